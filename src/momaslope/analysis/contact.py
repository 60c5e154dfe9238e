"""The worst contact margins of a run (metrics, summary rows) from the contact columns every model-plant run
logs (:mod:`momaslope.sim.contact_log`)."""

from __future__ import annotations

import math

import numpy as np

from ..model.contact import CONTACT_NAMES
from ..sim.contact_log import contact_violations
from ..sim.log_layout import CONTACT_DEMAND, CONTACT_FORCE_ANGLE, CONTACT_NORMAL, CONTACT_ZMP_MARGIN
from ..sim.result import Result

__all__ = ["contact_metrics", "contact_summary_rows"]


def _argmin_time(time, values) -> tuple[float, float | None]:
    finite = np.where(np.isnan(values), np.inf, values)
    index = int(np.argmin(finite))
    return float(values[index]), float(time[index])


def contact_metrics(result: Result, friction: float) -> dict:
    """Worst contact margins of a run with the ``contact`` block of its log (empty dict if it has none).

    Keys: ``min_normal_force_n`` and ``min_normal_force_time_s`` (per contact), ``max_friction_demand``
    and ``max_friction_demand_time_s`` (per wheel, over the samples where that wheel is loaded),
    ``min_zmp_margin_m``/``_time_s``, ``min_force_angle_measure``/``_time_s``, ``slip_time_fraction``
    (samples with μ_req > μ at either wheel, a lifted wheel counting as slipping), ``lift_off_time_fraction``
    (samples with a normal force ≤ 0), ``ground_friction``.
    """
    columns = result.columns
    if not result.layout.has("contact") or result.time.size == 0:
        return {}
    time = result.time
    metrics: dict = {"ground_friction": friction, "min_normal_force_n": {}, "min_normal_force_time_s": {},
                     "max_friction_demand": {}, "max_friction_demand_time_s": {}}
    for name, column in zip(CONTACT_NAMES, CONTACT_NORMAL):
        value, at = _argmin_time(time, columns[column])
        metrics["min_normal_force_n"][name], metrics["min_normal_force_time_s"][name] = value, at
    for name, column in zip(CONTACT_NAMES, CONTACT_DEMAND):
        demand = columns[column]
        loaded = np.where(np.isfinite(demand), demand, -np.inf)
        index = int(np.argmax(loaded))
        finite = bool(np.isfinite(demand[index]))
        metrics["max_friction_demand"][name] = float(demand[index]) if finite else math.nan
        metrics["max_friction_demand_time_s"][name] = float(time[index]) if finite else None
    metrics["min_zmp_margin_m"], metrics["min_zmp_margin_time_s"] = _argmin_time(time, columns[CONTACT_ZMP_MARGIN])
    metrics["min_force_angle_measure"], metrics["min_force_angle_measure_time_s"] = \
        _argmin_time(time, columns[CONTACT_FORCE_ANGLE])
    lifted, slipping = contact_violations(columns, friction)
    metrics["slip_time_fraction"] = float(slipping.any(axis=1).mean())
    metrics["lift_off_time_fraction"] = float(lifted.any(axis=1).mean())
    metrics["worst_normal_force_n"] = min(metrics["min_normal_force_n"].values())
    metrics["worst_friction_demand"] = max((value for value in metrics["max_friction_demand"].values()
                                            if math.isfinite(value)), default=math.nan)
    return metrics


def contact_summary_rows(metrics: dict) -> list[tuple[str, str]]:
    """(quantity, value) rows of the worst contact margins in ``metrics`` (from :func:`contact_metrics`), for the
    CLI's summary table; empty if the run has none."""
    if "min_normal_force_n" not in metrics:
        return []

    def worst(values, times, unit):
        return ", ".join("—" if value is None or value != value else f"{name} {value:.3g}{unit} at {times[name]:.3g} s"
                         for name, value in values.items())

    return [("min normal force", worst(metrics["min_normal_force_n"], metrics["min_normal_force_time_s"], " N")),
            ("max friction demand", worst(metrics["max_friction_demand"], metrics["max_friction_demand_time_s"], "")
             + f" (μ = {metrics['ground_friction']:g})"),
            ("min ZMP margin", f"{metrics['min_zmp_margin_m'] * 1e3:.1f} mm at {metrics['min_zmp_margin_time_s']:.3g} s"),
            ("min force-angle measure", f"{metrics['min_force_angle_measure']:.3g} at "
                                        f"{metrics['min_force_angle_measure_time_s']:.3g} s"),
            ("time slipping / lifted", f"{metrics['slip_time_fraction']:.1%} / {metrics['lift_off_time_fraction']:.1%}")]
