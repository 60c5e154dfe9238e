"""Controller design: the initial parameters of the ANFC's neural-fuzzy system (section 3 of Liu & Li).

Section 3: "if we know the system very well, then the adjustable parameters can be initialized according
to human experience. However, if we does not have any apriori knowledge of the system, [they] can be
initialized in such a way that the centroids are scattered evenly in the fuzzy sets", eq. (14). Both need
the input set [χ̲, χ̄]; here it comes from χ along the reference motion (with e = 0, as the designer knows
the reference before the run). The functions take that motion as arrays, so this layer does not depend on
how the trajectory was made.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import ModelError
from ..model.compiled import CompiledModel, pose_and_jacobian, task_space_force
from .inputs import CHI_BLOCK_CODES
from .law import TASK_X_GAMMA_DDOT, TASK_X_GAMMA_DOT, assemble_chi, chi_size
from .nfs import NeuralFuzzySystem

__all__ = ["reference_chi", "reference_g", "chi_range", "evenly_spaced_system", "experience_system",
           "NFSDesignInputs", "design_nfs"]


def reference_chi(model, zeta, qdot, pose, velocity, acceleration, inputs, rows) -> np.ndarray:
    """χ (N, N_i) along a reference motion: the blocks ``inputs`` as the ANFC assembles them, with e = 0
    (so x = x_d, ẋ = ẋ_d, ẋ_γ = ẋ_d, ẍ_γ = ẍ_d).

    Parameters
    ----------
    model : kinematics provider with ``zeta_dot(ζ, q̇)`` (a SlopeModel).
    zeta (N, n+5), qdot (N, n+2) : the reference's wheel-joint motion; pose, velocity, acceleration (N, 6):
        x_d, ẋ_d, ẍ_d. inputs : χ block names. rows : (m,) controlled rows.
    """
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    blocks = np.array([CHI_BLOCK_CODES[name] for name in inputs], dtype=np.int64)
    m = rows.size
    chi = np.zeros((zeta.shape[0], chi_size(inputs, n_zeta=zeta.shape[1], n_q=qdot.shape[1], n_task=m)))
    task = np.zeros((3, m))
    for k in range(zeta.shape[0]):
        reference = np.ascontiguousarray(np.stack([pose[k], velocity[k], acceleration[k]]))
        task[TASK_X_GAMMA_DOT] = velocity[k, rows]
        task[TASK_X_GAMMA_DDOT] = acceleration[k, rows]
        zeta_dot = np.ascontiguousarray(model.zeta_dot(zeta[k], qdot[k]), dtype=float)
        assemble_chi(blocks, np.ascontiguousarray(zeta[k]), zeta_dot, np.ascontiguousarray(qdot[k]),
                     reference[0].copy(), reference[1].copy(), reference, task, rows, chi[k])
    return chi


def reference_g(model, zeta, qdot, velocity, acceleration, rows) -> np.ndarray:
    """g = M̄ẍ_d + V̄ẋ_d + Ḡ (eq. 12 with e = 0) of ``model`` along a reference motion, (N, m).

    For a square J_c (m = n + 2) by the compiled task force of computed torque
    (:func:`~momaslope.model.compiled.task_force.task_space_force`, equal to :meth:`~momaslope.model.SlopeModel.task_space`
    to ~1e-14, tested), which needs no matrices; else (a redundant arm) by eq. (9) generalised in Python.
    """
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    compiled = _compiled(model) if rows.size == model.n_q else None
    values = np.empty((len(zeta), rows.size))
    if compiled is not None:
        work = compiled.workspace()
        pose, jacobian = np.empty(6), np.empty((6, model.n_q))
        for k, (z, qd, v, a) in enumerate(zip(zeta, qdot, velocity, acceleration)):
            z, qd = np.ascontiguousarray(z, dtype=float), np.ascontiguousarray(qd, dtype=float)
            pose_and_jacobian(compiled.params, work, z, pose, jacobian)
            if not task_space_force(compiled.params, work, z, qd, jacobian, rows, np.ascontiguousarray(v[rows]),
                                    np.ascontiguousarray(a[rows]), values[k]):
                raise ModelError("the controlled Jacobian is singular on the reference")
        return values
    for k, (z, qd, v, a) in enumerate(zip(zeta, qdot, velocity, acceleration)):
        task_mass, task_coriolis, task_gravity = model.task_space(z, qd, task_indices=rows)
        values[k] = task_mass @ a[rows] + task_coriolis @ v[rows] + task_gravity
    return values


def _compiled(model):
    """The compiled twin of ``model``, or None if its chain has no compiled kernels."""
    try:
        return CompiledModel.from_model(model)
    except ModelError:
        return None


def chi_range(chi: np.ndarray, *, margin: float = 0.0, min_span: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """[χ̲, χ̄] (N_i,) each: the range of the samples ``chi`` (N, N_i), widened by ``margin`` of its span
    on each side, every input at least ``min_span`` wide."""
    low, high = chi.min(axis=0), chi.max(axis=0)
    span = np.maximum(high - low, min_span)
    centre = 0.5 * (low + high)
    half = 0.5 * span * (1.0 + 2.0 * margin)
    return centre - half, centre + half


def evenly_spaced_system(chi: np.ndarray, g_lower, g_upper, n_rules: int, *, margin: float,
                         sigma_floor: float, min_span: float = 1e-3) -> NeuralFuzzySystem:
    """Eq. (14), no a-priori knowledge: centres evenly along the diagonal of [χ̲, χ̄] (from :func:`chi_range`
    of the reference's χ with ``margin`` and ``min_span``), widths (χ̄ − χ̲)/N_r, weights evenly in [g̲, ḡ]
    (m,) each."""
    lower, upper = chi_range(chi, margin=margin, min_span=min_span)
    return NeuralFuzzySystem.evenly_spaced(lower, upper, g_lower, g_upper, n_rules, sigma_floor=sigma_floor)


def experience_system(chi_rules: np.ndarray, chi_fit: np.ndarray, g_fit: np.ndarray | None, *, width_scale: float,
                      sigma_floor: float, ridge: float = 1e-9, min_span: float = 1e-3,
                      n_outputs: int | None = None) -> NeuralFuzzySystem:
    """"According to human experience" (section 3): rules along the reference, weights fitted to a model.

    Rule j's centre is the reference's χ at the j-th rule time (``chi_rules`` (N_r, N_i)); every rule has
    the widths σ_i = width_scale·√N_i·span_i/N_r (span_i the range of input i over ``chi_fit``, at least
    ``min_span``: χ scaled by its expected range), so that neighbouring rules overlap; the weights are the ridge-regularised least-squares fit of ``g_fit`` (N, m)
    at the inputs ``chi_fit`` (N, N_i): minimise Σ_t ‖Φ(χ_t)w − g_t‖² + ridge·‖w‖², Φ the normalised firing
    strengths (∂ĝ/∂w of eq. 16), one output at a time. The controller stays model-free; only this starting
    point uses a model (the one ``g_fit`` came from). With ``g_fit`` None (no model: the ``reference``
    initialisation) the weights are 0 and ``n_outputs`` gives their number.
    """
    n_rules, n_inputs = chi_rules.shape
    n_task = g_fit.shape[1] if g_fit is not None else int(n_outputs)
    low, high = chi_fit.min(axis=0), chi_fit.max(axis=0)
    span = np.maximum(high - low, min_span)
    widths_row = np.maximum(width_scale * math.sqrt(n_inputs) * span / n_rules, sigma_floor)
    centers = np.broadcast_to(chi_rules, (n_task, n_rules, n_inputs)).copy()
    widths = np.broadcast_to(widths_row, (n_task, n_rules, n_inputs)).copy()
    nfs = NeuralFuzzySystem(centers, widths, np.zeros((n_task, n_rules)), sigma_floor=sigma_floor)
    if g_fit is None:
        return nfs
    firing = np.array([nfs.firing_strengths(chi)[0] for chi in chi_fit])  # ∂ĝ/∂w of eq. (16)
    regular = firing.T @ firing + ridge * np.eye(n_rules)
    nfs.weights = np.linalg.solve(regular, firing.T @ g_fit).T
    return nfs


@dataclass(frozen=True, eq=False)
class NFSDesignInputs:
    """The NFS's design, resolved by the build step into plain arrays (section 3 of Liu & Li).

    ``initialization``: ``"evenly-spaced"`` (eq. 14, no a-priori knowledge: [χ̲, χ̄] from ``chi_dense`` widened by
    ``margin``, weights evenly in [``g_lower``, ``g_upper``] (m,)); ``"experience"`` (rule centres ``chi_rules``
    (N_r, N_i) on the reference, weights fitted to ``g_dense`` (N, m) of a nominal model at ``chi_dense``
    (N, N_i)); ``"reference"`` (the centres and widths of ``experience``, weights 0). ``n_task`` outputs.
    """

    initialization: str
    n_rules: int
    n_task: int
    chi_dense: np.ndarray
    chi_rules: np.ndarray | None = None
    g_dense: np.ndarray | None = None
    g_lower: np.ndarray | None = None
    g_upper: np.ndarray | None = None
    margin: float = 0.1
    sigma_floor: float = 1e-6
    min_span: float = 1e-3
    width_scale: float = 3.0

    @cached_property
    def system(self) -> NeuralFuzzySystem:
        """:func:`design_nfs` of these inputs, made once: the build cache keeps the inputs between the runs of a
        batch (the least-squares fit of eq. (16)'s weights was ~60 ms of every ANFC run's build), and the ANFC
        adapts a copy, so this one is never changed."""
        return design_nfs(self)


def design_nfs(inputs: NFSDesignInputs) -> NeuralFuzzySystem:
    """The ANFC's initial NFS from its :class:`NFSDesignInputs` (:func:`evenly_spaced_system` or
    :func:`experience_system`)."""
    if inputs.initialization == "evenly-spaced":
        return evenly_spaced_system(inputs.chi_dense, inputs.g_lower, inputs.g_upper, inputs.n_rules,
                                    margin=inputs.margin, sigma_floor=inputs.sigma_floor, min_span=inputs.min_span)
    if inputs.initialization == "reference":
        return experience_system(inputs.chi_rules, inputs.chi_dense, None, width_scale=inputs.width_scale,
                                 sigma_floor=inputs.sigma_floor, min_span=inputs.min_span, n_outputs=inputs.n_task)
    return experience_system(inputs.chi_rules, inputs.chi_dense, inputs.g_dense, width_scale=inputs.width_scale,
                             sigma_floor=inputs.sigma_floor, min_span=inputs.min_span)
