"""Tests for analysis/estimators.py (seeded, deterministic, fast).

Every statistical tolerance below is fixed from theory (exact values, known
asymptotic variances, or a stated number of reported standard errors), not
tuned to make a particular seed pass.
"""

import math

import numpy as np
import pytest
from scipy import integrate, stats
from scipy.signal import lfilter

from analysis.estimators import (
    SeriesTooShortError,
    a2_from_moments,
    block_count,
    block_length,
    blocked_jackknife,
    blocking,
    default_block_len,
    energy_statistics,
    gamma_same_moments,
    histogram_pdf,
    rescaled,
    rescaled_gamma_pdf,
    series_tau,
    tau_int,
    unit_gaussian_pdf,
)


# ---------------------------------------------------------------------------
# generators
# ---------------------------------------------------------------------------

def ar1(phi, n, rng, size=None):
    """Stationary Gaussian AR(1) with unit variance (axis 0 is time)."""
    shape = (n,) if size is None else (n,) + tuple(np.atleast_1d(size))
    e = rng.standard_normal(shape) * math.sqrt(1.0 - phi * phi)
    e[0] = rng.standard_normal(shape[1:])  # start in the stationary law
    return lfilter([1.0], [1.0, -phi], e, axis=0)


def tau_ar1(phi):
    return (1.0 + phi) / (2.0 * (1.0 - phi))


# ---------------------------------------------------------------------------
# 1. tau_int
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("phi", [0.0, 0.5, 0.9])
def test_tau_int_ar1(phi):
    rng = np.random.default_rng(1000 + int(100 * phi))
    x = ar1(phi, 2**17, rng)
    r = tau_int(x)
    exact = tau_ar1(phi)
    assert abs(r.tau - exact) < 3.0 * r.tau_err, (r, exact)
    assert r.reliable
    assert r.window >= 5.0 * r.tau  # Sokal's self-consistency condition
    assert r.tau_err == pytest.approx(math.sqrt(2 * (2 * r.window + 1) / x.size) * r.tau)


def test_tau_int_flags_short_series():
    # tau = 199.5 samples but only n = 2000 samples (n < 50 tau)
    rng = np.random.default_rng(11)
    r = tau_int(ar1(0.995, 2000, rng))
    assert not r.reliable


def test_tau_int_window_is_smallest():
    rng = np.random.default_rng(12)
    x = ar1(0.7, 5000, rng)
    r = tau_int(x, c=5.0)
    y = x - x.mean()
    rho = np.array([np.dot(y[: y.size - t], y[t:]) for t in range(r.window + 1)]) / np.dot(y, y)
    taus = 0.5 + np.concatenate(([0.0], np.cumsum(rho[1:])))
    assert taus[-1] == pytest.approx(r.tau, rel=1e-10)
    assert r.window >= 5.0 * taus[r.window]
    assert all(m < 5.0 * taus[m] for m in range(1, r.window))


# ---------------------------------------------------------------------------
# 2. blocking
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("phi,n", [(0.0, 2**18), (0.5, 2**18), (0.9, 2**18), (0.9, 250_001)])
def test_blocking_ar1_standard_error(phi, n):
    rng = np.random.default_rng(2000 + int(100 * phi) + n % 7)
    x = ar1(phi, n, rng)
    b = blocking(x)
    exact = math.sqrt(1.0 / n * (1.0 + phi) / (1.0 - phi))  # sigma^2 = 1
    assert abs(b.se / exact - 1.0) < 0.15, (b.se, exact, b.level)
    assert b.reliable
    assert b.n_blocks == b.n_blocks_curve[b.level]
    assert b.se == b.se_curve[b.level]
    assert b.se_err == pytest.approx(b.se / math.sqrt(2 * (b.n_blocks - 1)))
    # level 0 is the naive iid standard error
    assert b.se_curve[0] == pytest.approx(np.std(x, ddof=1) / math.sqrt(n))


def test_blocking_flags_insufficient_data():
    rng = np.random.default_rng(21)
    b = blocking(ar1(0.99, 2000, rng))  # tau ~ 100, only ~10 tau of data
    assert not b.reliable


# ---------------------------------------------------------------------------
# 3. blocked jackknife
# ---------------------------------------------------------------------------

def test_jackknife_exact_identities_block_len_1():
    rng = np.random.default_rng(31)
    x = rng.gamma(2.0, 1.5, size=500)
    # mean: jackknife error == std(ddof=1)/sqrt(n)
    r = blocked_jackknife(lambda m: m, x, block_len=1)
    assert r.value == pytest.approx(x.mean())
    assert r.err == pytest.approx(np.std(x, ddof=1) / math.sqrt(x.size), rel=1e-10)
    # plug-in variance: bias-corrected jackknife == unbiased variance
    r = blocked_jackknife(lambda m1, m2: m2 - m1 * m1, x, x * x, block_len=1)
    assert r.value == pytest.approx(np.var(x), rel=1e-12)
    assert r.bias_corrected == pytest.approx(np.var(x, ddof=1), rel=1e-10)


def test_jackknife_mean_equals_batch_means():
    rng = np.random.default_rng(32)
    x = ar1(0.8, 10_007, rng)
    L = 100
    r = blocked_jackknife(lambda m: m, x, block_len=L)
    B = x.size // L
    xb = x[x.size - B * L:].reshape(B, L).mean(axis=1)
    assert r.n_blocks == B and r.n_used == B * L
    assert r.err == pytest.approx(np.std(xb, ddof=1) / math.sqrt(B), rel=1e-10)
    assert r.value == pytest.approx(x.mean())


def test_jackknife_data_mode_matches_means_mode():
    rng = np.random.default_rng(33)
    x = 3.0 + ar1(0.6, 4000, rng)
    N = 10
    a = blocked_jackknife(lambda m1, m2: N * (m2 - m1**2) / m1**2, x, x * x, block_len=100)
    b = blocked_jackknife(lambda e: N * np.var(e) / np.mean(e) ** 2, x, block_len=100, mode="data")
    assert a.value == pytest.approx(b.value, rel=1e-10)
    assert a.err == pytest.approx(b.err, rel=1e-8)
    assert a.bias_corrected == pytest.approx(b.bias_corrected, rel=1e-8)


def test_jackknife_variance_iid_gamma():
    k, theta, n = 3.0, 2.0, 200_000
    rng = np.random.default_rng(34)
    x = rng.gamma(k, theta, size=n)
    r = blocked_jackknife(lambda m1, m2: m2 - m1 * m1, x, x * x)
    var = k * theta**2
    exact_err = math.sqrt(var**2 * (2.0 + 6.0 / k) / n)  # (mu4 - sigma^4)/n
    assert abs(r.err / exact_err - 1.0) < 0.10, (r.err, exact_err, r.block_len)
    assert abs(r.value - var) < 3.0 * r.err
    assert r.n_blocks >= 20


def test_jackknife_coverage_ar1_variance_ratio():
    """Scatter over independent replicas vs the mean reported error."""
    phi, n, R, mu = 0.9, 20_000, 100, 5.0
    rng = np.random.default_rng(35)
    X = mu + ar1(phi, n, rng, size=R)
    est, err = [], []
    for j in range(R):
        x = X[:, j]
        r = blocked_jackknife(lambda m1, m2: (m2 - m1**2) / m1**2, x, x * x)
        est.append(r.value)
        err.append(r.err)
    ratio = np.std(est, ddof=1) / np.mean(err)
    assert abs(ratio - 1.0) < 0.25, ratio


def test_jackknife_vector_valued_func():
    rng = np.random.default_rng(36)
    x = rng.normal(size=3000)
    r = blocked_jackknife(lambda m1, m2: np.array([m1, m2 - m1**2]), x, x * x, block_len=50)
    r0 = blocked_jackknife(lambda m1: m1, x, block_len=50)
    assert r.value.shape == (2,) and r.err.shape == (2,)
    assert r.err[0] == pytest.approx(r0.err)


def test_jackknife_of_series_side_by_side_equals_column_by_column():
    """A (n, k) series is k series of the same frames: the means mode gives func arrays of
    the k time averages, the same numbers as k separate 1-D series, and the default block
    length takes the largest tau_int over the columns."""
    rng = np.random.default_rng(37)
    X = np.column_stack([ar1(0.5, 4000, rng), ar1(0.9, 4000, rng), rng.normal(size=4000)])
    r = blocked_jackknife(lambda m: m[1] / (1.0 + m[0] ** 2), X)
    cols = blocked_jackknife(lambda a, b, c: b / (1.0 + a ** 2), X[:, 0], X[:, 1], X[:, 2])
    assert r.block_len == cols.block_len == default_block_len(X[:, 1])  # phi = 0.9 dominates
    assert r.value == pytest.approx(cols.value, rel=1e-14)
    assert r.err == pytest.approx(cols.err, rel=1e-12)
    d = blocked_jackknife(lambda k: np.mean(k[:, 1]), X, block_len=r.block_len, mode="data")
    m = blocked_jackknife(lambda m: m[1], X, block_len=r.block_len)
    assert d.err == pytest.approx(m.err, rel=1e-10)


# ---------------------------------------------------------------------------
# the one block-length rule

@pytest.mark.parametrize("phi", [0.0, 0.8, 0.95])
def test_every_error_bar_uses_the_one_block_rule(phi):
    """Blocks of 10 tau_int (at most 1000 blocks): block_length decides it, and the
    jackknife default, energy_statistics, a2_from_moments and histogram_pdf(errors="blocks")
    all get the block length it gives for the tau of their inputs."""
    rng = np.random.default_rng(40)
    n = 20000
    x = ar1(phi, n, rng)
    tau = series_tau(x)
    expected = max(math.ceil(10 * tau), math.ceil(n / 1000))
    assert block_length(tau, n) == expected == default_block_len(x)
    assert blocked_jackknife(lambda m: m, x).block_len == expected
    # for a strongly correlated series the rule is 10 tau_int, near the exact AR(1) value
    if phi > 0.5:
        assert expected == math.ceil(10 * tau)
        assert tau == pytest.approx((1 + phi) / (2 * (1 - phi)), rel=0.25)
    E = 100.0 + 10.0 * x
    D2 = (E - E.mean()) ** 2
    tau_E = max(tau_int(E).tau, series_tau(D2))
    assert energy_statistics(E, 50, 2)["block_len"] == block_length(tau_E, n)
    m2, m4 = 50.0 + x, 300.0 + 3.0 * x * x
    assert default_block_len(m2, m4) == block_length(max(series_tau(m2), series_tau(m4)), n)
    h = histogram_pdf(x, bins=10, errors="blocks")
    B = block_length(h.tau, n)
    nb = n // B
    occ = np.stack([np.histogram(x[n - nb * B:][i * B:(i + 1) * B], bins=h.edges)[0]
                    for i in range(nb)]) / (B * np.diff(h.edges))
    np.testing.assert_allclose(h.err, occ.std(axis=0, ddof=1) / math.sqrt(nb), rtol=1e-10)


def test_block_rule_floor_and_too_few_blocks():
    """tau below 1/2 counts as 1/2 (blocks of >= 5 samples); fewer than 20 blocks is a
    SeriesTooShortError asking for 20 blocks."""
    assert block_length(0.1, 100) == 5 and block_length(3.2, 100) == 32
    assert block_length(1.0, 10**6) == 1000       # at most 1000 blocks
    assert block_count(100, 5) == 20
    with pytest.raises(SeriesTooShortError, match="only 19 blocks") as exc:
        block_count(99, 5, "x")
    assert exc.value.n == 99 and exc.value.n_needed == 100
    with pytest.raises(SeriesTooShortError):
        energy_statistics(np.random.default_rng(1).gamma(50, 1, size=60), 50, 2)
    for bad in (float("nan"), "1", None):
        with pytest.raises(ValueError, match="^tau must be"):
            block_length(bad, 100)


# ---------------------------------------------------------------------------
# 4. energy statistics
# ---------------------------------------------------------------------------

def test_energy_statistics_iid_gamma():
    N, d, T, n = 30, 3, 1.7, 100_000
    k = N * d / 2.0  # ideal gas at equilibrium: E ~ Gamma(N d / 2, T)
    rng = np.random.default_rng(41)
    E = rng.gamma(k, T, size=n)
    s = energy_statistics(E, N, d, dt=0.01)
    checks = {
        "mean_E": k * T,
        "var_E": k * T**2,
        "sigma_E2": N / k,
        "N_f": 2.0 * k,
        "T_E": T,
        "T_g": T,  # dof defaults to N d = 2k
        "skewness": 2.0 / math.sqrt(k),
        "excess_kurtosis": 6.0 / k,
    }
    for key, exact in checks.items():
        assert abs(s[key] - exact) < 3.0 * s[key + "_err"], (key, s[key], s[key + "_err"], exact)
    # errors agree with the exact iid values (data are iid here)
    assert s["mean_E_err"] == pytest.approx(math.sqrt(k * T**2 / n), rel=0.10)
    assert s["var_E_err"] == pytest.approx(math.sqrt((k * T**2) ** 2 * (2 + 6 / k) / n), rel=0.10)
    assert s["T_g_err"] == pytest.approx(2.0 * s["mean_E_err"] / (N * d))
    assert s["tau_int"] == pytest.approx(0.5, abs=3 * s["tau_int_err"])
    assert s["tau_int_time"] == pytest.approx(0.01 * s["tau_int"])
    assert s["n_samples"] == n
    assert s["n_eff"] == pytest.approx(n / (2 * s["tau_int"]))
    assert s["n_blocks"] >= 20 and s["block_len"] * s["n_blocks"] <= n
    assert s["sigma_E2"] == pytest.approx(2.0 * N / s["N_f"])
    # homogeneous gas: (N - 1) d degrees of freedom
    s2 = energy_statistics(E, N, d, dof=(N - 1) * d)
    assert s2["T_g"] == pytest.approx(2.0 * E.mean() / ((N - 1) * d))


def test_energy_statistics_correlated_ideal_gas():
    """E = sum of squares of OU velocities: exact gamma marginal, known tau."""
    N, d, T, phi, n = 20, 2, 0.8, 0.9, 50_000
    f = N * d
    rng = np.random.default_rng(42)
    v = math.sqrt(T) * ar1(phi, n, rng, size=f)
    E = 0.5 * np.sum(v * v, axis=1)
    s = energy_statistics(E, N, d)
    tau_exact = (1 + phi**2) / (2 * (1 - phi**2))  # rho_E(t) = phi^(2t)
    assert abs(s["tau_int"] - tau_exact) < 3 * s["tau_int_err"]
    for key, exact in {"N_f": f, "T_E": T, "sigma_E2": 2.0 / d, "mean_E": f * T / 2}.items():
        assert abs(s[key] - exact) < 3.0 * s[key + "_err"], (key, s[key], s[key + "_err"], exact)
    # correlated error of the mean: Var(<E>) = 2 tau Var(E) / n (asymptotic)
    exact_mean_err = math.sqrt(2 * tau_exact * f * T**2 / 2 / n)
    assert s["mean_E_err"] == pytest.approx(exact_mean_err, rel=0.15)


# ---------------------------------------------------------------------------
# 5. a2
# ---------------------------------------------------------------------------

def frame_moments(c):
    """c: (frames, N, d) -> per-frame sums of |c|^2 and |c|^4."""
    c2 = np.sum(c * c, axis=2)
    return c2.sum(axis=1), (c2 * c2).sum(axis=1)


@pytest.mark.parametrize("d", [2, 3])
def test_a2_maxwellian_is_zero(d):
    frames, N = 2000, 200
    rng = np.random.default_rng(50 + d)
    v = rng.normal(0.0, 1.3, size=(frames, N, d))
    c = v - v.mean(axis=1, keepdims=True)  # peculiar velocities (still Gaussian)
    a2, err = a2_from_moments(*frame_moments(c), N, d)
    assert abs(a2) < 3.0 * err, (a2, err)
    # delta-method iid error for chi^2_d moments: Var(a2) = K_d / (frames N)
    K = (d + 4) * (d + 6) / (d * (d + 2)) - 1 - 8 / d
    assert err == pytest.approx(math.sqrt(K / (frames * N)), rel=0.15)


@pytest.mark.parametrize("d", [2, 3])
def test_a2_scale_mixture_exact(d):
    # v = s g, g standard Gaussian d-vector, s^2 in {1, 2} with prob 1/2:
    # a2 = <s^4>/<s^2>^2 - 1 = 2.5/2.25 - 1 = 1/9 in every dimension
    frames, N = 2000, 200
    rng = np.random.default_rng(60 + d)
    s = np.sqrt(rng.choice([1.0, 2.0], size=(frames, N, 1)))
    c = s * rng.standard_normal((frames, N, d))
    a2, err = a2_from_moments(*frame_moments(c), N, d)
    assert abs(a2 - 1.0 / 9.0) < 3.0 * err, (a2, err)
    assert err < 0.02  # the test is able to distinguish 1/9 from 0


def test_a2_correlated_maxwellian():
    frames, N, d, phi = 10_000, 50, 3, 0.9
    rng = np.random.default_rng(70)
    c = ar1(phi, frames, rng, size=(N, d))
    a2, err = a2_from_moments(*frame_moments(c), N, d)
    assert abs(a2) < 3.0 * err
    K = (d + 4) * (d + 6) / (d * (d + 2)) - 1 - 8 / d
    assert err > 1.5 * math.sqrt(K / (frames * N))  # correlation inflates the error


def test_a2_formula_matches_paper_definition():
    # paper: a2 = 4/(d(d+2)) [<c~^4> - d(d+2)/4], c~ = c / sqrt(2T), T = <c^2>/d
    rng = np.random.default_rng(80)
    d, N = 3, 1000
    c = rng.laplace(size=(1, N, d)).repeat(20, axis=0)  # 20 identical frames
    T = np.mean(np.sum(c[0] ** 2, axis=1)) / d
    ct4 = np.mean(np.sum(c[0] ** 2, axis=1) ** 2) / (2 * T) ** 2
    paper = 4.0 / (d * (d + 2)) * (ct4 - d * (d + 2) / 4.0)
    a2, _ = a2_from_moments(*frame_moments(c), N, d, block_len=1)
    assert a2 == pytest.approx(paper, rel=1e-12)


# ---------------------------------------------------------------------------
# 6. pdf helpers
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("n_f", [3.0, 20.0, 1759.0])
def test_rescaled_gamma_pdf_moments(n_f):
    lo = -math.sqrt(n_f / 2.0)
    f = lambda y: rescaled_gamma_pdf(y, n_f)  # noqa: E731
    m0 = integrate.quad(f, lo, np.inf, limit=200)[0]
    m1 = integrate.quad(lambda y: y * f(y), lo, np.inf, limit=200)[0]
    m2 = integrate.quad(lambda y: y * y * f(y), lo, np.inf, limit=200)[0]
    assert m0 == pytest.approx(1.0, abs=1e-7)
    assert m1 == pytest.approx(0.0, abs=1e-7)
    assert m2 == pytest.approx(1.0, abs=1e-6)
    assert rescaled_gamma_pdf(lo - 0.1, n_f) == 0.0


def test_rescaled_gamma_consistent_with_gamma_same_moments():
    mean, var = 150.0, 34.0
    g = gamma_same_moments(mean, var)
    assert g.mean() == pytest.approx(mean) and g.var() == pytest.approx(var)
    n_f = 2 * mean**2 / var
    y = np.linspace(-3, 4, 15)
    sd = math.sqrt(var)
    np.testing.assert_allclose(rescaled_gamma_pdf(y, n_f), sd * g.pdf(mean + sd * y), rtol=1e-10)
    # large n_f -> unit Gaussian
    np.testing.assert_allclose(rescaled_gamma_pdf(y, 1e8), unit_gaussian_pdf(y), atol=1e-4)
    assert unit_gaussian_pdf(0.0) == pytest.approx(1 / math.sqrt(2 * math.pi))


def test_rescaled():
    rng = np.random.default_rng(90)
    y = rescaled(rng.gamma(4.0, 2.0, size=1000))
    assert y.mean() == pytest.approx(0.0, abs=1e-12)
    assert y.std() == pytest.approx(1.0, rel=1e-12)


def test_histogram_pdf_iid_chi2():
    rng = np.random.default_rng(91)
    n = 100_000
    x = rng.standard_normal(n)
    edges = np.linspace(-4, 4, 41)
    h = histogram_pdf(x, bins=edges, tau=0.5)
    exact = np.diff(stats.norm.cdf(edges)) / np.diff(edges)
    ok = h.err > 0
    chi2 = np.sum(((h.density - exact)[ok] / h.err[ok]) ** 2)
    dof = int(ok.sum())
    assert stats.chi2.ppf(0.001, dof) < chi2 < stats.chi2.ppf(0.999, dof), (chi2, dof)
    np.testing.assert_allclose(h.centres, 0.5 * (edges[1:] + edges[:-1]))
    # default tau ~ 1/2 for iid data, so the inflation factor is ~1
    h2 = histogram_pdf(x, bins=edges)
    np.testing.assert_allclose(h2.err, h.err, rtol=0.05)
    np.testing.assert_allclose(np.sum(h.density * np.diff(edges)), np.mean(np.abs(x) <= 4))


def test_histogram_pdf_tau_inflation_formula():
    rng = np.random.default_rng(93)
    x = ar1(0.8, 5000, rng)
    h = histogram_pdf(x, bins=20)
    counts, _ = np.histogram(x, bins=h.edges)
    p = counts / x.size
    w = np.diff(h.edges)
    expected = np.sqrt(x.size * p * (1 - p)) / (x.size * w) * math.sqrt(2 * tau_int(x).tau)
    np.testing.assert_allclose(h.err, expected, rtol=1e-12)


@pytest.mark.parametrize("phi", [0.5, 0.9])
def test_histogram_pdf_error_bars_correlated(phi):
    """Scatter of the density over replicas vs the reported error bars.

    Compared as variances, sqrt(mean_bins(scatter^2 / mean_replicas(err^2))),
    over bins with >= 100 expected counts, so that the Jensen bias of
    mean(err) for sparse bins does not enter.
    """
    R, n = 50, 20_000
    rng = np.random.default_rng(92 + int(10 * phi))
    X = ar1(phi, n, rng, size=R)
    edges = np.linspace(-4, 4, 33)
    ok = n * np.diff(stats.norm.cdf(edges)) >= 100
    res = {m: [histogram_pdf(X[:, j], bins=edges, errors=m) for j in range(R)]
           for m in ("tau", "blocks")}
    dens = np.array([h.density for h in res["tau"]])
    scatter2 = dens.var(axis=0, ddof=1)
    for m, hs in res.items():
        err2 = np.mean([h.err ** 2 for h in hs], axis=0)
        ratio = math.sqrt(np.mean(scatter2[ok] / err2[ok]))
        if m == "tau":
            # Gaussian AR(1), phi > 0: true scatter <= sqrt(2 tau) * iid error
            # (Gebelein); without the inflation phi = 0.9 would give ~1.5 here
            assert ratio < 1.1, ratio
        else:
            assert abs(ratio - 1.0) < 0.15, ratio


# ---------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------

_GOOD = np.random.default_rng(0).gamma(5.0, 1.0, size=400)
_NAN = _GOOD.copy()
_NAN[7] = np.nan


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda: tau_int(np.ones((20, 3))), r"^x must be 1-D"),
        (lambda: tau_int(np.arange(5.0)), r"^x is too short"),
        (lambda: tau_int(_NAN), r"^x contains 1 non-finite"),
        (lambda: tau_int(np.ones(100)), r"^x has zero variance"),
        (lambda: tau_int(_GOOD, c=-1.0), r"^c must be"),
        (lambda: blocking(np.arange(10.0)), r"^x is too short"),
        (lambda: blocked_jackknife(lambda m: m, _GOOD, block_len=50), r"block_len=50"),
        (lambda: blocked_jackknife(lambda m: m, _GOOD, block_len=0), r"^block_len must be"),
        (lambda: blocked_jackknife(lambda m: m, _GOOD, _GOOD[:-1]), r"^series\[1\] has length"),
        (lambda: blocked_jackknife(lambda m: m, _GOOD, mode="x"), r"^mode must be"),
        (lambda: blocked_jackknife(3.0, _GOOD), r"^func must be callable"),
        (lambda: blocked_jackknife(lambda m: m), r"^series: at least one"),
        (lambda: energy_statistics(_NAN, 10, 2), r"^E contains"),
        (lambda: energy_statistics(_GOOD.reshape(20, 20), 10, 2), r"^E must be 1-D"),
        (lambda: energy_statistics(_GOOD[:100], 10, 2, block_len=10), r"^E is too short"),
        (lambda: energy_statistics(-_GOOD, 10, 2), r"^E must have a positive mean"),
        (lambda: energy_statistics(_GOOD, 0, 2), r"^N must be"),
        (lambda: energy_statistics(_GOOD, 10, 1.5), r"^d must be"),
        (lambda: energy_statistics(_GOOD, 10, 2, dof=-3), r"^dof must be"),
        (lambda: energy_statistics(_GOOD, 10, 2, dt=0.0), r"^dt must be"),
        (lambda: a2_from_moments(_GOOD, _GOOD[:-1], 10, 2), r"^m4 has length"),
        (lambda: a2_from_moments(_GOOD, _GOOD, 0, 2), r"^N must be"),
        (lambda: a2_from_moments(_GOOD, _GOOD, 10, 0), r"^d must be"),
        (lambda: a2_from_moments(-_GOOD, _GOOD, 10, 2), r"^m2 must be >= 0"),
        (lambda: a2_from_moments(_GOOD[:30], _GOOD[:30], 10, 2, block_len=5), r"^m2 is too short"),
        (lambda: histogram_pdf(_GOOD, bins=0), r"^bins must be"),
        (lambda: histogram_pdf(_GOOD, bins=[1.0, 0.5]), r"^bins must be"),
        (lambda: histogram_pdf(_GOOD, range=(2.0, 1.0)), r"^range must be"),
        (lambda: histogram_pdf(_GOOD, tau=-1.0), r"^tau must be"),
        (lambda: histogram_pdf(_GOOD, errors="poisson"), r"^errors must be"),
        (lambda: rescaled(np.ones(10)), r"^x is constant"),
        (lambda: gamma_same_moments(-1.0, 1.0), r"^mean must be"),
        (lambda: gamma_same_moments(1.0, 0.0), r"^var must be"),
        (lambda: rescaled_gamma_pdf(0.0, 0.0), r"^n_f must be"),
        (lambda: rescaled_gamma_pdf(0.0, float("nan")), r"^n_f must be"),
    ],
)
def test_validation_errors_name_parameter(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_gamma_pdf_is_the_gamma_density():
    """estimators.gamma_pdf against scipy.stats.gamma (its light-import replacement in the
    vibrated analysis), 0 at and below 0, and a density (integrates to 1)."""
    from scipy import stats

    from analysis.estimators import gamma_pdf

    x = np.linspace(-1.0, 3000.0, 20001)
    for k, theta in ((500.0, 1.3), (2.5, 0.7), (0.7, 2.0), (1.0, 5.0)):
        want = stats.gamma(a=k, scale=theta).pdf(x)
        np.testing.assert_allclose(gamma_pdf(x, k, theta), want, rtol=1e-12,
                                   atol=1e-300)
    assert gamma_pdf(np.array([-1.0, 0.0]), 2.0, 1.0).tolist() == [0.0, 0.0]
    y = gamma_pdf(x, 500.0, 1.3)
    assert float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x))) == pytest.approx(1.0, rel=1e-9)
    with pytest.raises(ValueError, match="shape"):
        gamma_pdf(x, 0.0, 1.0)
