"""Reading a run folder (:mod:`momaslope.viz.run_data`): the columns of ``timeseries.csv`` are named in one
function, ``run_data._read_columns``, so that the log's layout can be switched there alone (the checker can
fail); a run that stopped on a numerical failure is read up to its first bad row; time must increase."""

import ast
from pathlib import Path

import numpy as np
import pytest

from momaslope.sim.simulator import column_names
from momaslope.viz.run_data import CONTACT_COLUMNS, RunFolderError, load_run

from .test_animation import write_synthetic_run

VIZ = Path(__file__).resolve().parents[2] / "src" / "momaslope" / "viz"
#: The function that names the log's columns, the list of contact columns it reads, and the names that
#: stand for columns.
READER = ("run_data.py", "_read_columns")
DEFINITIONS = {("run_data.py", "CONTACT_COLUMNS")}
COLUMN_HELPERS = {"column_names", "CONTACT_COLUMNS"}
#: Strings equal to a column name that are not one: the page's payload key read by data/animation.js.
NOT_COLUMNS = {("scene.py", "zmp_margin_m")}


def column_accesses(source: str, columns: set[str], *, module: str) -> list[tuple[int, str]]:
    """(line, what) of every column name in ``source`` outside :data:`READER` and :data:`DEFINITIONS`: a string
    equal to one of ``columns``, a load of :data:`COLUMN_HELPERS`, an attribute ``.columns`` (RunData's
    columns by name)."""
    found = []
    for top in ast.parse(source).body:
        if isinstance(top, ast.FunctionDef) and (module, top.name) == READER:
            continue
        if isinstance(top, ast.Assign) and any((module, getattr(target, "id", None)) in DEFINITIONS
                                               for target in top.targets):
            continue
        for node in ast.walk(top):
            if isinstance(node, ast.Constant) and node.value in columns and (module, node.value) not in NOT_COLUMNS:
                found.append((node.lineno, repr(node.value)))
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load) and node.id in COLUMN_HELPERS:
                found.append((node.lineno, node.id))
            elif isinstance(node, ast.Attribute) and node.attr == "columns":
                found.append((node.lineno, ".columns"))
    return sorted(found)


@pytest.fixture(scope="module")
def logged_columns(tmp_path_factory):
    """Every column name a run logs or the animation reads (the header of a synthetic run, the simulator's
    blocks for 1 to 7 joints, the contact columns)."""
    folder, _, _ = write_synthetic_run(tmp_path_factory.mktemp("columns") / "run", contacts=True, duration=0.1)
    names = set((folder / "timeseries.csv").read_text().splitlines()[0].split(","))
    for n_joints in range(1, 8):
        names.update(name for block in column_names(n_joints).values() for name in block)
    return names | set(CONTACT_COLUMNS)


@pytest.mark.parametrize("path", sorted(VIZ.glob("*.py")), ids=lambda path: path.name)
def test_only_the_reader_names_columns(path, logged_columns):
    found = column_accesses(path.read_text(), logged_columns, module=path.name)
    assert not found, f"{path.name}: column names outside run_data._read_columns at {found}"


def test_the_checker_sees_a_column_name(logged_columns):
    """Outside the reader every kind of access is found; inside it (and in the contact list) none."""
    source = ('CONTACT_COLUMNS = ("zmp_margin_m",)\n'
              'def frames(run):\n    return run.columns["x_m"], column_names(4), CONTACT_COLUMNS\n'
              'def _read_columns(path, n_joints):\n    return "x_m", column_names(n_joints)\n')
    in_frames = column_accesses(source, logged_columns, module="frames.py")
    assert in_frames == [(1, "'zmp_margin_m'"), (3, "'x_m'"), (3, ".columns"), (3, "CONTACT_COLUMNS"),
                         (3, "column_names"), (5, "'x_m'"), (5, "column_names")]
    in_reader_module = column_accesses(source, logged_columns, module="run_data.py")
    assert in_reader_module == [(3, "'x_m'"), (3, ".columns"), (3, "CONTACT_COLUMNS"), (3, "column_names")]


def test_a_run_is_read_up_to_its_first_row_that_is_not_finite(tmp_path):
    folder, _, _ = write_synthetic_run(tmp_path / "run", contacts=True, duration=1.0)
    path = folder / "timeseries.csv"
    lines = path.read_text().splitlines()
    complete = load_run(folder)
    cells = lines[31].split(",")  # data row 30
    cells[2] = "nan"
    lines[31] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    run = load_run(folder)
    series, whole = run.series, complete.series
    assert run.time.size == 30 and series.zeta.shape == (30, whole.zeta.shape[1])
    for name in ("time", "zeta", "desired_position", "position_error", "force", "normal_forces", "zmp_margin"):
        np.testing.assert_array_equal(getattr(series, name), getattr(whole, name)[:30])
    for name, values in run.columns.items():
        np.testing.assert_array_equal(values, complete.columns[name][:30])


def test_time_must_increase_strictly(tmp_path):
    folder, _, _ = write_synthetic_run(tmp_path / "run", contacts=False, duration=0.2)
    path = folder / "timeseries.csv"
    lines = path.read_text().splitlines()
    lines[6] = lines[5]  # a repeated sample
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(RunFolderError, match=r"timeseries.csv: column '\w+' must increase strictly"):
        load_run(folder)
