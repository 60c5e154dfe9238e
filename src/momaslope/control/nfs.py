"""Batched MISO neural-fuzzy systems: Eqs. (10), (14), (16) and (19) of Liu & Li."""

from dataclasses import dataclass
from numbers import Integral

import numpy as np

from . import _nfs_kernels as _kernels
from ._checks import real_number

__all__ = ["NeuralFuzzySystem", "NFSSnapshot", "DEFAULT_SIGMA_FLOOR"]

#: Default lower bound on every width sigma_kji (units of the matching input chi_i).
#: The paper keeps sigma positive only implicitly; the adaptation law (19) can drive it
#: through zero in finite time, so widths are projected onto [sigma_floor, inf).
DEFAULT_SIGMA_FLOOR = 1e-6


@dataclass(frozen=True)
class NFSSnapshot:
    """Frozen copy of the adjustable parameters of a :class:`NeuralFuzzySystem`.

    Attributes
    ----------
    parameters : ndarray, shape (P,), read-only
        Flat parameters in the layout of :meth:`NeuralFuzzySystem.parameter_vector`.
    shape : tuple of int
        ``(K, N_r, N_i)`` of the system it was taken from.
    """

    parameters: np.ndarray
    shape: tuple


class NeuralFuzzySystem:
    """K multiple-input single-output fuzzy systems of Eq. (10) of Liu & Li, batched.

    Output k (``k = 0..K-1``) is the centre-average, product-inference, Gaussian
    fuzzy system of Eq. (10)::

        ĝ_k(χ) = Σ_j w_kj Π_i exp(-((χ_i - ϖ_kji) / σ_kji)²)
                 / Σ_j Π_i exp(-((χ_i - ϖ_kji) / σ_kji)²)

    Rule j = 1..N_r of the paper is stored at index ``j - 1``.

    Parameters
    ----------
    centers : array_like, shape (K, N_r, N_i)
        Membership-function centres ϖ_kji, units of χ_i.
    widths : array_like, shape (K, N_r, N_i)
        Membership-function widths σ_kji >= sigma_floor, units of χ_i.
    weights : array_like, shape (K, N_r)
        Consequent weights w_kj, units of g_k.
    sigma_floor : float, optional
        Positive lower bound on the widths, units of χ (default 1e-6).

    Notes
    -----
    Numerics the paper does not give:

    * the firing strength of rule j is kept as its logarithm
      ``s_kj = -Σ_i ((χ_i - ϖ_kji) / σ_kji)²`` and normalised with a log-sum-exp over
      j, ``φ_kj = exp(s_kj - max_j s - log Σ_j exp(s_kj - max_j s))``, so the product of
      many Gaussians never underflows (with N_i = 36 it does in plain arithmetic).
      Far from every centre the rule with the largest ``s_kj`` takes all the weight.
      Results are finite while ``|χ_i - ϖ_kji| / σ_kji < 1e150``;
    * the widths are projected onto [sigma_floor, ∞): after each :meth:`adapt` step,
      in :meth:`rates` (inward rates at the floor are zeroed) and in
      :meth:`set_parameter_vector`.

    Parameters are copied in and the properties return copies; assign to a property
    (or use :meth:`set_parameter_vector` / :meth:`restore`) to change them.  ``1/σ`` is
    cached internally, so the hot path divides once per width update only.
    """

    def __init__(self, centers, widths, weights, *, sigma_floor=DEFAULT_SIGMA_FLOOR):
        self._sigma_floor = _positive_scalar(sigma_floor, "sigma_floor")
        centers = _finite_array(centers, "centers")
        if centers.ndim != 3 or 0 in centers.shape:
            raise ValueError(
                f"centers must have shape (K, N_r, N_i) with all sizes >= 1, got {centers.shape}")
        n_k, n_r, n_i = centers.shape
        self._shape = (n_k, n_r, n_i)
        n_w, n_c = n_k * n_r, n_k * n_r * n_i
        self._theta = np.empty(n_w + 2 * n_c)          # [weights, centers, widths], flat
        self._weights = self._theta[:n_w].reshape(n_k, n_r)
        self._centers = self._theta[n_w:n_w + n_c].reshape(n_k, n_r, n_i)
        self._widths = self._theta[n_w + n_c:].reshape(n_k, n_r, n_i)
        self._inv_widths = np.empty((n_k, n_r, n_i))   # 1 / widths, kept in sync
        self._phi = np.zeros((n_k, n_r))               # scratch: normalised firing (0: not evaluated yet)
        self._g = np.zeros(n_k)                        # scratch: value of Eq. (10)
        self._ones = np.ones(n_k)
        self._centers[...] = centers
        self.widths = widths
        self.weights = weights

    # ------------------------------------------------------------------ Eq. (14)
    @classmethod
    def evenly_spaced(cls, chi_lower, chi_upper, g_lower, g_upper, n_rules, *,
                      sigma_floor=DEFAULT_SIGMA_FLOOR):
        """Initialise by Eq. (14) of Liu & Li (no a-priori knowledge of the system).

        For j = 1..N_r (stored at index j - 1), every output k and input i::

            varpi_kji = chi_lower_i + j (chi_upper_i - chi_lower_i) / N_r
            sigma_kji = (chi_upper_i - chi_lower_i) / N_r
            w_kj      = g_lower_k + j (g_upper_k - g_lower_k) / N_r

        so the first rule sits one step above the lower bound and the last one on
        ``chi_upper``.  As printed, one index j serves all inputs: the rule centres lie
        on the diagonal of the box [chi_lower, chi_upper], not on a grid, and a point
        off that diagonal is many widths away from every centre (which the log-domain
        evaluation handles).

        Parameters
        ----------
        chi_lower, chi_upper : array_like, shape (N_i,)
            Assumed bounds of the input chi, ``chi_upper > chi_lower``, units of chi.
        g_lower, g_upper : array_like, shape (K,)
            Assumed bounds of the approximated function g, ``g_upper >= g_lower``.
        n_rules : int
            Number of rules N_r >= 1 per output.
        sigma_floor : float, optional
            Lower bound on the widths; must not exceed the initial widths.

        Returns
        -------
        NeuralFuzzySystem
        """
        chi_lower = _finite_array(chi_lower, "chi_lower")
        chi_upper = _finite_array(chi_upper, "chi_upper")
        g_lower = _finite_array(g_lower, "g_lower")
        g_upper = _finite_array(g_upper, "g_upper")
        for name, value in (("chi_lower", chi_lower), ("chi_upper", chi_upper),
                            ("g_lower", g_lower), ("g_upper", g_upper)):
            if value.ndim != 1 or value.size == 0:
                raise ValueError(f"{name} must be a non-empty 1-D array, got shape {value.shape}")
        if chi_upper.shape != chi_lower.shape:
            raise ValueError(f"chi_upper must have the shape of chi_lower {chi_lower.shape}, "
                             f"got {chi_upper.shape}")
        if g_upper.shape != g_lower.shape:
            raise ValueError(f"g_upper must have the shape of g_lower {g_lower.shape}, "
                             f"got {g_upper.shape}")
        bad = np.flatnonzero(chi_upper <= chi_lower)
        if bad.size:
            i = bad[0]
            raise ValueError(f"chi_upper must be > chi_lower elementwise; at index {i}: "
                             f"chi_upper = {chi_upper[i]!r} <= chi_lower = {chi_lower[i]!r}")
        bad = np.flatnonzero(g_upper < g_lower)
        if bad.size:
            k = bad[0]
            raise ValueError(f"g_upper must be >= g_lower elementwise; at index {k}: "
                             f"g_upper = {g_upper[k]!r} < g_lower = {g_lower[k]!r}")
        if isinstance(n_rules, bool) or not isinstance(n_rules, Integral) or n_rules < 1:
            raise ValueError(f"n_rules must be an integer >= 1, got {n_rules!r}")
        sigma_floor = _positive_scalar(sigma_floor, "sigma_floor")
        n_r, n_k, n_i = int(n_rules), g_lower.size, chi_lower.size
        j = np.arange(1, n_r + 1, dtype=np.float64)
        span = chi_upper - chi_lower
        width = span / n_r
        if np.any(width < sigma_floor):
            i = int(np.argmin(width))
            raise ValueError(f"(chi_upper - chi_lower) / n_rules = {width[i]!r} at index {i} "
                             f"is below sigma_floor = {sigma_floor!r}; widen the bounds, use "
                             f"fewer rules or lower sigma_floor")
        centers = chi_lower + j[:, None] * span / n_r                       # (N_r, N_i)
        weights = g_lower[:, None] + j[None, :] * (g_upper - g_lower)[:, None] / n_r
        return cls(np.broadcast_to(centers, (n_k, n_r, n_i)),
                   np.broadcast_to(width, (n_k, n_r, n_i)),
                   weights, sigma_floor=sigma_floor)

    # ------------------------------------------------------------ shapes, access
    @property
    def shape(self):
        """``(K, N_r, N_i)``: outputs, rules per output, inputs."""
        return self._shape

    @property
    def n_outputs(self):
        """K, number of outputs."""
        return self._shape[0]

    @property
    def n_rules(self):
        """N_r, number of rules per output."""
        return self._shape[1]

    @property
    def n_inputs(self):
        """N_i, length of the input chi."""
        return self._shape[2]

    @property
    def n_parameters(self):
        """P = K N_r (2 N_i + 1), length of :meth:`parameter_vector`."""
        return self._theta.size

    @property
    def sigma_floor(self):
        """Lower bound on the widths (units of chi)."""
        return self._sigma_floor

    @property
    def centers(self):
        """Centres varpi, shape (K, N_r, N_i), units of chi (a copy)."""
        return self._centers.copy()

    @centers.setter
    def centers(self, value):
        self._centers[...] = self._checked(value, "centers", self._shape)

    @property
    def widths(self):
        """Widths sigma >= sigma_floor, shape (K, N_r, N_i), units of chi (a copy)."""
        return self._widths.copy()

    @widths.setter
    def widths(self, value):
        value = self._checked(value, "widths", self._shape)
        if np.any(value <= 0.0):
            raise ValueError(f"widths must be positive, got min {value.min()!r}")
        if np.any(value < self._sigma_floor):
            raise ValueError(f"widths must be >= sigma_floor = {self._sigma_floor!r}, "
                             f"got min {value.min()!r}")
        self._widths[...] = value
        np.divide(1.0, self._widths, out=self._inv_widths)

    @property
    def weights(self):
        """Consequent weights w, shape (K, N_r), units of g (a copy)."""
        return self._weights.copy()

    @weights.setter
    def weights(self, value):
        self._weights[...] = self._checked(value, "weights", self._shape[:2])

    def parameter_vector(self):
        """All parameters as one flat vector, for an integrator that carries them as state.

        Returns
        -------
        ndarray, shape (P,)
            A copy, laid out ``[weights.ravel(), centers.ravel(), widths.ravel()]``
            (C order), P = K N_r (2 N_i + 1); the layout of ``rates(..., flat=True)``.
        """
        return self._theta.copy()

    def set_parameter_vector(self, v):
        """Set all parameters from a flat vector laid out as :meth:`parameter_vector`.

        Widths below ``sigma_floor`` (an integrator stage may overshoot) are projected
        onto the floor, as after an adaptation step.

        Parameters
        ----------
        v : array_like, shape (P,)
            Finite parameter vector.
        """
        v = self._checked(v, "v", self._theta.shape)
        self._theta[...] = v
        np.maximum(self._widths, self._sigma_floor, out=self._widths)
        np.divide(1.0, self._widths, out=self._inv_widths)

    def copy(self):
        """Return a deep, independent copy (own parameters and scratch)."""
        return NeuralFuzzySystem(self._centers, self._widths, self._weights,
                                 sigma_floor=self._sigma_floor)

    def __deepcopy__(self, memo):
        return self.copy()

    def snapshot(self):
        """Return an :class:`~momaslope.control.nfs.NFSSnapshot` of the parameters, for :meth:`restore`."""
        parameters = self._theta.copy()
        parameters.flags.writeable = False
        return NFSSnapshot(parameters=parameters, shape=self._shape)

    def restore(self, snapshot):
        """Reset the parameters to those of ``snapshot`` (taken from a system of this shape)."""
        if not isinstance(snapshot, NFSSnapshot):
            raise TypeError(f"snapshot must be an NFSSnapshot, got {type(snapshot).__name__}")
        if tuple(snapshot.shape) != self._shape:
            raise ValueError(f"snapshot has shape {tuple(snapshot.shape)}, "
                             f"this system has {self._shape}")
        n = self._shape[0] * self._shape[1] * (1 + self._shape[2])
        self.widths = snapshot.parameters[n:].reshape(self._shape)
        self._theta[:n] = snapshot.parameters[:n]

    def kernel_arrays(self):
        """The internal arrays (centers, widths, inv_widths, weights, phi, g) that the Numba kernels of
        ``momaslope.control._nfs_kernels`` update in place, for compiled callers. Not copies: a caller
        that writes them must keep ``inv_widths == 1/widths`` and widths >= ``sigma_floor``."""
        return (self._centers, self._widths, self._inv_widths, self._weights, self._phi, self._g)

    def __repr__(self):
        k, r, i = self._shape
        return (f"NeuralFuzzySystem(n_outputs={k}, n_rules={r}, n_inputs={i}, "
                f"sigma_floor={self._sigma_floor!r})")

    # ------------------------------------------------------------ Eqs. (10), (16)
    def __call__(self, chi):
        """Evaluate Eq. (10) of Liu & Li for all K outputs.

        Parameters
        ----------
        chi : array_like, shape (N_i,)
            Finite input, units per entry as in the bounds.

        Returns
        -------
        g_hat : ndarray, shape (K,)
            Estimate of g, units of the weights.
        """
        chi = self._chi(chi)
        if not _kernels.nfs_value(chi, self._centers, self._inv_widths, self._weights,
                                  self._phi, self._g):
            raise ValueError("chi must be finite")
        return self._g.copy()

    def firing_strengths(self, chi):
        """The normalised firing strengths φ_kj(χ) of Eq. (10) (K, N_r): ∂ĝ_k/∂w_kj of Eq. (16), the first
        output of :meth:`gradients` bit for bit, without the centre and width derivatives."""
        chi = self._chi(chi)
        if not _kernels.nfs_value(chi, self._centers, self._inv_widths, self._weights, self._phi, self._g):
            raise ValueError("chi must be finite")
        return self._phi.copy()

    def gradients(self, chi):
        """Partial derivatives of g_hat_k, Eq. (16) of Liu & Li.

        Parameters
        ----------
        chi : array_like, shape (N_i,)
            Finite input.

        Returns
        -------
        d_weights : ndarray, shape (K, N_r)
            d g_k / d w_kj (the normalised firing strengths), dimensionless.
        d_centers : ndarray, shape (K, N_r, N_i)
            d g_k / d varpi_kji, units of g / chi.
        d_widths : ndarray, shape (K, N_r, N_i)
            d g_k / d sigma_kji, units of g / chi.
        """
        chi = self._chi(chi)
        d_w = np.empty(self._shape[:2])
        d_c = np.empty(self._shape)
        d_s = np.empty(self._shape)
        ones = self._ones
        if not _kernels.nfs_scaled_gradients(chi, self._centers, self._inv_widths,
                                             self._weights, ones, ones, ones,
                                             self._widths, self._sigma_floor, False,
                                             self._phi, self._g, d_w, d_c, d_s):
            raise ValueError("chi must be finite")
        return d_w, d_c, d_s

    # ------------------------------------------------------------------ Eq. (19)
    def rates(self, chi, gamma, gamma_w, gamma_center, gamma_sigma, *, flat=False, out=None):
        """Right-hand side of the adaptation laws, Eq. (19) of Liu & Li.

        ``d/dt w = -Gamma_w gamma_k dg_k/dw``, ``d/dt varpi = -Gamma_varpi gamma_k
        dg_k/dvarpi``, ``d/dt sigma = -Gamma_sigma gamma_k dg_k/dsigma``, with the
        projection that keeps sigma >= sigma_floor: where a width is at (or below) the
        floor its rate is clipped at zero from below.  For a controller integrated
        inside an ODE together with :meth:`parameter_vector`.

        Parameters
        ----------
        chi : array_like, shape (N_i,)
            Finite input.
        gamma : array_like, shape (K,)
            Tracking error measure gamma of Eq. (11), finite.
        gamma_w, gamma_center, gamma_sigma : float
            Adaptation gains Gamma_w, Gamma_varpi, Gamma_sigma >= 0.
        flat : bool, optional
            Return the three rates as one vector in the layout of
            :meth:`parameter_vector` instead of three arrays.
        out : ndarray, shape (P,), optional
            Writeable C-contiguous float64 buffer to write the rates into (they are
            views of it), e.g. a slice of an ODE right-hand side; saves an allocation.

        Returns
        -------
        g_hat : ndarray, shape (K,)
            Eq. (10) at the current parameters.
        d_weights, d_centers, d_widths : ndarray, shapes (K, N_r), (K, N_r, N_i) x 2
            Time derivatives of the parameters (per second); or, with ``flat=True``,
            one ndarray of shape (P,).
        """
        chi = self._chi(chi)
        gamma = self._gamma(gamma)
        g_w = -_gain(gamma_w, "gamma_w") * gamma
        g_c = -_gain(gamma_center, "gamma_center") * gamma
        g_s = -_gain(gamma_sigma, "gamma_sigma") * gamma
        n_k, n_r, n_i = self._shape
        n_w, n_c = n_k * n_r, n_k * n_r * n_i
        if out is None:
            out = np.empty(self._theta.size)
        elif not (isinstance(out, np.ndarray) and out.dtype == np.float64
                  and out.shape == self._theta.shape and out.flags.c_contiguous
                  and out.flags.writeable):
            raise ValueError(f"out must be a writeable C-contiguous float64 array of shape "
                             f"{self._theta.shape}")
        r_w = out[:n_w].reshape(n_k, n_r)
        r_c = out[n_w:n_w + n_c].reshape(n_k, n_r, n_i)
        r_s = out[n_w + n_c:].reshape(n_k, n_r, n_i)
        if not _kernels.nfs_scaled_gradients(chi, self._centers, self._inv_widths,
                                             self._weights, g_w, g_c, g_s,
                                             self._widths, self._sigma_floor, True,
                                             self._phi, self._g, r_w, r_c, r_s):
            raise ValueError("chi must be finite")
        if flat:
            return self._g.copy(), out
        return self._g.copy(), r_w, r_c, r_s

    def adapt(self, chi, gamma, dt, gamma_w, gamma_center, gamma_sigma):
        """One explicit Euler step of the adaptation laws, Eq. (19) of Liu & Li, in place.

        Fused value (Eq. (10)), gradients (Eq. (16)) and update: all three gradients
        are taken at the parameters before the step, i.e. ``theta += dt * rates``;
        widths are then projected onto [sigma_floor, inf).  Allocates only the
        returned (K,) array.

        Parameters
        ----------
        chi : array_like, shape (N_i,)
            Finite input.
        gamma : array_like, shape (K,)
            Tracking error measure gamma of Eq. (11), finite.
        dt : float
            Step length > 0, s.
        gamma_w, gamma_center, gamma_sigma : float
            Adaptation gains Gamma_w, Gamma_varpi, Gamma_sigma >= 0.

        Returns
        -------
        g_hat : ndarray, shape (K,)
            Eq. (10) evaluated before the step.
        """
        chi = self._chi(chi)
        gamma = self._gamma(gamma)
        dt = _positive_scalar(dt, "dt")
        if not _kernels.nfs_adapt(chi, gamma, dt, _gain(gamma_w, "gamma_w"),
                                  _gain(gamma_center, "gamma_center"),
                                  _gain(gamma_sigma, "gamma_sigma"), self._sigma_floor,
                                  self._centers, self._widths, self._inv_widths,
                                  self._weights, self._phi, self._g):
            raise ValueError("chi and gamma must be finite")
        return self._g.copy()

    # ------------------------------------------------------------------ helpers
    def _chi(self, chi):
        chi = np.ascontiguousarray(chi, dtype=np.float64)
        if chi.shape != (self._shape[2],):
            raise ValueError(f"chi must have shape ({self._shape[2]},), got {chi.shape}")
        return chi

    def _gamma(self, gamma):
        gamma = np.ascontiguousarray(gamma, dtype=np.float64)
        if gamma.shape != (self._shape[0],):
            raise ValueError(f"gamma must have shape ({self._shape[0]},), got {gamma.shape}")
        return gamma

    @staticmethod
    def _checked(value, name, shape):
        value = _finite_array(value, name)
        if value.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, got {value.shape}")
        return value


def _finite_array(value, name):
    try:
        value = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an array of real numbers ({exc})") from None
    if not np.all(np.isfinite(value)):
        raise ValueError(f"{name} must be finite")
    return value


def _positive_scalar(value, name):
    value = real_number(value, name)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return value


def _gain(value, name):
    value = real_number(value, name)
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return value
