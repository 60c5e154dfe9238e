"""The Pinocchio chain of a :class:`~momaslope.model.SlopeModel` flattened into the arrays of :mod:`.layout`,
with array-in/array-out methods over the kernels (see the package docstring of :mod:`momaslope.model.compiled`)."""

from __future__ import annotations

import numpy as np

from ...errors import ModelError
from .dynamics import bias, forward_dynamics, mass_matrix, plant_rate
from .contact import CONTACT_ROW_SIZE, contact_rows
from .integration import rk4_step, semi_implicit_euler_step
from .kinematics import jacobian_dot_times_qdot, pose_and_jacobian, task_motion
from .layout import (C_CASTER_OFFSET, C_EE_ROTATION, C_EE_TRANSLATION, C_GRAVITY, C_ROTATION_BASE_SLOPE, C_SIZE, C_TRACK,
                     C_WHEEL_RADIUS, EE_SUPPORT, JD_ARMATURE, JD_COULOMB, JD_FIRST_MOMENT, JD_INERTIA, JD_MASS,
                     JD_ROTATION, JD_SMOOTHING, JD_TRANSLATION, JD_VISCOUS, JD_WIDTH, JOINT_TYPE, JOINT_TYPE_CODES,
                     PARENT, ModelParams, Workspace, make_workspace)

__all__ = ["CompiledModel"]


# ---------------------------------------------------------------------------------------------- wrapper
def _readonly(array, dtype) -> np.ndarray:
    array = np.array(array, dtype=dtype, order="C", copy=True)
    array.flags.writeable = False
    return array


def _skew_squared(vector: np.ndarray) -> np.ndarray:
    """[v]×² = v vᵀ − (v·v) 𝟙."""
    return np.outer(vector, vector) - float(vector @ vector) * np.eye(3)


class CompiledModel:
    """The chain of a :class:`~momaslope.model.SlopeModel` as flat arrays, with array-in/array-out methods.

    ``params`` (:class:`~momaslope.model.compiled.layout.ModelParams`, read-only) is the fixed model; ``work``
    (:class:`~momaslope.model.compiled.layout.Workspace`) the scratch
    data the methods use (as Pinocchio's ``model``/``data``). Compiled callers pass ``params`` and a
    :meth:`workspace` of their own to the module's kernels. Each method checks shapes, calls its kernel and
    returns new arrays.
    """

    def __init__(self, params: ModelParams, *, slope_deg: float, name: str = ""):
        self.params = params
        self.n_joints = params.joint_index.shape[0] - 5
        self.n_zeta = self.n_joints + 5
        self.n_q = self.n_joints + 2
        self.n_state = self.n_zeta + self.n_q
        self.slope_deg = slope_deg
        self.name = name
        self.work = self.workspace()

    def __repr__(self) -> str:
        return f"CompiledModel({self.name!r}, slope_deg={self.slope_deg:g}, n={self.n_joints})"

    @classmethod
    def from_model(cls, slope_model) -> "CompiledModel":
        """Flatten ``slope_model``'s Pinocchio chain (joints, placements, inertias, armatures, gravity,
        end-effector) and its robot's joint friction.

        Raises
        ------
        ModelError
            If the chain is not one joint per ζ coordinate in ζ order with parents first, uses a joint type
            without a code in :data:`~momaslope.model.compiled.layout.JOINT_TYPE_CODES`, or the end-effector is not on the last joint.
        """
        pin_model = slope_model.pin_model
        nj = pin_model.njoints - 1
        if nj != slope_model.n_zeta:
            raise ModelError(f"the Pinocchio model has {nj} joints, expected n + 5 = {slope_model.n_zeta}")
        joint_index = np.zeros((nj, 3), dtype=np.int64)
        joint_data = np.zeros((nj, JD_WIDTH))
        for i in range(nj):
            joint = pin_model.joints[i + 1]
            kind = joint.shortname()
            if kind not in JOINT_TYPE_CODES or joint.nq != 1 or joint.idx_q != i or joint.idx_v != i:
                raise ModelError(f"joint {pin_model.names[i + 1]!r} ({kind}, idx_q {joint.idx_q}) is not a "
                                 f"1-DoF prismatic/revolute joint on ζ[{i}]")
            parent = pin_model.parents[i + 1] - 1
            if parent >= i:
                raise ModelError(f"joint {pin_model.names[i + 1]!r} comes before its parent")
            joint_index[i, PARENT] = parent
            joint_index[i, JOINT_TYPE] = JOINT_TYPE_CODES[kind]
            placement = pin_model.jointPlacements[i + 1]
            body = pin_model.inertias[i + 1]
            com = np.asarray(body.lever, dtype=float)
            joint_data[i, JD_ROTATION:JD_ROTATION + 9] = np.asarray(placement.rotation).ravel()
            joint_data[i, JD_TRANSLATION:JD_TRANSLATION + 3] = placement.translation
            joint_data[i, JD_MASS] = body.mass
            joint_data[i, JD_FIRST_MOMENT:JD_FIRST_MOMENT + 3] = body.mass * com
            joint_data[i, JD_INERTIA:JD_INERTIA + 9] = (np.asarray(body.inertia)
                                                        - body.mass * _skew_squared(com)).ravel()
        # the actuators: Pinocchio's armature on every joint, the friction of q = ζ[3:] (smoothing 1 elsewhere)
        joint_data[:, JD_ARMATURE] = np.asarray(pin_model.armature, dtype=float)
        joint_data[:, JD_SMOOTHING] = 1.0
        actuators = slope_model.robot.actuators
        joint_data[3:, JD_VISCOUS] = actuators.viscous_friction
        joint_data[3:, JD_COULOMB] = actuators.coulomb_friction
        joint_data[3:, JD_SMOOTHING] = actuators.coulomb_smoothing
        frame = pin_model.frames[slope_model.end_effector_frame]
        if frame.parentJoint != nj:
            raise ModelError(f"the end-effector frame is on joint {frame.parentJoint}, expected the last ({nj})")
        j = nj - 1
        while j >= 0:
            joint_index[j, EE_SUPPORT] = 1
            j = joint_index[j, PARENT]
        gravity = pin_model.gravity
        if np.any(np.asarray(gravity.angular) != 0.0):
            raise ModelError("the Pinocchio model's gravity has an angular part")
        platform = slope_model.robot.platform
        constants = np.zeros(C_SIZE)
        constants[C_GRAVITY:C_GRAVITY + 3] = gravity.linear
        constants[C_ROTATION_BASE_SLOPE:C_ROTATION_BASE_SLOPE + 9] = np.asarray(slope_model.rotation_base_slope).ravel()
        constants[C_EE_ROTATION:C_EE_ROTATION + 9] = np.asarray(frame.placement.rotation).ravel()
        constants[C_EE_TRANSLATION:C_EE_TRANSLATION + 3] = frame.placement.translation
        constants[C_WHEEL_RADIUS] = platform.wheel_radius
        constants[C_TRACK] = platform.track
        constants[C_CASTER_OFFSET] = platform.caster_offset
        params = ModelParams(_readonly(joint_index, np.int64), _readonly(joint_data, np.float64),
                             _readonly(constants, np.float64))
        return cls(params, slope_deg=slope_model.slope_deg, name=slope_model.robot.name)

    def workspace(self) -> Workspace:
        """Fresh scratch arrays for this model (one per thread / per compiled caller)."""
        return make_workspace(self.n_joints)

    # ------------------------------------------------------------------------------- readable views
    @property
    def parent(self) -> np.ndarray:
        """(nj,) parent joint index, −1 for the root."""
        return self.params.joint_index[:, PARENT]

    @property
    def joint_type(self) -> np.ndarray:
        """(nj,) joint type code (0-2 prismatic x/y/z, 3-5 revolute x/y/z)."""
        return self.params.joint_index[:, JOINT_TYPE]

    @property
    def placement_rotation(self) -> np.ndarray:
        """(nj, 3, 3) joint placements' rotations in the parent frame."""
        return self.params.joint_data[:, JD_ROTATION:JD_ROTATION + 9].reshape(-1, 3, 3)

    @property
    def placement_translation(self) -> np.ndarray:
        """(nj, 3) joint placements' translations in the parent frame (m)."""
        return self.params.joint_data[:, JD_TRANSLATION:JD_TRANSLATION + 3]

    @property
    def mass(self) -> np.ndarray:
        """(nj,) body masses (kg)."""
        return self.params.joint_data[:, JD_MASS]

    @property
    def first_moment(self) -> np.ndarray:
        """(nj, 3) m·c in the joint frame (kg·m)."""
        return self.params.joint_data[:, JD_FIRST_MOMENT:JD_FIRST_MOMENT + 3]

    @property
    def rotational_inertia(self) -> np.ndarray:
        """(nj, 3, 3) inertia about the joint-frame origin (kg·m²)."""
        return self.params.joint_data[:, JD_INERTIA:JD_INERTIA + 9].reshape(-1, 3, 3)

    @property
    def gravity(self) -> np.ndarray:
        """(3,) gravity in S (m/s²)."""
        return self.params.constants[C_GRAVITY:C_GRAVITY + 3]

    @property
    def rotation_base_slope(self) -> np.ndarray:
        """ᴮR_S (3×3)."""
        return self.params.constants[C_ROTATION_BASE_SLOPE:C_ROTATION_BASE_SLOPE + 9].reshape(3, 3)

    # --------------------------------------------------------------------------------------- checks
    @staticmethod
    def _vector(value, size: int, name: str) -> np.ndarray:
        array = np.ascontiguousarray(value, dtype=float)
        if array.shape != (size,):
            raise ModelError(f"{name} must have shape ({size},), got {array.shape}")
        return array

    def _force(self, f_ext) -> np.ndarray:
        return np.zeros(6) if f_ext is None else self._vector(f_ext, 6, "f_ext")

    # -------------------------------------------------------------------------------------- methods
    def mass_matrix(self, zeta) -> np.ndarray:
        """M(ζ) ((n+5)×(n+5)) of eq. (6)."""
        zeta = self._vector(zeta, self.n_zeta, "zeta")
        out = np.empty((self.n_zeta, self.n_zeta))
        mass_matrix(self.params, self.work, zeta, out)
        return out

    def bias(self, zeta, zeta_dot, acceleration) -> np.ndarray:
        """M(ζ)·a + V(ζ, ζ̇)ζ̇ + G(ζ) (n+5,) of eq. (6)."""
        n = self.n_zeta
        out = np.empty(n)
        bias(self.params, self.work, self._vector(zeta, n, "zeta"), self._vector(zeta_dot, n, "zeta_dot"),
             self._vector(acceleration, n, "acceleration"), out)
        return out

    def forward_dynamics(self, zeta, qdot, tau, f_ext=None) -> np.ndarray:
        """q̈ (n+2,) of eq. (7); ``f_ext`` (6,) or None."""
        out = np.empty(self.n_q)
        forward_dynamics(self.params, self.work, self._vector(zeta, self.n_zeta, "zeta"),
                         self._vector(qdot, self.n_q, "qdot"), self._vector(tau, self.n_q, "tau"),
                         self._force(f_ext), out)
        return out

    def plant_rate(self, state, tau, f_ext=None) -> np.ndarray:
        """[S̄q̇, q̈] (2n+7,) for state = [ζ, q̇]."""
        out = np.empty(self.n_state)
        plant_rate(self.params, self.work, self._vector(state, self.n_state, "state"),
                   self._vector(tau, self.n_q, "tau"), self._force(f_ext), out)
        return out

    def rk4_step(self, state, tau, f_ext, dt: float) -> np.ndarray:
        """The state after one RK4 step of ``dt`` s (τ, F_ext held; ``f_ext`` may be None)."""
        out = np.empty(self.n_state)
        rk4_step(self.params, self.work, self._vector(state, self.n_state, "state"),
                 self._vector(tau, self.n_q, "tau"), self._force(f_ext), float(dt), out)
        return out

    def semi_implicit_euler_step(self, state, tau, f_ext, dt: float) -> np.ndarray:
        """The state after one semi-implicit Euler step of ``dt`` s (τ, F_ext held; ``f_ext`` may be None)."""
        out = np.empty(self.n_state)
        semi_implicit_euler_step(self.params, self.work, self._vector(state, self.n_state, "state"),
                                 self._vector(tau, self.n_q, "tau"), self._force(f_ext), float(dt), out)
        return out

    def pose_and_jacobian(self, zeta) -> tuple[np.ndarray, np.ndarray]:
        """(x (6,), J (6×(n+2))) of eqs. (1), (2), (5)."""
        pose, jacobian = np.empty(6), np.empty((6, self.n_q))
        pose_and_jacobian(self.params, self.work, self._vector(zeta, self.n_zeta, "zeta"), pose, jacobian)
        return pose, jacobian

    def task_motion(self, zeta, qdot, qddot) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(x, ẋ, ẍ (N, 6), J (N, 6, n+2)) at N states ``zeta`` (N, n+5), ``qdot``, ``qddot`` (N, n+2): eqs. (1),
        (2), (5) with ẋ = Jq̇, ẍ = Jq̈ + J̇q̇, in one compiled pass."""
        checked = self._rows(zeta=(zeta, self.n_zeta), qdot=(qdot, self.n_q), qddot=(qddot, self.n_q))
        count = checked["zeta"].shape[0]
        pose, velocity, acceleration = np.empty((count, 6)), np.empty((count, 6)), np.empty((count, 6))
        jacobian = np.empty((count, 6, self.n_q))
        task_motion(self.params, self.work, checked["zeta"], checked["qdot"], checked["qddot"], pose, velocity,
                    acceleration, jacobian)
        return pose, velocity, acceleration, jacobian

    @staticmethod
    def _rows(**arrays) -> dict:
        """{name: C-contiguous float array (N, width)} of ``name=(value, width)``, N = the first one's length.

        Raises
        ------
        ModelError
            Naming the first array whose shape is not (N, width).
        """
        first = np.asarray(next(iter(arrays.values()))[0])
        count = first.shape[0] if first.ndim == 2 else -1
        checked = {}
        for name, (value, width) in arrays.items():
            array = np.ascontiguousarray(value, dtype=float)
            if array.shape != (count, width):
                raise ModelError(f"{name} must have shape (N, {width}) with N = len(zeta), got {array.shape}")
            checked[name] = array
        return checked

    def jacobian_dot_times_qdot(self, zeta, qdot) -> np.ndarray:
        """J̇q̇ (6,)."""
        out = np.empty(6)
        jacobian_dot_times_qdot(self.params, self.work, self._vector(zeta, self.n_zeta, "zeta"),
                                self._vector(qdot, self.n_q, "qdot"), out)
        return out

    def contact_rows(self, zeta, qdot, tau, f_ext=None) -> np.ndarray:
        """The slope's contact picture at N states, (N, 9): normal forces [left, right, caster] (N), μ_req
        [left, right], the ZMP (x, y) in S (m), its margin (m) and the force-angle measure (N·m·rad), as
        :func:`momaslope.model.contact.contact_forces` gives them (:mod:`momaslope.model.compiled.contact`).

        ``zeta`` (N, n+5), ``qdot`` (N, n+2), ``tau`` (N, n+2) the total actuator torque (τ + τ_dist, N·m),
        ``f_ext`` (N, 6) F_ext of eq. (6) or None.
        """
        zeta = np.asarray(zeta)
        count = zeta.shape[0] if zeta.ndim == 2 else 0
        checked = self._rows(zeta=(zeta, self.n_zeta), qdot=(qdot, self.n_q), tau=(tau, self.n_q),
                             f_ext=(np.zeros((count, 6)) if f_ext is None else f_ext, 6))
        out = np.empty((count, CONTACT_ROW_SIZE))
        scratch = np.empty(2 * self.n_zeta + 40)
        contact_rows(self.params, self.work, checked["zeta"], checked["qdot"], checked["tau"], checked["f_ext"],
                     scratch, out)
        return out
