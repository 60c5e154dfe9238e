"""Reading robot and scenario files, and turning pydantic validation errors into one-line messages."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from pydantic import ValidationError

__all__ = ["first_error", "read_toml_document"]

_BRANCH_NAMES = ("float", "int", "list[float]", "list[int]", "bool", "str", "none")


def _field_path(location: tuple) -> str:
    parts: list[str] = []
    for part in location:
        if isinstance(part, int):
            parts[-1:] = [f"{parts[-1]}[{part}]"] if parts else [f"[{part}]"]
        elif part in _BRANCH_NAMES or "[" in str(part) or "Annotated" in str(part) \
                or str(part).startswith(("constrained-", "function-")):
            continue  # the names pydantic gives the branches of a union (scalar-or-list fields)
        else:
            parts.append(str(part))
    return ".".join(parts) or "(top level)"


def _message(error: dict) -> str:
    kind = error["type"]
    if kind == "missing":
        return "is required but missing"
    if kind == "extra_forbidden":
        return "is not a known key (check the spelling)"
    message = error["msg"].removeprefix("Value error, ")
    if "input" in error and not isinstance(error["input"], dict):
        return f"{message}, got {error['input']!r}"
    return message


def first_error(exc: ValidationError) -> str:
    """``"field '<dotted.path[i]>' <what is allowed>, got <value>"`` for the first error of ``exc``."""
    error = exc.errors()[0]
    return f"field '{_field_path(error['loc'])}' {_message(error)}"


def read_toml_document(name_or_path, *, builtins: list[str], package: str, noun: str, label: str,
                       error: type[Exception], relative_to: Path | None = None) -> tuple[dict, str, Path | None]:
    """Parse a builtin document (by name, from ``package``) or a TOML file (by path).

    Returns the parsed data, its source (``builtin:<name>`` or the path) and the file's folder (None for a
    builtin). Every failure is ``error`` with one line: ``unknown <noun> '<name>': …``, ``<label> <path>:
    cannot be read (…)``, ``… is not UTF-8 text`` or ``… is not valid TOML (…)``.
    """
    text_name = str(name_or_path)
    if text_name in builtins:
        source, folder = f"builtin:{text_name}", None
        text = (resources.files(package) / f"{text_name}.toml").read_text(encoding="utf-8")
    else:
        path = Path(name_or_path)
        if relative_to is not None and not path.is_absolute():
            path = relative_to / path
        if path.suffix != ".toml" and not path.exists():
            raise error(f"unknown {noun} '{text_name}': give a builtin name ({', '.join(builtins)}) "
                        f"or a path to a .toml file")
        source, folder = str(path), path.parent
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise error(f"{label} {path}: cannot be read ({exc.strerror or exc})") from None
        except UnicodeDecodeError:
            raise error(f"{label} {path}: is not UTF-8 text") from None
    try:
        return tomllib.loads(text), source, folder
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{label} {source}: is not valid TOML ({exc})") from None
