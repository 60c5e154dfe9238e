"""run_to_folder's figures: prepared in a background thread while the run simulates, which the compiled
loops allow by releasing the GIL, and the thread finished before anything is drawn and before it returns."""

import threading
import time

import pytest

from momaslope import load_scenario, run_to_folder
from momaslope.analysis.plots import CONTACT_FIGURE, FIGURES
from momaslope.runs import report


@pytest.mark.parametrize("figures", [True, False])
def test_figures_prepared_in_the_background_and_joined(tmp_path, monkeypatch, figures):
    started, drawn_after = [], []
    in_background = report.in_background

    def recording(function, *, name):
        thread = in_background(function, name=name)
        started.append(thread)
        return thread

    monkeypatch.setattr(report, "in_background", recording)
    prepare, run_written = report._prepare_figures, threading.Event()
    write_metrics = report.write_metrics

    def writing_metrics(*args, **kwargs):
        write_metrics(*args, **kwargs)
        run_written.set()

    def slow_preparation():  # still running after the run and its files: the join must wait for it
        run_written.wait(timeout=600)
        time.sleep(0.3)
        prepare()

    monkeypatch.setattr(report, "write_metrics", writing_metrics)
    monkeypatch.setattr(report, "_prepare_figures", slow_preparation)
    plot_all = report.__dict__.get("plot_all")
    assert plot_all is None, "plot_all is imported where it is used, after the join"
    from momaslope.analysis import plots
    original = plots.plot_all

    def plotting(*args, **kwargs):
        drawn_after.append([thread.is_alive() for thread in started])
        return original(*args, **kwargs)

    monkeypatch.setattr(plots, "plot_all", plotting)
    scenario = load_scenario("paper", overrides=["duration_s=0.05"])
    written = run_to_folder(scenario, tmp_path / "run", figures=figures)
    assert len(started) == (1 if figures else 0)
    assert not any(thread.is_alive() for thread in started)
    assert not [thread for thread in threading.enumerate() if thread.name == "prepare figures"]
    names = {path.name for path in written.files}
    if figures:
        assert drawn_after == [[False]], "drawn once, after the background thread ended"
        assert {*FIGURES, CONTACT_FIGURE} <= names
    else:
        assert drawn_after == [] and not any(name.endswith(".png") for name in names)


def test_the_compiled_loops_release_the_gil():
    """The kernels a run spends its time in are compiled ``nogil``: another thread of the process (the
    figures' preparation) runs meanwhile."""
    from momaslope.sim.compiled_loop import _loop
    from momaslope.sim.mujoco_loop import _periods
    for dispatcher in (_loop, _periods):
        assert dispatcher.targetoptions.get("nogil") is True, dispatcher.py_func.__name__
