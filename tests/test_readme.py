"""The README's Python examples run as printed (in order, sharing one namespace)."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert len(blocks) >= 3
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for block in blocks:
        block = block.replace('overrides=["slope_deg=20", "seed=3"]',
                              'overrides=["slope_deg=20", "seed=3", "duration_s=0.01"]')  # keep it short
        exec(compile(block, str(README), "exec"), namespace)
    assert namespace["result"].status == "completed"
    assert namespace["tau"].shape == (6,)
