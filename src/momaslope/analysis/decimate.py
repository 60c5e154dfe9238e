"""Decimation of long series for drawing: per bucket of x (one pixel column or narrower) the first, last,
smallest and largest sample (M4 / min-max decimation), so the drawn line keeps every extreme.

A line through the kept samples covers, in each bucket, the same y-range as the original line, and between
two buckets it joins the same two adjacent samples; at one bucket per pixel column or finer the two lines
rasterise alike. NaN is skipped by the extremes; a bucket holding a NaN keeps its first NaN, so the drawn
line still breaks there. Everything is vectorised over the samples (``ufunc.reduceat`` per bucket).
"""

from __future__ import annotations

import numpy as np

__all__ = ["DECIMATE_ABOVE", "bucket_extremes", "decimate_series", "decimate_path"]

#: A series is decimated only when it has more than this many samples per bucket (M4 keeps at most four).
DECIMATE_ABOVE = 4


def _bucket_starts(x: np.ndarray, buckets: int) -> np.ndarray:
    """Index of the first sample of each non-empty bucket of x (non-decreasing), ``buckets`` equal widths."""
    span = x[-1] - x[0]
    if not span > 0:
        return np.zeros(1, dtype=np.intp)
    which = np.minimum(((x - x[0]) * buckets / span).astype(np.intp), buckets - 1)
    return np.flatnonzero(np.r_[True, which[1:] != which[:-1]])


def bucket_extremes(x, values, *, buckets: int) -> list[np.ndarray]:
    """The samples M4 keeps of each series: per bucket of x the first, last, first smallest, first largest
    and first NaN sample.

    Parameters
    ----------
    x : array_like, shape (N,)
        The abscissa (time), non-decreasing; the buckets split [x[0], x[-1]] into ``buckets`` equal widths.
    values : array_like, shape (N,) or (k, N)
        One series or k series over x; NaN allowed.
    buckets : int
        The number of buckets (≥ 1): the axes' width in pixels or more.

    Returns
    -------
    list of ndarray
        Per series, the kept sample indices, increasing (at most 5 per bucket; 0 and N − 1 always kept).
    """
    x = np.asarray(x, dtype=float)
    table = np.atleast_2d(np.asarray(values, dtype=float))
    n = x.size
    if n == 0:
        return [np.zeros(0, dtype=np.intp) for _ in table]
    starts = _bucket_starts(x, max(int(buckets), 1))
    ends = np.r_[starts[1:] - 1, n - 1]
    counts = np.diff(np.r_[starts, n])
    sample = np.arange(n)
    missing = np.isnan(table)
    # smallest and largest of each bucket, NaN skipped (NaN where a bucket is all NaN)
    low = np.repeat(np.fmin.reduceat(table, starts, axis=1), counts, axis=1)
    high = np.repeat(np.fmax.reduceat(table, starts, axis=1), counts, axis=1)
    # the first sample of each bucket that attains it (n where none does: an all-NaN bucket)
    first_low = np.minimum.reduceat(np.where(table == low, sample, n), starts, axis=1)
    first_high = np.minimum.reduceat(np.where(table == high, sample, n), starts, axis=1)
    first_nan = np.minimum.reduceat(np.where(missing, sample, n), starts, axis=1)
    kept = []
    for row in range(table.shape[0]):
        candidates = np.concatenate([starts, ends, first_low[row], first_high[row], first_nan[row]])
        kept.append(np.unique(candidates[candidates < n]))
    return kept


def decimate_series(x, values, *, buckets: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each series of ``values`` over ``x`` as (x, y) to draw: unchanged when it has at most
    :data:`DECIMATE_ABOVE` samples per bucket, else its :func:`bucket_extremes`.

    Parameters
    ----------
    x : array_like, shape (N,)
        The abscissa (time), non-decreasing.
    values : array_like, shape (N,) or (k, N)
        One series or k series over x.
    buckets : int
        The number of buckets: the axes' width in pixels or more.

    Returns
    -------
    list of (ndarray, ndarray)
        Per series, the abscissae and values to draw.
    """
    x = np.asarray(x, dtype=float)
    table = np.atleast_2d(np.asarray(values, dtype=float))
    if x.size <= DECIMATE_ABOVE * buckets:
        return [(x, row) for row in table]
    return [(x[kept], row[kept]) for row, kept in zip(table, bucket_extremes(x, table, buckets=buckets))]


def decimate_path(x, points, *, buckets: int) -> np.ndarray:
    """The samples to draw of a path in space: per bucket of ``x`` the union of each coordinate's
    :func:`bucket_extremes` (so every coordinate keeps its extremes), or every sample for a short path.

    Parameters
    ----------
    x : array_like, shape (N,)
        The path's parameter (time), non-decreasing.
    points : array_like, shape (N, d)
        The path's points.
    buckets : int
        The number of buckets.

    Returns
    -------
    ndarray, shape (M, d)
        The points to draw, in order.
    """
    points = np.asarray(points, dtype=float)
    if points.shape[0] <= DECIMATE_ABOVE * buckets:
        return points
    kept = np.unique(np.concatenate(bucket_extremes(x, points.T, buckets=buckets)))
    return points[kept]
