"""The animation's page (:mod:`momaslope.viz.page`): its HTML template and its player are package data that
a wheel ships, and the written page is made of them, every placeholder filled."""

import tomllib
from fnmatch import fnmatch
from pathlib import Path

from momaslope.viz.animation import animate_run

from .test_animation import write_synthetic_run

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "src" / "momaslope"
DATA = PACKAGE / "viz" / "data"
PLACEHOLDERS = ("__TITLE__", "__DATA__", "__VIEWER__", "__PLAYER__")


def test_the_page_files_are_package_data():
    globs = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["momaslope"]
    files = sorted(path for path in DATA.iterdir() if path.is_file() and path.suffix != ".py")
    assert {path.name for path in files} >= {"animation.html", "animation.js"}
    for path in files:
        relative = path.relative_to(PACKAGE).as_posix()
        assert any(fnmatch(relative, pattern) for pattern in globs), (
            f"{relative} is not matched by [tool.setuptools.package-data] momaslope = {globs}")


def test_the_page_is_the_template_with_the_player(tmp_path):
    template, player = (DATA / "animation.html").read_text(), (DATA / "animation.js").read_text()
    assert all(template.count(name) >= 1 for name in PLACEHOLDERS)
    folder, _, _ = write_synthetic_run(tmp_path / "run", contacts=False, duration=0.2)
    page = animate_run(folder).read_text(encoding="utf-8")
    assert not any(name in page for name in PLACEHOLDERS)
    assert page.count(player) == 1
    head, tail = template.split("__DATA__")
    assert page.startswith(head.split("__TITLE__")[0]) and page.endswith(tail.split("__PLAYER__")[1])
