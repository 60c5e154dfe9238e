"""Numba kernels of the neural-fuzzy system (Eqs. (10), (16), (19) of Liu & Li).

Private module: the kernels assume valid, C-contiguous float64 input of consistent
shapes (validated once by :class:`momaslope.control.nfs.NeuralFuzzySystem`) and write
into caller-owned scratch arrays, so the hot path allocates nothing.

Shapes: ``K`` outputs, ``N_r`` rules, ``N_i`` inputs;
``centers``, ``widths``, ``inv_widths`` (K, N_r, N_i); ``weights``, ``phi`` (K, N_r);
``chi`` (N_i,); ``gamma``, ``g`` (K,).

Numerics (the paper is silent on them): the firing strength of rule j of output k is
kept as its logarithm ``s_kj = -sum_i ((chi_i - centers_kji) * inv_widths_kji)**2`` and
normalised with a log-sum-exp over j, so the product of N_i Gaussians never underflows.
``inv_widths`` (= 1 / widths, maintained by the owner) turns the divisions of the
inner loops into multiplications.  ``error_model="numpy"`` (IEEE division, no
ZeroDivisionError check) lets LLVM vectorise the remaining reciprocal of the width
update. ``fastmath`` is used in one place only, the distance sum of ``_log_firing``
(reassociation, so that it vectorises); every other sum is evaluated in the order written.
"""

import numpy as np

from .._jit import kernel

#: Relative log firing strengths below this are flushed to 0: exp(-700) ≈ 1e-304, just above the subnormal
#: range (< 2.2e-308), where every multiplication costs ~100× more on x86 (measured: a rule layout with many
#: near-underflow rules tripled the step). A flushed rule's value share and gradients are < 1e-290 and are
#: dropped; exp() itself underflows to exactly 0.0 only below -745.13.
_EXP_UNDERFLOW = -700.0

__all__ = [
    "nfs_value",
    "nfs_scaled_gradients",
    "nfs_adapt",
]


@kernel(error_model="numpy", fastmath={"reassoc", "nsz"})
def _log_firing(chi, centers, inv_widths, k, j):
    """Return s_kj = -sum_i ((chi_i - centers_kji) / widths_kji)**2 (log of the product in Eq. (10)).

    The sum over i may be reassociated (``fastmath`` reassoc/nsz, this function only, not inlined so the
    flags stay on its instructions): LLVM then vectorises it, which makes every NFS kernel ~10 % faster
    (benchmarks/results/bench_nfs.txt) and changes s_kj by a few ulp. All callers share it."""
    acc = 0.0
    for i in range(chi.shape[0]):
        z = (chi[i] - centers[k, j, i]) * inv_widths[k, j, i]
        acc += z * z
    return -acc


@kernel(error_model="numpy", inline="always")
def _forward(chi, centers, inv_widths, weights, phi, g):
    """Fill phi (normalised firing strengths, dg/dw of Eq. (16)) and g (Eq. (10))."""
    n_k, n_r = weights.shape
    for k in range(n_k):
        s_max = -np.inf
        for j in range(n_r):
            s = _log_firing(chi, centers, inv_widths, k, j)
            phi[k, j] = s
            if s > s_max:
                s_max = s
        total = 0.0
        for j in range(n_r):
            d = phi[k, j] - s_max
            # flush near-underflow rules to exactly 0 (no subnormal arithmetic downstream)
            e = np.exp(d) if d > _EXP_UNDERFLOW else 0.0
            phi[k, j] = e
            total += e
        inv_total = 1.0 / total
        gk = 0.0
        for j in range(n_r):
            p = phi[k, j] * inv_total
            phi[k, j] = p
            gk += weights[k, j] * p
        g[k] = gk


@kernel(error_model="numpy", inline="always")
def _all_finite(x):
    acc = 0.0
    for i in range(x.shape[0]):
        acc += x[i] * 0.0
    return acc == 0.0


@kernel(error_model="numpy")
def nfs_value(chi, centers, inv_widths, weights, phi, g):
    """Eq. (10) for all K outputs; write phi (K, N_r) and g (K,).

    Returns False (and touches nothing) if chi has a non-finite entry.
    """
    if not _all_finite(chi):
        return False
    _forward(chi, centers, inv_widths, weights, phi, g)
    return True


@kernel(error_model="numpy")
def nfs_scaled_gradients(chi, centers, inv_widths, weights, scale_w, scale_c,
                         scale_s, widths, sigma_floor, project, phi, g,
                         out_w, out_c, out_s):
    """Scaled gradients of Eq. (16): out_x[k] = scale_x[k] * d g_k / d x_k.

    With unit scales this is Eq. (16); with scale_x[k] = -Gamma_x * gamma_k it is the
    right-hand side of the adaptation laws, Eq. (19), and with ``project`` the width
    rates are clipped at zero from below where widths <= sigma_floor (the projection
    that keeps the widths on [sigma_floor, inf)).  Also fills phi and g.
    Returns False (and touches nothing) if chi has a non-finite entry.
    """
    if not _all_finite(chi):
        return False
    _forward(chi, centers, inv_widths, weights, phi, g)
    n_k, n_r, n_i = centers.shape
    for k in range(n_k):
        gk = g[k]
        for j in range(n_r):
            p = phi[k, j]
            out_w[k, j] = scale_w[k] * p
            if p == 0.0:               # exactly zero gradients
                for i in range(n_i):
                    out_c[k, j, i] = 0.0
                    out_s[k, j, i] = 0.0
                continue
            base = 2.0 * (weights[k, j] - gk) * p
            bc = scale_c[k] * base
            bs = scale_s[k] * base
            for i in range(n_i):
                iw = inv_widths[k, j, i]
                z = (chi[i] - centers[k, j, i]) * iw
                out_c[k, j, i] = bc * z * iw
                r = bs * z * z * iw
                if project and r < 0.0 and widths[k, j, i] <= sigma_floor:
                    r = 0.0
                out_s[k, j, i] = r
    return True


@kernel(error_model="numpy")
def nfs_adapt(chi, gamma, dt, gain_w, gain_c, gain_s, sigma_floor,
              centers, widths, inv_widths, weights, phi, g):
    """One explicit Euler step of Eq. (19), in place, fused with Eqs. (10) and (16).

    All gradients are taken at the parameters before the step; widths are then
    projected onto [sigma_floor, inf) and inv_widths refreshed.  g receives the value
    of Eq. (10) before the step.  Rules whose normalised firing strength is exactly
    zero have exactly zero gradients and are skipped.
    Returns False (and touches nothing) if chi or gamma has a non-finite entry.
    """
    if not (_all_finite(chi) and _all_finite(gamma)):
        return False
    _forward(chi, centers, inv_widths, weights, phi, g)
    n_k, n_r, n_i = centers.shape
    for k in range(n_k):
        gk = g[k]
        step = dt * gamma[k]
        step_w = step * gain_w
        for j in range(n_r):
            p = phi[k, j]
            if p == 0.0:
                continue
            base = 2.0 * (weights[k, j] - gk) * p * step
            bc = base * gain_c
            bs = base * gain_s
            weights[k, j] -= step_w * p
            for i in range(n_i):
                iw = inv_widths[k, j, i]
                z = (chi[i] - centers[k, j, i]) * iw
                centers[k, j, i] -= bc * z * iw
                s = widths[k, j, i] - bs * z * z * iw
                if s < sigma_floor:
                    s = sigma_floor
                widths[k, j, i] = s
                inv_widths[k, j, i] = 1.0 / s
    return True
