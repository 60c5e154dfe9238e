"""What every task-space controller of this package shares: gains, measurement (Remark 2), the ∫γ state,
and the call of the one law kernel :func:`~momaslope.control.law.control_step`.

A subclass says what its compensation c of eq. (17) is (:attr:`TaskSpaceController.compensation`), how its
signals are named, and — for the compiled loop — how its state maps onto the kernel's arrays
(:meth:`TaskSpaceController.compiled_law`). The torque itself is never assembled outside the kernel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..reference import Reference
from ._checks import control_period, diagonal_gain, require_kinematics, task_rows
from .protocol import CompiledSignals, ControlOutput
from .error_system import TaskErrors, stack_reference
from .inputs import CHI_BLOCK_CODES
from .law import (COMPENSATION_NONE, N_PARTS, NFS_HOLD, PART_COMPENSATION, PART_FORCE,
                  PART_INTEGRAL, PART_PROPORTIONAL, PART_SWITCHING, CompiledLaw, LawGains, LawWorkspace,
                  control_step, make_law_workspace,
                  SOURCE_CHI, SOURCE_COMPENSATION, SOURCE_ERROR, SOURCE_ERROR_RATE, SOURCE_GAMMA, SOURCE_INTEGRAL,
                  SOURCE_PART_COMPENSATION, SOURCE_PART_FORCE, SOURCE_PART_INTEGRAL, SOURCE_PART_PROPORTIONAL,
                  SOURCE_PART_SWITCHING, SOURCE_POSE, SOURCE_RECORDED, SOURCE_TAU, SOURCE_X_DOT)

__all__ = ["TaskSpaceController", "Measurement"]

_NO_NFS = (np.zeros((1, 1, 1)), np.ones((1, 1, 1)), np.ones((1, 1, 1)), np.zeros((1, 1)), np.zeros((1, 1)))


@dataclass(frozen=True, eq=False)
class Measurement:
    """What a controller reads at one instant (Remark 2: x and ẋ from the kinematics of the measured ζ, q̇).

    zeta, zeta_dot : (n+5,); qdot : (n+2,); pose : (6,) x; jacobian : (6, n+2) full J; reference : (3, 6)
    x_d, ẋ_d, ẍ_d.
    """

    zeta: np.ndarray
    zeta_dot: np.ndarray
    qdot: np.ndarray
    pose: np.ndarray
    jacobian: np.ndarray
    reference: np.ndarray


class TaskSpaceController:
    """Gains, kinematics, the ∫γ state and the law kernel call of every task-space controller (eq. 17).

    Subclasses set :attr:`compensation` (a ``COMPENSATION_*`` code of :mod:`~momaslope.control.law`),
    ``_use_integral`` and the signal names, and implement ``evaluate``/``compute``. Gains are stored in
    :attr:`gains` as the diagonals (m,) of K_P, K_I, Λ, K_ε and Φ for the m controlled rows.
    """

    name = "task_space"
    #: The compensation c of eq. (17): a ``COMPENSATION_*`` code of :mod:`momaslope.control.law` (none here).
    compensation = COMPENSATION_NONE
    #: Name of the compensation signal (``"g_hat"``, ``"g"``), or None when c ≡ 0.
    compensation_name: str | None = None
    #: Name of the switching-term signal (``tau_sgn`` of eq. 17; ``tau_s`` for the sliding mode).
    switching_name = "tau_sgn"
    _use_integral = True
    #: Control periods between NFS updates (the ANFC sets its own); 1 for the laws without one.
    update_every = 1
    #: Why :meth:`compiled_law` is None (None: it is not).
    python_only_reason: str | None = None

    def __init__(self, model, *, k_p, k_i, lam, k_eps, boundary_layer, measured_force, task_indices,
                 extra_kinematics=()):
        require_kinematics(model, extra_kinematics)
        self.model = model
        self.n_q = int(model.n_q)
        self.n_zeta = int(model.n_zeta)
        rows = task_rows(task_indices, self.n_q)
        m = rows.size
        self.n_task = m
        #: The controlled rows and the diagonals (m,) of K_P, K_I, Λ, K_ε and Φ
        #: (a :class:`~momaslope.control.law.LawGains`).
        self.gains = LawGains(rows=rows, k_p=diagonal_gain(k_p, "k_p", m, positive=True),
                              k_i=diagonal_gain(k_i, "k_i", m, positive=False),
                              lam=diagonal_gain(lam, "lam", m, positive=True),
                              k_eps=diagonal_gain(k_eps, "k_eps", m, positive=False),
                              boundary_layer=diagonal_gain(boundary_layer, "boundary_layer", m, positive=False))
        if not isinstance(measured_force, (bool, np.bool_)):
            raise ValueError(f"measured_force must be True or False, got {measured_force!r}")
        self.measured_force = bool(measured_force)
        self._integral = np.zeros(m)
        self._compensation = np.zeros(m)
        self._work = make_law_workspace(self.n_q, m, 0, with_parts=True)

    # gains, read-only views ----------------------------------------------------------------------
    @property
    def task_indices(self) -> np.ndarray:
        """(m,) the controlled rows of x."""
        return self.gains.rows

    @property
    def k_p(self) -> np.ndarray:
        return self.gains.k_p

    @property
    def k_i(self) -> np.ndarray:
        return self.gains.k_i

    @property
    def lam(self) -> np.ndarray:
        return self.gains.lam

    @property
    def k_eps(self) -> np.ndarray:
        return self.gains.k_eps

    @property
    def boundary_layer(self) -> np.ndarray:
        return self.gains.boundary_layer

    # state of ∫γ ---------------------------------------------------------------------------------
    @property
    def integral(self) -> np.ndarray:
        """∫₀ᵗ γ dt (m,) (m·s⁻¹·s = m, rad), a copy."""
        return self._integral.copy()

    def _state_check(self, state, size: int) -> np.ndarray:
        state = np.asarray(state, dtype=float)
        if state.shape != (size,):
            raise ValueError(f"state must have shape ({size},), got {state.shape}")
        return state

    # measurement (Remark 2) ----------------------------------------------------------------------
    def measure(self, zeta, qdot, reference: Reference) -> Measurement:
        """x = pose(ζ), the full J(ζ), ζ̇ = S̄q̇ (if the model gives it) and the stacked reference."""
        zeta = np.ascontiguousarray(zeta, dtype=float)
        qdot = np.ascontiguousarray(qdot, dtype=float)
        zeta_dot = (np.ascontiguousarray(self.model.zeta_dot(zeta, qdot), dtype=float)
                    if hasattr(self.model, "zeta_dot") else np.zeros(self.n_zeta))
        return Measurement(zeta=zeta, zeta_dot=zeta_dot, qdot=qdot,
                           pose=np.ascontiguousarray(self.model.pose(zeta), dtype=float),
                           jacobian=np.ascontiguousarray(self.model.jacobian(zeta), dtype=float),
                           reference=stack_reference(reference))

    # the law -------------------------------------------------------------------------------------
    def compiled_law(self) -> CompiledLaw | None:
        """This controller's law as plain arrays for :func:`~momaslope.control.law.control_step`, or None
        if it needs Python every period (then a compiled loop cannot run it)."""
        return CompiledLaw(self.gains, self.compensation, self.measured_force, np.zeros(0, dtype=np.int64),
                           *_NO_NFS, np.zeros(4))

    def _law(self) -> CompiledLaw:
        return self.compiled_law()

    def compiled_signals(self) -> CompiledSignals:
        """The signals a compiled loop records: τ, ∫γ (if the law integrates γ) and the compensation (if any)."""
        return CompiledSignals(torque="tau", integral="int_gamma" if self._use_integral else None,
                               compensation=self.compensation_name)

    def compensation_model(self):
        """None: the compensation needs no model (computed torque overrides this)."""
        return None

    def _workspace(self) -> LawWorkspace:
        return self._work

    def _step(self, measured: Measurement, f_ext, *, integral, compensation, nfs_mode=NFS_HOLD, nfs_dt=0.0,
              integral_dt=0.0):
        """Call the law kernel; return (errors, task, workspace). ``integral`` and ``compensation`` are
        the kernel's in/out arrays (∫γ, c)."""
        work = self._workspace()
        use_force = self.measured_force and f_ext is not None
        force = np.zeros(6) if f_ext is None else np.ascontiguousarray(f_ext, dtype=float)
        ok = control_step(self._law(), work, measured.zeta, measured.zeta_dot, measured.qdot, measured.pose,
                          measured.jacobian, measured.reference, force, use_force, integral, compensation,
                          nfs_mode, nfs_dt, integral_dt)
        if not ok:
            raise ValueError("chi and gamma must be finite")
        return work

    def signal_sources(self) -> tuple[tuple[str, int], ...]:
        """The logged signals, in order, and where each comes from (``SOURCE_*`` of :mod:`~momaslope.control.law`):
        x, ẋ, e, ė, γ, ∫γ (if the law integrates γ), τ, the compensation and its torque (if any), the switching
        term, the proportional, integral and force terms of eq. (17). The one definition of the signals both
        .evaluate and the compiled loop's rebuilding of the log use."""
        sources = [("x", SOURCE_POSE), ("x_dot", SOURCE_X_DOT), ("e", SOURCE_ERROR), ("e_dot", SOURCE_ERROR_RATE),
                   ("gamma", SOURCE_GAMMA)]
        if self._use_integral:
            sources.append(("int_gamma", SOURCE_INTEGRAL))
        sources.append(("tau", SOURCE_TAU))
        if self.compensation_name is not None:
            sources += [(self.compensation_name, SOURCE_COMPENSATION),
                        ("tau_" + self.compensation_name, SOURCE_PART_COMPENSATION)]
        sources += [(self.switching_name, SOURCE_PART_SWITCHING), ("tau_p", SOURCE_PART_PROPORTIONAL)]
        if self._use_integral:
            sources.append(("tau_i", SOURCE_PART_INTEGRAL))
        sources.append(("tau_force", SOURCE_PART_FORCE))
        return tuple(sources)

    def _output(self, measured: Measurement, work: LawWorkspace, integral, compensation, state_rate,
                extra=None) -> ControlOutput:
        """τ and the named signals of eq. (17) (:meth:`signal_sources`) from the kernel's outputs (copies); the
        ``SOURCE_RECORDED`` ones and χ from ``extra``."""
        parts = work.parts
        assert parts.shape[0] == N_PARTS
        errors = TaskErrors.from_arrays(work.errors.copy(), work.task.copy())
        tau = work.tau.copy()
        values = {SOURCE_POSE: measured.pose, SOURCE_X_DOT: work.x_dot, SOURCE_ERROR: errors.e,
                  SOURCE_ERROR_RATE: errors.e_dot, SOURCE_GAMMA: errors.gamma, SOURCE_TAU: tau,
                  SOURCE_INTEGRAL: integral, SOURCE_COMPENSATION: compensation,
                  SOURCE_PART_COMPENSATION: parts[PART_COMPENSATION], SOURCE_PART_SWITCHING: parts[PART_SWITCHING],
                  SOURCE_PART_PROPORTIONAL: parts[PART_PROPORTIONAL], SOURCE_PART_INTEGRAL: parts[PART_INTEGRAL],
                  SOURCE_PART_FORCE: parts[PART_FORCE]}
        extra = extra or {}
        signals = {}
        for key, source in self.signal_sources():
            value = extra[key] if source in (SOURCE_RECORDED, SOURCE_CHI) else values[source]
            signals[key] = tau if source == SOURCE_TAU else np.array(value, dtype=float)
        return ControlOutput(tau=tau, state_rate=state_rate, signals=signals)

    # the compiled loop's view of the state -------------------------------------------------------
    def compiled_state(self) -> tuple[np.ndarray, int, np.ndarray]:
        """(∫γ (m,), calls of ``compute`` so far, held compensation (m,)): copies for a compiled loop."""
        return self._integral.copy(), 0, self._compensation.copy()

    def resume_sampled(self, *, integral: np.ndarray, calls: int, held_g_hat: np.ndarray) -> None:
        """Take over the state a compiled sampled loop reached (∫γ; the call count and the held ĝ matter
        only to the ANFC, whose NFS parameters the loop updated in place)."""
        if self._use_integral:
            self._integral[:] = self._state_check(integral, self.n_task)

    def signals_at(self, zeta: np.ndarray, qdot: np.ndarray, reference: Reference, *, integral=None,
                   compensation=None, f_ext: np.ndarray | None = None) -> ControlOutput:
        """The output of eq. (17) at (ζ, q̇) with ∫γ and c given explicitly instead of taken from the state
        (to rebuild the logged signals of a compiled run). The state rate is not formed (NaN)."""
        measured = self.measure(zeta, qdot, reference)
        integral = np.zeros(self.n_task) if integral is None else np.array(integral, dtype=float)
        given = self._compensation.copy() if compensation is None else np.array(compensation, dtype=float)
        work = self._step(measured, f_ext, integral=integral, compensation=given)
        return self._output(measured, work, integral, given, np.full(self.get_state().size, np.nan),
                            self._extra_signals(measured, work))

    def _extra_signals(self, measured: Measurement, work: LawWorkspace) -> dict:
        return {}

    @staticmethod
    def chi_codes(blocks) -> np.ndarray:
        """int64 codes of the χ block names (see :data:`~momaslope.control.inputs.CHI_BLOCKS`)."""
        return np.array([CHI_BLOCK_CODES[name] for name in blocks], dtype=np.int64)

    @staticmethod
    def _check_dt(dt) -> float:
        return control_period(dt)
