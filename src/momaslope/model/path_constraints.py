"""Limits along a fixed path as second-order path constraints a(s)·s̈ + b(s)·ṡ² + c(s) ≤ 0 (beyond Liu & Li).

Along a path q(s) of the wheels and joints (a reference motion that satisfies eq. (3); ζ(s) follows from it by
eq. (5)), any timing s(t) gives q̇ = q′ṡ and q̈ = q′s̈ + q″ṡ², and ζ̇ = ζ′ṡ, ζ̈ = ζ′s̈ + ζ″ṡ² with

    ζ′ = S̄(ζ)·q′,   ζ″ = S̄(ζ)·q″ + S̄′(ζ, q′)·q′        (S̄′ = dS̄/ds along q′; :func:`path_rates`).

Newton–Euler (Pinocchio's RNEA) is affine in ζ̈ and quadratic in ζ̇, so with r(ζ̇, ζ̈) any of its outputs — the
generalised forces Bτ + Cλ of eq. (6), the slope's total wrench on the robot (:func:`~momaslope.model.contact.slope_wrench`)
— and F_ext held fixed,

    r = a·s̈ + b·ṡ² + c,   c = r(0, 0),   a = r(0, ζ′) − c,   b = r(ζ′, ζ″) − c        (exactly).

Everything :func:`~momaslope.model.contact.contact_forces` derives from them is linear in them: τ = S̄ᵀ(Bτ + Cλ),
λ from the wheel and side rows of eq. (6), the three normal forces (:func:`~momaslope.model.contact.resolve_normal_forces`),
the wheels' longitudinal forces λ₁, λ₂ and the lateral total −λ₃. :func:`path_forces` gives their a, b, c.

**Limits as rows** (:func:`constraint_rows`), each ``a·s̈ + b·ṡ² + c ≤ 0``:

* torque: ‖τ_j‖ ≤ τ_max,j of the robot file (eq. 7 reduced: S̄ᵀ of eq. 6);
* normal forces: N_i ≥ N_min for the left wheel, the right wheel and the caster;
* ZMP margin: the centre of pressure is Σ N_i p_i / Σ N_i, so its distance to the edge opposite contact i is
  h_i·N_i/ΣN (h_i the triangle's height over that edge) and margin ≥ d ⇔ d·ΣN − h_i·N_i ≤ 0 for every i (exact);
* friction cone of each drive wheel, ‖F_t‖ ≤ μ′·N_w with μ′ = (1 − margin)·μ. The model gives a wheel the
  longitudinal force λ_w and the share N_w/S of the lateral total −λ₃ (S = N_L + N_R), so the cone is
  (λ_w/N_w)² + (λ₃/S)² ≤ μ′²: not linear (a ratio of affine functions, squared). It is **linearised
  conservatively**, in one of two ways, each of which implies the true cone:

  - *polygon* (``lateral_share=None``): each wheel is asked to carry the whole lateral force (its share is ≤ 1),
    ‖(λ_w, λ₃)‖ ≤ μ′N_w, and the circle is replaced by the inscribed regular polygon of :data:`CONE_SIDES` sides
    with a face normal to the longitudinal axis: rows cos θ_k·λ_w − sin θ_k·λ₃ − cos(π/K)·μ′·N_w ≤ 0,
    θ_k = 2πk/K. It needs nothing about the motion, and gives up 1 − cos(π/K) of μ′N (0.48 % for K = 32) plus what
    the whole lateral force costs over its share;
  - *split* (``lateral_share=β`` ∈ [0, 1] per point): the grip is split between the two directions, ‖λ_w‖ ≤
    √(1 − β²)·μ′·N_w for each wheel and ‖λ₃‖ ≤ β·μ′·S: a box inside the circle for any β, whose corner is on it.
    With β the lateral demand ‖λ₃‖/(μ′S) of a nearby timing (:func:`~momaslope.runs.retime.retime` refines it
    from its own previous pass) nothing is given up where the cone binds.

Velocity limits are first-order (‖q′_j‖·ṡ ≤ v_j): :func:`velocity_bound` gives the bound on ṡ².
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .contact import CONTACT_NAMES, TIP_AXES, resolve_normal_forces, slope_wrench
from .kinematics import rot_z

__all__ = ["CONE_SIDES", "PathForces", "PathLimits", "path_rates", "path_forces", "support_heights",
           "constraint_rows", "contact_measures", "forces_at", "velocity_bound", "ROW_FAMILIES"]

#: Sides of the polygon that replaces each wheel's friction circle (:func:`constraint_rows`).
CONE_SIDES = 32
_CONE_COSINES = np.cos(2.0 * np.pi * np.arange(CONE_SIDES) / CONE_SIDES)
_CONE_SINES = np.sin(2.0 * np.pi * np.arange(CONE_SIDES) / CONE_SIDES)
_OPPOSITE_EDGES = (TIP_AXES[1], TIP_AXES[2], TIP_AXES[0])  # the edge opposite left, right, caster
#: The families of limits, as reports and figures name them.
ROW_FAMILIES = ("torque", "friction", "normal force", "ZMP margin")


def path_rates(model, zeta: np.ndarray, q_s: np.ndarray, q_ss: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ζ′, ζ″) (n+5,) of a path through ζ with dq/ds = ``q_s`` and d²q/ds² = ``q_ss`` (n+2,) (eq. 5 along s).

    ζ′ = S̄·q′ and ζ″ = S̄·q″ + S̄′·q′, with S̄′ the derivative of S̄ along the path (dS̄/dt at q̇ = q′).
    """
    s_bar = model.null_space(zeta)
    return s_bar @ q_s, s_bar @ q_ss + model.null_space_dot(zeta, q_s) @ q_s


@dataclass(frozen=True, eq=False)
class PathForces:
    """Quantities at one path point as ``a·s̈ + b·ṡ² + c``; each field is (3, k): the rows a, b, c.

    Attributes
    ----------
    torque : (3, n+2) τ = [τ_L, τ_R, τ_1..τ_n] (N·m), eq. (7) reduced.
    multipliers : (3, 3) λ of eq. (6): λ₁, λ₂ the wheels' longitudinal forces (N), −λ₃ the lateral total (N).
    normal : (3, 3) normal forces [left, right, caster] (N).
    """

    torque: np.ndarray
    multipliers: np.ndarray
    normal: np.ndarray

    def at(self, sdd: float, sd2: float) -> dict[str, np.ndarray]:
        """Each quantity at path acceleration s̈ = ``sdd`` and squared path velocity ṡ² = ``sd2``."""
        weights = np.array([sdd, sd2, 1.0])
        return {name: weights @ getattr(self, name) for name in ("torque", "multipliers", "normal")}


def _linear_quantities(model, zeta: np.ndarray, force: np.ndarray, moment_origin: np.ndarray,
                       generalized: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(τ, λ, N), each (k, ·), from k terms of the slope's wrench (force (k, 3), moment about O_S (k, 3), in S) and
    of Bτ + Cλ ((k, n+5)): the linear maps of :func:`~momaslope.model.contact.contact_forces` (no constant terms,
    so they map a, b and c alike)."""
    platform = model.robot.platform
    ground = np.array([zeta[0], zeta[1], 0.0])
    moment = moment_origin - np.cross(ground, force)  # about P
    rotation = rot_z(zeta[2])
    force_m, moment_m = force @ rotation, moment @ rotation  # rows: Rᵀ·vector
    normal = np.array([resolve_normal_forces(fz, mx, my, track=platform.track, caster_offset=platform.caster_offset)
                       for fz, mx, my in zip(force_m[:, 2], moment_m[:, 0], moment_m[:, 1])])
    tau = generalized @ model.null_space(zeta)
    residual = generalized - tau @ model.input_matrix.T
    multipliers = np.linalg.lstsq(model.constraint_force_matrix(zeta), residual.T, rcond=None)[0].T
    return tau, multipliers, normal


def path_forces(model, zeta: np.ndarray, q_s: np.ndarray, q_ss: np.ndarray, f_ext=None) -> PathForces:
    """The torques, λ and normal forces at one path point as a·s̈ + b·ṡ² + c (see the module docstring).

    Parameters
    ----------
    model : a :class:`~momaslope.model.SlopeModel`.
    zeta : (n+5,) ζ on the path; q_s, q_ss : (n+2,) dq/ds and d²q/ds² there.
    f_ext : optional (6,) F_ext of eq. (6) acting at this point (it enters c only).
    """
    zeta = np.asarray(zeta, dtype=float)
    zeta_s, zeta_ss = path_rates(model, zeta, np.asarray(q_s, dtype=float), np.asarray(q_ss, dtype=float))
    zero = np.zeros(model.n_zeta)
    constant = slope_wrench(model, zeta, zero, zero, f_ext)
    terms = [slope_wrench(model, zeta, zero, zeta_s, f_ext), slope_wrench(model, zeta, zeta_s, zeta_ss, f_ext)]
    parts = [np.array([term[k] - constant[k] for term in terms] + [constant[k]]) for k in range(3)]
    torque, multipliers, normal = _linear_quantities(model, zeta, *parts)
    return PathForces(torque=torque, multipliers=multipliers, normal=normal)


def forces_at(model, zeta: np.ndarray, zeta_dot: np.ndarray, zeta_ddot: np.ndarray, f_ext=None) -> dict:
    """The torques, λ and normal forces of one state (``{"torque", "multipliers", "normal"}``, as
    :meth:`PathForces.at` gives them), by one Newton–Euler pass."""
    wrench = slope_wrench(model, np.asarray(zeta, dtype=float), zeta_dot, zeta_ddot, f_ext)
    torque, multipliers, normal = _linear_quantities(model, np.asarray(zeta, dtype=float),
                                                     *(part[None, :] for part in wrench))
    return {"torque": torque[0], "multipliers": multipliers[0], "normal": normal[0]}


def support_heights(*, track: float, caster_offset: float) -> np.ndarray:
    """(3,) the support triangle's heights (m) from [left, right, caster] to the opposite edge."""
    across = track * caster_offset / math.hypot(caster_offset, track / 2.0)
    return np.array([across, across, caster_offset])


@dataclass(frozen=True)
class PathLimits:
    """The limits of a retiming; ``None`` leaves a limit out.

    Attributes
    ----------
    friction : μ of the ground; friction_margin : the share of μ kept in reserve, ‖F_t‖ ≤ (1 − margin)·μ·N.
    min_normal_force_n : N_min (N) for every contact. min_zmp_margin_m : the ZMP's least distance (m) to the
        support triangle's edges. torque_limits : (n+2,) τ_max (N·m) per actuator [L, R, 1..n].
    """

    friction: float
    friction_margin: float | None = 0.1
    min_normal_force_n: float | None = 5.0
    min_zmp_margin_m: float | None = 0.01
    torque_limits: np.ndarray | None = None


def constraint_rows(forces: PathForces, limits: PathLimits, *, track: float, caster_offset: float,
                    lateral_share: float | None = None) -> tuple[np.ndarray, list[tuple[str, str]]]:
    """The limits at one path point as rows ``a·s̈ + b·ṡ² + c ≤ 0`` (see the module docstring).

    ``lateral_share``: None linearises each friction cone by the polygon, β ∈ [0, 1] by the split.

    Returns
    -------
    rows : (m, 3) the coefficients [a, b, c] of each row.
    names : m pairs (family, item): family one of :data:`ROW_FAMILIES`, item the actuator ("L", "R", "1"..), the
        wheel or contact ("left", "right", "caster"; "lateral" for the split's lateral rows) it limits, or for the
        ZMP margin the edge of the support triangle (a tip-over axis of ``TIP_AXES``) it keeps the ZMP from.
    """
    rows, names = [], []
    if limits.torque_limits is not None:
        bounds = np.asarray(limits.torque_limits, dtype=float)
        actuators = ("L", "R", *(str(i) for i in range(1, bounds.size - 1)))
        for j, name in enumerate(actuators):
            for sign in (1.0, -1.0):
                rows.append(sign * forces.torque[:, j] - np.array([0.0, 0.0, bounds[j]]))
                names.append(("torque", name))
    if limits.friction_margin is not None:
        grip = (1.0 - limits.friction_margin) * limits.friction
        lateral = forces.multipliers[:, 2]
        if lateral_share is None:
            usable = grip * math.cos(math.pi / CONE_SIDES)
            cosines, sines = _CONE_COSINES[:, None], _CONE_SINES[:, None]
            for w, name in enumerate(CONTACT_NAMES[:2]):
                longitudinal, normal = forces.multipliers[:, w], forces.normal[:, w]
                rows.extend(cosines * longitudinal - sines * lateral - usable * normal)
                names.extend([("friction", name)] * CONE_SIDES)
        else:
            share = min(max(float(lateral_share), 0.0), 1.0)
            along = grip * math.sqrt(1.0 - share * share)
            for w, name in enumerate(CONTACT_NAMES[:2]):
                for sign in (1.0, -1.0):
                    rows.append(sign * forces.multipliers[:, w] - along * forces.normal[:, w])
                    names.append(("friction", name))
            wheels = forces.normal[:, 0] + forces.normal[:, 1]
            for sign in (1.0, -1.0):
                rows.append(sign * lateral - grip * share * wheels)
                names.append(("friction", "lateral"))
    if limits.min_normal_force_n is not None:
        for i, name in enumerate(CONTACT_NAMES):
            rows.append(np.array([0.0, 0.0, limits.min_normal_force_n]) - forces.normal[:, i])
            names.append(("normal force", name))
    if limits.min_zmp_margin_m is not None:
        heights = support_heights(track=track, caster_offset=caster_offset)
        total = forces.normal.sum(axis=1)
        for i in range(3):  # the ZMP's distance to the edge opposite contact i
            rows.append(limits.min_zmp_margin_m * total - heights[i] * forces.normal[:, i])
            names.append(("ZMP margin", _OPPOSITE_EDGES[i]))
    return (np.array(rows) if rows else np.zeros((0, 3))), names


def contact_measures(values: dict[str, np.ndarray], heights: np.ndarray) -> dict[str, np.ndarray | float]:
    """The measures of :func:`~momaslope.model.contact.contact_forces` from :meth:`PathForces.at`'s values: the
    friction demand per wheel (μ_req, lateral split in proportion to the normal loads; ∞ where N ≤ 0), the
    normal forces and the ZMP margin min_i h_i·N_i/ΣN (m): the signed distance to the nearest edge while the ZMP is
    inside the triangle (then every N_i ≥ 0); negative outside (not the distance then), −∞ if ΣN ≤ 0."""
    normal, multipliers = values["normal"], values["multipliers"]
    wheels = normal[:2].sum()
    shares = normal[:2] / wheels if wheels > 0 else np.full(2, 0.5)
    demand = np.array([math.hypot(multipliers[w], multipliers[2] * shares[w]) / normal[w] if normal[w] > 0
                       else math.inf for w in range(2)])
    total = normal.sum()
    margin = float(np.min(heights * normal / total)) if total > 0 else -math.inf
    return {"friction_demand": demand, "normal": normal, "zmp_margin": margin}


def velocity_bound(q_s: np.ndarray, velocity_limits: np.ndarray) -> float:
    """The largest ṡ² with ‖q′_j‖·ṡ ≤ v_j for every coordinate (∞ where the path does not move them)."""
    q_s = np.abs(np.asarray(q_s, dtype=float))
    moving = q_s > 0.0
    if not moving.any():
        return math.inf
    return float(np.min((np.asarray(velocity_limits, dtype=float)[moving] / q_s[moving]) ** 2))
