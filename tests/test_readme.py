"""The README is one page, and its Python example runs as printed (shortened: the run to 0.01 s)."""

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"

#: The one run in the README's example, and how the test shortens it. If the README's wording changes, the
#: test fails here instead of running the full scenario.
LONG_RUN = 'overrides=["slope_deg=20", "seed=3"]'
SHORT_RUN = 'overrides=["slope_deg=20", "seed=3", "duration_s=0.01"]'


def test_readme_is_one_page_that_links_existing_pages():
    text = README.read_text()
    assert len(text.splitlines()) < 200
    for target in re.findall(r"\]\(([^)#]+)\)", text):
        if not target.startswith(("http://", "https://")):
            assert (README.parent / target).exists(), f"README links a missing file: {target}"


def test_readme_python_example_runs(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert len(blocks) == 1, "the README keeps one Python example (the rest is in docs/)"
    assert blocks[0].count(LONG_RUN) == 1, f"the example must contain {LONG_RUN} exactly once"
    for line in blocks[0].splitlines():  # only the public API
        assert not re.search(r"momaslope\.[a-z_]+\.", line) and "from momaslope" not in line, line
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(blocks[0].replace(LONG_RUN, SHORT_RUN), str(README), "exec"), namespace)
    assert namespace["result"].status == "completed" and namespace["result"].simulated_s == 0.01
    assert namespace["tau"].shape == (6,) and np.all(np.isfinite(namespace["tau"]))
    assert namespace["report"].metrics["status"] == "completed"
    assert (tmp_path / "runs" / "quick" / "metrics.json").is_file()
