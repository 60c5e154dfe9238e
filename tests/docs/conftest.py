"""The built documentation site (``make docs`` → docs/_build/html) for the docs tests (``make docs-check``).

Every test that needs the site fails — never skips — when it is missing, with what to run.
"""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
SITE = DOCS / "_build" / "html"
#: Screenshots the browser tests take, to look at (and kept as artefacts of a CI run).
SCREENSHOTS = DOCS / "_build" / "screenshots"


def built_page(relative: str) -> Path:
    """The built page ``relative`` (e.g. ``"index.html"``); fails the test if the site or the page is missing."""
    if not (SITE / "index.html").is_file():
        pytest.fail(f"the documentation site is not built ({SITE / 'index.html'} is missing): run `make docs` "
                    f"before `make docs-check`", pytrace=False)
    page = SITE / relative
    if not page.is_file():
        pytest.fail(f"the built site has no page {relative} ({page})", pytrace=False)
    return page


@pytest.fixture
def site() -> Path:
    built_page("index.html")
    return SITE
