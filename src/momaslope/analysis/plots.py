"""Figures of a run in the style of the paper's Fig. 4, plus the torques (which the paper omits).

Matplotlib figures made directly (``matplotlib.figure.Figure`` on its own Agg canvas), without pyplot, so
nothing here selects a backend or keeps global figure state; every function writes one PNG and returns its
path. Each figure is laid out once, its legends are placed once (where ``loc="best"`` puts them), and it is
drawn once (``savefig`` would lay out and draw twice, and search for the best legend place in every pass); a
long series is drawn from its per-pixel-column extremes (:mod:`momaslope.analysis.decimate`), which
rasterise like the whole series. The figures share one mathtext parser (each Agg renderer would parse the
same ``$...$`` labels again), a legend inside its axes stays out of the layout, and a title sits at the axes'
top (the default place, without Matplotlib's search for top tick labels): the same pixels in less time
(benchmarks/results/figures.json).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.mathtext import MathTextParser

from ..model.contact import CONTACT_NAMES
from ..sim.log_layout import CONTACT_DEMAND, CONTACT_NORMAL, CONTACT_ZMP_MARGIN
from ..sim.result import Result
from .decimate import decimate_path, decimate_series

__all__ = ["FIGURES", "CONTACT_FIGURE", "plot_all", "plot_locus", "plot_contact", "load_fonts"]

#: The figures :func:`plot_all` writes into a run folder: the paper's Fig. 4(a)–(f), then the torques.
FIGURES = ("fig4a_locus.png", "fig4b_disturbance.png", "fig4c_position_error.png", "fig4d_euler_error.png",
           "fig4e_velocity_error.png", "fig4f_euler_rate_error.png", "torques.png")
#: The contact figure (:func:`plot_contact`): normal forces, friction demand and stability margins.
CONTACT_FIGURE = "contact.png"
_POSITION_LABELS = ("$x$", "$y$", "$z$")
_EULER_LABELS = (r"$\phi$", r"$\theta$", r"$\psi$")


_DPI = 120  # of every PNG; the figures are made at it, so the layout is computed once, at the resolution drawn
#: One parser for every figure's mathtext: Matplotlib caches parses per parser, and each Agg renderer has its own.
_MATHTEXT = MathTextParser("path")


def _figure(width_in: float, height_in: float) -> Figure:
    """A figure of the given size at 120 dpi under the constrained layout, on its own Agg canvas (whose
    renderer uses the shared mathtext parser, where the renderer has one)."""
    figure = Figure(figsize=(width_in, height_in), dpi=_DPI, layout="constrained")
    renderer = FigureCanvasAgg(figure).get_renderer()
    if hasattr(renderer, "mathtext_parser"):
        renderer.mathtext_parser = _MATHTEXT
    return figure


def _title(axis, text: str) -> None:
    """The axes' title at its default place (y = 1, above the axes); given explicitly, Matplotlib skips its
    search for top tick labels to clear, which the figures here do not have (and which costs a tick pass)."""
    axis.set_title(text, fontsize=10, y=1.0)


def _buckets(figure: Figure) -> int:
    """One decimation bucket per pixel column of the whole figure (at least one per column of any axes)."""
    return int(np.ceil(figure.get_figwidth() * figure.dpi))


def _legend(axis, **options):
    """A legend to be placed where Matplotlib's ``loc="best"`` puts it, worked out once by ``_save``
    (Matplotlib would redo that search, over every vertex of every line, in each layout pass and the draw).
    It lies inside its axes, so it is left out of the layout (which would measure it for nothing)."""
    legend = axis.legend(loc="upper right", **options)
    legend.set_in_layout(False)
    return legend


def _save(figure: Figure, path: Path, best=()) -> Path:
    """Lay out, place the ``best`` legends, draw and write the figure, each once.

    The constrained layout runs once and is then frozen (``savefig`` lays out and draws twice); each legend
    of ``best`` is then put, by Matplotlib's own search, where ``loc="best"`` would draw it, and pinned there.
    """
    with warnings.catch_warnings():  # very short runs: the layout may not fit; the figure is still written
        warnings.simplefilter("ignore", UserWarning)
        try:
            figure.get_layout_engine().execute(figure)
        except ValueError:  # a degenerate layout: as Figure.draw does, draw without it
            pass
        figure.set_layout_engine("none")
        renderer = figure.canvas.get_renderer()
        for legend in best:
            legend.set_loc("best")
            corner, anchor = legend.get_window_extent(renderer).p0, legend.get_bbox_to_anchor()
            if anchor.width > 0 and anchor.height > 0:
                legend.set_loc(((corner[0] - anchor.x0) / anchor.width, (corner[1] - anchor.y0) / anchor.height))
        figure.canvas.print_png(path, pil_kwargs={"compress_level": 3})
    return path


def load_fonts() -> None:
    """Draw one small figure off screen with the figures' text (tick labels, mathtext, a legend, an
    annotation): loads the fonts and fills Matplotlib's font caches, the ~0.2 s the first :func:`plot_all`
    of a process would otherwise pay. :func:`momaslope.run_to_folder` calls it in a background thread while
    the run simulates."""
    figure = _figure(2.0, 1.5)
    axis = figure.subplots()
    axis.plot([0.0, 1.0], [0.0, 1.0], label=r"$\dot e_{x}$")
    axis.set_xlabel("time (s)")
    _title(axis, "fonts")
    _legend(axis, fontsize=8)
    axis.annotate("F_ext", (0.5, 0.5), fontsize=8)
    figure.canvas.draw()


def _mark_events(axis, events):
    for time, label in events:
        axis.axvline(time, color="0.5", linestyle=":", linewidth=1.0)
        axis.annotate(label, (time, 1.0), xycoords=("data", "axes fraction"), fontsize=8, color="0.3",
                      xytext=(3, -10), textcoords="offset points")


def _plot_series(axis, time, series, labels, buckets: int, **style) -> None:
    """One line per series (rows of ``series``), drawn decimated."""
    for (x, y), label in zip(decimate_series(time, series, buckets=buckets), labels):
        axis.plot(x, y, label=label, **style)


def _time_plot(path: Path, time, series, labels, ylabel, title, events=(), limits=None) -> Path:
    figure = _figure(7.0, 3.6)
    axis = figure.subplots()
    for index, ((x, y), label) in enumerate(zip(decimate_series(time, series, buckets=_buckets(figure)), labels)):
        line, = axis.plot(x, y, linewidth=1.1, label=label)
        if limits is not None:
            for sign in (1, -1):
                axis.axhline(sign * limits[index], color=line.get_color(), linestyle="--", linewidth=0.7, alpha=0.6)
    axis.set_xlabel("time (s)")
    axis.set_ylabel(ylabel)
    _title(axis, title)
    axis.grid(True, alpha=0.3)
    axis.set_xlim(time[0], time[-1]) if len(time) > 1 else None
    legend = _legend(axis, fontsize=8, ncol=min(len(labels), 6))
    _mark_events(axis, events)
    return _save(figure, path, best=[legend])


def plot_locus(path: Path, result: Result, *, title: str = "Fig. 4(a): desired and controlled locus") -> Path:
    """3-D locus of the end-effector in frame B: desired (dashed) and controlled (solid), start and end."""
    figure = _figure(6.4, 5.2)
    buckets = _buckets(figure)
    desired = decimate_path(result.time, result.get("pose_d")[:, :3], buckets=buckets)
    actual = decimate_path(result.time, result.get("pose")[:, :3], buckets=buckets)
    axis = figure.add_subplot(projection="3d")
    axis.plot(*desired.T, "--", color="C1", linewidth=1.6, label="desired")
    axis.plot(*actual.T, color="C0", linewidth=1.0, label="controlled")
    axis.scatter(*desired[0], color="k", marker="o", s=18, label="start")
    axis.scatter(*desired[-1], color="k", marker="s", s=18, label="end")
    axis.set_xlabel("$X_B$ (m)")
    axis.set_ylabel("$Y_B$ (m)")
    axis.set_zlabel("$Z_B$ (m)")
    axis.set_title(title, fontsize=10)
    axis.legend(loc="upper left", fontsize=8)
    return _save(figure, path)


def plot_all(result: Result, out_dir: Path, *, n_joints: int, torque_limits, title: str = "",
             events=(), friction: float | None = None) -> list[Path]:
    """Write every figure of :data:`FIGURES` into ``out_dir``; ``events`` is [(time, label)] to mark.

    With ``friction`` (the ground's μ) and the contact columns, also :data:`CONTACT_FIGURE`.
    """
    out_dir = Path(out_dir)
    time = result.time
    actuator_labels = [rf"$\tau_{{{name}}}$" for name in result.layout.actuators]
    error, error_rate = result.get("error"), result.get("error_rate")
    prefix = f"{title}: " if title else ""
    paths = [plot_locus(out_dir / FIGURES[0], result, title=f"{prefix}Fig. 4(a) desired and controlled locus")]
    paths.append(_time_plot(out_dir / FIGURES[1], time, result.get("tau_dist").T,
                            actuator_labels, "disturbance torque (N·m)", f"{prefix}Fig. 4(b) disturbance torques",
                            events))
    paths.append(_time_plot(out_dir / FIGURES[2], time, 1e3 * error[:, :3].T,
                            [f"$e_{label[1]}$" for label in _POSITION_LABELS], "position error (mm)",
                            f"{prefix}Fig. 4(c) position errors", events))
    paths.append(_time_plot(out_dir / FIGURES[3], time, np.degrees(error[:, 3:].T),
                            [rf"$e_{{{label[1:-1]}}}$" for label in _EULER_LABELS], "Euler angle error (deg)",
                            f"{prefix}Fig. 4(d) Euler angle errors", events))
    paths.append(_time_plot(out_dir / FIGURES[4], time, 1e3 * error_rate[:, :3].T,
                            [rf"$\dot e_{label[1]}$" for label in _POSITION_LABELS], "velocity error (mm/s)",
                            f"{prefix}Fig. 4(e) linear velocity errors", events))
    paths.append(_time_plot(out_dir / FIGURES[5], time, np.degrees(error_rate[:, 3:].T),
                            [rf"$\dot e_{{{label[1:-1]}}}$" for label in _EULER_LABELS],
                            "Euler rate error (deg/s)", f"{prefix}Fig. 4(f) Euler angle rate errors", events))
    paths.append(_time_plot(out_dir / FIGURES[6], time, result.get("tau").T,
                            actuator_labels, "torque (N·m)", f"{prefix}actuator torques (dashed: limits)",
                            events, limits=np.asarray(torque_limits)))
    if result.layout.has("contact") and friction is not None:
        paths.append(plot_contact(out_dir / CONTACT_FIGURE, result, friction=friction, title=prefix, events=events))
    return paths


def plot_contact(path: Path, result: Result, *, friction: float, title: str = "", events=()) -> Path:
    """Normal forces, μ_req against the ground's μ, and the ZMP margin over time (three panels)."""
    time, columns = result.time, result.columns
    figure = _figure(7.0, 7.2)
    buckets = _buckets(figure)
    axes = figure.subplots(3, 1, sharex=True)
    _plot_series(axes[0], time, [columns[column] for column in CONTACT_NORMAL], CONTACT_NAMES, buckets,
                 linewidth=1.1)
    axes[0].axhline(0.0, color="k", linewidth=0.8)
    axes[0].set_ylabel("normal force (N)")
    _plot_series(axes[1], time, [columns[column] for column in CONTACT_DEMAND],
                 [f"μ_req {name}" for name in CONTACT_NAMES], buckets, linewidth=1.1)
    axes[1].axhline(friction, color="C3", linestyle="--", linewidth=1.0, label=f"ground μ = {friction:g}")
    axes[1].set_ylabel("friction demand")
    _plot_series(axes[2], time, [1e3 * columns[CONTACT_ZMP_MARGIN]], ["ZMP margin"], buckets, linewidth=1.1,
                 color="C2")
    axes[2].axhline(0.0, color="k", linewidth=0.8)
    axes[2].set_ylabel("ZMP margin (mm)")
    axes[2].set_xlabel("time (s)")
    _title(axes[0], f"{title}contact forces and margins (from the logged samples)")
    legends = []
    for axis in axes:
        axis.grid(True, alpha=0.3)
        legends.append(_legend(axis, fontsize=8))
        _mark_events(axis, events)
    if len(time) > 1:
        axes[2].set_xlim(time[0], time[-1])
    return _save(figure, path, best=legends)
