"""Contact forces and tip/slip margins along a run, computed from its logged samples (after the loop).

At each logged sample the acceleration is recomputed from the logged state and inputs,
q̈ = forward_dynamics(ζ, q̇, τ + τ_dist, F_ext) (eq. 7 reduced, by the compiled plant: equal to the Pinocchio
path to ~1e-10 and ~100× cheaper per sample; the logged τ_dist and F_ext are the values the integrator held
over the step that starts at the sample), and the slope's contact picture follows from
:func:`momaslope.model.contact.contact_forces`. The checks of ``[ground]`` are made on these logged samples
only (every ``integration.log_period_s``), not inside the integration loop: a violation shorter than a log
period can be missed, and ``on_violation = "stop"`` cuts the run's result at the first logged sample with a
violation rather than stopping the integration there.
"""

from __future__ import annotations

import dataclasses
import numpy as np

from ..errors import SimulationDiverged
from ..model import SlopeModel
from ..model.compiled import CompiledModel
from ..model.contact import CONTACT_NAMES
from .simulator import Result, RunStatus, column_names

__all__ = ["CONTACT_COLUMNS", "contact_columns", "with_contact", "first_violation", "contact_violations"]

#: Columns added to ``timeseries.csv`` (the animation reads these names).
CONTACT_COLUMNS = ("normal_force_left_n", "normal_force_right_n", "normal_force_caster_n",
                   "friction_demand_left", "friction_demand_right", "zmp_x_m", "zmp_y_m", "zmp_margin_m",
                   "force_angle_measure")
_FORCE_NAMES = ("x", "y", "z", "phi", "theta", "psi")


def contact_columns(result: Result, plant: SlopeModel) -> dict[str, np.ndarray]:
    """The :data:`CONTACT_COLUMNS` (N, μ, m, N·m·rad) at every logged sample of ``result``.

    μ_req is ∞ where a wheel's normal force is ≤ 0; the ZMP is NaN where the total normal force is ≤ 0.
    """
    names = column_names(plant.n_joints)
    zeta = result.block("", names["zeta"])
    qdot = result.block("", names["qdot"])
    tau = result.block("tau_", names["actuators"]) + result.block("tau_dist_", names["actuators"])
    force = result.block("f_ext_", _FORCE_NAMES)
    rows = np.empty((result.time.size, len(CONTACT_COLUMNS)))
    dynamics = CompiledModel.from_model(plant)  # q̈ as the compiled plant integrated it (Pinocchio's to 1e-10)
    for index in range(result.time.size):
        qddot = dynamics.forward_dynamics(zeta[index], qdot[index], tau[index], force[index])
        state = plant.contact_forces(zeta[index], qdot[index], qddot, force[index])
        rows[index] = [*state.normal, *state.friction_demand, *state.zmp, state.zmp_margin, state.force_angle]
    return {name: rows[:, column] for column, name in enumerate(CONTACT_COLUMNS)}


def contact_violations(columns: dict, friction: float) -> tuple[np.ndarray, np.ndarray]:
    """(lifted (N, 3), slipping (N, 2)) flags per logged sample: a normal force ≤ 0, μ_req > ``friction``."""
    normals = np.column_stack([columns[f"normal_force_{name}_n"] for name in CONTACT_NAMES])
    demand = np.column_stack([columns["friction_demand_left"], columns["friction_demand_right"]])
    return normals <= 0.0, demand > friction


def first_violation(columns: dict, friction: float) -> tuple[int, str] | None:
    """(index, cause) of the first logged sample with a normal force ≤ 0 or μ_req > ``friction``."""
    lifted, slipping = contact_violations(columns, friction)
    bad = np.nonzero(lifted.any(axis=1) | slipping.any(axis=1))[0]
    if bad.size == 0:
        return None
    index = int(bad[0])
    causes = [f"lift-off (tip-over): normal force {columns[f'normal_force_{name}_n'][index]:.3g} N <= 0 at the "
              f"{name}{' wheel' if name != 'caster' else ''}" for name, flag in zip(CONTACT_NAMES, lifted[index])
              if flag]
    causes += [f"wheel slip: μ_req = {columns[f'friction_demand_{name}'][index]:.3g} > μ = {friction:g} at the "
               f"{name} wheel" for name, flag in zip(CONTACT_NAMES[:2], slipping[index]) if flag and
               not lifted[index, CONTACT_NAMES.index(name)]]
    return index, "; ".join(causes)


def with_contact(result: Result, plant: SlopeModel, ground) -> Result:
    """``result`` with the :data:`CONTACT_COLUMNS` added; with ``ground.on_violation == "stop"`` it ends at
    the first logged sample with a violation (kept), as a failure naming its time and cause.

    ``ground`` is the scenario's ``[ground]`` table (``friction``, ``on_violation``).
    """
    if result.time.size == 0:
        return result
    columns = dict(result.columns)
    columns.update(contact_columns(result, plant))
    result = dataclasses.replace(result, columns=columns, metadata=dict(result.metadata))
    if ground.on_violation != "stop":
        return result
    found = first_violation(columns, ground.friction)
    if found is None:
        return result
    index, cause = found
    time = float(columns["t"][index])
    cut = {name: values[:index + 1] for name, values in columns.items()}
    return dataclasses.replace(result, columns=cut, status=RunStatus.STOPPED, failure=SimulationDiverged(time, cause),
                               simulated_s=time)


