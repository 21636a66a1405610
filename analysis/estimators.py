"""Statistical estimators for time series of granular-gas observables.

Everything here works on *time series* sampled at a fixed interval ``dt``
(simulation time units; with the project conventions m = sigma = k_B = 1).
Successive samples are in general correlated, so every error bar returned by
this module accounts for autocorrelation, either through the integrated
autocorrelation time or through a blocked (leave-one-block-out) jackknife.
No error bar uses an i.i.d. formula on correlated data.

Public API
----------
tau_int(x, c=5.0) -> TauIntResult
    Integrated autocorrelation time, Sokal's automatic windowing.
blocking(x) -> BlockingResult
    Flyvbjerg-Petersen blocking with Jonsson's (2018) automatic level choice.
blocked_jackknife(func, *series, block_len=None, mode="means", ...) -> JackknifeResult
    Leave-one-block-out jackknife for (nonlinear) functions of time averages.
block_length(tau, n) -> int, series_tau(*series), default_block_len(*series)
    The one block-length rule (blocks of 10 tau_int, at most 1000 blocks; an error
    bar needs at least 20 blocks, else SeriesTooShortError) and the tau it is given.
energy_statistics(E, N, d, dof=None, dt=1.0) -> dict
    Mean, variance, sigma_E^2 (paper eq. sigmae), N_f, T_E, T_g, skewness,
    excess kurtosis of a total-energy series, all with jackknife errors.
a2_from_moments(m2, m4, N, d) -> A2Estimate(a2, a2_err)
    Sonine coefficient a2 from per-frame velocity moment sums.
histogram_pdf(x, bins=50, range=None, tau=None, errors='tau') -> HistogramPDF
    Histogram density with autocorrelation-corrected error bars.
rescaled(x), gamma_same_moments(mean, var), rescaled_gamma_pdf(y, n_f),
unit_gaussian_pdf(y)
    Helpers for the rescaled energy pdfs (paper Figs. allrescalebis and
    figenpdfcool).

Conventions
-----------
* The integrated autocorrelation time is
  ``tau_int = 1/2 + sum_{t>=1} rho(t)`` (in samples), so that
  ``Var(mean) ~= 2 tau_int sigma^2 / n`` and the effective number of
  independent samples is ``n_eff = n / (2 tau_int)``.  An AR(1) process
  ``x_t = phi x_{t-1} + noise`` has ``tau_int = (1 + phi) / (2 (1 - phi))``.
* sigma_E^2 = N Var(E) / <E>^2 (paper eq. sigmae), N_f = 2 <E>^2 / Var(E)
  = 2 N / sigma_E^2, T_E = Var(E) / <E>, T_g = 2 <E> / dof.  For homogeneous
  (momentum-conserving) gases E must be measured in the centre-of-mass frame
  and dof = (N - 1) d; for the vibrated gas (walls) dof = N d.
"""

from __future__ import annotations

import math
import numbers
from typing import Callable, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np
from scipy import fft as _fft

__all__ = [
    "TauIntResult",
    "BlockingResult",
    "JackknifeResult",
    "A2Estimate",
    "HistogramPDF",
    "tau_int",
    "blocking",
    "blocked_jackknife",
    "default_block_len",
    "block_length",
    "series_tau",
    "energy_statistics",
    "a2_from_moments",
    "histogram_pdf",
    "rescaled",
    "gamma_same_moments",
    "gamma_pdf",
    "rescaled_gamma_pdf",
    "unit_gaussian_pdf",
    "TAU_MIN_SAMPLES",
    "TAU_RELIABLE_FACTOR",
    "BLOCKING_MIN_SAMPLES",
    "BLOCKING_MIN_BLOCKS",
    "SeriesTooShortError",
    "block_count",
    "BlockedErrors",
    "blocked_errors",
    "JACKKNIFE_MIN_BLOCKS",
    "JACKKNIFE_TAU_FACTOR",
    "JACKKNIFE_MAX_BLOCKS",
]

#: Minimum series length accepted by :func:`tau_int`.
TAU_MIN_SAMPLES = 16
#: :func:`tau_int` flags its result reliable only if n >= this factor * (tau + tau_err).
TAU_RELIABLE_FACTOR = 50.0
#: Minimum series length accepted by :func:`blocking`.
BLOCKING_MIN_SAMPLES = 32
#: :func:`blocking` flags its result reliable only if the chosen level keeps
#: at least this many blocks.
BLOCKING_MIN_BLOCKS = 32
#: The blocked jackknife refuses to run with fewer blocks than this.
JACKKNIFE_MIN_BLOCKS = 20
#: Default jackknife block length is this factor times the largest tau_int.
JACKKNIFE_TAU_FACTOR = 10.0
#: Default jackknife block length is raised so that there are at most this
#: many blocks (longer blocks only reduce the bias; 1000 blocks already give
#: a ~2 % statistical precision on the error bar).
JACKKNIFE_MAX_BLOCKS = 1000


# ---------------------------------------------------------------------------
# validation helpers
# ---------------------------------------------------------------------------

def _as_series(x, name: str, min_len: int = 2) -> np.ndarray:
    """Return ``x`` as a finite 1-D float array with at least ``min_len`` samples."""
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{name} must be a 1-D array of real numbers; got {type(x).__name__} "
            f"that cannot be converted to float ({exc})"
        ) from None
    if arr.ndim != 1:
        raise ValueError(
            f"{name} must be 1-D (a single time series); got an array with "
            f"shape {arr.shape} (ndim={arr.ndim}); valid: ndim == 1"
        )
    if arr.size < min_len:
        raise ValueError(
            f"{name} is too short: n={arr.size} samples; valid: n >= {min_len}"
        )
    _check_finite(arr, name)
    return arr


def _check_finite(arr: np.ndarray, name: str) -> None:
    """ValueError naming ``name``, the count and the first index of the NaN/inf in ``arr``."""
    bad = ~np.isfinite(arr)
    if bad.any():
        first = tuple(int(i) for i in np.unravel_index(int(np.argmax(bad)), arr.shape))
        raise ValueError(
            f"{name} contains {int(bad.sum())} non-finite value(s) (NaN or inf), "
            f"first at index {first[0] if arr.ndim == 1 else first}; valid: all samples finite"
        )


def _check_positive_int(value, name: str, minimum: int = 1) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise ValueError(
            f"{name} must be an integer >= {minimum}; got {value!r} "
            f"of type {type(value).__name__}"
        )
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got {name}={value}")
    return int(value)


def _check_positive_float(value, name: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(
            f"{name} must be a finite real number > 0; got {value!r} "
            f"of type {type(value).__name__}"
        )
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite real number > 0; got {name}={value}")
    return value


# ---------------------------------------------------------------------------
# 1. integrated autocorrelation time
# ---------------------------------------------------------------------------

class TauIntResult(NamedTuple):
    """Result of :func:`tau_int`.

    Attributes
    ----------
    tau : float
        Integrated autocorrelation time ``1/2 + sum_{t=1}^{M} rho(t)``, in
        samples (multiply by the sampling interval to get time units).
    tau_err : float
        Statistical error of ``tau`` (Madras-Sokal), in samples:
        ``sqrt(2 (2M + 1) / n) * tau``.
    window : int
        Summation window M, in samples.
    reliable : bool
        True when a self-consistent window was found (``M >= c tau(M)`` with
        ``M <= n // 2``), ``tau > 0`` and
        ``n >= TAU_RELIABLE_FACTOR * (tau + tau_err)`` (i.e. n >= 50 tau,
        using the 1-sigma upper value of tau; with M ~ 5 tau this amounts to
        n >~ 77 tau for short series and -> 50 tau for long ones).
    n : int
        Number of samples used.
    """

    tau: float
    tau_err: float
    window: int
    reliable: bool
    n: int


def _autocorrelation(x: np.ndarray) -> np.ndarray:
    """Normalised autocorrelation rho(t), t = 0..n-1 (biased 1/n estimator, FFT)."""
    n = x.size
    y = x - x.mean()
    nfft = _fft.next_fast_len(2 * n, real=True)
    f = _fft.rfft(y, n=nfft)
    acov = _fft.irfft(f * np.conj(f), n=nfft)[:n] / n
    return acov / acov[0]


def tau_int(x, c: float = 5.0) -> TauIntResult:
    """Integrated autocorrelation time by Sokal's automatic windowing.

    The normalised autocorrelation function rho(t) is computed by FFT (with
    the mean subtracted and the biased 1/n normalisation), and

        tau(M) = 1/2 + sum_{t=1}^{M} rho(t).

    The window is the smallest ``M >= 1`` with ``M >= c * tau(M)`` (Sokal,
    "Monte Carlo methods in statistical mechanics", 1996).  With this
    convention ``Var(mean) ~= 2 tau sigma^2 / n``, and an AR(1) series
    ``x_t = phi x_{t-1} + noise`` has ``tau = (1 + phi) / (2 (1 - phi))``.

    Parameters
    ----------
    x : array_like, shape (n,)
        Time series, sampled at a constant interval.  Must be 1-D, finite,
        with ``n >= TAU_MIN_SAMPLES`` (16) samples and non-zero variance.
        Any units.
    c : float, optional
        Window constant, ``c > 0`` (default 5).  For an exponential
        autocorrelation the truncation bias is about ``exp(-c)`` relative.

    Returns
    -------
    TauIntResult
        ``(tau, tau_err, window, reliable, n)``; ``tau``, ``tau_err`` and
        ``window`` in samples.  ``tau_err = sqrt(2 (2M + 1) / n) * tau``
        (Madras & Sokal 1988).  ``reliable`` is False if no window with
        ``M <= n // 2`` satisfies the condition (then ``M = n // 2`` is used),
        if ``tau <= 0``, or if ``n < 50 (tau + tau_err)``.  The upper value
        guards against the frequent underestimate of tau on series only a
        few tens of tau long.

    Raises
    ------
    ValueError
        If ``x`` is not 1-D, too short, contains NaN/inf or is constant, or
        if ``c`` is not a finite positive number.
    """
    x = _as_series(x, "x", TAU_MIN_SAMPLES)
    c = _check_positive_float(c, "c")
    if np.ptp(x) == 0.0:
        raise ValueError(
            "x has zero variance (constant series); tau_int is undefined; "
            "valid: a series with var(x) > 0"
        )
    n = x.size
    rho = _autocorrelation(x)
    mmax = n // 2
    taus = np.cumsum(rho[: mmax + 1]) - 0.5  # taus[M] = 1/2 + sum_{t=1}^{M} rho(t)
    lags = np.arange(mmax + 1)
    ok = (lags >= 1) & (lags >= c * taus)
    found = bool(ok.any())
    window = int(np.argmax(ok)) if found else mmax
    tau = float(taus[window])
    tau_err = float(math.sqrt(2.0 * (2 * window + 1) / n) * abs(tau))
    reliable = found and tau > 0.0 and n >= TAU_RELIABLE_FACTOR * (tau + tau_err)
    return TauIntResult(tau=tau, tau_err=tau_err, window=window, reliable=bool(reliable), n=n)


# ---------------------------------------------------------------------------
# 2. blocking analysis
# ---------------------------------------------------------------------------

class BlockingResult(NamedTuple):
    """Result of :func:`blocking`.

    Attributes
    ----------
    se : float
        Chosen standard error of the mean (units of ``x``).
    se_err : float
        Its statistical uncertainty, ``se / sqrt(2 (n_blocks - 1))``.
    level : int
        Chosen blocking level k (block size ``2**k`` samples).
    block_size : int
        ``2**level``, in samples.
    n_blocks : int
        Number of blocks at the chosen level.
    reliable : bool
        True if the chosen level keeps ``>= BLOCKING_MIN_BLOCKS`` (32) blocks.
    mean : float
        Sample mean of the whole series.
    levels, block_sizes, n_blocks_curve : ndarray of int
        The full blocking curve: level, block size and number of blocks.
    se_curve, se_err_curve : ndarray of float
        Standard error of the mean and its uncertainty at every level.
    jonsson_M, jonsson_threshold : ndarray of float
        Jonsson's statistic M_j and its 99 % chi-square threshold per level.
    """

    se: float
    se_err: float
    level: int
    block_size: int
    n_blocks: int
    reliable: bool
    mean: float
    levels: np.ndarray
    block_sizes: np.ndarray
    n_blocks_curve: np.ndarray
    se_curve: np.ndarray
    se_err_curve: np.ndarray
    jonsson_M: np.ndarray
    jonsson_threshold: np.ndarray


def blocking(x) -> BlockingResult:
    """Flyvbjerg-Petersen blocking analysis with automatic level choice.

    At level k = 0, 1, ... the series is replaced by the means of
    non-overlapping pairs of the level k-1 series (an odd trailing element is
    dropped first), so a level-k value is the mean of ``2**k`` consecutive
    samples.  At every level with ``n_k >= 2`` values (Flyvbjerg & Petersen,
    J. Chem. Phys. 91, 461 (1989))

        se_k     = sqrt(s_k^2 / (n_k - 1)),  s_k^2 = (1/n_k) sum (x_i - xbar_k)^2,
        se_err_k = se_k / sqrt(2 (n_k - 1)).

    Plateau rule (Jonsson, Phys. Rev. E 98, 043304 (2018), "automatic
    blocking"): with the lag-1 autocovariance ``g_k`` of the level-k series
    and ``M_j = sum_{k >= j} n_k (g_k / s_k^2)^2``, which is asymptotically
    chi-square with (L - j) degrees of freedom (L = number of levels) when
    levels ``>= j`` are uncorrelated, the chosen level is the smallest j with
    ``M_j < chi2.ppf(0.99, L - j)``.  The result is flagged unreliable when
    that level keeps fewer than 32 blocks (too little data for the
    correlation time).

    Parameters
    ----------
    x : array_like, shape (n,)
        Time series (any units), 1-D, finite, ``n >= 32``.

    Returns
    -------
    BlockingResult
        Chosen ``se`` (units of x), ``se_err``, ``level``, ``block_size``
        (samples), ``n_blocks``, ``reliable``, ``mean`` and the full curve
        (see :class:`BlockingResult`).

    Raises
    ------
    ValueError
        If ``x`` is not 1-D, has fewer than 32 samples or contains NaN/inf.
    """
    x = _as_series(x, "x", BLOCKING_MIN_SAMPLES)
    mean = float(x.mean())
    y = x.copy()
    n_k, s2_k, g_k = [], [], []
    while y.size >= 2:
        m = y.size
        mu = y.mean()
        dy = y - mu
        s2 = float(np.dot(dy, dy) / m)
        g = float(np.dot(dy[:-1], dy[1:]) / m)
        n_k.append(m)
        s2_k.append(s2)
        g_k.append(g)
        if m % 2:
            y = y[:-1]
        y = 0.5 * (y[0::2] + y[1::2])
    n_k = np.asarray(n_k, dtype=int)
    s2_k = np.asarray(s2_k)
    g_k = np.asarray(g_k)
    L = n_k.size
    levels = np.arange(L)
    se_curve = np.sqrt(s2_k / (n_k - 1))
    se_err_curve = se_curve / np.sqrt(2.0 * (n_k - 1))

    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(s2_k > 0, n_k * (g_k / s2_k) ** 2, 0.0)
    M = np.cumsum(terms[::-1])[::-1]
    from scipy import stats as _stats  # lazily: 2 s to import

    thresh = _stats.chi2.ppf(0.99, L - levels)
    passing = M < thresh
    level = int(np.argmax(passing)) if passing.any() else L - 1
    nb = int(n_k[level])
    return BlockingResult(
        se=float(se_curve[level]),
        se_err=float(se_err_curve[level]),
        level=level,
        block_size=int(2**level),
        n_blocks=nb,
        reliable=bool(passing.any() and nb >= BLOCKING_MIN_BLOCKS),
        mean=mean,
        levels=levels,
        block_sizes=2**levels,
        n_blocks_curve=n_k,
        se_curve=se_curve,
        se_err_curve=se_err_curve,
        jonsson_M=M,
        jonsson_threshold=thresh,
    )


# ---------------------------------------------------------------------------
# 3. blocked jackknife
# ---------------------------------------------------------------------------

class JackknifeResult(NamedTuple):
    """Result of :func:`blocked_jackknife`.

    Attributes
    ----------
    value : float or ndarray
        Plain estimate ``func`` evaluated on the full data (all n samples).
        This is the value to report.
    bias_corrected : float or ndarray
        Jackknife bias-corrected estimate ``B theta_used - (B - 1) mean_i theta_(i)``
        (computed on the ``n_used`` samples entering the jackknife).
    err : float or ndarray
        Jackknife standard error ``sqrt((B - 1)/B sum_i (theta_(i) - mean theta_(.))^2)``.
    block_len : int
        Block length, in samples.
    n_blocks : int
        Number of blocks B.
    n_used : int
        Samples used by the jackknife, ``B * block_len`` (the first
        ``n - n_used`` samples are dropped).
    replicas : ndarray, shape (B,) + shape of value
        Leave-one-block-out estimates theta_(i).
    """

    value: Union[float, np.ndarray]
    bias_corrected: Union[float, np.ndarray]
    err: Union[float, np.ndarray]
    block_len: int
    n_blocks: int
    n_used: int
    replicas: np.ndarray


def _tau_for_blocks(x: np.ndarray) -> float:
    """tau_int of a 1-D series for block-length purposes (>= 1/2; constant or shorter than
    TAU_MIN_SAMPLES -> 1/2)."""
    if x.size < TAU_MIN_SAMPLES or np.ptp(x) == 0.0:
        return 0.5
    return max(tau_int(x).tau, 0.5)


def block_length(tau: float, n: int, tau_factor: float = JACKKNIFE_TAU_FACTOR,
                 max_blocks: int = JACKKNIFE_MAX_BLOCKS) -> int:
    """The block-length rule of every blocked error bar of granfluct, in samples.

    ``block_len = max(ceil(tau_factor * max(tau, 1/2)), ceil(n / max_blocks))``: blocks
    of 10 tau_int (default factor), raised so that there are at most ``max_blocks``
    (1000) blocks.  The error bar is then refused below ``JACKKNIFE_MIN_BLOCKS`` (20)
    blocks (:class:`SeriesTooShortError`, whose ``n_needed`` is ``20 * block_len``).
    For exponentially decaying correlations the leave-one-block-out estimate of the
    variance is biased low by roughly ``tau / block_len`` (about 10 % on the variance,
    5 % on the error bar, for the default factor 10).

    Used by :func:`default_block_len` (hence :func:`blocked_jackknife`,
    :func:`a2_from_moments`), :func:`energy_statistics`, :func:`histogram_pdf` (error
    bars by blocks) and analysis.vibrated.LayerAnalysis.

    Parameters
    ----------
    tau : float
        Integrated autocorrelation time in samples (the largest of the series the
        estimate is a function of: :func:`series_tau`); values below 1/2 count as 1/2.
    n : int
        Number of samples, >= 1.
    tau_factor : float, optional
        Block length in units of tau (> 0; default 10).
    max_blocks : int, optional
        Upper bound on the number of blocks (>= JACKKNIFE_MIN_BLOCKS; default 1000).

    Returns
    -------
    int
        Block length in samples.

    Raises
    ------
    ValueError
        If ``tau`` is not a finite real number, or ``n``, ``tau_factor`` or
        ``max_blocks`` are out of range.
    """
    if isinstance(tau, (bool, np.bool_)) or not isinstance(tau, numbers.Real) \
            or not math.isfinite(float(tau)):
        raise ValueError(f"tau must be a finite real number (samples); got tau={tau!r}")
    n = _check_positive_int(n, "n", 1)
    tau_factor = _check_positive_float(tau_factor, "tau_factor")
    max_blocks = _check_positive_int(max_blocks, "max_blocks", JACKKNIFE_MIN_BLOCKS)
    return int(max(math.ceil(tau_factor * max(float(tau), 0.5)), math.ceil(n / max_blocks), 1))


def series_tau(*series) -> float:
    """The tau_int (samples) that :func:`block_length` is given for these series.

    The largest integrated autocorrelation time (:func:`tau_int`) over the series and,
    for a series with several columns (shape ``(n, k, ...)``, time along axis 0), over
    every column; at least 1/2 (a constant column, or a series shorter than
    ``TAU_MIN_SAMPLES``, counts as 1/2).

    Raises
    ------
    ValueError
        As :func:`default_block_len`.
    """
    arrs = _validate_series_list(series)
    return max(_tau_for_blocks(col) for a in arrs for col in a.reshape(a.shape[0], -1).T)


def default_block_len(*series, tau_factor: float = JACKKNIFE_TAU_FACTOR,
                      max_blocks: int = JACKKNIFE_MAX_BLOCKS) -> int:
    """Default jackknife block length, in samples: ``block_length(series_tau(*series), n)``.

    That is ``max(ceil(tau_factor * tau_max), ceil(n / max_blocks))`` where
    ``tau_max = max(1/2, max over series (and their columns) of tau_int)`` (constant
    series count as tau = 1/2); see :func:`block_length`.

    Parameters
    ----------
    *series : array_like
        One or more finite series of equal length n (shape ``(n,)``, or ``(n, k, ...)``
        for several series of the same frames side by side).
    tau_factor, max_blocks : as for :func:`block_length`.

    Returns the block length in samples; ValueError if no series is given, a series is
    not finite or has no time axis, lengths differ, or ``tau_factor``/``max_blocks`` are
    out of range.
    """
    arrs = _validate_series_list(series)
    return block_length(series_tau(*arrs), arrs[0].shape[0], tau_factor=tau_factor,
                        max_blocks=max_blocks)


def _as_frames(x, name: str) -> np.ndarray:
    """``x`` as a finite float array with time along axis 0 and >= 2 samples: a 1-D series
    (checked by :func:`_as_series`) or several series of the same frames side by side."""
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim < 2:
        return _as_series(x, name, 2)
    if arr.shape[0] < 2:
        raise ValueError(f"{name} is too short: n={arr.shape[0]} samples (axis 0); "
                         "valid: n >= 2")
    _check_finite(arr, name)
    return arr


def _validate_series_list(series) -> list:
    if len(series) == 0:
        raise ValueError("series: at least one time series is required; got none")
    arrs = [_as_frames(s, f"series[{i}]") for i, s in enumerate(series)]
    n0 = arrs[0].shape[0]
    for i, a in enumerate(arrs[1:], start=1):
        if a.shape[0] != n0:
            raise ValueError(
                f"series[{i}] has length {a.shape[0]} but series[0] has length {n0}; "
                "valid: all series of equal length (same time frames)"
            )
    return arrs


class SeriesTooShortError(ValueError):
    """A series is too short for a reliable error bar; ``n_needed`` samples would do."""

    def __init__(self, message: str, n: int, n_needed: int):
        super().__init__(message)
        self.n, self.n_needed = int(n), int(n_needed)


def block_count(n: int, block_len: int, name: str = "series") -> int:
    """The number of jackknife blocks of ``block_len`` samples in ``n`` samples, ``n //
    block_len`` (the first ``n mod block_len`` samples are left out).

    Raises SeriesTooShortError (naming the series ``name``; ``n_needed = 20 * block_len``)
    below ``JACKKNIFE_MIN_BLOCKS`` (20) blocks: no error bar is computed from fewer.
    """
    nb = n // block_len
    if nb < JACKKNIFE_MIN_BLOCKS:
        raise SeriesTooShortError(
            f"{name} is too short for the blocked jackknife: n={n} samples with "
            f"block_len={block_len} gives only {nb} blocks; valid: at least "
            f"{JACKKNIFE_MIN_BLOCKS} blocks, i.e. n >= {JACKKNIFE_MIN_BLOCKS * block_len} "
            f"(or a smaller block_len, at the cost of a biased error if "
            f"block_len is not >> tau_int)", n, JACKKNIFE_MIN_BLOCKS * block_len
        )
    return nb


def _scalar_or_array(a: np.ndarray):
    return float(a) if a.ndim == 0 else a


def _jackknife_core(theta_used: np.ndarray, replicas: np.ndarray):
    B = replicas.shape[0]
    rbar = replicas.mean(axis=0)
    err = np.sqrt((B - 1) / B * np.sum((replicas - rbar) ** 2, axis=0))
    bc = B * theta_used - (B - 1) * rbar
    return bc, err


def blocked_jackknife(func: Callable, *series, block_len: Optional[int] = None,
                      mode: str = "means", tau_factor: float = JACKKNIFE_TAU_FACTOR,
                      max_blocks: int = JACKKNIFE_MAX_BLOCKS) -> JackknifeResult:
    """Leave-one-block-out jackknife error for a function of time averages.

    The (equal-length) series are cut into B non-overlapping blocks of
    ``block_len`` consecutive samples (the first ``n mod block_len`` samples
    are dropped so that ``n_used = B * block_len``); replica i is ``func``
    evaluated with block i removed.  Then

        err            = sqrt((B - 1)/B * sum_i (theta_(i) - theta_(.))^2)
        bias_corrected = B * theta_used - (B - 1) * theta_(.)

    where theta_(.) is the mean of the replicas and theta_used is ``func`` on
    the n_used samples.  ``value`` is ``func`` on the full data and is the
    number to report.  For blocks much longer than the correlation time the
    replicas are effectively independent (Efron & Stein; e.g. Berg,
    "Markov Chain Monte Carlo Simulations", 2004).

    Parameters
    ----------
    func : callable
        * ``mode="means"`` (default, fast): ``func(mean_0, mean_1, ...)``
          receives the time averages of each series over the kept data (a
          float for a 1-D series, an array of shape ``(k, ...)`` for a series
          of shape ``(n, k, ...)``).  Example, the variance ratio N Var(E)/<E>^2:
          ``blocked_jackknife(lambda m1, m2: N*(m2 - m1**2)/m1**2, E, E**2)``.
        * ``mode="data"``: ``func(kept_0, kept_1, ...)`` receives the kept
          samples of each series as 1-D arrays (the remaining blocks
          concatenated, so ``func`` must not depend on the time ordering),
          e.g. ``lambda e: N*np.var(e)/np.mean(e)**2``.  Cost O(B n).
        ``func`` may return a scalar or an array (all components are
        jackknifed).
    *series : array_like, each shape (n,) or (n, k, ...)
        One or more finite series of equal length n, sampled on the same
        time frames (time along axis 0; a 2-D or higher array holds several
        series side by side, e.g. one per bin).
    block_len : int, optional
        Block length in samples.  Default: :func:`default_block_len`, i.e.
        :func:`block_length` ``max(ceil(10 * tau_max), ceil(n / 1000))`` with
        tau_max the largest integrated autocorrelation time (samples) of the
        series and of their columns (:func:`series_tau`).
    mode : {"means", "data"}
        What ``func`` receives (see above).
    tau_factor : float, optional
        Default block length in units of tau_max (default 10).
    max_blocks : int, optional
        Upper bound on B for the default block length (default 1000).

    Returns
    -------
    JackknifeResult
        ``value`` (full-sample), ``bias_corrected``, ``err`` (units of
        ``func``), ``block_len`` (samples), ``n_blocks``, ``n_used``,
        ``replicas``.

    Raises
    ------
    ValueError
        If ``func`` is not callable, no series is given, series have no time
        axis, contain NaN/inf or differ in length, ``mode`` is unknown,
        ``block_len`` is not a positive integer, or the series are too short
        for ``JACKKNIFE_MIN_BLOCKS`` (20) blocks of ``block_len`` samples.
    """
    if not callable(func):
        raise ValueError(f"func must be callable; got {func!r} of type {type(func).__name__}")
    if mode not in ("means", "data"):
        raise ValueError(f"mode must be 'means' or 'data'; got mode={mode!r}")
    arrs = _validate_series_list(series)
    n = arrs[0].shape[0]
    if block_len is None:
        block_len = default_block_len(*arrs, tau_factor=tau_factor, max_blocks=max_blocks)
    else:
        block_len = _check_positive_int(block_len, "block_len", 1)
    B = block_count(n, block_len, "series")
    n_used = B * block_len
    start = n - n_used
    used = [a[start:] for a in arrs]

    if mode == "means":
        value = np.asarray(func(*[float(a.mean()) if a.ndim == 1 else a.mean(axis=0)
                                  for a in arrs]), dtype=float)
        block_sums = [u.reshape((B, block_len) + u.shape[1:]).sum(axis=1) for u in used]
        totals = [bs.sum(axis=0) for bs in block_sums]
        theta_used = np.asarray(func(*[t / n_used for t in totals]), dtype=float)
        n_keep = n_used - block_len
        loo = [(t - bs) / n_keep for t, bs in zip(totals, block_sums)]
        replicas = np.array(
            [np.asarray(func(*[m[i] for m in loo]), dtype=float) for i in range(B)]
        )
    else:
        value = np.asarray(func(*arrs), dtype=float)
        theta_used = np.asarray(func(*used), dtype=float)
        reps = []
        for i in range(B):
            lo, hi = i * block_len, (i + 1) * block_len
            kept = [np.concatenate((u[:lo], u[hi:])) for u in used]
            reps.append(np.asarray(func(*kept), dtype=float))
        replicas = np.array(reps)

    bc, err = _jackknife_core(theta_used, replicas)
    return JackknifeResult(
        value=_scalar_or_array(value),
        bias_corrected=_scalar_or_array(np.asarray(bc)),
        err=_scalar_or_array(np.asarray(err)),
        block_len=int(block_len),
        n_blocks=int(B),
        n_used=int(n_used),
        replicas=replicas,
    )


class BlockedErrors(NamedTuple):
    """Result of :func:`blocked_errors`.

    Attributes
    ----------
    err : ndarray or float, or None
        The jackknife errors of ``func`` (None when the series are too short for them).
    tau : float
        :func:`series_tau` of the series (samples; 1/2 below 2 samples).
    block_len, n_blocks : int
        The blocking (samples; ``n // block_len``).
    problem : str or None
        Why there are no errors (the :class:`SeriesTooShortError` message), else None.
    n_needed : int
        Samples the rule needs when there are no errors, else 0.
    """

    err: Optional[Union[float, np.ndarray]]
    tau: float
    block_len: int
    n_blocks: int
    problem: Optional[str]
    n_needed: int


def blocked_errors(func: Callable, *series, block_len: Optional[int] = None,
                   name: str = "series") -> BlockedErrors:
    """The rule of every error bar of an analysis of frames: :func:`blocked_jackknife`
    (mode "means") of ``func`` over ``series`` with blocks of :func:`block_length` of their
    :func:`series_tau` (or ``block_len`` samples), or no errors, and why, when the series
    (named ``name`` in the message) are too short for :data:`JACKKNIFE_MIN_BLOCKS` blocks.

    Used by analysis.vibrated.LayerAnalysis and analysis.covariance.EnergyCovariance, whose
    results then carry NaN errors, the problem and the samples needed (the runner extends a
    run that is too short)."""
    n = np.shape(series[0])[0] if series else 0
    tau = series_tau(*series) if n >= 2 else 0.5
    block_len = block_len or block_length(tau, max(n, 1))
    try:
        block_count(n, block_len, name)
        err = blocked_jackknife(func, *series, block_len=block_len).err
    except SeriesTooShortError as exc:
        return BlockedErrors(None, float(tau), int(block_len), n // block_len, str(exc),
                             exc.n_needed)
    return BlockedErrors(err, float(tau), int(block_len), n // block_len, None, 0)


# ---------------------------------------------------------------------------
# 4. energy statistics
# ---------------------------------------------------------------------------

_ENERGY_KEYS = ("mean_E", "var_E", "sigma_E2", "N_f", "T_E", "T_g",
                "skewness", "excess_kurtosis")


def energy_statistics(E, N, d, dof=None, dt: float = 1.0,
                      block_len: Optional[int] = None) -> dict:
    """Fluctuation statistics of a total kinetic-energy time series.

    With time averages <.> over the series and central moments
    mu_k = <(E - <E>)^k> (1/n normalisation):

    * ``var_E = mu_2``
    * ``sigma_E2 = N var_E / <E>^2``  (paper eq. sigmae; 2/d at equilibrium)
    * ``N_f = 2 <E>^2 / var_E = 2 N / sigma_E2``  (degrees of freedom of the
      gamma law with the same mean and variance)
    * ``T_E = var_E / <E>``  (scale of that gamma law)
    * ``T_g = 2 <E> / dof``  (granular temperature)
    * ``skewness = mu_3 / mu_2^{3/2}``, ``excess_kurtosis = mu_4 / mu_2^2 - 3``
      (gamma law: 2 sqrt(2/N_f) and 12/N_f).

    All errors come from :func:`blocked_jackknife` (mode "means" on the
    powers 1..4 of E - <E>), with the block length of :func:`block_length`,
    ``max(ceil(10 tau_max), ceil(n / 1000))``, tau_max the larger of the
    integrated autocorrelation times of E and of (E - <E>)^2.

    Parameters
    ----------
    E : array_like, shape (n,)
        Total kinetic energy at each sampled frame (energy units, m = k_B = 1).
        For homogeneous gases it must be measured in the centre-of-mass
        frame, E = sum_i |v_i - V|^2 / 2.  1-D, finite, <E> > 0, Var(E) > 0,
        and long enough for 20 jackknife blocks.
    N : int
        Number of particles, >= 1.
    d : int
        Space dimension, >= 1.
    dof : float, optional
        Number of kinetic degrees of freedom used for T_g, > 0.  Default
        ``N * d`` (vibrated gas, walls).  Homogeneous, momentum-conserving
        gases must pass ``(N - 1) * d``.
    dt : float, optional
        Time between successive samples (simulation time units), > 0.
    block_len : int, optional
        Override the jackknife block length (samples).

    Returns
    -------
    dict
        ``mean_E``, ``mean_E_err`` (energy); ``var_E``, ``var_E_err``
        (energy^2); ``sigma_E2``, ``sigma_E2_err`` (dimensionless);
        ``N_f``, ``N_f_err`` (dimensionless); ``T_E``, ``T_E_err`` (energy);
        ``T_g``, ``T_g_err`` (energy); ``skewness``, ``skewness_err``,
        ``excess_kurtosis``, ``excess_kurtosis_err`` (dimensionless);
        ``tau_int``, ``tau_int_err`` (samples), ``tau_int_time``,
        ``tau_int_time_err`` (= tau * dt, time units), ``tau_reliable``
        (bool, see :func:`tau_int`); ``n_samples``; ``n_eff`` = n / (2 tau_int);
        ``block_len`` (samples); ``n_blocks``; ``dof``; ``N``; ``d``; ``dt``;
        ``bias_corrected`` (dict: jackknife bias-corrected estimates of the
        eight quantities above; the reported values are the plain
        full-sample estimates).

    Raises
    ------
    ValueError
        On invalid ``E`` (non-1-D, NaN/inf, too short, <E> <= 0, constant),
        ``N``, ``d``, ``dof``, ``dt`` or ``block_len``.
    """
    E = _as_series(E, "E", TAU_MIN_SAMPLES)
    N = _check_positive_int(N, "N", 1)
    d = _check_positive_int(d, "d", 1)
    dof = float(N * d) if dof is None else _check_positive_float(dof, "dof")
    dt = _check_positive_float(dt, "dt")
    Ebar = float(E.mean())
    if Ebar <= 0.0:
        raise ValueError(f"E must have a positive mean (kinetic energy); got <E>={Ebar}")
    if np.ptp(E) == 0.0:
        raise ValueError("E is constant (Var(E) = 0); valid: a fluctuating energy series")

    if block_len is not None:
        block_len = _check_positive_int(block_len, "block_len", 1)

    D = E - Ebar
    D2 = D * D
    tE = tau_int(E)
    if block_len is None:  # = default_block_len(E, D2), without computing tau_int(E) again
        block_len = block_length(max(tE.tau, _tau_for_blocks(D2)), E.size)
    block_count(E.size, block_len, "E")

    def stats_from_moments(m1, m2, m3, m4):
        # m_k = <D^k>, D = E - Ebar (fixed shift); convert to central moments
        mean = Ebar + m1
        mu2 = m2 - m1 * m1
        mu3 = m3 - 3.0 * m1 * m2 + 2.0 * m1 ** 3
        mu4 = m4 - 4.0 * m1 * m3 + 6.0 * m1 * m1 * m2 - 3.0 * m1 ** 4
        return np.array([
            mean,
            mu2,
            N * mu2 / mean ** 2,
            2.0 * mean ** 2 / mu2,
            mu2 / mean,
            2.0 * mean / dof,
            mu3 / mu2 ** 1.5,
            mu4 / mu2 ** 2 - 3.0,
        ])

    jk = blocked_jackknife(stats_from_moments, D, D2, D2 * D, D2 * D2,
                           block_len=block_len, mode="means")
    out = {}
    for i, key in enumerate(_ENERGY_KEYS):
        out[key] = float(jk.value[i])
        out[key + "_err"] = float(jk.err[i])
    n = E.size
    out.update(
        tau_int=float(tE.tau),
        tau_int_err=float(tE.tau_err),
        tau_int_time=float(tE.tau * dt),
        tau_int_time_err=float(tE.tau_err * dt),
        tau_reliable=bool(tE.reliable),
        n_samples=int(n),
        n_eff=float(n / (2.0 * tE.tau)),
        block_len=int(jk.block_len),
        n_blocks=int(jk.n_blocks),
        dof=dof,
        N=N,
        d=d,
        dt=dt,
        bias_corrected={k: float(jk.bias_corrected[i]) for i, k in enumerate(_ENERGY_KEYS)},
    )
    return out


# ---------------------------------------------------------------------------
# 5. Sonine coefficient a2
# ---------------------------------------------------------------------------

class A2Estimate(NamedTuple):
    """Result of :func:`a2_from_moments`: ``(a2, a2_err)`` (dimensionless)."""

    a2: float
    a2_err: float


def a2_from_moments(m2, m4, N, d, block_len: Optional[int] = None) -> A2Estimate:
    """Sonine coefficient a2 from per-frame velocity moment sums.

    Estimator (time averages <.> over frames):

        a2 = d/(d+2) * N <m4> / <m2>^2 - 1,

    i.e. ``d/(d+2) * <c^4>_p / <c^2>_p^2 - 1`` with per-particle averages
    <c^k>_p = <m_k>/N.  Error from :func:`blocked_jackknife` over frames.

    Agreement with the paper's definition: the paper uses the reduced
    velocity c~ = c/v0, v0 = sqrt(2T), T = <c^2>_p/d (m = 1), and
    a2 = 4/(d(d+2)) [<c~^4> - d(d+2)/4].  Since
    <c~^4> = <c^4>_p / (4 T^2) = d^2 <c^4>_p / (4 <c^2>_p^2),

        a2 = 4/(d(d+2)) * d^2 <c^4>_p / (4 <c^2>_p^2) - 1
           = d/(d+2) * <c^4>_p / <c^2>_p^2 - 1,

    which is the estimator above.  For a Maxwellian <c^4>_p = d(d+2) T^2 and
    <c^2>_p = d T, so a2 = 0.

    Parameters
    ----------
    m2 : array_like, shape (n_frames,)
        Per-frame sum over particles of |c_i|^2 (velocity^2), c = peculiar
        velocity.  1-D, finite, <m2> > 0.
    m4 : array_like, shape (n_frames,)
        Per-frame sum over particles of |c_i|^4 (velocity^4), same frames.
    N : int
        Number of particles summed over in each frame, >= 1.
    d : int
        Space dimension, >= 1.
    block_len : int, optional
        Jackknife block length in frames (default: :func:`default_block_len`
        of m2 and m4).

    Returns
    -------
    A2Estimate
        ``(a2, a2_err)``, dimensionless; ``a2`` is the full-sample estimate.

    Raises
    ------
    ValueError
        On invalid ``m2``, ``m4`` (non-1-D, NaN/inf, unequal length,
        negative values, <m2> = 0, too short for 20 blocks), ``N``, ``d``.
    """
    m2 = _as_series(m2, "m2", 2)
    m4 = _as_series(m4, "m4", 2)
    if m4.size != m2.size:
        raise ValueError(
            f"m4 has length {m4.size} but m2 has length {m2.size}; valid: equal lengths"
        )
    N = _check_positive_int(N, "N", 1)
    d = _check_positive_int(d, "d", 1)
    for name, a in (("m2", m2), ("m4", m4)):
        if (a < 0).any():
            raise ValueError(f"{name} must be >= 0 (sum of |c|^k); got min({name})={a.min()}")
    if m2.mean() <= 0.0:
        raise ValueError("m2 must have a positive mean; got <m2>=0 (all velocities zero)")
    if block_len is None:
        block_len = default_block_len(m2, m4)
    else:
        block_len = _check_positive_int(block_len, "block_len", 1)
    block_count(m2.size, block_len, "m2")
    pref = d / (d + 2.0)

    def a2_func(mm2, mm4):
        return pref * N * mm4 / mm2 ** 2 - 1.0

    jk = blocked_jackknife(a2_func, m2, m4, block_len=block_len, mode="means")
    return A2Estimate(a2=float(jk.value), a2_err=float(jk.err))


# ---------------------------------------------------------------------------
# 6. pdf helpers
# ---------------------------------------------------------------------------

class HistogramPDF(NamedTuple):
    """Result of :func:`histogram_pdf`.

    Attributes
    ----------
    centres : ndarray, shape (nbins,)
        Bin centres (units of x).
    density : ndarray, shape (nbins,)
        Estimated pdf, counts / (n * width) (units of 1/x), normalised by the
        total number of samples n (including samples outside ``range``).
    err : ndarray, shape (nbins,)
        Error bar of ``density`` (units of 1/x).
    edges : ndarray, shape (nbins + 1,)
        Bin edges.
    tau : float
        Autocorrelation time (samples) used to inflate the errors.
    """

    centres: np.ndarray
    density: np.ndarray
    err: np.ndarray
    edges: np.ndarray
    tau: float


def histogram_pdf(x, bins: Union[int, Sequence[float]] = 50,
                  range: Optional[Tuple[float, float]] = None,
                  tau: Optional[float] = None, errors: str = "tau",
                  block_len: Optional[int] = None) -> HistogramPDF:
    """Histogram estimate of the pdf with autocorrelation-aware error bars.

    ``density_j = n_j / (n w_j)`` with n_j the count in bin j, w_j its width
    and n the total number of samples (samples outside ``range`` count in n,
    so the density integrates to the fraction of samples inside the range).

    Error bars:

    * ``errors="tau"`` (default): the i.i.d. binomial error
      ``sqrt(n p_j (1 - p_j)) / (n w_j)``, p_j = n_j / n, multiplied by
      ``sqrt(max(2 tau, 1))``, tau the integrated autocorrelation time of the
      series x itself (:func:`tau_int`) unless ``tau`` is given.  This is
      exact only if the bin-occupation series has the autocorrelation of x.
      For a Gaussian process with positive correlations it is an upper bound
      (Gebelein's inequality: any function of x_t has |correlation| <=
      |rho_x(t)|, and the occupation correlations are >= 0), and for bins
      narrow compared with the width of the pdf it can be conservative by a
      large factor (e.g. about 2.5 for AR(1), phi = 0.9, bins of 0.25 sigma).
      Empty bins get a zero error bar.
    * ``errors="blocks"``: batch means of the bin occupations over
      non-overlapping blocks of ``block_len`` samples (default
      :func:`block_length` of tau: ``max(ceil(10 tau), ceil(n / 1000))``,
      at least 20 blocks),
      ``err_j = std_blocks(density_j) / sqrt(B)``.  This measures each bin's
      own autocorrelation (same as a blocked jackknife of the bin mean).

    Parameters
    ----------
    x : array_like, shape (n,)
        Time series (any units), 1-D, finite, n >= 16.
    bins : int or sequence of float, optional
        Number of bins (>= 1) or monotonically increasing bin edges
        (as :func:`numpy.histogram`).  Default 50.
    range : (float, float), optional
        Lower and upper range of the bins (as :func:`numpy.histogram`).
    tau : float, optional
        Integrated autocorrelation time (samples, > 0) to use instead of
        ``tau_int(x).tau``; pass 0.5 for independent samples.
    errors : {"tau", "blocks"}, optional
        Error-bar method (see above).
    block_len : int, optional
        Block length in samples for ``errors="blocks"``.

    Returns
    -------
    HistogramPDF
        ``(centres, density, err, edges, tau)``: centres in units of x,
        density and err in units of 1/x, tau in samples.

    Raises
    ------
    ValueError
        On invalid ``x``, ``bins``, ``range``, ``tau``, ``errors`` or
        ``block_len`` (including too few blocks).
    """
    x = _as_series(x, "x", TAU_MIN_SAMPLES)
    if isinstance(bins, numbers.Integral) and not isinstance(bins, (bool, np.bool_)):
        _check_positive_int(bins, "bins", 1)
    else:
        e = None
        if not isinstance(bins, (str, bool, np.bool_)):
            try:
                e = np.asarray(bins, dtype=float)
            except (TypeError, ValueError):
                e = None
        if e is None or e.ndim != 1 or e.size < 2 or not np.all(np.isfinite(e)) \
                or np.any(np.diff(e) <= 0):
            raise ValueError(
                f"bins must be an integer >= 1 or a 1-D increasing sequence of >= 2 "
                f"finite edges; got bins={bins!r}"
            )
    if range is not None:
        try:
            lo, hi = (float(v) for v in range)
        except (TypeError, ValueError):
            raise ValueError(f"range must be a pair (lo, hi) of floats; got range={range!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"range must be finite with lo < hi; got range={range!r}")
        range = (lo, hi)
    if errors not in ("tau", "blocks"):
        raise ValueError(f"errors must be 'tau' or 'blocks'; got errors={errors!r}")
    if tau is None:
        tau = tau_int(x).tau
    else:
        tau = _check_positive_float(tau, "tau")
    n = x.size
    if errors == "blocks":
        if block_len is None:
            block_len = block_length(tau, n)
        else:
            block_len = _check_positive_int(block_len, "block_len", 1)
        block_count(n, block_len, "x")

    counts, edges = np.histogram(x, bins=bins, range=range)
    widths = np.diff(edges)
    p = counts / n
    density = p / widths
    if errors == "tau":
        err = np.sqrt(n * p * (1.0 - p)) / (n * widths) * math.sqrt(max(2.0 * tau, 1.0))
    else:
        nb = widths.size
        B = n // block_len
        xu = x[n - B * block_len:]
        j = np.searchsorted(edges, xu, side="right") - 1
        j[xu == edges[-1]] = nb - 1  # numpy.histogram: last bin is closed
        inside = (j >= 0) & (j < nb)
        blk = np.arange(xu.size) // block_len
        bc = np.bincount(blk[inside] * nb + j[inside], minlength=B * nb).reshape(B, nb)
        dens_b = bc / (block_len * widths)
        err = dens_b.std(axis=0, ddof=1) / math.sqrt(B)
    centres = 0.5 * (edges[:-1] + edges[1:])
    return HistogramPDF(centres=centres, density=density, err=err, edges=edges, tau=float(tau))


def rescaled(x) -> np.ndarray:
    """Standardised series ``(x - mean(x)) / std(x)`` (1/n normalisation).

    Parameters
    ----------
    x : array_like, shape (n,)
        1-D finite series, n >= 2, non-constant (any units).

    Returns
    -------
    ndarray, shape (n,)
        Dimensionless rescaled values, e.g. E~ = (E - <E>)/sqrt(Var E).

    Raises
    ------
    ValueError
        If ``x`` is not 1-D, too short, non-finite or constant.
    """
    x = _as_series(x, "x", 2)
    s = x.std()
    if s == 0.0:
        raise ValueError("x is constant (std = 0); valid: a series with std(x) > 0")
    return (x - x.mean()) / s


def gamma_same_moments(mean, var):
    """Gamma distribution with prescribed mean and variance.

    Shape ``k = mean^2 / var`` and scale ``theta = var / mean``.  For the
    total energy, k = N_f / 2 and theta = T_E (paper: "chi^2 distribution
    with same mean and same variance").

    Parameters
    ----------
    mean : float
        Mean (> 0), units of the variable (e.g. energy).
    var : float
        Variance (> 0), units squared.

    Returns
    -------
    scipy.stats.rv_continuous frozen
        ``scipy.stats.gamma(a=mean**2/var, scale=var/mean)``.

    Raises
    ------
    ValueError
        If ``mean`` or ``var`` is not finite and positive.
    """
    mean = _check_positive_float(mean, "mean")
    var = _check_positive_float(var, "var")
    from scipy import stats as _stats  # lazily: 2 s to import

    return _stats.gamma(a=mean * mean / var, scale=var / mean)


def gamma_pdf(x, shape: float, scale: float) -> np.ndarray:
    """The gamma density x^(k-1) e^(-x/theta) / (Gamma(k) theta^k), k = ``shape``, theta =
    ``scale`` (> 0 both), at ``x`` (0 for x <= 0), in log space (scipy.special.gammaln: no
    import of scipy.stats, which costs the analysis of a run 0.7 s)."""
    from scipy.special import gammaln, xlogy

    k = _check_positive_float(shape, "shape")
    theta = _check_positive_float(scale, "scale")
    x = np.asarray(x, dtype=float)
    u = np.where(x > 0, x, 1.0) / theta
    out = np.exp(xlogy(k - 1.0, u) - u - gammaln(k)) / theta
    return np.where(x > 0, out, 0.0)


def rescaled_gamma_pdf(y, n_f):
    """Pdf of the standardised gamma variable with shape n_f/2.

    If X ~ Gamma(k, theta) with k = n_f/2, Y = (X - k theta)/(sqrt(k) theta)
    has zero mean, unit variance and pdf

        p(y) = sqrt(k) g_k(k + sqrt(k) y),   y > -sqrt(k),

    g_k the unit-scale gamma density (independent of theta).  This is the
    solid line of the paper's Figs. allrescalebis and figenpdfcool with
    n_f = N_f = 2N/sigma_E^2; it tends to the unit Gaussian as n_f -> inf.

    Parameters
    ----------
    y : array_like
        Rescaled energy values (dimensionless).
    n_f : float
        Number of degrees of freedom N_f (> 0, dimensionless).

    Returns
    -------
    ndarray or float
        Density at ``y`` (zero for y <= -sqrt(n_f/2)).

    Raises
    ------
    ValueError
        If ``n_f`` is not finite and positive or ``y`` is not numeric.
    """
    n_f = _check_positive_float(n_f, "n_f")
    try:
        y = np.asarray(y, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"y must be real numbers; got {y!r}") from None
    k = 0.5 * n_f
    sk = math.sqrt(k)
    from scipy import stats as _stats  # lazily: 2 s to import

    out = sk * _stats.gamma.pdf(k + sk * y, a=k)
    return float(out) if out.ndim == 0 else out


def unit_gaussian_pdf(y):
    """Zero-mean, unit-variance Gaussian pdf (``scipy.stats.norm.pdf``).

    Parameters
    ----------
    y : array_like
        Rescaled values (dimensionless).

    Returns
    -------
    ndarray or float
        exp(-y^2/2)/sqrt(2 pi).
    """
    try:
        y = np.asarray(y, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"y must be real numbers; got {y!r}") from None
    from scipy import stats as _stats  # lazily: 2 s to import

    out = _stats.norm.pdf(y)
    return float(out) if np.ndim(out) == 0 else out
