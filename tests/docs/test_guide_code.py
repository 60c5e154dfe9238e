"""The user guide's Python examples run as printed: page by page, in the guide's order, one namespace per page.

Only ```` ```python ```` fences count; a ``{code-block} python`` (a cluster, a long run) is shown, not run. Each page
runs in its own temporary folder, so the run folders its examples write do not land in the repository.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from .conftest import DOCS

GUIDE = DOCS / "guide"
FENCE = re.compile(r"^```python\n(.*?)^```", flags=re.S | re.M)


def guide_pages() -> list[Path]:
    """The pages of the guide's toctree, in its order."""
    index = (GUIDE / "index.md").read_text(encoding="utf-8")
    toctree = re.search(r"```\{toctree\}\n(.*?)```", index, flags=re.S)
    assert toctree, "docs/guide/index.md has no toctree"
    names = [line.strip() for line in toctree.group(1).splitlines() if line.strip() and not line.startswith(":")]
    return [GUIDE / f"{name}.md" for name in names]


def python_blocks(page: Path) -> list[str]:
    return FENCE.findall(page.read_text(encoding="utf-8"))


def test_every_guide_page_is_in_the_toctree():
    listed = {page.name for page in guide_pages()}
    files = {page.name for page in GUIDE.glob("*.md")} - {"index.md"}
    assert listed == files, f"guide pages not in docs/guide/index.md: {sorted(files - listed)}; listed but missing: {sorted(listed - files)}"


def test_the_block_finder_finds_fences_and_nothing_else():
    text = "a\n```python\nx = 1\n```\n```{code-block} python\ny = 2\n```\n```sh\nz\n```\n```python\nw = 3\n```\n"
    assert FENCE.findall(text) == ["x = 1\n", "w = 3\n"]


@pytest.mark.parametrize("page", guide_pages(), ids=lambda page: page.stem)
def test_guide_page_python_blocks_run(page, tmp_path, monkeypatch):
    blocks = python_blocks(page)
    assert blocks, f"{page.relative_to(DOCS)} has no ```python example (every guide page shows its task in Python)"
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": f"docs_guide_{page.stem}"}
    for number, block in enumerate(blocks, start=1):
        code = compile(block, f"{page.relative_to(DOCS)} (python block {number})", "exec")
        exec(code, namespace)  # noqa: S102 - the page's own examples
