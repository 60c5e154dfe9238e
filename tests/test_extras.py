"""Optional extras: the core runs with none of them; a command that needs one says in one ``error:`` line which
extra to install (exit 2), checked with the extra's modules made unimportable in a fresh process."""

import subprocess
import sys
from pathlib import Path

import pytest

from momaslope._extras import EXTRAS

pytestmark = pytest.mark.slow  # fresh processes with modules made unimportable


SRC = Path(__file__).resolve().parents[1] / "src"
TINY = ["--set", 'controller.name="pid"', "--set", "duration_s=0.002", "--no-progress"]


def cli_without(modules, argv, cwd):
    """Run the command line in a new process in which ``modules`` cannot be imported."""
    code = (f"import sys\nfor name in {list(modules)!r}:\n    sys.modules[name] = None\n"
            f"from momaslope.cli import main\nsys.exit(main({list(argv)!r}))\n")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd,
                          env={"PYTHONPATH": str(SRC), "PATH": "/usr/bin:/bin"}, timeout=600)


def one_error(process) -> str:
    lines = [line for line in process.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), process.stderr
    return lines[0]


def test_the_core_needs_no_extra(tmp_path):
    every = [name for modules in EXTRAS.values() for name in modules]
    process = cli_without(every, ["run", "paper", "--no-figures", "--out", str(tmp_path / "run"), *TINY], tmp_path)
    assert process.returncode == 0, process.stderr
    assert (tmp_path / "run" / "metrics.json").is_file()
    checked = cli_without(every, ["check-model", "--samples", "1"], tmp_path)
    assert checked.returncode == 0, checked.stderr
    assert "MuJoCo's independent checks not run: they need the 'mujoco' extra" in checked.stdout


@pytest.mark.parametrize("extra, argv", [
    ("mujoco", ["run", "paper", "--set", 'integration.plant="mujoco"', *TINY]),
    ("mujoco", ["mjcf", "pioneer3dx-powercube4"]),
    ("batch", ["compare", "paper", "--controllers", "pid", "--workers", "2", *TINY]),
    ("retime", ["retime", "paper", "--friction-margin", "0.05"]),
    ("rl", ["env-check", "paper", "--set", "duration_s=0.002"]),
])
def test_a_command_names_its_missing_extra(tmp_path, extra, argv):
    out = ["--out", str(tmp_path / "out")] if argv[0] in ("run", "compare", "retime") else []
    process = cli_without(EXTRAS[extra], [*argv, *out], tmp_path)
    assert process.returncode == 2, process.stderr
    assert f"needs the '{extra}' extra: pip install 'momaslope[{extra}]'" in one_error(process)
    assert "Traceback" not in process.stderr
    assert not (tmp_path / "out").exists()  # nothing was written


def test_the_animation_names_the_viz_extra(tmp_path):
    from momaslope.cli import main
    assert main(["run", "paper", "--no-figures", "--out", str(tmp_path / "run"), *TINY]) == 0
    for fmt, module in (("html", "meshcat"), ("mp4", "imageio_ffmpeg")):
        process = cli_without([module], ["animate", str(tmp_path / "run"), "--format", fmt], tmp_path)
        assert process.returncode == 2, process.stderr
        assert "needs the 'viz' extra: pip install 'momaslope[viz]'" in one_error(process)
    assert sorted(path.name for path in (tmp_path / "run").iterdir()) == ["metrics.json", "scenario.toml",
                                                                          "timeseries.csv"]
