"""The figures: the decimation for drawing against a brute-force computation per bucket (random data with
spikes and NaNs, and generated cases), the decimated line rasterised against the whole line, the legends
placed where Matplotlib's ``loc="best"`` puts them, and every file of a short run written."""

import math

import matplotlib
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from momaslope import load_scenario, run_scenario
from momaslope.analysis import plots
from momaslope.analysis.decimate import DECIMATE_ABOVE, bucket_extremes, decimate_path, decimate_series


def _buckets_by_hand(x, buckets):
    """The bucket of each sample, one sample at a time: [x0, x_end] cut into ``buckets`` equal widths."""
    span = x[-1] - x[0]
    return np.array([min(int((value - x[0]) * buckets / span), buckets - 1) for value in x])


def _check_against_brute_force(x, y, buckets):
    """Every property of :func:`bucket_extremes` checked against a plain loop over the buckets."""
    (kept,) = bucket_extremes(x, y, buckets=buckets)
    assert np.all(np.diff(kept) > 0), "kept samples in time order, none twice"
    assert kept[0] == 0 and kept[-1] == x.size - 1
    which = _buckets_by_hand(x, buckets)
    for bucket in np.unique(which):
        inside = np.flatnonzero(which == bucket)
        kept_inside = kept[which[kept] == bucket]
        assert kept_inside[0] == inside[0] and kept_inside[-1] == inside[-1], f"bucket {bucket}: first and last"
        assert kept_inside.size <= 5
        values, kept_values = y[inside], y[kept_inside]
        if np.all(np.isnan(values)):
            continue
        assert np.nanmin(kept_values) == np.nanmin(values), f"bucket {bucket}: the minimum"
        assert np.nanmax(kept_values) == np.nanmax(values), f"bucket {bucket}: the maximum"
        assert np.isnan(kept_values).any() == np.isnan(values).any(), f"bucket {bucket}: a gap stays a gap"
    if not np.all(np.isnan(y)):
        assert np.nanmin(y[kept]) == np.nanmin(y) and np.nanmax(y[kept]) == np.nanmax(y)
    return kept


def _spiky_series(rng, n):
    y = np.cumsum(rng.standard_normal(n)) * 0.01 + 0.1 * rng.standard_normal(n)
    y[rng.integers(0, n, 12)] += rng.choice([-5.0, 5.0], 12) * rng.uniform(1, 3, 12)  # spikes
    y[n // 3] = 40.0  # one sample far above everything else
    y[n // 2: n // 2 + 37] = np.nan  # a gap over several buckets
    y[rng.integers(0, n, 20)] = np.nan  # single missing samples
    return y


def test_extremes_of_every_bucket_kept_random_data_with_spikes_and_nans():
    rng = np.random.default_rng(7)
    n = 50_000
    x = np.sort(rng.uniform(0.0, 12.0, n))  # uneven sampling: buckets of different sizes
    x[0], x[-1] = 0.0, 12.0
    y = _spiky_series(rng, n)
    kept = _check_against_brute_force(x, y, buckets=840)
    assert kept.size < n / 10
    assert y[n // 3] in y[kept]
    # several series at once: each gets the same samples as alone
    table = np.vstack([y, -y, rng.standard_normal(n)])
    for row, together in zip(table, bucket_extremes(x, table, buckets=840)):
        np.testing.assert_array_equal(together, bucket_extremes(x, row, buckets=840)[0])


def test_a_single_sample_spike_and_an_all_nan_bucket():
    x = np.linspace(0.0, 1.0, 10_001)
    y = np.zeros_like(x)
    y[4321] = -1e-9  # the only sample below zero
    y[100:400] = np.nan
    kept = _check_against_brute_force(x, y, buckets=100)
    assert 4321 in kept
    [(x_drawn, y_drawn)] = decimate_series(x, y, buckets=100)
    assert np.nanmin(y_drawn) == -1e-9 and np.isnan(y_drawn).any()
    assert x_drawn[0] == x[0] and x_drawn[-1] == x[-1]


@settings(max_examples=60, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), n=st.integers(1, 600), buckets=st.integers(1, 50))
def test_extremes_kept_generated(data, n, buckets):
    y = data.draw(hnp.arrays(np.float64, n, elements=st.one_of(
        st.floats(-1e6, 1e6, allow_nan=False), st.just(math.nan), st.just(0.0))))
    steps = data.draw(hnp.arrays(np.float64, n, elements=st.sampled_from([0.0, 0.5, 1.0, 3.0])))
    x = np.cumsum(steps)  # non-decreasing, with repeated times
    if x[-1] == x[0]:
        (kept,) = bucket_extremes(x, y, buckets=buckets)  # no span: one bucket
        assert kept[0] == 0 and kept[-1] == n - 1
        if not np.all(np.isnan(y)):
            assert np.nanmin(y[kept]) == np.nanmin(y) and np.nanmax(y[kept]) == np.nanmax(y)
        return
    _check_against_brute_force(x, y, buckets)


def test_short_series_untouched():
    x = np.linspace(0.0, 12.0, 2401)
    table = np.vstack([np.sin(x), np.cos(x)])
    for (x_drawn, y_drawn), row in zip(decimate_series(x, table, buckets=840), table):
        assert x_drawn is x or np.shares_memory(x_drawn, x)
        np.testing.assert_array_equal(y_drawn, row)
    assert decimate_series(x, table, buckets=math.ceil(2401 / DECIMATE_ABOVE))[0][0].size == 2401
    assert decimate_series(x, table, buckets=2401 // DECIMATE_ABOVE)[0][0].size < 2401  # just above: decimated
    points = np.column_stack([x, np.sin(x), np.cos(x)])
    np.testing.assert_array_equal(decimate_path(x, points, buckets=840), points)
    assert bucket_extremes(x[:1], table[:, :1], buckets=840)[0].tolist() == [0]


def test_path_keeps_every_coordinates_extremes():
    rng = np.random.default_rng(3)
    n = 30_000
    t = np.linspace(0.0, 12.0, n)
    points = np.column_stack([np.cos(t), np.sin(t), 0.01 * rng.standard_normal(n)])
    points[777, 2] = 9.0
    drawn = decimate_path(t, points, buckets=300)
    assert drawn.shape[0] < n / 5
    np.testing.assert_array_equal(drawn[[0, -1]], points[[0, -1]])
    assert 9.0 in drawn[:, 2]
    # the sample index as a fourth coordinate (increasing: its extremes are the first and last, kept anyway)
    tagged = decimate_path(t, np.column_stack([points, np.arange(n)]), buckets=300)
    np.testing.assert_array_equal(tagged[:, :3], drawn)
    kept = tagged[:, 3].astype(int)
    which = _buckets_by_hand(t, 300)
    for bucket in range(300):
        inside = which == bucket
        for axis in range(3):
            assert points[kept[which[kept] == bucket], axis].max() == points[inside, axis].max()
            assert points[kept[which[kept] == bucket], axis].min() == points[inside, axis].min()


def _painted(x, y):
    """The pixels a 1-px black line through (x, y) paints on a 7 × 3.6 in axes at 120 dpi (no smoothing,
    no path simplification), as a boolean image."""
    with matplotlib.rc_context({"path.simplify": False}):
        figure = Figure(figsize=(7.0, 3.6), dpi=120)
        FigureCanvasAgg(figure)
        axis = figure.add_axes((0.0, 0.0, 1.0, 1.0))
        axis.set_axis_off()
        axis.plot(x, y, color="k", linewidth=1.0, antialiased=False)
        axis.set_xlim(x[0], x[-1])
        axis.set_ylim(-3.0, 3.5)
        figure.canvas.draw()
        return np.asarray(figure.canvas.buffer_rgba())[..., 0] < 128


def _column_extents(image):
    rows = np.arange(image.shape[0])[:, None]
    return np.where(image, rows, image.shape[0]).min(axis=0), np.where(image, rows, -1).max(axis=0)


def test_decimated_line_paints_what_the_whole_line_paints():
    rng = np.random.default_rng(1)
    n = 40_000
    t = np.linspace(0.0, 12.0, n)
    y = np.sin(t) + 0.05 * rng.standard_normal(n)
    y[12345], y[30000] = 3.0, -2.5
    y[20000:20100] = np.nan
    [(t_drawn, y_drawn)] = decimate_series(t, y, buckets=840)
    assert t_drawn.size < n / 10
    whole, drawn = _painted(t, y), _painted(t_drawn, y_drawn)
    rows_whole, rows_drawn = np.flatnonzero(whole.any(axis=1)), np.flatnonzero(drawn.any(axis=1))
    assert (rows_whole[0], rows_whole[-1]) == (rows_drawn[0], rows_drawn[-1]), "the same y-range"
    np.testing.assert_array_equal(whole.any(axis=0), drawn.any(axis=0))
    # per pixel column, each line's extent lies within the other's over the neighbouring columns (±1 px:
    # a 1-px stroke of a slanted segment reaches into the next column)
    for first, second in ((whole, drawn), (drawn, whole)):
        low, high = _column_extents(first)
        other_low, other_high = _column_extents(second)
        near_low = np.minimum.reduce([np.r_[other_low[1:], 10**6], other_low, np.r_[10**6, other_low[:-1]]])
        near_high = np.maximum.reduce([np.r_[other_high[1:], -1], other_high, np.r_[-1, other_high[:-1]]])
        painted = high >= 0
        assert np.all(low[painted] >= near_low[painted] - 1) and np.all(high[painted] <= near_high[painted] + 1)


def _legend_figure(n):
    figure = Figure(figsize=(7.0, 3.6), dpi=120, layout="constrained")
    FigureCanvasAgg(figure)
    axis = figure.subplots()
    t = np.linspace(0.0, 12.0, n)
    axis.plot(t, t / 12.0, label="rises to the upper right")
    axis.plot(t, 0.5 + 0.4 * np.sin(t), label="waves")
    axis.set_title("a title")
    return figure, axis


def test_legends_placed_where_matplotlib_puts_loc_best(tmp_path):
    reference, axis = _legend_figure(500)
    axis.legend(loc="best", fontsize=8)
    reference.savefig(tmp_path / "reference.png", dpi=120)
    figure, axis = _legend_figure(500)
    plots._save(figure, tmp_path / "ours.png", best=[plots._legend(axis, fontsize=8)])
    ours, theirs = (np.asarray(Image.open(tmp_path / name)) for name in ("ours.png", "reference.png"))
    np.testing.assert_array_equal(ours, theirs)
    legend = axis.get_legend().get_window_extent()
    assert legend.x1 < axis.bbox.x1 - 100, "moved from the upper right corner it was laid out in"


@pytest.fixture(scope="module")
def short_run():
    return run_scenario(load_scenario("paper", overrides=["duration_s=0.05"]))


def test_plot_all_writes_every_figure(short_run, tmp_path):
    paths = plots.plot_all(short_run, tmp_path, n_joints=4, torque_limits=[80.0] * 6, title="paper / anfc",
                           events=[(0.02, "F_ext 20 N")], friction=0.8)
    assert [path.name for path in paths] == [*plots.FIGURES, plots.CONTACT_FIGURE]
    for path in paths:
        with Image.open(path) as image:
            assert image.format == "PNG" and image.size[0] in (768, 840)
            assert np.asarray(image.convert("L")).min() < 100, f"{path.name}: something drawn"
    assert sorted(item.name for item in tmp_path.iterdir()) == sorted(path.name for path in paths)


def _time_plot_by_hand(path, time, series, labels, ylabel, title, events):
    """What ``plots._time_plot`` draws, with Matplotlib's defaults only: the constrained layout run by
    ``savefig``, the legend in the layout at ``loc="best"``, the title placed by Matplotlib's own search, the
    renderer's own mathtext parser."""
    figure = Figure(figsize=(7.0, 3.6), dpi=120, layout="constrained")
    FigureCanvasAgg(figure)
    axis = figure.subplots()
    for (x, y), label in zip(decimate_series(time, series, buckets=840), labels):
        axis.plot(x, y, linewidth=1.1, label=label)
    axis.set_xlabel("time (s)")
    axis.set_ylabel(ylabel)
    axis.set_title(title, fontsize=10)
    axis.grid(True, alpha=0.3)
    axis.set_xlim(time[0], time[-1])
    axis.legend(loc="best", fontsize=8, ncol=len(labels))
    for when, text in events:
        axis.axvline(when, color="0.5", linestyle=":", linewidth=1.0)
        axis.annotate(text, (when, 1.0), xycoords=("data", "axes fraction"), fontsize=8, color="0.3",
                      xytext=(3, -10), textcoords="offset points")
    figure.savefig(path, dpi=120)
    return path


def test_time_plot_is_matplotlibs_default_drawing(tmp_path):
    """The shortcuts of ``plots`` (one layout pass, the legend out of the layout, the title at its default
    place, one mathtext parser for every figure) change no pixel: drawn twice, so that the second figure's
    ``$...$`` labels come from the shared parser's cache, against Matplotlib's defaults."""
    rng = np.random.default_rng(3)
    time = np.linspace(0.0, 12.0, 2401)
    series = np.cumsum(rng.standard_normal((3, time.size)), axis=1) * 1e-2
    labels = [r"$\dot e_x$", r"$\dot e_y$", r"$\tau_{\theta_1}$"]
    events = [(6.0, "F_ext 10 N")]
    args = (time, series, labels, "velocity error (mm/s)", "paper / anfc: Fig. 4(e)", events)
    for name in ("first.png", "second.png"):
        plots._time_plot(tmp_path / name, *args)
    _time_plot_by_hand(tmp_path / "reference.png", *args)
    reference = np.asarray(Image.open(tmp_path / "reference.png"))
    for name in ("first.png", "second.png"):
        np.testing.assert_array_equal(np.asarray(Image.open(tmp_path / name)), reference, err_msg=name)
