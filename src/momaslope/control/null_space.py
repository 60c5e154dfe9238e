"""Self-motion of a redundant mobile manipulator (n + 2 > 6): a null-space torque that keeps the robot
from tipping or slipping while eq. (17) tracks all six task coordinates (beyond Liu & Li; their conclusion
names "adjusting self-motions for redundant mobile manipulators" as the open remedy for overturning).

**Torque.** τ = τ_task + τ_N with τ_task of eq. (17) (any controller of this package, J 6 × (n+2)) and

    τ_N = N(ζ)ᵀ τ₀,   N = I − J⁺J   ((n+2) × (n+2)),

so that τ_N acts only on the self-motion. Two projectors (``projector``):

- ``"dynamic"``: J⁺ = M_q⁻¹JᵀM̄, M̄ = (J M_q⁻¹ Jᵀ)⁻¹, M_q = S̄ᵀM S̄ (Khatib's dynamically consistent
  inverse). Then J M_q⁻¹ Nᵀ = 0: τ_N causes **no** end-effector acceleration (ẍ = Jq̈ + J̇q̇ and
  q̈ = M_q⁻¹(τ − …) by eq. 7 with S̄ᵀB = I). It needs M_q: a model-free ANFC cannot know it, so the
  projector is built from a **nominal model** (the controller model of the scenario: the plant, or the
  plant without an unknown payload). With a wrong M_q the leak into the task is J M̂_q⁻¹… ≠ 0, which the
  task-space law then rejects as a disturbance.
- ``"kinematic"``: J⁺ = Jᵀ(JJᵀ)⁻¹ (no model at all). It annihilates task *velocities* of a velocity-level
  command, not accelerations: τ_N then disturbs the task; :ref:`guide-redundant` measures how much.

**Objectives** (τ₀ on the arm joints; all gradients at the current arm angles, quasi-static q̇ = q̈ = 0):

    τ₀ = k_tip ∇_q m(q) − k_slip ∇_q max_w μ_req,w(q) − k_posture (q_arm − q_posture) − D q̇ [+ Ĝ_q]

- m: the ZMP margin (m; analytic gradient, :func:`static_zmp_margin_gradient`, the static ZMP being the
  point where the gravity line through the centre of mass meets the slope) or the force-angle measure
  (N·m·rad; central differences of :func:`~momaslope.model.contact.contact_forces`);
- μ_req: the worst wheel's friction demand (central differences of the same static contact picture);
- the posture term keeps the arm near ``q_posture`` (rad; the robot files carry no joint limits, so "stay
  away from the joint limits" is a pull towards a posture): a fixed one, or (in runs) the reference's own
  arm angles q_r(t), so that the self-motion stays near the reference's (the ANFC's NFS is trained along
  ζ_r: a self-motion far from it takes χ out of the rules' region);
- D q̇ (N·m·s/rad on every input; q̇ − q̇_r with a reference) damps the self-motion (after projection it
  acts on the self-motion only);
- optionally (``gravity``) + Ĝ_q = S̄ᵀĜ of the nominal model: Jᵀ(·) of eq. (17) can never hold the
  self-motion against gravity (NᵀJᵀ = 0), so without this (or a stiff posture term) the arm sags.

The gradients are recomputed every ``update_period_s`` and held in between (they cost contact-force
evaluations). The wrapped controller's state, signals and law are untouched; its torque gets τ_N added and
the signal ``tau_null`` (n+2,). A wrapped controller has no compiled law (``compiled_law() → None``), so a
run with the self-motion uses the Python loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from ..model import contact
from ._checks import nonnegative
from .protocol import ControlOutput

__all__ = ["NullSpaceObjective", "NullSpaceController", "PROJECTORS", "MARGINS", "null_space_projector",
           "static_contact", "static_zmp_margin_gradient", "contact_gradient", "null_space_torque0"]

PROJECTORS = ("dynamic", "kinematic")
MARGINS = ("zmp", "force-angle")


@dataclass(frozen=True)
class NullSpaceObjective:
    """Gains and choices of the self-motion objective (see the module docstring).

    projector : ``"dynamic"`` | ``"kinematic"``. margin : ``"zmp"`` | ``"force-angle"``.
    tip_gain : k_tip ≥ 0 (N·m per unit of margin gradient: N·m·rad/m for the ZMP margin).
    slip_gain : k_slip ≥ 0 (N·m·rad per unit friction demand). posture_gain : k_posture ≥ 0 (N·m/rad).
    posture : (n,) q_posture (rad), or None for the controller's (reference) posture. damping : D ≥ 0 (N·m·s/rad).
    update_period_s : gradients recomputed every this many s (0 = every call). step_rad : central-difference
    step (rad). gravity : add the nominal model's S̄ᵀG to τ₀ (holds the self-motion against gravity).
    ramp_s : the tip and slip terms fade in over this many s (a smoothstep from t = 0), so that they do not
    jolt the robot at the start (0 = at once).
    """

    projector: str = "dynamic"
    margin: str = "zmp"
    tip_gain: float = 0.0
    slip_gain: float = 0.0
    posture_gain: float = 0.0
    posture: tuple | None = None
    damping: float = 0.0
    update_period_s: float = 0.0
    step_rad: float = 1e-4
    gravity: bool = False
    ramp_s: float = 0.0

    def __post_init__(self):
        if self.projector not in PROJECTORS:
            raise ValueError(f"projector must be one of {', '.join(PROJECTORS)}, got {self.projector!r}")
        if self.margin not in MARGINS:
            raise ValueError(f"margin must be one of {', '.join(MARGINS)}, got {self.margin!r}")
        for name in ("tip_gain", "slip_gain", "posture_gain", "damping", "update_period_s", "ramp_s"):
            nonnegative(getattr(self, name), name)
        if not nonnegative(self.step_rad, "step_rad") > 0.0:
            raise ValueError("step_rad must be > 0")


def null_space_projector(jacobian: np.ndarray, reduced_mass: np.ndarray | None = None) -> np.ndarray:
    """N = I − J⁺J ((n+2) × (n+2)) for J (m × (n+2)), m < n+2.

    ``reduced_mass`` M_q = S̄ᵀMS̄ given: the dynamically consistent J⁺ = M_q⁻¹JᵀM̄, M̄ = (J M_q⁻¹ Jᵀ)⁻¹;
    None: the kinematic pseudo-inverse J⁺ = Jᵀ(JJᵀ)⁻¹.
    """
    jacobian = np.asarray(jacobian, dtype=float)
    if reduced_mass is None:
        pseudo_inverse = jacobian.T @ np.linalg.inv(jacobian @ jacobian.T)
    else:
        mass_inv_jt = np.linalg.solve(reduced_mass, jacobian.T)
        pseudo_inverse = mass_inv_jt @ np.linalg.inv(jacobian @ mass_inv_jt)
    return np.eye(jacobian.shape[1]) - pseudo_inverse @ jacobian


def _with_joints(zeta: np.ndarray, joints: np.ndarray) -> np.ndarray:
    zeta = np.array(zeta, dtype=float)
    zeta[5:] = joints
    return zeta


def static_contact(model, zeta: np.ndarray) -> contact.ContactState:
    """The static contact picture (q̇ = q̈ = 0, no F_ext) at ζ."""
    zeros = np.zeros(model.n_q)
    return contact.contact_forces(model, zeta, zeros, zeros)


def static_zmp_margin_gradient(model, zeta: np.ndarray) -> tuple[float, np.ndarray]:
    """(m, ∂m/∂q_arm (n,)): the static ZMP margin (m) and its analytic gradient (m/rad).

    Statically the ZMP is p = c − (c_z/g_z)·g on the slope (c the centre of mass in S, g gravity in S), so
    ∂p/∂q = J_c,xy − (g_xy/g_z)·J_c,z with Pinocchio's centre-of-mass Jacobian J_c; the margin is ±the
    distance to the nearest point k of the support triangle's boundary, so ∂m/∂q = ±(p − k)ᵀ/‖p − k‖·∂p/∂q.
    """
    zeta = np.asarray(zeta, dtype=float)
    platform = model.robot.platform
    jac_com = pin.jacobianCenterOfMass(model.pin_model, model.pin_data, zeta)
    center = model.pin_data.com[0].copy()
    gravity = model.gravity_vector
    ratio = gravity[:2] / gravity[2]
    zmp = center[:2] - center[2] * ratio
    zmp_jac = jac_com[:2, 5:] - np.outer(ratio, jac_com[2, 5:])
    triangle = contact.contact_points(zeta, track=platform.track, caster_offset=platform.caster_offset)[:, :2]
    best, nearest = math.inf, None
    for i in range(3):
        start, end = triangle[i], triangle[(i + 1) % 3]
        edge = end - start
        fraction = np.clip(np.dot(zmp - start, edge) / np.dot(edge, edge), 0.0, 1.0)
        point = start + fraction * edge
        distance = float(np.linalg.norm(zmp - point))
        if distance < best:
            best, nearest = distance, point
    sign = 1.0 if contact.zmp_margin(zmp, triangle) >= 0.0 else -1.0
    direction = (zmp - nearest) / best if best > 0.0 else np.zeros(2)
    return sign * best, sign * direction @ zmp_jac


def _measure(state: contact.ContactState, which: str) -> float:
    if which == "force-angle":
        return float(state.force_angle)
    if which == "zmp":
        return float(state.zmp_margin)
    return float(np.max(state.friction_demand))


def contact_gradient(model, zeta: np.ndarray, which: str, step_rad: float = 1e-4) -> tuple[float, np.ndarray]:
    """(value, central-difference gradient (n,)) of a static contact measure w.r.t. the arm joints.

    which : ``"zmp"`` (m), ``"force-angle"`` (N·m·rad) or ``"friction-demand"`` (the worst wheel's μ_req).
    """
    zeta = np.asarray(zeta, dtype=float)
    joints = zeta[5:]
    gradient = np.zeros(joints.size)
    for i in range(joints.size):
        offset = np.zeros(joints.size)
        offset[i] = step_rad
        plus = _measure(static_contact(model, _with_joints(zeta, joints + offset)), which)
        minus = _measure(static_contact(model, _with_joints(zeta, joints - offset)), which)
        gradient[i] = (plus - minus) / (2.0 * step_rad)
    return _measure(static_contact(model, zeta), which), gradient


def null_space_torque0(model, objective: NullSpaceObjective, zeta: np.ndarray, qdot: np.ndarray,
                       posture: np.ndarray, gradients=None, t: float = math.inf,
                       posture_rate: np.ndarray | None = None) -> tuple[np.ndarray, tuple]:
    """τ₀ (n+2,) of the module docstring at time t (s), and the (margin gradient, demand gradient) it used.

    ``posture`` (n,) q_posture (rad); ``posture_rate`` (n+2,) the rate the damping is measured against
    (None: 0). ``gradients`` given: reuse them (held between updates); else computed here.
    """
    if gradients is None:
        tip = np.zeros(model.n_joints)
        slip = np.zeros(model.n_joints)
        if objective.tip_gain > 0.0:
            if objective.margin == "zmp":
                tip = static_zmp_margin_gradient(model, zeta)[1]
            else:
                tip = contact_gradient(model, zeta, "force-angle", objective.step_rad)[1]
        if objective.slip_gain > 0.0:
            slip = contact_gradient(model, zeta, "friction-demand", objective.step_rad)[1]
        gradients = (tip, slip)
    rate = np.asarray(qdot, dtype=float) if posture_rate is None else np.asarray(qdot, dtype=float) - posture_rate
    tau0 = -objective.damping * rate
    if objective.gravity:
        tau0 += model.null_space(zeta).T @ model.gravity(zeta)
    fade = 1.0
    if objective.ramp_s > 0.0:
        u = min(max(t / objective.ramp_s, 0.0), 1.0)
        fade = u * u * (3.0 - 2.0 * u)
    tau0[2:] += (fade * (objective.tip_gain * gradients[0] - objective.slip_gain * gradients[1])
                 - objective.posture_gain * (np.asarray(zeta)[5:] - posture))
    return tau0, gradients


class NullSpaceController:
    """A task-space controller with the self-motion torque τ_N = Nᵀτ₀ added (redundant arms only).

    Parameters
    ----------
    inner : a :class:`~momaslope.control.task_space.TaskSpaceController` controlling all six rows of x.
    objective : :class:`~momaslope.control.null_space.NullSpaceObjective`.
    projector_model : the model whose kinematics give J and whose M_q the dynamic projector uses (a
        nominal model: the controller model of the run) and on which the contact gradients are evaluated.
    posture : (n,) q_posture (rad) if ``objective.posture`` is None and no ``reference_joints``.
    reference_joints : optional callable t ↦ (ζ_r (n+5,), q̇_r (n+2,)): the reference's joint motion; used
        as the posture (q_posture = ζ_r[5:], the damping against q̇_r) when ``objective.posture`` is None.
    """

    def __init__(self, inner, objective: NullSpaceObjective, projector_model, *, posture=None,
                 reference_joints=None):
        n_q = int(inner.n_q)
        if n_q <= 6:
            raise ValueError(f"the null space needs a redundant arm (n + 2 > 6), this one has n + 2 = {n_q}")
        if inner.n_task != 6:
            raise ValueError("the null space needs all six task coordinates controlled")
        self.inner = inner
        self.objective = objective
        self.model = projector_model
        self.reference_joints = reference_joints if objective.posture is None else None
        chosen = objective.posture if objective.posture is not None else posture
        if self.reference_joints is None and (chosen is None or len(chosen) != n_q - 2):
            raise ValueError(f"posture must hold n = {n_q - 2} arm angles (rad)")
        self.posture = None if chosen is None else np.array(chosen, dtype=float)
        self.name = inner.name
        self._held = None
        self._last_update = self._next_update = -math.inf

    def __repr__(self) -> str:
        return f"NullSpaceController({self.inner!r}, {self.objective!r})"

    @property
    def n_q(self) -> int:
        """n + 2 actuators."""
        return self.inner.n_q

    @property
    def n_task(self) -> int:
        """The six controlled task coordinates."""
        return self.inner.n_task

    #: Why :meth:`compiled_law` is None (reported with the engine of a run).
    python_only_reason = "the null-space self-motion (controller.null_space) runs in Python only"

    def compiled_law(self):
        """None: the self-motion term runs in Python (the compiled loops cannot run it)."""
        return None

    # The rest of the CompiledController protocol, for completeness: with no compiled law no loop calls these;
    # they answer for the wrapped controller.
    @property
    def update_every(self) -> int:
        return self.inner.update_every

    def compiled_state(self):
        return self.inner.compiled_state()

    def compiled_signals(self):
        return self.inner.compiled_signals()

    def signal_sources(self):
        return self.inner.signal_sources()

    def compensation_model(self):
        return self.inner.compensation_model()

    def signals_at(self, zeta, qdot, reference, *, integral=None, compensation=None, f_ext=None):
        return self.inner.signals_at(zeta, qdot, reference, integral=integral, compensation=compensation, f_ext=f_ext)

    def resume_sampled(self, *, integral, calls, held_g_hat) -> None:
        self.inner.resume_sampled(integral=integral, calls=calls, held_g_hat=held_g_hat)

    def reset(self) -> None:
        self.inner.reset()
        self._held = None
        self._last_update = self._next_update = -math.inf

    def get_state(self) -> np.ndarray:
        return self.inner.get_state()

    def set_state(self, state: np.ndarray) -> None:
        self.inner.set_state(state)

    def null_torque(self, t: float, zeta: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """τ_N = Nᵀτ₀ (n+2,) at time t (s); the gradients are refreshed every ``update_period_s``."""
        zeta = np.asarray(zeta, dtype=float)
        refresh = self._held is None or t >= self._next_update or t < self._last_update
        posture, posture_rate = self.posture, None
        if self.reference_joints is not None:
            zeta_r, qdot_r = self.reference_joints(t)
            posture, posture_rate = np.asarray(zeta_r)[5:], np.asarray(qdot_r)
        tau0, gradients = null_space_torque0(self.model, self.objective, zeta, qdot, posture,
                                             None if refresh else self._held, t, posture_rate)
        if refresh:
            self._held = gradients
            self._last_update = t
            self._next_update = t + self.objective.update_period_s
        jacobian = self.model.jacobian(zeta)
        mass = None
        if self.objective.projector == "dynamic":
            s_bar = self.model.null_space(zeta)
            mass = s_bar.T @ self.model.mass_matrix(zeta) @ s_bar
        return null_space_projector(jacobian, mass).T @ tau0

    def _with_null(self, t, zeta, qdot, output: ControlOutput) -> ControlOutput:
        tau_null = self.null_torque(t, zeta, qdot)
        signals = dict(output.signals)
        tau = output.tau + tau_null
        signals["tau"] = tau
        signals["tau_null"] = tau_null
        return replace(output, tau=tau, signals=signals)

    def evaluate(self, t, zeta, qdot, reference, f_ext=None) -> ControlOutput:
        return self._with_null(t, zeta, qdot, self.inner.evaluate(t, zeta, qdot, reference, f_ext))

    def compute(self, t, zeta, qdot, reference, dt, f_ext=None) -> ControlOutput:
        return self._with_null(t, zeta, qdot, self.inner.compute(t, zeta, qdot, reference, dt, f_ext))
