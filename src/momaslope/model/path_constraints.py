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

* torque: |τ_j| ≤ τ_max,j of the robot file (eq. 7 reduced: S̄ᵀ of eq. 6);
* normal forces: N_i ≥ N_min for the left wheel, the right wheel and the caster;
* ZMP margin: the centre of pressure is Σ N_i p_i / Σ N_i, so its distance to the edge opposite contact i is
  h_i·N_i/ΣN (h_i the triangle's height over that edge) and margin ≥ d ⇔ d·ΣN − h_i·N_i ≤ 0 for every i (exact);
* friction cone of each drive wheel, |F_t| ≤ (1 − margin)·μ·N_w, **linearised conservatively** twice:
  (1) the lateral force the model gives a wheel is its share N_w/(N_L + N_R) ≤ 1 of the lateral total −λ₃, a ratio
  of two affine functions; each wheel is instead asked to carry the whole of it, ‖(λ_w, λ₃)‖ ≤ μ′N_w, which implies
  the true cone; (2) the circle is replaced by the inscribed regular polygon of :data:`CONE_SIDES` sides with a face
  normal to the longitudinal axis: rows cos θ_k·λ_w − sin θ_k·λ₃ − cos(π/K)·μ′·N_w ≤ 0, θ_k = 2πk/K, which gives up
  at most 1 − cos(π/K) of μ′N (0.48 % for K = 32) in any direction.

Velocity limits are first-order (|q′_j|·ṡ ≤ v_j): :func:`velocity_bound` gives the bound on ṡ².
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .contact import CONTACT_NAMES, resolve_normal_forces, slope_wrench
from .kinematics import rot_z

__all__ = ["CONE_SIDES", "PathForces", "PathLimits", "path_rates", "path_forces", "support_heights",
           "constraint_rows", "velocity_bound", "ROW_FAMILIES"]

#: Sides of the polygon that replaces each wheel's friction circle (:func:`constraint_rows`).
CONE_SIDES = 32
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
    """(τ, λ, N) from one term of the slope's wrench (force, moment about O_S, in S) and of Bτ + Cλ: the linear
    maps of :func:`~momaslope.model.contact.contact_forces` (no constant terms, so they map a, b and c alike)."""
    platform = model.robot.platform
    moment = moment_origin - np.cross(np.array([zeta[0], zeta[1], 0.0]), force)  # about P
    rotation = rot_z(zeta[2])
    force_m, moment_m = rotation.T @ force, rotation.T @ moment
    normal = resolve_normal_forces(force_m[2], moment_m[0], moment_m[1], track=platform.track,
                                   caster_offset=platform.caster_offset)
    tau = model.null_space(zeta).T @ generalized
    multipliers, *_ = np.linalg.lstsq(model.constraint_force_matrix(zeta), generalized - model.input_matrix @ tau,
                                      rcond=None)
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
    wrench_c = slope_wrench(model, zeta, zero, zero, f_ext)
    wrench_a = slope_wrench(model, zeta, zero, zeta_s, f_ext)
    wrench_b = slope_wrench(model, zeta, zeta_s, zeta_ss, f_ext)
    terms = [_linear_quantities(model, zeta, *(part - constant for part, constant in zip(wrench, wrench_c)))
             for wrench in (wrench_a, wrench_b)]
    terms.append(_linear_quantities(model, zeta, *wrench_c))
    torque, multipliers, normal = (np.array([term[k] for term in terms]) for k in range(3))
    return PathForces(torque=torque, multipliers=multipliers, normal=normal)


def support_heights(*, track: float, caster_offset: float) -> np.ndarray:
    """(3,) the support triangle's heights (m) from [left, right, caster] to the opposite edge."""
    across = track * caster_offset / math.hypot(caster_offset, track / 2.0)
    return np.array([across, across, caster_offset])


@dataclass(frozen=True)
class PathLimits:
    """The limits of a retiming; ``None`` leaves a limit out.

    Attributes
    ----------
    friction : μ of the ground; friction_margin : the share of μ kept in reserve, |F_t| ≤ (1 − margin)·μ·N.
    min_normal_force_n : N_min (N) for every contact. min_zmp_margin_m : the ZMP's least distance (m) to the
        support triangle's edges. torque_limits : (n+2,) τ_max (N·m) per actuator [L, R, 1..n].
    """

    friction: float
    friction_margin: float | None = 0.1
    min_normal_force_n: float | None = 5.0
    min_zmp_margin_m: float | None = 0.01
    torque_limits: np.ndarray | None = None


def constraint_rows(forces: PathForces, limits: PathLimits, *, track: float,
                    caster_offset: float) -> tuple[np.ndarray, list[tuple[str, str]]]:
    """The limits at one path point as rows ``a·s̈ + b·ṡ² + c ≤ 0`` (see the module docstring).

    Returns
    -------
    rows : (m, 3) the coefficients [a, b, c] of each row.
    names : m pairs (family, item): family one of :data:`ROW_FAMILIES`, item the actuator ("L", "R", "1"..),
        wheel or contact ("left", "right", "caster") it limits ("" for the ZMP margin).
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
        usable = (1.0 - limits.friction_margin) * limits.friction * math.cos(math.pi / CONE_SIDES)
        angles = 2.0 * math.pi * np.arange(CONE_SIDES) / CONE_SIDES
        lateral = forces.multipliers[:, 2]
        for w, name in enumerate(CONTACT_NAMES[:2]):
            longitudinal, normal = forces.multipliers[:, w], forces.normal[:, w]
            for angle in angles:
                rows.append(math.cos(angle) * longitudinal - math.sin(angle) * lateral - usable * normal)
                names.append(("friction", name))
    if limits.min_normal_force_n is not None:
        for i, name in enumerate(CONTACT_NAMES):
            rows.append(np.array([0.0, 0.0, limits.min_normal_force_n]) - forces.normal[:, i])
            names.append(("normal force", name))
    if limits.min_zmp_margin_m is not None:
        heights = support_heights(track=track, caster_offset=caster_offset)
        total = forces.normal.sum(axis=1)
        for i in range(3):
            rows.append(limits.min_zmp_margin_m * total - heights[i] * forces.normal[:, i])
            names.append(("ZMP margin", ""))
    return (np.array(rows) if rows else np.zeros((0, 3))), names


def velocity_bound(q_s: np.ndarray, velocity_limits: np.ndarray) -> float:
    """The largest ṡ² with |q′_j|·ṡ ≤ v_j for every coordinate (∞ where the path does not move them)."""
    q_s = np.abs(np.asarray(q_s, dtype=float))
    moving = q_s > 0.0
    if not moving.any():
        return math.inf
    return float(np.min((np.asarray(velocity_limits, dtype=float)[moving] / q_s[moving]) ** 2))
