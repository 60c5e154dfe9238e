"""Reading a run folder (:mod:`momaslope.viz.run_data`): a run that stopped on a numerical failure is read up to
its first bad row; time must increase. (That only the log layout spells column names: tests/sim/test_log_layout.py.)"""

import numpy as np
import pytest

from momaslope.viz.run_data import RunFolderError, load_run

from .test_animation import write_synthetic_run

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
