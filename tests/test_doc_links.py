"""Comments in the package's data files and code cite the documentation by label (``docs: guide-contact``):
every label cited exists in ``docs/`` (docstrings cite with ``:ref:``, which the docs build checks)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CITE = re.compile(r"docs:\s*(?:#\s*)?([a-z][a-z0-9-]+)")


def labels() -> set[str]:
    return {match for path in (ROOT / "docs").rglob("*.md")
            for match in re.findall(r"^\(([a-z][a-z0-9-]*)\)=\s*$", path.read_text(), flags=re.M)}


def citations() -> list[tuple[str, str]]:
    found = []
    for path in sorted((ROOT / "src" / "momaslope").rglob("*")):
        if path.suffix in (".py", ".toml"):
            found += [(str(path.relative_to(ROOT)), label) for label in CITE.findall(path.read_text())]
    return found


def test_every_cited_label_exists():
    known = labels()
    assert {"guide-contact", "explain-learning", "guide-redundant"} <= known  # the docs have labels at all
    missing = [(path, label) for path, label in citations() if label not in known]
    assert not missing, f"comments cite labels the docs do not have: {missing}"
    assert len(citations()) >= 20


def test_the_citation_pattern_reads_a_wrapped_comment():
    assert CITE.findall("see the docs (docs:\n# guide-redundant) and docs: explain-numerics") == [
        "guide-redundant", "explain-numerics"]
