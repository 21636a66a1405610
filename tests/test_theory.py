"""Tests of analysis/theory.py (Visco et al. 2006 closed forms and docs/theory.md).

Independent checks (energy balances, cumulants) are computed here by direct
quadrature, without calling the library formula under test.
"""

import math

import numpy as np
import pytest
from scipy import integrate, optimize, special, stats

from analysis import theory as th

DIMS = (2, 3)
INV_SQRT2 = 1.0 / math.sqrt(2.0)


# ---------------------------------------------------------------- a2, b, sigma_E^2

A2_CLOSURES = {
    "stochastic": lambda a, d: th.a2_stochastic(a, d),
    "gaussian": lambda a, d: th.a2_gaussian(a, d),
    "gaussian_printed": lambda a, d: th.a2_gaussian(a, d, variant="printed"),
    "hcs": lambda a, d: th.a2_hcs(a, d),
}


@pytest.mark.parametrize("d", DIMS)
def test_b_brey_elastic(d):
    assert th.b_brey(1.0, d) == pytest.approx(-(1 + d) / (2 * d), rel=1e-14)


@pytest.mark.parametrize("d", DIMS)
def test_b_brey_inv_sqrt2(d):
    assert th.b_brey(INV_SQRT2, d) == pytest.approx(-0.5, rel=1e-13)


@pytest.mark.parametrize("d", DIMS)
@pytest.mark.parametrize("variant", ["corrected", "printed"])
def test_sigma2_brey_limits(d, variant):
    assert th.sigma_E2_brey(1.0, d, variant=variant) == pytest.approx(0.0, abs=1e-13)
    # continuous approach to 0
    s = th.sigma_E2_brey(np.array([1 - 1e-3, 1 - 1e-5]), d, variant=variant)
    assert abs(s[1]) < abs(s[0]) < 1e-1
    # printed normalisation S = Var(E)/(N T^2): d/2 at 1/sqrt 2 (docs/theory.md §H6, §C7);
    # eq. (eq:sigmae) normalisation: (2/d)^2 S = 2/d, the uncorrelated Maxwellian value
    assert th.sigma_E2_brey(INV_SQRT2, d, variant=variant, normalisation="printed") == \
        pytest.approx(d / 2, rel=1e-13)
    assert th.sigma_E2_brey(INV_SQRT2, d, variant=variant) == pytest.approx(2 / d, rel=1e-13)
    with pytest.raises(ValueError, match="normalisation"):
        th.sigma_E2_brey(0.5, d, normalisation="other")


def test_sigma2_brey_correction4_values():
    assert round(th.sigma_E2_brey(0.5, 2), 3) == 1.512
    assert round(th.sigma_E2_brey(0.5, 2, variant="printed"), 3) == 1.588


@pytest.mark.parametrize("d", DIMS)
@pytest.mark.parametrize("name", list(A2_CLOSURES))
def test_a2_zero_and_sign_change_at_inv_sqrt2(name, d):
    f = A2_CLOSURES[name]
    assert f(INV_SQRT2, d) == pytest.approx(0.0, abs=1e-15)
    assert f(INV_SQRT2 - 1e-3, d) > 0 > f(INV_SQRT2 + 1e-3, d)


@pytest.mark.parametrize("d", DIMS)
@pytest.mark.parametrize("name,factor", [("stochastic", 1.0), ("gaussian", 1.0), ("hcs", 1.0),
                                         ("gaussian_printed", 2.0)])
def test_a2_elastic_slope(name, factor, d):
    # a2 ~ -factor (1-alpha)/(2(d-1)); relative correction is O(1-alpha)
    f = A2_CLOSURES[name]
    for eps in (1e-4, 1e-6):
        ratio = f(1.0 - eps, d) / (-factor * eps / (2 * (d - 1)))
        assert ratio == pytest.approx(1.0, abs=20 * eps)


def test_a2_vectorised():
    al = np.linspace(0.1, 1.0, 7)
    for f in A2_CLOSURES.values():
        v = f(al, 2)
        assert v.shape == al.shape
        assert np.allclose(v, [f(float(a), 2) for a in al], rtol=1e-15, atol=0)


@pytest.mark.parametrize("d", DIMS)
def test_sigma2_uncorrelated(d):
    a = np.array([0.3, 0.5, 0.9])
    a2 = th.a2_stochastic(a, d)
    assert np.allclose(th.sigma_E2_uncorrelated(a, d), (2 / d) * (1 + (d + 2) * a2 / 2), rtol=1e-15)
    assert th.sigma_E2_uncorrelated(INV_SQRT2, d) == pytest.approx(2 / d, rel=1e-14)
    assert th.sigma_E2_uncorrelated(0.5, d, thermostat="gaussian", variant="printed") == pytest.approx(
        (2 / d) * (1 + (d + 2) * th.a2_gaussian(0.5, d, variant="printed") / 2), rel=1e-15)


# ---------------------------------------------------------------- kinetic constants


def test_solid_angle_and_beta():
    assert th.solid_angle(2) == pytest.approx(2 * math.pi, rel=1e-15)
    assert th.solid_angle(3) == pytest.approx(4 * math.pi, rel=1e-15)
    assert th.collision_kernel_beta(2) == pytest.approx(2.0, rel=1e-15)
    assert th.collision_kernel_beta(3) == pytest.approx(math.pi, rel=1e-15)
    # direct hemisphere quadratures of g_hat . s_hat
    b2 = integrate.quad(np.cos, -math.pi / 2, math.pi / 2)[0]
    b3 = 2 * math.pi * integrate.quad(lambda t: math.cos(t) * math.sin(t), 0, math.pi / 2)[0]
    assert th.collision_kernel_beta(2) == pytest.approx(b2, rel=1e-13)
    assert th.collision_kernel_beta(3) == pytest.approx(b3, rel=1e-13)


def test_collision_frequency_closed_forms():
    T, n, s = 1.7, 0.05, 1.3
    assert th.collision_frequency(T, n, 2, sigma=s) == pytest.approx(2 * n * s * math.sqrt(math.pi * T), rel=1e-14)
    assert th.collision_frequency(T, n, 3, sigma=s) == pytest.approx(
        4 * math.sqrt(math.pi) * n * s**2 * math.sqrt(T), rel=1e-14)


# ---- independent quadratures for the energy balances (test-side only)

SURFACE = {2: 2 * math.pi, 3: 4 * math.pi}


def _hemi_cos_power(k, d):
    if d == 2:
        return integrate.quad(lambda t: math.cos(t) ** k, -math.pi / 2, math.pi / 2, epsabs=0, epsrel=1e-13)[0]
    return 2 * math.pi * integrate.quad(lambda t: math.cos(t) ** k * math.sin(t), 0, math.pi / 2,
                                        epsabs=0, epsrel=1e-13)[0]


def _maxwell_g_moment(k, T, d):
    """<|g|^k>: g = v1 - v2 is Gaussian with variance 2T per component (r = 2 sqrt(T) u)."""
    def integrand(u):
        return SURFACE[d] * u ** (d - 1 + k) * math.pi ** (-d / 2) * math.exp(-u * u)
    return (2 * math.sqrt(T)) ** k * integrate.quad(integrand, 0, np.inf, epsabs=0, epsrel=1e-13)[0]


def _loss_per_particle(T, alpha, d, n, sigma, g3_factor=1.0):
    """(1-alpha^2)/8 n sigma^{d-1} <|g|^3> int_hemisphere cos^3: collisional energy loss per particle."""
    return (1 - alpha**2) / 8 * n * sigma ** (d - 1) * _maxwell_g_moment(3, T, d) * _hemi_cos_power(3, d) * g3_factor


def _sonine_g3_ratio(a2, d, T=0.8):
    """<|g|^3>_{Sonine a2} / <|g|^3>_{Maxwell}, pair density f(v1) f(v2) integrated exactly.

    v1 = V + g/2, v2 = V - g/2; f = Maxwell (1 + a2 S2(v^2/(2T))). The V integral is
    Gaussian x polynomial (degree 8), done exactly by Gauss-Hermite; g along x by isotropy.
    """
    x, w = np.polynomial.hermite.hermgauss(12)
    grids = np.meshgrid(*([x] * d), indexing="ij")
    V = np.stack([g.ravel() for g in grids], axis=1) * math.sqrt(T)
    W = np.prod(np.meshgrid(*([w] * d), indexing="ij"), axis=0).ravel() * T ** (d / 2)

    def S2(c2):
        return 0.5 * c2**2 - 0.5 * (d + 2) * c2 + d * (d + 2) / 8

    def F(r):
        g = np.zeros(d)
        g[0] = r
        c1 = np.sum((V + g / 2) ** 2, axis=1) / (2 * T)
        c2 = np.sum((V - g / 2) ** 2, axis=1) / (2 * T)
        poly = (1 + a2 * S2(c1)) * (1 + a2 * S2(c2))
        # exp(-(|v1|^2+|v2|^2)/(2T)) = exp(-V^2/T) exp(-r^2/(4T)); exp(-V^2/T) is the Hermite weight
        return (2 * math.pi * T) ** (-d) * math.exp(-r * r / (4 * T)) * np.sum(W * poly)

    def moment(k):
        return integrate.quad(lambda r: SURFACE[d] * r ** (d - 1 + k) * F(r), 0, np.inf, epsabs=0, epsrel=1e-13)[0]

    norm = moment(0)
    assert norm == pytest.approx(1.0, rel=1e-11)
    return moment(3) / _maxwell_g_moment(3, T, d)


@pytest.mark.parametrize("d", DIMS)
def test_sonine_cooling_factor_linear_coefficient(d):
    # ratio is exactly quadratic in a2: the symmetric difference gives the linear coefficient
    h = 0.1
    rp, rm = _sonine_g3_ratio(h, d), _sonine_g3_ratio(-h, d)
    c1 = (rp - rm) / (2 * h)
    c2 = (rp + rm - 2) / (2 * h * h)
    assert c1 == pytest.approx(3 / 16, rel=1e-10)
    # the a2^2 term neglected by the (1 + 3 a2/16) closure (documented in theory.cooling_rate)
    assert c2 == pytest.approx(9 / 1024, rel=1e-8)


@pytest.mark.parametrize("d", DIMS)
def test_cooling_rate_matches_quadrature(d):
    T, alpha, n, s = 2.3, 0.6, 0.04, 1.2
    loss = _loss_per_particle(T, alpha, d, n, s)
    assert 0.5 * d * th.cooling_rate(T, alpha, d, n, sigma=s) * T == pytest.approx(loss, rel=1e-11)
    a2 = 0.05
    assert th.cooling_rate(T, alpha, d, n, sigma=s, a2=a2) == pytest.approx(
        th.cooling_rate(T, alpha, d, n, sigma=s) * (1 + 3 * a2 / 16), rel=1e-14)


@pytest.mark.parametrize("d", DIMS)
@pytest.mark.parametrize("alpha", [0.2, 0.5, 0.9])
def test_temperature_stochastic_energy_balance(alpha, d):
    xi2, n, s = 1.0, 0.04, 1.1
    # injection d xi0^2/2 per particle = collisional loss
    T_maxw = optimize.brentq(lambda T: 0.5 * d * xi2 - _loss_per_particle(T, alpha, d, n, s), 1e-6, 1e6,
                             xtol=1e-14, rtol=1e-14)
    assert th.temperature_stochastic(xi2, alpha, d, n, sigma=s, sonine=False) == pytest.approx(T_maxw, rel=1e-10)
    a2 = th.a2_stochastic(alpha, d)
    c1 = 3 / 16  # verified by quadrature in test_sonine_cooling_factor_linear_coefficient
    T_son = optimize.brentq(lambda T: 0.5 * d * xi2 - _loss_per_particle(T, alpha, d, n, s, 1 + c1 * a2),
                            1e-6, 1e6, xtol=1e-14, rtol=1e-14)
    assert th.temperature_stochastic(xi2, alpha, d, n, sigma=s) == pytest.approx(T_son, rel=1e-10)


@pytest.mark.parametrize("d", DIMS)
@pytest.mark.parametrize("alpha", [0.2, 0.5, 0.9])
def test_temperature_gaussian_energy_balance(alpha, d):
    gamma, n, s = 0.3, 0.05, 0.9
    # injection 2 gamma E per particle = gamma d T
    T_maxw = optimize.brentq(lambda T: gamma * d * T - _loss_per_particle(T, alpha, d, n, s), 1e-8, 1e8,
                             xtol=1e-14, rtol=1e-14)
    assert th.temperature_gaussian(gamma, alpha, d, n, sigma=s, sonine=False) == pytest.approx(T_maxw, rel=1e-10)
    for variant in ("corrected", "printed"):
        a2 = th.a2_gaussian(alpha, d, variant=variant)
        T_son = optimize.brentq(lambda T: gamma * d * T - _loss_per_particle(T, alpha, d, n, s, 1 + 3 * a2 / 16),
                                1e-8, 1e8, xtol=1e-14, rtol=1e-14)
        assert th.temperature_gaussian(gamma, alpha, d, n, sigma=s, variant=variant) == pytest.approx(T_son, rel=1e-10)


def test_temperature_vectorised_and_report_value():
    al = np.array([0.3, 0.5, 0.8])
    T = th.temperature_stochastic(1.0, al, 2, 0.04)
    assert np.allclose(T, [th.temperature_stochastic(1.0, a, 2, 0.04) for a in al], rtol=1e-15)
    # closed form at xi2 = 1, alpha = 0.5, d = 2, n = 0.04
    base = (2 * math.sqrt(math.pi) / (0.75 * 2 * math.pi * 0.04)) ** (2 / 3)
    assert th.temperature_stochastic(1.0, 0.5, 2, 0.04, sonine=False) == pytest.approx(base, rel=1e-14)


# ---------------------------------------------------------------- uncorrelated characteristic function


@pytest.mark.parametrize("d", DIMS)
@pytest.mark.parametrize("thermostat", ["stochastic", "gaussian"])
def test_charfun_uncorrelated_cumulants(d, thermostat):
    N, T, alpha = 40, 1.7, 0.3
    h = 1e-4 / T

    def logP(k):
        return np.log(th.characteristic_function_uncorrelated(k, N, T, alpha, d, thermostat=thermostat))

    lp, lm = logP(h), logP(-h)
    k1 = np.imag(lp - lm) / (2 * h)
    k2 = -np.real(lp + lm) / h**2
    a2 = th.a2_stochastic(alpha, d) if thermostat == "stochastic" else th.a2_gaussian(alpha, d)
    # truncation errors ~ kappa3 h^2/6 and kappa4 h^2/12, far below 1e-7 relative
    assert k1 == pytest.approx(0.5 * d * N * T, rel=1e-7)
    assert k2 == pytest.approx(0.5 * d * N * T**2 * (1 + 0.5 * (d + 2) * a2), rel=1e-7)
    assert th.characteristic_function_uncorrelated(0.0, N, T, alpha, d) == pytest.approx(1.0)


def test_charfun_uncorrelated_is_pdf_of_sonine_energy():
    # one particle, d = 2: density of e = T x, x ~ gamma(1)(1 + a2 S2(x)); compare at one k by quadrature
    T, alpha, d, k = 1.3, 0.2, 2, 0.7
    a2 = th.a2_stochastic(alpha, d)

    def dens(x):
        return math.exp(-x) * (1 + a2 * (0.5 * x * x - 0.5 * (d + 2) * x + d * (d + 2) / 8))

    re = integrate.quad(lambda x: math.cos(k * T * x) * dens(x), 0, np.inf, epsabs=1e-14)[0]
    im = integrate.quad(lambda x: math.sin(k * T * x) * dens(x), 0, np.inf, epsabs=1e-14)[0]
    assert th.characteristic_function_uncorrelated(k, 1, T, alpha, d) == pytest.approx(re + 1j * im, rel=1e-10)


# ---------------------------------------------------------------- a(alpha), profile, closed forms


def test_a_profile_check_values():
    assert float(f"{th.a_profile(0.90, 2):.4g}") == 2.163e-2
    assert float(f"{th.a_profile(0.95, 2):.4g}") == 1.034e-2
    assert float(f"{th.a_profile(0.99, 2):.4g}") == 1.986e-3


def test_a_profile_quasi_elastic():
    # docs/theory.md §V3: a/[pi(1-alpha^2)/32] - 1 is 1.6 % at 0.99, 16 % at 0.9 (rounded)
    for alpha, digits, value in ((0.99, 1, 1.6), (0.9, 0, 16.0)):
        approx = math.pi * (1 - alpha**2) / 32
        assert round(100 * (th.a_profile(alpha, 2) / approx - 1), digits) == value
    eps = 1e-6
    assert th.a_profile(1 - eps, 2) / (math.pi * (1 - (1 - eps) ** 2) / 32) == pytest.approx(1.0, abs=1e-4)
    assert th.a_profile(1.0, 2) == 0.0


@pytest.mark.parametrize("d", DIMS)
def test_transport_elastic_limits(d):
    tc = th.transport_coefficients(1.0, d)
    assert tc.kappa_star == pytest.approx(1.0, rel=1e-14)
    assert tc.mu_star == 0.0
    tc = th.transport_coefficients(1 - 1e-7, d)
    assert tc.kappa_star == pytest.approx(1.0, abs=1e-5)
    assert tc.mu_star == pytest.approx(0.0, abs=1e-5)
    al = np.array([0.5, 0.8, 1.0])
    assert np.asarray(th.transport_coefficients(al, d).mu_star).shape == (3,)


def test_a_profile_d3_prefactor():
    tc = th.transport_coefficients(0.8, 3)
    assert th.a_profile(0.8, 3) == pytest.approx(128 * tc.zeta_star / (125 * math.pi * (tc.kappa_star - tc.mu_star)),
                                                 rel=1e-14)


def test_ell_constants():
    assert th.ell_scale_constant(2) == pytest.approx(2 * math.sqrt(2), rel=1e-15)
    assert th.ell_scale_constant(3) == pytest.approx(math.sqrt(2) * math.pi, rel=1e-15)
    assert th.ell_max(500, 10.0, 3, sigma=1.2) == pytest.approx(math.sqrt(2) * math.pi * 1.44 * 5.0, rel=1e-14)


def test_theory_md_example_profiles_figure():
    lm = th.ell_max(1000, 100.0, 2)
    X = math.sqrt(th.a_profile(0.99, 2)) * lm
    assert round(lm, 2) == 28.28
    assert round(X, 3) == 1.260
    assert round(th.nf_over_Nd(X), 3) == 0.846
    assert round(th.te_over_t0(X), 3) == 0.562
    assert round(th.tg_over_t0(X), 3) == 0.475


@pytest.mark.parametrize("d", DIMS)
def test_temperature_profile_shape(d):
    alpha, lm, T0 = 0.95, 12.0, 2.0
    a = th.a_profile(alpha, d)
    ell = np.linspace(0, lm, 7)
    T = th.temperature_profile(ell, T0, alpha, lm, d)
    assert T[0] == pytest.approx(T0, rel=1e-14)
    assert np.allclose(T, T0 * (np.cosh(math.sqrt(a) * (lm - ell)) / np.cosh(math.sqrt(a) * lm)) ** 2, rtol=1e-13)
    # d^2 sqrt(T)/d ell^2 = a sqrt(T), zero slope at ell_m (finite differences)
    hh = 1e-3
    l0 = 5.0
    s = [math.sqrt(th.temperature_profile(l0 + j * hh, T0, alpha, lm, d)) for j in (-1, 0, 1)]
    assert (s[0] - 2 * s[1] + s[2]) / hh**2 == pytest.approx(a * s[1], rel=1e-5)
    assert (th.temperature_profile(lm, T0, alpha, lm, d) - th.temperature_profile(lm - hh, T0, alpha, lm, d)) / hh \
        == pytest.approx(0.0, abs=1e-4)
    # no overflow for very thick gases
    assert np.isfinite(th.temperature_profile(np.array([0.0, 5e3]), 1.0, 0.9, 1e4, d)).all()


@pytest.mark.parametrize("d", DIMS)
@pytest.mark.parametrize("lm", [2.0, 28.28, 150.0])
def test_closed_forms_match_quadrature_of_energymom(d, lm):
    alpha, T0, N = 0.99, 1.3, 1000
    X = math.sqrt(th.a_profile(alpha, d)) * lm

    def prof(l):
        return th.temperature_profile(l, T0, alpha, lm, d)

    # direct quadrature of eq. (energymom) with scipy (independent of the library quadrature)
    i1 = integrate.quad(prof, 0, lm, epsabs=0, epsrel=1e-13)[0]
    i2 = integrate.quad(lambda l: prof(l) ** 2, 0, lm, epsabs=0, epsrel=1e-13)[0]
    k1 = N * d / (2 * lm) * i1
    k2 = N * d / (2 * lm) * i2
    assert th.nf_over_Nd(X) == pytest.approx(2 * k1**2 / k2 / (N * d), rel=1e-11)
    assert th.te_over_t0(X) == pytest.approx(k2 / k1 / T0, rel=1e-11)
    assert th.tg_over_t0(X) == pytest.approx(k1 / (N * d / 2) / T0, rel=1e-11)
    # library cumulants (Gauss-Legendre on the callable and trapezoid on samples)
    assert th.cumulant_energy(1, prof, lm, N, d) == pytest.approx(k1, rel=1e-12)
    assert th.cumulant_energy(2, prof, lm, N, d) == pytest.approx(k2, rel=1e-12)
    ell = np.linspace(0, lm, 4001)
    assert th.cumulant_energy(2, prof(ell), ell, N, d) == pytest.approx(k2, rel=1e-5)
    eff = th.effective_parameters(prof, lm, N, d)
    assert eff["N_f"] / (N * d) == pytest.approx(th.nf_over_Nd(X), rel=1e-11)
    assert eff["T_E"] / T0 == pytest.approx(th.te_over_t0(X), rel=1e-11)
    assert eff["T_g"] / T0 == pytest.approx(th.tg_over_t0(X), rel=1e-11)


def test_cumulant_factorial_correction():
    # flat profile: E ~ gamma(N d/2, T0), kappa_p = (p-1)! (N d/2) T0^p
    N, d, T0 = 50, 3, 1.4
    for p in (1, 2, 3, 4):
        exact = math.factorial(p - 1) * 0.5 * N * d * T0**p
        assert th.cumulant_energy(p, lambda l: np.full_like(l, T0), 3.0, N, d) == pytest.approx(exact, rel=1e-13)
        assert th.cumulant_energy(p, lambda l: np.full_like(l, T0), 3.0, N, d, variant="printed") == pytest.approx(
            exact / math.factorial(p - 1), rel=1e-13)
    # gamma law cumulants from scipy
    m, v, s, k = stats.gamma(0.5 * N * d, scale=T0).stats(moments="mvsk")
    assert th.cumulant_energy(3, lambda l: np.full_like(l, T0), 1.0, N, d) == pytest.approx(s * v**1.5, rel=1e-12)


def test_limits_of_closed_forms():
    assert th.nf_over_Nd(0.0) == 1.0 and th.te_over_t0(0.0) == 1.0 and th.tg_over_t0(0.0) == 1.0
    small = 1e-6
    assert th.nf_over_Nd(small) == pytest.approx(1.0, abs=1e-9)
    assert th.te_over_t0(small) == pytest.approx(1.0, abs=1e-9)
    big = np.array([50.0, 400.0, 1e4])
    assert np.all(np.isfinite(th.te_over_t0(big)))
    assert np.allclose(th.te_over_t0(big), th.te_over_t0_asymptote(big), rtol=1e-10)
    assert np.allclose(th.nf_over_Nd(big) / th.nf_over_Nd_asymptote(big), 1.0, rtol=3e-2)
    assert th.nf_over_Nd(1e4) / th.nf_over_Nd_asymptote(1e4) == pytest.approx(1.0, rel=1e-4)
    assert th.tg_over_t0(1e4) / th.tg_over_t0_asymptote(1e4) == pytest.approx(1.0, rel=1e-4)


def test_integral_asymptote_vs_quadrature():
    alpha, d, T0 = 0.9, 2, 1.5
    a = th.a_profile(alpha, d)
    lm = 40 / math.sqrt(a)
    for p in (1, 2, 3):
        q = integrate.quad(lambda l: th.temperature_profile(l, T0, alpha, lm, d) ** p, 0, lm,
                           epsabs=0, epsrel=1e-12, limit=200)[0]
        # corrections are O(1/X) ~ O(e^0 / X) from the cosh^2 -> exp tail: X = 40 gives < 2.5 %
        assert q == pytest.approx(th.integral_tp_asymptote(p, T0, a), rel=1.0 / (p * 40))


def test_te_minimum():
    res = optimize.minimize_scalar(th.te_over_t0, bounds=(0.5, 10.0), method="bounded", options={"xatol": 1e-9})
    # docs/theory.md §V5: the minimum (checked against quadrature) is 0.48714 at X = 2.239
    # (T_E(2.5) = 0.48838: an earlier, rounded statement was "~0.488 near X ~ 2.5").
    assert round(res.fun, 4) == 0.4871
    assert round(res.x, 2) == 2.24
    assert abs(res.fun - 0.488) < 1e-3
    X = res.x
    l = np.linspace(0, X, 20001)
    T = (np.cosh(X - l) / np.cosh(X)) ** 2
    assert integrate.simpson(T**2, x=l) / integrate.simpson(T, x=l) == pytest.approx(res.fun, rel=1e-10)
    assert th.te_over_t0(1e3) == pytest.approx(0.5, rel=1e-12)


# ---------------------------------------------------------------- pdf from eq. (charfunen)


@pytest.mark.parametrize("N,d,T0", [(100, 2, 1.3), (101, 3, 0.7), (15, 2, 2.0)])
def test_pdf_flat_profile_is_gamma(N, d, T0):
    g = stats.gamma(0.5 * N * d, scale=T0)
    E = np.linspace(g.ppf(1e-4), g.isf(1e-4), 41)  # the bulk: central 1 - 2e-4 of the mass
    p_call = th.pdf_energy_charfun(E, lambda l: np.full_like(l, T0), 7.0, N, d)
    ell = np.linspace(0, 3.0, 9)
    p_samp = th.pdf_energy_charfun(E, np.full(ell.size, T0), ell, N, d)
    assert np.allclose(p_call, g.pdf(E), rtol=1e-6, atol=0)
    assert np.allclose(p_samp, g.pdf(E), rtol=1e-6, atol=0)
    assert th.pdf_energy_charfun(-1.0, np.full(3, T0), np.arange(3.0), N, d) == 0.0


def test_pdf_profile_moments():
    # pdf of the Fig. profiles parameters: normalised, with the cumulants of eq. (energymom)
    N, d, alpha, T0 = 1000, 2, 0.99, 1.0
    lm = th.ell_max(N, 100.0, d)

    def prof(l):
        return th.temperature_profile(l, T0, alpha, lm, d)

    k1 = th.cumulant_energy(1, prof, lm, N, d)
    k2 = th.cumulant_energy(2, prof, lm, N, d)
    k3 = th.cumulant_energy(3, prof, lm, N, d)
    s = math.sqrt(k2)
    E = np.linspace(k1 - 14 * s, k1 + 16 * s, 6001)
    P = th.pdf_energy_charfun(E, prof, lm, N, d)
    m0 = integrate.simpson(P, x=E)
    m1 = integrate.simpson(E * P, x=E)
    c2 = integrate.simpson((E - m1) ** 2 * P, x=E)
    c3 = integrate.simpson((E - m1) ** 3 * P, x=E)
    assert m0 == pytest.approx(1.0, rel=1e-9)
    assert m1 == pytest.approx(k1, rel=1e-9)
    assert c2 == pytest.approx(k2, rel=1e-7)
    assert c3 == pytest.approx(k3, rel=1e-5)  # checks the (p-1)! correction (printed would be k3/2)


# ---------------------------------------------------------------- strip pdf


@pytest.mark.parametrize("n_dx,T", [(0.3, 1.0), (2.5, 0.6), (12.0, 1.7)])
def test_strip_pdf_2d(n_dx, T):
    f = lambda e: th.strip_energy_pdf(e, n_dx, T, d=2)  # noqa: E731
    up = T * (n_dx + 40 + 20 * math.sqrt(n_dx + 1))
    m0 = integrate.quad(f, 0, up, epsabs=1e-14, epsrel=1e-12, limit=400)[0]
    m1 = integrate.quad(lambda e: e * f(e), 0, up, epsabs=1e-14, epsrel=1e-12, limit=400)[0]
    m2 = integrate.quad(lambda e: e * e * f(e), 0, up, epsabs=1e-14, epsrel=1e-12, limit=400)[0]
    m3 = integrate.quad(lambda e: e**3 * f(e), 0, up, epsabs=1e-14, epsrel=1e-12, limit=400)[0]
    p0 = th.strip_empty_probability(n_dx)
    assert p0 == pytest.approx(math.exp(-n_dx), rel=1e-15)
    assert m0 == pytest.approx(1 - math.exp(-n_dx), rel=1e-10)
    assert m0 + p0 == pytest.approx(1.0, rel=1e-10)
    assert m0 + th.strip_empty_probability(n_dx, variant="printed") > 1.0 + 0.5 * p0
    var = m2 - m1**2
    third = m3 - 3 * m1 * m2 + 2 * m1**3
    assert m1 == pytest.approx(th.strip_energy_cumulant(1, n_dx, T, 2), rel=1e-10)
    assert var == pytest.approx(th.strip_energy_cumulant(2, n_dx, T, 2), rel=1e-9)
    assert third == pytest.approx(th.strip_energy_cumulant(3, n_dx, T, 2), rel=1e-8)
    eps = np.concatenate([[0.0, 1e-12], np.linspace(1e-3, up, 200)])
    assert np.allclose(th.strip_energy_pdf(eps, n_dx, T, d=2, method="bessel"),
                       th.strip_energy_pdf(eps, n_dx, T, d=2, method="poisson"), rtol=1e-11, atol=1e-300)
    assert th.strip_energy_pdf(-0.5, n_dx, T) == 0.0


@pytest.mark.parametrize("d", [1, 3])
def test_strip_pdf_general_d(d):
    n_dx, T = 1.7, 0.9
    f = lambda e: th.strip_energy_pdf(e, n_dx, T, d=d)  # noqa: E731
    up = 80.0
    kw = dict(epsabs=1e-14, epsrel=1e-12, limit=400)
    m0 = integrate.quad(f, 0, up, **kw)[0]
    m1 = integrate.quad(lambda e: e * f(e), 0, up, **kw)[0]
    m2 = integrate.quad(lambda e: e * e * f(e), 0, up, **kw)[0]
    assert m0 == pytest.approx(1 - math.exp(-n_dx), rel=1e-9)
    assert m1 == pytest.approx(th.strip_energy_cumulant(1, n_dx, T, d), rel=1e-9)
    assert m2 - m1**2 == pytest.approx(th.strip_energy_cumulant(2, n_dx, T, d), rel=1e-9)


def test_strip_cumulant_formula():
    # d(d+2)...(d+2p-2)/2^p as printed
    for d in (1, 2, 3):
        for p in (1, 2, 3, 4):
            prod = np.prod([d + 2 * j for j in range(p)])
            assert th.strip_energy_cumulant(p, 0.7, 1.9, d) == pytest.approx(0.7 * 1.9**p * prod / 2**p, rel=1e-14)


# ---------------------------------------------------------------- domain errors

PROF = (np.ones(3), np.arange(3.0))
DOMAIN_CASES = [
    (th.a2_stochastic, (1.3, 2), {}, "alpha"),
    (th.a2_stochastic, (0.0, 2), {}, "alpha"),
    (th.a2_stochastic, (np.array([0.5, -0.1]), 2), {}, "alpha"),
    (th.a2_stochastic, (0.5, 4), {}, "d"),
    (th.a2_gaussian, (0.5, 2), {"variant": "typo"}, "variant"),
    (th.a2_gaussian, (np.nan, 2), {}, "alpha"),
    (th.a2_hcs, (0.5, 1), {}, "d"),
    (th.sigma_E2_uncorrelated, (0.5, 2), {"thermostat": "lang"}, "thermostat"),
    (th.sigma_E2_uncorrelated, (2.0, 2), {}, "alpha"),
    (th.b_brey, (0.5, 2.0), {}, "d"),
    (th.sigma_E2_brey, (1.01, 3), {}, "alpha"),
    (th.solid_angle, (5,), {}, "d"),
    (th.collision_kernel_beta, (1,), {}, "d"),
    (th.collision_frequency, (-1.0, 0.1, 2), {}, "T"),
    (th.collision_frequency, (1.0, 0.0, 2), {}, "density"),
    (th.collision_frequency, (1.0, 0.1, 2), {"sigma": -1.0}, "sigma"),
    (th.cooling_rate, (1.0, 1.2, 2, 0.1), {}, "alpha"),
    (th.temperature_stochastic, (0.0, 0.5, 2, 0.04), {}, "xi2"),
    (th.temperature_stochastic, (1.0, 1.0, 2, 0.04), {}, "alpha"),
    (th.temperature_stochastic, (1.0, 0.5, 2, -0.04), {}, "density"),
    (th.temperature_gaussian, (-1.0, 0.5, 2, 0.04), {}, "gamma"),
    (th.temperature_gaussian, (1.0, 1.0, 3, 0.04), {}, "alpha"),
    (th.characteristic_function_uncorrelated, (0.1, 0, 1.0, 0.5, 2), {}, "N"),
    (th.characteristic_function_uncorrelated, (0.1, 10, 0.0, 0.5, 2), {}, "T"),
    (th.characteristic_function_uncorrelated, (np.inf, 10, 1.0, 0.5, 2), {}, "k"),
    (th.characteristic_function_uncorrelated, (0.1, 10, 1.0, np.array([0.5, 0.6]), 2), {}, "alpha"),
    (th.transport_coefficients, (0.0, 2), {}, "alpha"),
    (th.a_profile, (0.5, 7), {}, "d"),
    (th.ell_scale_constant, (4,), {}, "d"),
    (th.ell_max, (0, 10.0, 2), {}, "N"),
    (th.ell_max, (10, -1.0, 2), {}, "L"),
    (th.temperature_profile, (1.0, -1.0, 0.9, 5.0, 2), {}, "T0"),
    (th.temperature_profile, (6.0, 1.0, 0.9, 5.0, 2), {}, "ell"),
    (th.temperature_profile, (1.0, 1.0, 0.9, 0.0, 2), {}, "ell_m"),
    (th.temperature_profile, (1.0, 1.0, 1.5, 5.0, 2), {}, "alpha"),
    (th.cumulant_energy, (0,) + PROF + (10, 2), {}, "p"),
    (th.cumulant_energy, (1, np.array([1.0, -1.0, 1.0]), np.arange(3.0), 10, 2), {}, "T_of_ell"),
    (th.cumulant_energy, (1, np.ones(3), np.array([0.0, 2.0, 1.0]), 10, 2), {}, "ell"),
    (th.cumulant_energy, (1,) + PROF + (10, 4), {}, "d"),
    (th.cumulant_energy, (1,) + PROF + (-10, 2), {}, "N"),
    (th.cumulant_energy, (1,) + PROF + (10, 2), {"variant": "x"}, "variant"),
    (th.nf_over_Nd, (-1.0,), {}, "X"),
    (th.te_over_t0, (np.nan,), {}, "X"),
    (th.tg_over_t0, (-0.1,), {}, "X"),
    (th.integral_tp_asymptote, (1, 1.0, 0.0), {}, "a"),
    (th.nf_over_Nd_asymptote, (0.0,), {}, "X"),
    (th.pdf_energy_charfun, (1.0,) + PROF + (2, 2), {}, "N"),
    (th.pdf_energy_charfun, (1.0,) + PROF + (100, 2), {"rtol": 0.0}, "rtol"),
    (th.pdf_energy_charfun, (1.0,) + PROF + (100, 5), {}, "d"),
    (th.strip_energy_pdf, (1.0, -0.1, 1.0), {}, "n_dx"),
    (th.strip_energy_pdf, (1.0, 0.1, 0.0), {}, "T"),
    (th.strip_energy_pdf, (1.0, 0.1, 1.0, 3), {"method": "bessel"}, "d"),
    (th.strip_energy_pdf, (1.0, 0.1, 1.0, 2), {"method": "fft"}, "method"),
    (th.strip_empty_probability, (-1.0,), {}, "n_dx"),
    (th.strip_energy_cumulant, (0, 0.1, 1.0, 2), {}, "p"),
    (th.strip_energy_cumulant, (1, 0.1, 1.0, 0), {}, "d"),
]


@pytest.mark.parametrize("func,args,kwargs,name", DOMAIN_CASES,
                         ids=[f"{c[0].__name__}-{c[3]}-{i}" for i, c in enumerate(DOMAIN_CASES)])
def test_domain_errors(func, args, kwargs, name):
    with pytest.raises(ValueError) as exc:
        func(*args, **kwargs)
    assert str(exc.value).startswith(f"{name}=")
    assert "outside" in str(exc.value)


def test_domain_message_format():
    with pytest.raises(ValueError, match=r"^alpha=1\.3 outside \(0, 1\]$"):
        th.a2_stochastic(1.3, 2)


# ---------------------------------------------------------------------------
# elastic limit of the white-noise-driven gas (correction C5, docs/theory.md §H8, §C5)

def test_sigma2_stochastic_elastic_limit_values():
    from analysis.theory import sigma_E2_stochastic_elastic_limit as lim
    assert lim(2) == pytest.approx(2.0 / 3.0, rel=1e-15)
    assert lim(3) == pytest.approx(4.0 / 9.0, rel=1e-15)
    for d in (2, 3):
        for N in (100, 1000, 10000):
            # leading finite-N behaviour (4/(3d)) N/(N-1); the rest is O(1/N) relative
            assert lim(d, N) == pytest.approx(lim(d) * N / (N - 1), rel=3.0 / N)
        assert abs(lim(d, 10**7) - lim(d)) < 1e-6
    with pytest.raises(ValueError, match="N"):
        lim(2, 1)
    with pytest.raises(ValueError, match="d"):
        lim(4)


def test_sigma2_stochastic_elastic_limit_generalised_gamma_sampling():
    """The closed form equals N Var(E)/<E>^2 of E = Y^(2/3), Y ~ Gamma((N-1)d/3), sampled."""
    from analysis.theory import sigma_E2_stochastic_elastic_limit as lim
    rng = np.random.default_rng(5)
    N, d = 50, 2
    E = rng.gamma((N - 1) * d / 3.0, size=2_000_000) ** (2.0 / 3.0)
    s2 = N * E.var() / E.mean() ** 2
    # standard error of the variance ratio for iid samples (delta method, generous 5 sigma)
    err = s2 * np.sqrt(2.0 / E.size) * 2
    assert abs(s2 - lim(d, N)) < 5 * err


def test_temperature_profile_a_is_the_closed_form():
    """eq. (tempprofile) with a given a: the alpha form at a(alpha), cosh^2 ratio elsewhere
    (also beyond ell_m, where the fit's model may be evaluated), a = 0 flat."""
    ell = np.linspace(0.0, 28.0, 15)
    a = th.a_profile(0.95, 2)
    np.testing.assert_allclose(th.temperature_profile_a(ell, 2.0, a, 28.0),
                               th.temperature_profile(ell, 2.0, 0.95, 28.0, 2), rtol=1e-13)
    x = np.array([-3.0, 10.0, 40.0])
    np.testing.assert_allclose(th.temperature_profile_a(x, 1.5, 0.01, 30.0),
                               1.5 * (np.cosh(0.1 * (30.0 - x)) / np.cosh(3.0)) ** 2, rtol=1e-13)
    np.testing.assert_allclose(th.temperature_profile_a(ell, 1.0, 0.0, 28.0), 1.0)
    with pytest.raises(ValueError, match="a="):
        th.temperature_profile_a(ell, 1.0, -1e-3, 28.0)


@pytest.mark.parametrize("d, reduced_b3", [(2, 4.0 / 3.0 - math.sqrt(3.0) / math.pi), (3, 5.0 / 8.0)])
def test_contact_value_low_density(d, reduced_b3):
    """chi = 1 + c eta + ...: Z = 1 + 2^(d-1) eta chi against the virial series Z = 1 + B2 n
    + B3 n^2 gives c = 2^(d-1) B3/B2^2 (exact B3/B2^2 of disks, 4/3 - sqrt 3/pi, and of
    spheres, 5/8).  Henderson's slope is 25/16 (0.1 % off the exact 1.5640), Carnahan-
    Starling's 5/2 (exact)."""
    n = 1e-7
    eta = math.pi * n / 4.0 if d == 2 else math.pi * n / 6.0
    slope = (th.contact_value(n, d) - 1.0) / eta
    assert slope == pytest.approx(2 ** (d - 1) * reduced_b3, rel=2e-3 if d == 2 else 1e-5)


def test_contact_value_bad_input():
    with pytest.raises(ValueError, match="density"):
        th.contact_value(-0.1, 2)


@pytest.mark.parametrize("X", [0.3, 1.0, 2.5, 6.0])
def test_far_wall_density_is_the_pressure_balance_of_the_profile(X):
    """n(l_m)/nbar = int_0^{l_m} T dl / (l_m T(l_m)) (n = p/T, dl = c n dx), computed here by
    quadrature of the profile itself (eq. tempprofile), against the closed form."""
    alpha, d = 0.99, 2
    ell_m = X / math.sqrt(th.a_profile(alpha, d))
    def T(ell):
        return th.temperature_profile(ell, 1.0, alpha, ell_m, d)
    integral = integrate.quad(T, 0.0, ell_m, epsabs=0, epsrel=1e-12, limit=200)[0]
    assert th.far_wall_density_ratio(X) == pytest.approx(integral / (ell_m * T(ell_m)), rel=1e-9)


def test_far_wall_density_limits():
    assert th.far_wall_density_ratio(0.0) == 1.0
    assert th.far_wall_density_ratio(1e-6) == pytest.approx(1.0, abs=1e-9)
    X = 30.0   # e^{2X}/(8X) beyond: overflow-free
    assert th.far_wall_density_ratio(X) == pytest.approx(math.exp(2 * X) / (8 * X), rel=1e-12)


def test_disk_centres_bound_holds_for_the_densest_packings():
    """Groemer's bound is never below a packing: the four corners of the unit square (its
    exact maximum, 4) and hexagonal patches of unit spacing; and within 2x of those."""
    from analysis.geometry import disk_centres_bound
    assert disk_centres_bound(1.0, 1.0) == 4
    for w, h in [(4.4, 4.4), (8.8, 9.0), (30.0, 5.0)]:
        best = 0
        for shift in np.linspace(0, 1, 11):
            i, j = np.meshgrid(np.arange(-2, 60), np.arange(-2, 80), indexing="ij")
            x = i + 0.5 * (j % 2) + shift
            y = j * math.sqrt(3) / 2 + shift * 0.5
            best = max(best, int(np.sum((x >= 0) & (x <= w) & (y >= 0) & (y <= h))))
        bound = disk_centres_bound(w, h)
        assert best <= bound < 2 * best, (w, h, best, bound)


def test_close_packing_density():
    from analysis.geometry import close_packing_density
    assert close_packing_density(2) * math.pi / 4 == pytest.approx(0.9069, abs=1e-4)
    assert close_packing_density(3) * math.pi / 6 == pytest.approx(0.7405, abs=1e-4)
    with pytest.raises(ValueError, match="d=4"):
        close_packing_density(4)


def test_far_wall_density_vectorised_and_bad_input():
    X = np.array([0.0, 1.0, 400.0])
    r = th.far_wall_density_ratio(X)
    assert r[0] == 1.0 and r[1] == pytest.approx(0.5 + math.sinh(2) / 4) and np.isinf(r[2])
    with pytest.raises(ValueError, match="X"):
        th.far_wall_density_ratio(-1.0)
    from analysis.geometry import disk_centres_bound
    with pytest.raises(ValueError, match="width=0.0 is invalid"):
        disk_centres_bound(0.0, 1.0)


@pytest.mark.parametrize("d", [2, 3])
def test_mean_free_path_is_mean_speed_over_collision_frequency(d):
    """lambda = <|v|>/nu of a Maxwellian gas (docs/th.md §V1), with <|v|> =
    sqrt(2T) Gamma((d+1)/2)/Gamma(d/2) and nu of §H3: independent of T."""
    n = 0.05
    for T in (0.3, 1.0, 7.0):
        mean_speed = math.sqrt(2 * T) * math.gamma((d + 1) / 2) / math.gamma(d / 2)
        nu = float(th.collision_frequency(T, n, d))
        assert th.mean_free_path(n, d) == pytest.approx(mean_speed / nu, rel=1e-13)
    assert th.mean_free_path(n, 2) == pytest.approx(1 / (2 * math.sqrt(2) * n), rel=1e-15)


def test_equilibration_rule():
    """eq. equilibration (docs/th.md §M5): the floor of 20 and 2/(1-alpha^2) for the
    homogeneous gas; 5/(1-alpha^2) or the diffusion time 2 (H/lambda)^2 between walls."""
    assert th.equilibration_time(0.5, "homogeneous") == 20.0
    assert th.equilibration_time(1.0, "homogeneous") == 20.0
    assert th.equilibration_time(0.99, "homogeneous") == pytest.approx(2 / 0.0199)
    assert th.equilibration_time(0.9, "vibrated", 1.0) == pytest.approx(5 / 0.19)
    assert th.equilibration_time(0.9, "vibrated", 30.0) == 1800.0
    with pytest.raises(KeyError):
        th.equilibration_time(0.9, "cooling")
