"""Turning pydantic validation errors into the one-line messages of robot and scenario files."""

from __future__ import annotations

from pydantic import ValidationError

__all__ = ["first_error"]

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
