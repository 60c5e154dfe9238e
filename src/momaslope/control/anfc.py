"""The adaptive neural-fuzzy controller (ANFC) of eqs. (11), (17), (19) of Liu & Li.

The controller works in task space from kinematics only (Remark 2): x and ẋ come from the forward and
differential kinematics of the measured ζ, q̇ (``model.pose``, ``model.jacobian``); it never uses the model's
dynamics. The shared machinery of all task-space controllers of this package (option validation, the error
system, the ∫γ state and the split of τ into named parts) lives in :class:`_TaskSpaceController`, which the
baselines in :mod:`momaslope.control.baselines` reuse.

Sampling (measured on the builtin robot, 30° slope): the fastest closed-loop mode of these laws is
≈ K_P/λ_min(M̄); with the paper's K_P = 100 on the ψ row and the wrist-roll inertia 8·10⁻⁴ kg·m² it is
1.25·10⁵ 1/s. A sampled (zero-order-hold) controller is then stable only for a control period
T < 2/1.25·10⁵ = 1.6·10⁻⁵ s (ANFC, PID, computed torque: 1.5·10⁻⁵ stable, 1.7·10⁻⁵ diverges), and explicit
RK4 in continuous mode needs a step h < 2.8/1.25·10⁵ ≈ 2.2·10⁻⁵ s. Both scale as 1/K_P.
"""

from __future__ import annotations

from numbers import Integral

import numpy as np

from ._checks import real_number as _real
from .base import ControlOutput, Reference
from .errors import TaskErrors, error_system
from .nfs import NeuralFuzzySystem

__all__ = ["ANFC", "DEFAULT_INPUTS", "INPUT_BLOCKS", "TASK_COORDINATES"]

#: Names of the six task coordinates x, in order (eq. 2).
TASK_COORDINATES = ("p_x", "p_y", "p_z", "phi", "theta", "psi")

#: The paper's NFS input χ = [ζᵀ, ζ̇ᵀ, x_dᵀ, ẋ_dᵀ, ẍ_dᵀ]ᵀ (section 3; 36 inputs for n = 4).
DEFAULT_INPUTS = ("zeta", "zeta_dot", "x_d", "x_d_dot", "x_d_ddot")

#: Blocks that may make up χ. ζ-space blocks have n+5 entries (``qdot``: n+2); task-space blocks have one
#: entry per controlled row. ``x_gamma_dot``/``x_gamma_ddot`` (ẋ_γ, ẍ_γ) give the arguments of g in eq. (12).
INPUT_BLOCKS = ("zeta", "zeta_dot", "qdot", "x", "x_dot", "x_d", "x_d_dot", "x_d_ddot",
                "x_gamma_dot", "x_gamma_ddot")


# ------------------------------------------------------------------------------------------ validation
def _nonnegative(value, name: str) -> float:
    value = _real(value, name)
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return value


def _diagonal(value, name: str, size: int, *, positive: bool) -> np.ndarray:
    """A diagonal gain given as a scalar or one entry per controlled row → (size,) float array."""
    bound = "> 0" if positive else ">= 0"
    if np.ndim(value) == 0:
        values = np.full(size, _real(value, name))
    else:
        try:
            values = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a scalar or a sequence of {size} real numbers, "
                             f"got {value!r}") from None
        if values.shape != (size,):
            raise ValueError(f"{name} must be a scalar or have shape ({size},) (one entry per controlled "
                             f"task coordinate), got shape {values.shape}")
        if not np.all(np.isfinite(values)):
            raise ValueError(f"{name} must be finite, got {value!r}")
    bad = values <= 0.0 if positive else values < 0.0
    if np.any(bad):
        raise ValueError(f"{name} must be {bound} (diagonal entries), got {values.tolist()}")
    return values


def _check_dt(dt) -> float:
    dt = _real(dt, "dt")
    if dt <= 0.0:
        raise ValueError(f"dt must be > 0, got {dt!r}")
    return dt


def _task_rows(task_indices, n_q: int) -> np.ndarray:
    """Validate ``task_indices``: n+2 distinct rows of x in 0..5 so that J is square."""
    n_joints = n_q - 2
    if task_indices is None:
        if n_q != 6:
            raise ValueError(
                f"task_indices is required for an arm with n = {n_joints} joints: the controlled task "
                f"coordinates must number n + 2 = {n_q} so that J is square; choose {n_q} of the rows "
                f"0..5 = {', '.join(TASK_COORDINATES)}")
        return np.arange(6)
    if isinstance(task_indices, (str, bytes)) or np.ndim(task_indices) != 1:
        raise ValueError(f"task_indices must be a sequence of {n_q} integers in 0..5, got {task_indices!r}")
    items = list(task_indices)
    if not all(isinstance(i, (Integral, np.integer)) and not isinstance(i, bool) for i in items):
        raise ValueError(f"task_indices must be integers in 0..5, got {task_indices!r}")
    rows = np.array(items, dtype=int)
    if rows.size != n_q:
        raise ValueError(f"task_indices must have n + 2 = {n_q} entries for an arm with n = {n_joints} "
                         f"joints (so that J is square), got {rows.size}")
    if np.any((rows < 0) | (rows > 5)):
        raise ValueError(f"task_indices must lie in 0..5 ({', '.join(TASK_COORDINATES)}), got {items}")
    if np.unique(rows).size != rows.size:
        raise ValueError(f"task_indices must be distinct, got {items}")
    return rows


def _check_kinematics(model, extra=()) -> None:
    missing = [name for name in ("pose", "jacobian", "n_q", "n_zeta", *extra) if not hasattr(model, name)]
    if missing:
        raise TypeError(f"model must provide the kinematics {', '.join(missing)} "
                        f"(e.g. a momaslope.SlopeModel), got {type(model).__name__}")


def _signum(gamma: np.ndarray, boundary_layer: np.ndarray) -> np.ndarray:
    """sgn(γ), or the boundary-layer saturation clip(γ/Φ, −1, 1) on rows with Φ > 0."""
    smooth = boundary_layer > 0.0
    if not np.any(smooth):
        return np.sign(gamma)
    out = np.sign(gamma)
    out[smooth] = np.clip(gamma[smooth] / boundary_layer[smooth], -1.0, 1.0)
    return out


# ------------------------------------------------------------------------------ shared controller core
class _TaskSpaceController:
    """Kinematics, error system (11), gains, the ∫γ state and the assembly of τ = Jᵀ{...} − JᵀF_ext.

    Subclasses set ``_use_integral`` and implement ``evaluate``/``compute``. Gains are stored as the
    diagonals (m,) of K_P, K_I, K_ε, Λ and Φ for the m controlled rows.
    """

    name = "task_space"
    _use_integral = True

    def __init__(self, model, *, k_p, k_i, lam, k_eps, boundary_layer, measured_force, task_indices,
                 extra_kinematics=()):
        _check_kinematics(model, extra_kinematics)
        self.model = model
        self.n_q = int(model.n_q)
        self.n_zeta = int(model.n_zeta)
        self.task_indices = _task_rows(task_indices, self.n_q)
        m = self.task_indices.size
        self.n_task = m
        self.k_p = _diagonal(k_p, "k_p", m, positive=True)
        self.k_i = _diagonal(k_i, "k_i", m, positive=False)
        self.lam = _diagonal(lam, "lam", m, positive=True)
        self.k_eps = _diagonal(k_eps, "k_eps", m, positive=False)
        self.boundary_layer = _diagonal(boundary_layer, "boundary_layer", m, positive=False)
        if not isinstance(measured_force, (bool, np.bool_)):
            raise ValueError(f"measured_force must be True or False, got {measured_force!r}")
        self.measured_force = bool(measured_force)
        self._integral = np.zeros(m if self._use_integral else 0)

    # state of ∫γ ----------------------------------------------------------------------------------
    @property
    def integral(self) -> np.ndarray:
        """∫₀ᵗ γ dt (m,) (m·s⁻¹·s = m, rad), a copy."""
        return self._integral.copy()

    # kinematics and errors (Remark 2) ------------------------------------------------------------
    def _measure(self, zeta, qdot, reference: Reference):
        """x, ẋ (6,), the full 6×(n+2) J, and the error system (11) on the controlled rows."""
        zeta = np.asarray(zeta, dtype=float)
        qdot = np.asarray(qdot, dtype=float)
        x = np.asarray(self.model.pose(zeta), dtype=float)
        jac_full = np.asarray(self.model.jacobian(zeta), dtype=float)
        x_dot = jac_full @ qdot
        errors = error_system(x, x_dot, reference.pose, reference.velocity, reference.acceleration,
                              self.lam, self.task_indices)
        return zeta, qdot, x, x_dot, jac_full, errors

    def _force_term(self, jac_full: np.ndarray, f_ext) -> np.ndarray:
        """−Jᵀ F_ext (n+2,) with the full 6-row J (F_ext is a 6-vector conjugate to x), if measured."""
        if not self.measured_force or f_ext is None:
            return np.zeros(self.n_q)
        return -(jac_full.T @ np.asarray(f_ext, dtype=float))

    def _assemble(self, x, x_dot, jac_full, errors: TaskErrors, integral, f_ext, state_rate, *,
                  compensation=None, compensation_name="g_hat") -> ControlOutput:
        """τ = Jᵀ{c − K_ε sgn(γ) − K_P γ − K_I ∫γ} − JᵀF_ext and its named parts (eq. 17).

        ``compensation`` c (m,) is ĝ for the ANFC, the model's g for computed torque, None (0) for PID;
        it is logged as the signal ``compensation_name`` and its torque as ``"tau_" + compensation_name``.
        """
        jac_t = jac_full[self.task_indices].T
        sgn_term, p_term, i_term = self._gain_terms(errors, integral)
        force = self._force_term(jac_full, f_ext)
        inner = -sgn_term - p_term - i_term
        if compensation is not None:
            inner = compensation + inner
        tau = jac_t @ inner + force
        signals = {"x": x, "x_dot": x_dot, "e": errors.e, "e_dot": errors.e_dot, "gamma": errors.gamma,
                   "int_gamma": integral, "tau": tau}
        if compensation is not None:
            signals[compensation_name] = compensation
            signals["tau_" + compensation_name] = jac_t @ compensation
        signals.update({"tau_sgn": -(jac_t @ sgn_term), "tau_p": -(jac_t @ p_term),
                        "tau_i": -(jac_t @ i_term), "tau_force": force})
        return ControlOutput(tau=tau, state_rate=state_rate, signals=signals)

    def _gain_terms(self, errors: TaskErrors, integral):
        """The task-space gain terms of eq. (17): (K_ε sgn γ, K_P γ, K_I ∫γ), each (m,)."""
        gamma = errors.gamma
        return (self.k_eps * _signum(gamma, self.boundary_layer), self.k_p * gamma, self.k_i * integral)

    def _state_check(self, state, size: int) -> np.ndarray:
        state = np.asarray(state, dtype=float)
        if state.shape != (size,):
            raise ValueError(f"state must have shape ({size},), got {state.shape}")
        return state


# ------------------------------------------------------------------------------------------------ ANFC
class ANFC(_TaskSpaceController):
    """Adaptive neural-fuzzy controller, eqs. (11), (17) and (19) of Liu & Li.

    Control law, eq. (17) of Liu & Li (here S̄ᵀB = I, so (SᵀB)⁻¹ = I)::

        τ = Jᵀ·{ĝ(χ) − K_ε·sgn(γ) − K_P·γ − K_I·∫₀ᵗγ dt} − Jᵀ·F_ext

    with the error system of eq. (11): e = x − x_d (Euler-angle rows wrapped to (−π, π]), ė = ẋ − ẋ_d,
    γ = ė + Λe, where x = pose(ζ) and ẋ = J(ζ)·q̇ come from the kinematics only (Remark 2). ĝ is the
    output of the neural-fuzzy system (eq. 10) with input χ, adapted by eq. (19) of Liu & Li::

        d/dt ŵ_kj = −Γ_w·γ_k·∂ĝ_k/∂w_kj,  d/dt ϖ̂_kji = −Γ_ϖ·γ_k·∂ĝ_k/∂ϖ_kji,  d/dt σ̂_kji = −Γ_σ·γ_k·∂ĝ_k/∂σ_kji

    The state is [∫γ (m,), NFS parameters (P,)] (layout of :meth:`NeuralFuzzySystem.parameter_vector`),
    with rate [γ, eq. (19)].

    Parameters
    ----------
    model : kinematics provider, e.g. :class:`~momaslope.model.SlopeModel`. Only ``pose(ζ)`` (6,),
        ``jacobian(ζ)`` (6×(n+2)), ``n_q``, ``n_zeta`` and, if χ contains ``"zeta_dot"``, ``zeta_dot(ζ, q̇)``
        are used — never the dynamics.
    nfs : :class:`~momaslope.control.nfs.NeuralFuzzySystem` with one output per controlled row and as many
        inputs as χ has entries. It is copied: the controller adapts its own copy (``self.nfs``), and
        :meth:`reset` returns to the parameters it had at construction.
    k_p, k_i : diagonals of K_P > 0 (N per m/s) and K_I ≥ 0 (N per m), scalar or (m,). Paper: 100, 10.
    lam : diagonal of Λ > 0 (1/s), scalar or (m,). Paper: 2.
    k_eps : diagonal of K_ε ≥ 0 (N), scalar or (m,); default 0 (the paper does not give it).
    boundary_layer : Φ ≥ 0 (m/s, rad/s), scalar or (m,). Where Φ > 0, sgn(γ) is replaced by
        clip(γ/Φ, −1, 1); 0 (default) is the pure sgn of eq. (17).
    gamma_w, gamma_center, gamma_sigma : adaptation gains Γ_w, Γ_ϖ, Γ_σ ≥ 0 of eq. (19) (0 freezes that
        parameter class). Paper: 0.2, 0.1, 0.1.
    measured_force : apply the −JᵀF_ext term of eq. (17) with the ``f_ext`` passed to :meth:`evaluate`
        (default False: F_ext is an unmeasured disturbance, as in the paper's section 4).
    inputs : names of the blocks of χ, in order, from :data:`INPUT_BLOCKS`; default :data:`DEFAULT_INPUTS`
        = the paper's χ = [ζ, ζ̇, x_d, ẋ_d, ẍ_d] (36 inputs for n = 4). Task-space blocks hold the
        controlled rows only.
    task_indices : the m = n+2 rows of x = [p_x, p_y, p_z, φ, θ, ψ] that are controlled (default all six,
        which requires n = 4); J is then the square m×(n+2) submatrix.
    update_every : sampled use only: the NFS is evaluated and adapted (one Euler step of eq. 19 over
        ``update_every``·dt) at every ``update_every``-th call of :meth:`compute`, and ĝ is held in between,
        while the rest of eq. (17) runs every call. 1 (default) adapts at every call, as the paper's
        continuous law discretised at the control period. :meth:`evaluate` (continuous use) ignores it.

    Raises
    ------
    ValueError
        If an option is out of range, naming it (e.g. ``k_p must be > 0``), if ``task_indices`` is missing
        for n ≠ 4 or does not give n+2 distinct rows, or if the NFS shape does not fit χ and the task.

    Notes
    -----
    Signals (``ControlOutput.signals``): ``x``, ``x_dot``, ``e``, ``e_dot`` (6,) measured pose, its rate,
    pose error (Euler rows wrapped) and its rate; ``gamma``, ``int_gamma``, ``g_hat`` (m,) γ, ∫γ and ĝ;
    ``chi`` (N_i,) the NFS input; ``tau`` (n+2,) and its parts (n+2,) each, which sum to it:
    ``tau_g_hat`` = Jᵀĝ, ``tau_sgn`` = −JᵀK_ε sgn(γ), ``tau_p`` = −JᵀK_Pγ, ``tau_i`` = −JᵀK_I∫γ,
    ``tau_force`` = −JᵀF_ext (zero unless ``measured_force``).
    """

    name = "anfc"

    def __init__(self, model, *, nfs: NeuralFuzzySystem, k_p=100.0, k_i=10.0, lam=2.0, k_eps=0.0,
                 boundary_layer=0.0, gamma_w=0.2, gamma_center=0.1, gamma_sigma=0.1,
                 measured_force: bool = False, inputs=DEFAULT_INPUTS, task_indices=None, update_every: int = 1):
        inputs = self._check_inputs(inputs)
        if isinstance(update_every, bool) or not isinstance(update_every, Integral) or update_every < 1:
            raise ValueError(f"update_every must be an integer >= 1, got {update_every!r}")
        self.update_every = int(update_every)
        self._calls = 0
        super().__init__(model, k_p=k_p, k_i=k_i, lam=lam, k_eps=k_eps, boundary_layer=boundary_layer,
                         measured_force=measured_force, task_indices=task_indices,
                         extra_kinematics=("zeta_dot",) if "zeta_dot" in inputs else ())
        self.inputs = inputs
        self.gamma_w = _nonnegative(gamma_w, "gamma_w")
        self.gamma_center = _nonnegative(gamma_center, "gamma_center")
        self.gamma_sigma = _nonnegative(gamma_sigma, "gamma_sigma")
        if not isinstance(nfs, NeuralFuzzySystem):
            raise ValueError(f"nfs must be a NeuralFuzzySystem, got {type(nfs).__name__}")
        sizes = {"zeta": self.n_zeta, "zeta_dot": self.n_zeta, "qdot": self.n_q}
        self.n_inputs = sum(sizes.get(block, self.n_task) for block in inputs)
        if nfs.n_outputs != self.n_task:
            raise ValueError(f"nfs must have one output per controlled task coordinate: {self.n_task} "
                             f"outputs, got {nfs.n_outputs}")
        if nfs.n_inputs != self.n_inputs:
            raise ValueError(f"nfs must have {self.n_inputs} inputs for inputs={inputs} (n = {self.n_q - 2}, "
                             f"{self.n_task} task coordinates), got {nfs.n_inputs}")
        self.nfs = nfs.copy()
        self._initial = self.nfs.snapshot()
        self._no_rate = np.full(self.n_task + self.nfs.n_parameters, np.nan)
        self._no_rate.flags.writeable = False

    @staticmethod
    def _check_inputs(inputs) -> tuple:
        if isinstance(inputs, (str, bytes)):
            raise ValueError(f"inputs must be a sequence of block names from {INPUT_BLOCKS}, got {inputs!r}")
        try:
            inputs = tuple(inputs)
        except TypeError:
            raise ValueError(f"inputs must be a sequence of block names from {INPUT_BLOCKS}, "
                             f"got {inputs!r}") from None
        if not inputs:
            raise ValueError("inputs must name at least one block of χ")
        unknown = [block for block in inputs if block not in INPUT_BLOCKS]
        if unknown:
            raise ValueError(f"inputs has unknown block {unknown[0]!r}; allowed: {', '.join(INPUT_BLOCKS)}")
        if len(set(inputs)) != len(inputs):
            raise ValueError(f"inputs must not repeat a block, got {inputs}")
        return inputs

    def __repr__(self) -> str:
        return (f"ANFC(n_task={self.n_task}, nfs={self.nfs!r}, inputs={self.inputs}, "
                f"measured_force={self.measured_force})")

    # state -----------------------------------------------------------------------------------------
    def reset(self) -> None:
        """∫γ ← 0 and the NFS parameters ← their values at construction."""
        self._integral[:] = 0.0
        self.nfs.restore(self._initial)
        self._calls = 0

    def get_state(self) -> np.ndarray:
        """[∫γ (m,), NFS parameter vector (P,)], a copy."""
        return np.concatenate([self._integral, self.nfs.parameter_vector()])

    def set_state(self, state: np.ndarray) -> None:
        """Set [∫γ, NFS parameters]; widths below the NFS's ``sigma_floor`` are projected onto it."""
        state = self._state_check(state, self.n_task + self.nfs.n_parameters)
        self._integral[:] = state[:self.n_task]
        self.nfs.set_parameter_vector(state[self.n_task:])

    # law -------------------------------------------------------------------------------------------
    def chi(self, zeta, qdot, reference: Reference) -> np.ndarray:
        """The NFS input χ (N_i,) assembled from the blocks named in ``inputs``."""
        zeta, qdot, x, x_dot, _, errors = self._measure(zeta, qdot, reference)
        return self._chi(zeta, qdot, x, x_dot, reference, errors)

    def _chi(self, zeta, qdot, x, x_dot, reference: Reference, errors: TaskErrors) -> np.ndarray:
        rows = self.task_indices
        blocks = []
        for block in self.inputs:
            if block == "zeta":
                blocks.append(zeta)
            elif block == "zeta_dot":
                blocks.append(np.asarray(self.model.zeta_dot(zeta, qdot), dtype=float))
            elif block == "qdot":
                blocks.append(qdot)
            elif block == "x":
                blocks.append(x[rows])
            elif block == "x_dot":
                blocks.append(x_dot[rows])
            elif block == "x_d":
                blocks.append(np.asarray(reference.pose, dtype=float)[rows])
            elif block == "x_d_dot":
                blocks.append(np.asarray(reference.velocity, dtype=float)[rows])
            elif block == "x_d_ddot":
                blocks.append(np.asarray(reference.acceleration, dtype=float)[rows])
            elif block == "x_gamma_dot":
                blocks.append(errors.x_gamma_dot)
            else:  # "x_gamma_ddot"
                blocks.append(errors.x_gamma_ddot)
        return np.concatenate(blocks)

    def _output(self, x, x_dot, jac_full, errors, chi, g_hat, integral, f_ext, state_rate) -> ControlOutput:
        output = self._assemble(x, x_dot, jac_full, errors, integral, f_ext, state_rate,
                                compensation=g_hat, compensation_name="g_hat")
        output.signals["chi"] = chi
        return output

    def evaluate(self, t: float, zeta: np.ndarray, qdot: np.ndarray, reference: Reference,
                 f_ext: np.ndarray | None = None) -> ControlOutput:
        """τ of eq. (17), the state rate [γ, eq. (19)] and the signals at time ``t`` (s); no side effects.

        Parameters
        ----------
        t : time (s), unused (the law is time-invariant). zeta : (n+5,) ζ; qdot : (n+2,) q̇ (rad/s).
        reference : x_d, ẋ_d, ẍ_d (6,) each. f_ext : (6,) measured F_ext, used only if ``measured_force``.
        """
        zeta, qdot, x, x_dot, jac_full, errors = self._measure(zeta, qdot, reference)
        chi = self._chi(zeta, qdot, x, x_dot, reference, errors)
        g_hat, nfs_rate = self.nfs.rates(chi, errors.gamma, self.gamma_w, self.gamma_center,
                                         self.gamma_sigma, flat=True)
        state_rate = np.concatenate([errors.gamma, nfs_rate])
        return self._output(x, x_dot, jac_full, errors, chi, g_hat, self._integral.copy(), f_ext, state_rate)

    def compute(self, t: float, zeta: np.ndarray, qdot: np.ndarray, reference: Reference, dt: float,
                f_ext: np.ndarray | None = None) -> ControlOutput:
        """Sampled use: the τ and signals of :meth:`evaluate`, then one explicit Euler step of ``dt`` s.

        The step is s ← s + dt·ṡ for the whole state (∫γ and every NFS parameter, gradients taken before
        the step), done with the NFS's fused :meth:`~NeuralFuzzySystem.adapt` for speed. The fused step
        never forms the adaptation rates, so the returned ``state_rate`` is a read-only vector of NaN
        (the rate of ∫γ is the ``gamma`` signal); use :meth:`evaluate` when the rates are needed.
        """
        dt = _check_dt(dt)
        zeta, qdot, x, x_dot, jac_full, errors = self._measure(zeta, qdot, reference)
        chi = self._chi(zeta, qdot, x, x_dot, reference, errors)
        integral = self._integral.copy()
        if self._calls % self.update_every == 0:
            self._held_g_hat = self.nfs.adapt(chi, errors.gamma, dt * self.update_every, self.gamma_w,
                                              self.gamma_center, self.gamma_sigma)
        g_hat = self._held_g_hat.copy()
        self._calls += 1
        self._integral += dt * errors.gamma
        return self._output(x, x_dot, jac_full, errors, chi, g_hat, integral, f_ext, self._no_rate)

    @property
    def sampling_state(self) -> tuple[int, np.ndarray | None]:
        """(calls of :meth:`compute` so far, the ĝ held since the last NFS update or None): the multirate
        bookkeeping of ``update_every``, which is not part of the flat state."""
        held = getattr(self, "_held_g_hat", None)
        return self._calls, None if held is None else held.copy()

    def resume_sampled(self, *, integral: np.ndarray, calls: int, held_g_hat: np.ndarray) -> None:
        """Take over the state a compiled sampled loop reached: ∫γ, the call count and the held ĝ (the NFS
        parameters were updated in place through :meth:`NeuralFuzzySystem.kernel_arrays`)."""
        self._integral[:] = self._state_check(integral, self.n_task)
        self._calls = int(calls)
        self._held_g_hat = np.array(held_g_hat, dtype=float)

    def signals_at(self, zeta: np.ndarray, qdot: np.ndarray, reference: Reference, *, integral: np.ndarray,
                   compensation: np.ndarray, f_ext: np.ndarray | None = None) -> ControlOutput:
        """The output of eq. (17) at (ζ, q̇) with ∫γ and ĝ given explicitly instead of taken from the state.

        Used to rebuild the logged signals of a compiled run from the ∫γ and ĝ it recorded; the state
        rate is not formed (NaN).
        """
        zeta, qdot, x, x_dot, jac_full, errors = self._measure(zeta, qdot, reference)
        chi = self._chi(zeta, qdot, x, x_dot, reference, errors)
        return self._output(x, x_dot, jac_full, errors, chi, np.asarray(compensation, dtype=float),
                            np.asarray(integral, dtype=float), f_ext, self._no_rate)
