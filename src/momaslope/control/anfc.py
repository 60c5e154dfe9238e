"""The adaptive neural-fuzzy controller (ANFC) of eqs. (11), (17), (19) of Liu & Li.

The controller works in task space from kinematics only (Remark 2): x and ẋ come from the forward and
differential kinematics of the measured ζ, q̇ (``model.pose``, ``model.jacobian``); it never uses the model's
dynamics. The law itself is the kernel :func:`~momaslope.control.law.control_step`, shared with the
baselines and the compiled loop; this class holds the NFS and the multirate bookkeeping. The stable control
period of these laws is discussed in :ref:`explain-numerics`.
"""

from __future__ import annotations

from numbers import Integral

import numpy as np

from ..reference import Reference
from ._checks import nonnegative
from .protocol import CompiledSignals, ControlOutput
from .inputs import CHI_BLOCKS, DEFAULT_INPUTS
from .law import (COMPENSATION_NFS, NFS_ADAPT, NFS_EVALUATE, NFS_HOLD, SOURCE_CHI, SOURCE_RECORDED, TASK_GAMMA,
                  CompiledLaw, chi_size, make_law_workspace)
from .nfs import NeuralFuzzySystem
from .task_space import TaskSpaceController

__all__ = ["ANFC", "INPUT_BLOCKS", "effective_rules", "RULES_SIGNAL", "UPDATE_STEP_SIGNAL"]

#: The ANFC's smoothness signals: 1/Σφ² of the last NFS evaluation (m,) and ``|Δĝ|`` of the last update (m,).
RULES_SIGNAL, UPDATE_STEP_SIGNAL = "nfs_effective_rules", "g_hat_step"

#: Blocks that may make up χ (see :data:`momaslope.control.inputs.CHI_BLOCKS`).
INPUT_BLOCKS = CHI_BLOCKS


def effective_rules(phi: np.ndarray) -> np.ndarray:
    """The effective number of firing rules 1/Σ_j φ_kj² of each output k, from the normalised firing
    strengths φ (K, N_r) of eq. (10) (Σ_j φ_kj = 1): 1 when one rule fires alone, N_r when all fire equally;
    ∞ where φ is all zero (an NFS not evaluated yet)."""
    with np.errstate(divide="ignore"):
        return 1.0 / np.sum(np.square(phi), axis=1)


class ANFC(TaskSpaceController):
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
    inputs : names of the blocks of χ, in order, from :data:`~momaslope.control.anfc.INPUT_BLOCKS`;
        default :data:`~momaslope.control.inputs.DEFAULT_INPUTS` = the paper's χ = [ζ, ζ̇, x_d, ẋ_d, ẍ_d]
        (36 inputs for n = 4). Task-space blocks hold the controlled rows only.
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
    ``chi`` (N_i,) the NFS input; ``nfs_effective_rules`` (m,) 1/Σφ² of the last NFS evaluation
    (:func:`~momaslope.control.anfc.effective_rules`); ``g_hat_step`` (m,) ``|Δĝ|`` between the last two NFS updates of :meth:`compute`
    (N on position rows, N·m on Euler rows; 0 before the second update); ``tau`` (n+2,) and its parts (n+2,) each, which sum to it:
    ``tau_g_hat`` = Jᵀĝ, ``tau_sgn`` = −JᵀK_ε sgn(γ), ``tau_p`` = −JᵀK_Pγ, ``tau_i`` = −JᵀK_I∫γ,
    ``tau_force`` = −JᵀF_ext (zero unless ``measured_force``).
    """

    name = "anfc"
    compensation = COMPENSATION_NFS
    compensation_name = "g_hat"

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
        self.gamma_w = nonnegative(gamma_w, "gamma_w")
        self.gamma_center = nonnegative(gamma_center, "gamma_center")
        self.gamma_sigma = nonnegative(gamma_sigma, "gamma_sigma")
        if not isinstance(nfs, NeuralFuzzySystem):
            raise ValueError(f"nfs must be a NeuralFuzzySystem, got {type(nfs).__name__}")
        self.n_inputs = chi_size(inputs, n_zeta=self.n_zeta, n_q=self.n_q, n_task=self.n_task)
        if nfs.n_outputs != self.n_task:
            raise ValueError(f"nfs must have one output per controlled task coordinate: {self.n_task} "
                             f"outputs, got {nfs.n_outputs}")
        if nfs.n_inputs != self.n_inputs:
            raise ValueError(f"nfs must have {self.n_inputs} inputs for inputs={inputs} (n = {self.n_q - 2}, "
                             f"{self.n_task} task coordinates), got {nfs.n_inputs}")
        self.nfs = nfs.copy()
        self._initial = self.nfs.snapshot()
        self._chi_codes = self.chi_codes(inputs)
        self._work = make_law_workspace(self.n_q, self.n_task, self.n_inputs, with_parts=True)
        self._g_step = np.zeros(self.n_task)  # |Δĝ| of the last NFS update (smoothness signal)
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
        """∫γ ← 0, the NFS parameters ← their values at construction, the multirate count ← 0."""
        self._integral[:] = 0.0
        self.nfs.restore(self._initial)
        self._calls = 0
        self._g_step[:] = 0.0

    def get_state(self) -> np.ndarray:
        """[∫γ (m,), NFS parameter vector (P,)], a copy."""
        return np.concatenate([self._integral, self.nfs.parameter_vector()])

    def set_state(self, state: np.ndarray) -> None:
        """Set [∫γ, NFS parameters]; widths below the NFS's ``sigma_floor`` are projected onto it."""
        state = self._state_check(state, self.n_task + self.nfs.n_parameters)
        self._integral[:] = state[:self.n_task]
        self.nfs.set_parameter_vector(state[self.n_task:])

    # law -------------------------------------------------------------------------------------------
    def compiled_law(self) -> CompiledLaw:
        """The law with this controller's own NFS arrays (adapted in place by the kernel)."""
        centers, widths, inv_widths, weights, phi, _ = self.nfs.kernel_arrays()
        return CompiledLaw(self.gains, self.compensation, self.measured_force, self._chi_codes, centers, widths,
                           inv_widths, weights, phi,
                           np.array([self.gamma_w, self.gamma_center, self.gamma_sigma, self.nfs.sigma_floor]))

    def compiled_signals(self) -> CompiledSignals:
        """τ, ∫γ, ĝ and the NFS's smoothness signals (1/Σφ², ``|Δĝ|``), which only the loop sees."""
        return super().compiled_signals()._replace(effective_rules=RULES_SIGNAL, update_step=UPDATE_STEP_SIGNAL)

    def chi(self, zeta, qdot, reference: Reference) -> np.ndarray:
        """The NFS input χ (N_i,) assembled from the blocks named in ``inputs``."""
        measured = self.measure(zeta, qdot, reference)
        work = self._step(measured, None, integral=self._integral.copy(), compensation=self._compensation.copy())
        return work.chi[:self.n_inputs].copy()

    def signal_sources(self) -> tuple[tuple[str, int], ...]:
        """The law's signals, then χ and the NFS's smoothness (1/Σφ², ``|Δĝ|``, recorded by a compiled loop)."""
        return (*super().signal_sources(), ("chi", SOURCE_CHI), (RULES_SIGNAL, SOURCE_RECORDED),
                (UPDATE_STEP_SIGNAL, SOURCE_RECORDED))

    def _extra_signals(self, measured, work) -> dict:
        phi = self.nfs.kernel_arrays()[4]  # φ of the last NFS evaluation
        return {"chi": work.chi[:self.n_inputs].copy(), RULES_SIGNAL: effective_rules(phi),
                UPDATE_STEP_SIGNAL: self._g_step.copy()}

    def evaluate(self, t: float, zeta: np.ndarray, qdot: np.ndarray, reference: Reference,
                 f_ext: np.ndarray | None = None) -> ControlOutput:
        """τ of eq. (17), the state rate [γ, eq. (19)] and the signals at time ``t`` (s); no side effects.

        Parameters
        ----------
        t : time (s), unused (the law is time-invariant). zeta : (n+5,) ζ; qdot : (n+2,) q̇ (rad/s).
        reference : x_d, ẋ_d, ẍ_d (6,) each. f_ext : (6,) measured F_ext, used only if ``measured_force``.
        """
        measured = self.measure(zeta, qdot, reference)
        integral, g_hat = self._integral.copy(), np.zeros(self.n_task)
        work = self._step(measured, f_ext, integral=integral, compensation=g_hat, nfs_mode=NFS_EVALUATE)
        gamma = work.task[TASK_GAMMA]
        _, nfs_rate = self.nfs.rates(work.chi[:self.n_inputs], gamma, self.gamma_w, self.gamma_center,
                                     self.gamma_sigma, flat=True)
        return self._output(measured, work, integral, g_hat, np.concatenate([gamma, nfs_rate]),
                            self._extra_signals(measured, work))

    def compute(self, t: float, zeta: np.ndarray, qdot: np.ndarray, reference: Reference, dt: float,
                f_ext: np.ndarray | None = None) -> ControlOutput:
        """Sampled use: the τ and signals of :meth:`evaluate`, then one explicit Euler step of ``dt`` s.

        The step is s ← s + dt·ṡ for the whole state (∫γ and every NFS parameter, gradients taken before
        the step), fused in the law kernel; at every ``update_every``-th call only, with a step of
        ``update_every``·dt, ĝ being held in between. The fused step never forms the adaptation rates, so
        the returned ``state_rate`` is a read-only vector of NaN (the rate of ∫γ is the ``gamma`` signal);
        use :meth:`evaluate` when the rates are needed.
        """
        dt = self._check_dt(dt)
        measured = self.measure(zeta, qdot, reference)
        integral = self._integral.copy()
        mode = NFS_ADAPT if self._calls % self.update_every == 0 else NFS_HOLD
        held = self._compensation.copy()
        work = self._step(measured, f_ext, integral=self._integral, compensation=self._compensation,
                          nfs_mode=mode, nfs_dt=dt * self.update_every, integral_dt=dt)
        if mode == NFS_ADAPT and self._calls > 0:
            np.abs(self._compensation - held, out=self._g_step)
        self._calls += 1
        return self._output(measured, work, integral, self._compensation, self._no_rate,
                            self._extra_signals(measured, work))

    @property
    def sampling_state(self) -> tuple[int, np.ndarray | None]:
        """(calls of :meth:`compute` so far, the ĝ held since the last NFS update or None): the multirate
        bookkeeping of ``update_every``, which is not part of the flat state."""
        return self._calls, None if self._calls == 0 else self._compensation.copy()

    def compiled_state(self) -> tuple[np.ndarray, int, np.ndarray]:
        """(∫γ, calls so far, held ĝ), copies, for a compiled loop to start from."""
        return self._integral.copy(), self._calls, self._compensation.copy()

    def resume_sampled(self, *, integral: np.ndarray, calls: int, held_g_hat: np.ndarray) -> None:
        """Take over the state a compiled sampled loop reached: ∫γ, the call count and the held ĝ (the NFS
        parameters were updated in place through :meth:`compiled_law`)."""
        self._integral[:] = self._state_check(integral, self.n_task)
        self._calls = int(calls)
        self._compensation[:] = held_g_hat
