r"""Closed-form theory of Visco et al., EPJ B 51, 377 (2006) ("granfluct").

Every formula of the paper and of the project's theory document (``docs/theory.md``,
where each one is derived) that the project uses lives in exactly one function of this
module; higher-level functions call the lower-level ones. Equation names are the paper's
``\label``s; "docs/theory.md §V3" names a section of the theory document.

Units
-----
m = sigma = k_B = 1 unless a parameter says otherwise. Temperatures are energies
(k_B = 1), the density ``density`` is a number density (particles per unit
d-volume), ``sigma`` is the particle diameter. The single-particle energy is
e = |v|^2 / 2.

Corrections to the printed paper
--------------------------------
The list is held once, in :mod:`analysis.corrections` (ids C1, C2, ...), and derived in
docs/theory.md §C. A function that implements a correction cites its id and, where the
printed form is a possible modelling choice, evaluates it with ``variant="printed"``
(``normalisation="printed"`` for correction C7).

The stationary temperatures of section III (unlabelled T_g after pdfsonine and
eq. temperaturegauss) were re-derived from the energy balance with the Boltzmann
cooling rate (docs/theory.md §H4); the derivation agrees with the printed formulas (see
:func:`temperature_stochastic`), so they have no variant.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Callable, Optional, Union

import numpy as np
from scipy import special

__all__ = [
    # section III
    "a2_stochastic",
    "a2_gaussian",
    "a2_hcs",
    "sigma_E2_uncorrelated",
    "temperature_profile_a",
    "b_brey",
    "sigma_E2_brey",
    "solid_angle",
    "collision_kernel_beta",
    "collision_frequency",
    "cooling_rate",
    "temperature_stochastic",
    "temperature_gaussian",
    "characteristic_function_uncorrelated",
    # section II
    "TransportCoefficients",
    "transport_coefficients",
    "a_profile",
    "a_profile_alpha_min",
    "ell_scale_constant",
    "ell_max",
    "temperature_profile",
    "cumulant_energy",
    "effective_parameters",
    "nf_over_Nd",
    "te_over_t0",
    "tg_over_t0",
    "integral_tp_asymptote",
    "nf_over_Nd_asymptote",
    "te_over_t0_asymptote",
    "tg_over_t0_asymptote",
    "pdf_energy_charfun",
    "charfun_k_points",
    "CHARFUN_MAX_K_POINTS",
    "strip_energy_pdf",
    "strip_empty_probability",
    "strip_energy_cumulant",
    "strip_energy_covariance",
]

ArrayLike = Union[float, np.ndarray]

# --------------------------------------------------------------------------
# domain validation (private)
# --------------------------------------------------------------------------


def _fmt(value) -> str:
    arr = np.asarray(value)
    if arr.ndim == 0:
        return repr(arr.item())
    return np.array2string(arr, threshold=6)


def _check_alpha(alpha, include_one: bool = True, name: str = "alpha") -> np.ndarray:
    """Restitution coefficient in (0, 1] (or (0, 1) when ``include_one`` is False)."""
    a = np.asarray(alpha, dtype=float)
    ok = np.isfinite(a) & (a > 0.0) & ((a <= 1.0) if include_one else (a < 1.0))
    if not np.all(ok):
        bad = a[~ok] if a.ndim else a
        rng = "(0, 1]" if include_one else "(0, 1)"
        raise ValueError(f"{name}={_fmt(bad)} outside {rng}")
    return a


def _check_d(d, allowed=(2, 3), name: str = "d") -> int:
    if isinstance(d, (bool, np.bool_)) or not isinstance(d, (int, np.integer)) or int(d) not in allowed:
        raise ValueError(f"{name}={d!r} outside {{{', '.join(map(str, allowed))}}}: d must be "
                         + " or ".join(map(str, allowed)))
    return int(d)


def _check_positive(value, name: str, allow_zero: bool = False) -> np.ndarray:
    v = np.asarray(value, dtype=float)
    ok = np.isfinite(v) & ((v >= 0.0) if allow_zero else (v > 0.0))
    if not np.all(ok):
        bad = v[~ok] if v.ndim else v
        rng = "[0, inf)" if allow_zero else "(0, inf)"
        raise ValueError(f"{name}={_fmt(bad)} outside {rng}")
    return v


def _check_posint(value, name: str, minimum: int = 1) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name}={value!r} outside integers >= {minimum}")
    return int(value)


def _check_choice(value, name: str, choices) -> str:
    if value not in choices:
        raise ValueError(f"{name}={value!r} outside {{{', '.join(repr(c) for c in choices)}}}")
    return value


def _scalar_or_array(x: np.ndarray):
    return x.item() if np.ndim(x) == 0 else x


# --------------------------------------------------------------------------
# Section III: Sonine coefficients
# --------------------------------------------------------------------------

_VARIANTS = ("corrected", "printed")
_THERMOSTATS = ("stochastic", "gaussian", "hcs")


def a2_stochastic(alpha: ArrayLike, d: int) -> ArrayLike:
    r"""Sonine coefficient a2 of the white-noise (stochastic) thermostat.

    van Noije & Ernst closure, paper unlabeled equation after eq. (pdfsonine)
    (docs/theory.md §H2)::

        a2 = 16 (1-alpha)(1-2 alpha^2) / (73 + 56 d - 24 alpha d - 105 alpha + 30 (1-alpha) alpha^2)

    Parameters
    ----------
    alpha : float or array, restitution coefficient, domain (0, 1].
    d : int, space dimension, 2 or 3.

    Returns
    -------
    a2 : dimensionless; vanishes at alpha = 1/sqrt(2) and alpha = 1;
        a2 ~ -(1-alpha)/(2(d-1)) as alpha -> 1.
    """
    a = _check_alpha(alpha)
    d = _check_d(d)
    num = 16.0 * (1.0 - a) * (1.0 - 2.0 * a**2)
    den = 73.0 + 56.0 * d - 24.0 * a * d - 105.0 * a + 30.0 * (1.0 - a) * a**2
    return _scalar_or_array(num / den)


def a2_gaussian(alpha: ArrayLike, d: int, variant: str = "corrected") -> ArrayLike:
    r"""Sonine coefficient a2 of the Gaussian (anti-drag) thermostat, Montanero & Santos.

    Paper eq. (a2gauss), corrected (correction C4, docs/theory.md §C4)::

        a2 = 16 (1-alpha)(1-2 alpha^2) / (25 + 24 d - alpha (57 - 8 d) - 2 (1-alpha) alpha^2)

    ``variant="printed"`` uses the numerator printed in the paper,
    16 (1-alpha^2)(1-2 alpha^2), whose alpha -> 1 slope, -(1-alpha)/(d-1), is
    twice that shared by the other closures; "corrected" (default) has the limit
    -(1-alpha)/(2(d-1)).

    Parameters
    ----------
    alpha : float or array, restitution coefficient, domain (0, 1].
    d : int, space dimension, 2 or 3.
    variant : {"corrected", "printed"}.

    Returns
    -------
    a2 : dimensionless.
    """
    a = _check_alpha(alpha)
    d = _check_d(d)
    variant = _check_choice(variant, "variant", _VARIANTS)
    first = (1.0 - a) if variant == "corrected" else (1.0 - a**2)
    num = 16.0 * first * (1.0 - 2.0 * a**2)
    den = 25.0 + 24.0 * d - a * (57.0 - 8.0 * d) - 2.0 * (1.0 - a) * a**2
    return _scalar_or_array(num / den)


def a2_hcs(alpha: ArrayLike, d: int) -> ArrayLike:
    r"""Sonine coefficient a2 of the homogeneous cooling state (van Noije & Ernst).

    docs/theory.md §H2 (used for a(alpha), §V3)::

        a2 = 16 (1-alpha)(1-2 alpha^2) / (9 + 24 d - alpha (41 - 8 d) + 30 (1-alpha) alpha^2)

    Used by :func:`transport_coefficients`.

    Parameters
    ----------
    alpha : float or array, restitution coefficient, domain (0, 1].
    d : int, space dimension, 2 or 3.

    Returns
    -------
    a2 : dimensionless; ~ -(1-alpha)/(2(d-1)) as alpha -> 1.
    """
    a = _check_alpha(alpha)
    d = _check_d(d)
    num = 16.0 * (1.0 - a) * (1.0 - 2.0 * a**2)
    den = 9.0 + 24.0 * d - a * (41.0 - 8.0 * d) + 30.0 * (1.0 - a) * a**2
    return _scalar_or_array(num / den)


def _a2_thermostat(alpha, d, thermostat, variant):
    thermostat = _check_choice(thermostat, "thermostat", _THERMOSTATS)
    if thermostat == "stochastic":
        return a2_stochastic(alpha, d)
    if thermostat == "gaussian":
        return a2_gaussian(alpha, d, variant=variant)
    return a2_hcs(alpha, d)


def sigma_E2_uncorrelated(alpha: ArrayLike, d: int, thermostat: str = "stochastic",
                        variant: str = "corrected") -> ArrayLike:
    r"""Relative energy fluctuations of an uncorrelated Sonine gas.

    Paper eq. (sigmauncorr) (correct as printed, docs/theory.md §H5)::

        sigma_E^2 = N Var(E) / <E>^2 = (2/d) (1 + (d+2) a2 / 2)

    Parameters
    ----------
    alpha : float or array, restitution coefficient, domain (0, 1].
    d : int, 2 or 3.
    thermostat : {"stochastic", "gaussian", "hcs"}
        Which a2 closure: :func:`a2_stochastic`, :func:`a2_gaussian`, :func:`a2_hcs`.
    variant : {"corrected", "printed"}, only used with ``thermostat="gaussian"``.

    Returns
    -------
    sigma_E^2 : dimensionless. Energy measured with N d degrees of freedom
        (uncorrelated particles, no centre-of-mass constraint).
    """
    _check_alpha(alpha)
    d = _check_d(d)
    _check_choice(variant, "variant", _VARIANTS)
    a2 = np.asarray(_a2_thermostat(alpha, d, thermostat, variant))
    return _scalar_or_array((2.0 / d) * (1.0 + 0.5 * (d + 2) * a2))


def b_brey(alpha: ArrayLike, d: int) -> ArrayLike:
    r"""Brey et al. coefficient b(alpha) of the HCS energy fluctuations (docs/theory.md §H6).

    Paper eq. (eq:b)::

        b = [4(1-2a^2)(1-3a+a^2(a-1)) - (1-a)(3-2a(8+5a)) d - 2(3+a) d^2]
            / [2 d (7 + 6 d - a (15 + 2 a (1-a) - 2 d))]

    Exact values: b(1) = -(1+d)/(2d); b(1/sqrt 2) = -1/2 for every d.

    Parameters
    ----------
    alpha : float or array, domain (0, 1].
    d : int, 2 or 3.

    Returns
    -------
    b : dimensionless.
    """
    a = _check_alpha(alpha)
    d = _check_d(d)
    num = (4.0 * (1.0 - 2.0 * a**2) * (1.0 - 3.0 * a + a**2 * (a - 1.0))
           - (1.0 - a) * (3.0 - 2.0 * a * (8.0 + 5.0 * a)) * d
           - 2.0 * (3.0 + a) * d**2)
    den = 2.0 * d * (7.0 + 6.0 * d - a * (15.0 + 2.0 * a * (1.0 - a) - 2.0 * d))
    return _scalar_or_array(num / den)


def sigma_E2_brey(alpha: ArrayLike, d: int, variant: str = "corrected",
                normalisation: str = "sigmae") -> ArrayLike:
    r"""Brey et al. relative energy fluctuations of the HCS / Gaussian thermostat.

    Derivation and normalisation: docs/theory.md §H6.

    Paper eq. (eq:sigmaegauss), as printed::

        S(alpha) = d(d+1)/2 + d(d+2)/4 a2(alpha) + d^2 b(alpha)

    with a2 = :func:`a2_gaussian` (``variant``; correction C4, docs/theory.md §C4) and
    b = :func:`b_brey`.  S -> 0 as alpha -> 1 and S = d/2 at alpha = 1/sqrt 2.

    Normalisation (correction C7, docs/theory.md §C7): S is the energy variance in units
    of the temperature, Var(E)/(N T^2) -- its uncorrelated Maxwellian value is d/2,
    which is why S(1/sqrt 2) = d/2 -- whereas eq. (eq:sigmae) defines
    sigma_E^2 = N Var(E)/<E>^2 with <E> = N d T/2, i.e. sigma_E^2 = (2/d)^2 S.  The two
    coincide only in d = 2 (the paper's case).  DSMC in d = 3 (N = 100, alpha = 0.5 and
    1/sqrt 2) agrees with (2/d)^2 S and excludes S by tens of standard errors.

    Parameters
    ----------
    alpha : float or array, domain (0, 1].
    d : int, 2 or 3.
    variant : {"corrected", "printed"} for a2 of eq. (a2gauss).
    normalisation : {"sigmae", "printed"}: "sigmae" (default) returns
        sigma_E^2 = N Var(E)/<E>^2 of eq. (eq:sigmae), "printed" returns S.

    Returns
    -------
    dimensionless; at d = 2, alpha = 0.5: 1.512 (a2 "corrected"), 1.588 ("printed").
    """
    _check_alpha(alpha)
    d = _check_d(d)
    _check_choice(normalisation, "normalisation", ("sigmae", "printed"))
    a2 = np.asarray(a2_gaussian(alpha, d, variant=variant))
    b = np.asarray(b_brey(alpha, d))
    S = 0.5 * d * (d + 1) + 0.25 * d * (d + 2) * a2 + d**2 * b
    return _scalar_or_array(S if normalisation == "printed" else (2.0 / d) ** 2 * S)


# --------------------------------------------------------------------------
# Section III: kinetic constants, collision frequency, temperatures
# --------------------------------------------------------------------------


def solid_angle(d: int) -> float:
    r"""Total solid angle of the unit sphere in d dimensions (docs/theory.md §H3).

    Omega_d = 2 pi^{d/2} / Gamma(d/2)  (2 pi in 2D, 4 pi in 3D); used in the
    stationary temperatures of section III.

    Parameters
    ----------
    d : int, 2 or 3.
    """
    d = _check_d(d)
    return 2.0 * math.pi ** (0.5 * d) / math.gamma(0.5 * d)


def _hemisphere_moment(k: float, d: int) -> float:
    r"""int_{g.s>0} (g_hat . s_hat)^k ds_hat = pi^{(d-1)/2} Gamma((k+1)/2) / Gamma((k+d)/2)."""
    return math.pi ** (0.5 * (d - 1)) * math.gamma(0.5 * (k + 1)) / math.gamma(0.5 * (k + d))


def collision_kernel_beta(d: int) -> float:
    r"""Hemisphere integral of the collision kernel (docs/theory.md §H3).

    beta_d = int_{g.s>0} (g_hat . s_hat) d s_hat = pi^{(d-1)/2} / Gamma((d+1)/2)
    (= 2 in 2D, pi in 3D).

    Parameters
    ----------
    d : int, 2 or 3.
    """
    d = _check_d(d)
    return _hemisphere_moment(1.0, d)


def _mean_relative_speed_moment(k: float, T, d: int):
    r"""<|g|^k> for two independent Maxwellians of temperature T (m = 1).

    |g| = sqrt(2T) chi_d, so <|g|^k> = (4T)^{k/2} Gamma((d+k)/2) / Gamma(d/2).
    """
    return (4.0 * T) ** (0.5 * k) * math.gamma(0.5 * (d + k)) / math.gamma(0.5 * d)


def collision_frequency(T: ArrayLike, density: ArrayLike, d: int, sigma: float = 1.0) -> ArrayLike:
    r"""Per-particle Boltzmann (no Enskog factor) collision frequency of a Maxwellian gas.

    docs/theory.md §H3.

    nu = density sigma^{d-1} beta_d <|g|>,  <|g|> = 2 sqrt(T) Gamma((d+1)/2)/Gamma(d/2)
    (m = 1). 2D: nu = 2 n sigma sqrt(pi T); 3D: nu = 4 sqrt(pi) n sigma^2 sqrt(T).
    The total collision rate of N particles is N nu / 2.

    Parameters
    ----------
    T : float or array, temperature (energy units), > 0.
    density : float or array, number density, > 0.
    d : int, 2 or 3.
    sigma : float, particle diameter, > 0.

    Returns
    -------
    nu : collisions per particle per unit time.
    """
    T = _check_positive(T, "T")
    density = _check_positive(density, "density")
    d = _check_d(d)
    sigma = float(_check_positive(sigma, "sigma"))
    nu = density * sigma ** (d - 1) * collision_kernel_beta(d) * _mean_relative_speed_moment(1.0, T, d)
    return _scalar_or_array(nu)


def contact_value(density: ArrayLike, d: int, sigma: float = 1.0) -> ArrayLike:
    r"""Pair correlation at contact chi of hard disks or spheres (docs/theory.md §H3).

    2D, Henderson (1975): chi = (1 - 7 eta/16)/(1 - eta)^2, eta = pi n sigma^2/4;
    3D, Carnahan & Starling (1969): chi = (1 - eta/2)/(1 - eta)^3, eta = pi n sigma^3/6.
    The Enskog collision frequency is chi :func:`collision_frequency` (fix edmd's and fix
    dsmc's ``enskog yes``, the same formulas).

    Parameters
    ----------
    density : float or array, number density n (sigma^-d), > 0, in the fluid (eta < 0.5).
    d : int, 2 or 3.
    sigma : float, particle diameter, > 0.

    Returns
    -------
    chi : dimensionless, >= 1.
    """
    density = _check_positive(density, "density")
    d = _check_d(d)
    sigma = float(_check_positive(sigma, "sigma"))
    if d == 2:
        eta = np.pi * density * sigma**2 / 4.0
        chi = (1.0 - 7.0 * eta / 16.0) / (1.0 - eta) ** 2
    else:
        eta = np.pi * density * sigma**3 / 6.0
        chi = (1.0 - 0.5 * eta) / (1.0 - eta) ** 3
    return _scalar_or_array(chi)


def _zeta_star(alpha, d, a2):
    r"""Reduced cooling rate zeta* = (d+2)/(4d) (1-alpha^2)(1 + 3 a2/16) (docs/theory.md §H3)."""
    return (d + 2) / (4.0 * d) * (1.0 - alpha**2) * (1.0 + 3.0 * a2 / 16.0)


def _nu0_over_nu(d):
    r"""nu0/nu = 4/(d+2), nu0 = n T/eta0, nu = :func:`collision_frequency` (docs/theory.md §V3)."""
    return 4.0 / (d + 2.0)


def cooling_rate(T: ArrayLike, alpha: ArrayLike, d: int, density: ArrayLike, sigma: float = 1.0,
                 a2: ArrayLike = 0.0) -> ArrayLike:
    r"""Boltzmann cooling rate zeta of a Sonine gas (first Sonine approximation).

    zeta = nu0 zeta*, nu0 = n T / eta0 (docs/theory.md §H3). Since
    nu0 = 4 nu/(d+2) with nu = :func:`collision_frequency`, this is
    zeta = (1-alpha^2) nu (1 + 3 a2/16) / d. The energy loss per particle and
    unit time is (d/2) zeta T. For a2 = 0 this equals the direct evaluation
    (1-alpha^2)/8 n sigma^{d-1} <|g|^3> int_hemisphere cos^3 / ((d/2) T)
    (checked by quadrature in the tests). The exact bilinear collision integral
    of two Sonine distributions gives the factor 1 + 3 a2/16 + 9 a2^2/1024 (both
    d = 2, 3; quadrature in the tests); the a2^2 term is neglected here, as in
    the first Sonine approximation.

    Parameters
    ----------
    T : temperature > 0.   alpha : (0, 1].   d : 2 or 3.
    density : number density > 0.   sigma : diameter > 0.
    a2 : Sonine coefficient (any real; default Maxwellian, 0).

    Returns
    -------
    zeta : inverse time, dT/dt = -zeta T for free cooling.
    """
    a = _check_alpha(alpha)
    d = _check_d(d)
    nu = np.asarray(collision_frequency(T, density, d, sigma))
    a2 = np.asarray(a2, dtype=float)
    return _scalar_or_array(_nu0_over_nu(d) * nu * _zeta_star(a, d, a2))


def temperature_stochastic(xi2: ArrayLike, alpha: ArrayLike, d: int, density: ArrayLike,
                           sigma: float = 1.0, sonine: bool = True) -> ArrayLike:
    r"""Stationary granular temperature under the white-noise thermostat.

    Paper, unlabeled equation after eq. (pdfsonine), with the exact Sonine factor
    of docs/theory.md §H4::

        T_g = ( d xi0^2 sqrt(pi) / ((1-alpha^2) Omega_d n sigma^{d-1}) )^{2/3} (1 + 3 a2/16)^{-2/3}

    a2 = :func:`a2_stochastic` (factor omitted when ``sonine=False``).

    Independent derivation (agrees with the paper): the noise injects
    d xi0^2/2 per particle and unit time; a collision dissipates
    (1-alpha^2)(g.s)^2/4, so the loss per particle is
    (1-alpha^2)/8 n sigma^{d-1} <|g|^3> int_hemisphere cos^3 =
    (1-alpha^2) n sigma^{d-1} Omega_d T^{3/2} / (2 sqrt(pi)) for a Maxwellian,
    using <|g|^3> = 8 T^{3/2} Gamma((d+3)/2)/Gamma(d/2) and
    int cos^3 = pi^{(d-1)/2}/Gamma((d+3)/2). For a Sonine gas <|g|^3> gets the
    factor (1 + 3a2/16) (linear in a2; the neglected 9 a2^2/1024 changes T_g
    by < 2e-5 relative for |a2| < 0.06). Equivalently (d/2) zeta T = d xi0^2/2
    with :func:`cooling_rate`. (With m != 1 the paper's prefactor m appears; here m = 1.)

    Parameters
    ----------
    xi2 : float or array, noise strength xi0^2 (velocity^2 per unit time), > 0.
    alpha : float or array, domain (0, 1) (no steady state at alpha = 1).
    d : int, 2 or 3.
    density : number density n, > 0.
    sigma : diameter, > 0.
    sonine : include the (1 + 3a2/16)^{-2/3} factor.

    Returns
    -------
    T_g : temperature (energy units).
    """
    xi2 = _check_positive(xi2, "xi2")
    a = _check_alpha(alpha, include_one=False)
    d = _check_d(d)
    density = _check_positive(density, "density")
    sigma = float(_check_positive(sigma, "sigma"))
    base = (d * xi2 * math.sqrt(math.pi)
            / ((1.0 - a**2) * solid_angle(d) * density * sigma ** (d - 1))) ** (2.0 / 3.0)
    if sonine:
        base = base * (1.0 + 3.0 * np.asarray(a2_stochastic(a, d)) / 16.0) ** (-2.0 / 3.0)
    return _scalar_or_array(base)


def temperature_gaussian(gamma: ArrayLike, alpha: ArrayLike, d: int, density: ArrayLike,
                         sigma: float = 1.0, sonine: bool = True,
                         variant: str = "corrected") -> ArrayLike:
    r"""Stationary temperature under the Gaussian (anti-drag) thermostat dv/dt = gamma v.

    Paper eq. (temperaturegauss) with the exact Sonine factor of docs/theory.md §H4::

        T = ( 2 sqrt(pi) gamma d / ((1-alpha^2) Omega_d n sigma^{d-1}) )^2 (1 + 3 a2/16)^{-2}

    a2 = :func:`a2_gaussian` (``variant``); factor omitted when ``sonine=False``.
    Independent derivation (agrees with the paper): injection 2 gamma E =
    gamma d T per particle balances the collisional loss
    (1-alpha^2) n sigma^{d-1} Omega_d T^{3/2} (1 + 3a2/16) / (2 sqrt(pi))
    (see :func:`temperature_stochastic`), i.e. gamma = zeta/2.

    Parameters
    ----------
    gamma : float or array, anti-drag rate (inverse time), > 0.
    alpha : float or array, domain (0, 1).
    d : int, 2 or 3.   density : > 0.   sigma : > 0.
    sonine : include the (1 + 3a2/16)^{-2} factor.
    variant : {"corrected", "printed"} for :func:`a2_gaussian`.

    Returns
    -------
    T : temperature (energy units).
    """
    g = _check_positive(gamma, "gamma")
    a = _check_alpha(alpha, include_one=False)
    d = _check_d(d)
    density = _check_positive(density, "density")
    sigma = float(_check_positive(sigma, "sigma"))
    _check_choice(variant, "variant", _VARIANTS)
    base = (2.0 * math.sqrt(math.pi) * g * d
            / ((1.0 - a**2) * solid_angle(d) * density * sigma ** (d - 1))) ** 2
    if sonine:
        base = base * (1.0 + 3.0 * np.asarray(a2_gaussian(a, d, variant=variant)) / 16.0) ** (-2.0)
    return _scalar_or_array(base)


def characteristic_function_uncorrelated(k: ArrayLike, N: int, T: float, alpha: float, d: int,
                                         thermostat: str = "stochastic",
                                         variant: str = "corrected") -> ArrayLike:
    r"""Characteristic function of E = sum_i |v_i|^2/2 for N uncorrelated Sonine particles.

    Derived in docs/theory.md §H5.

    Paper, unlabeled equation just before eq. (sigmauncorr)::

        P_N(k) = (1 - i k T)^{-N d/2}
                 [1 + d(d+2)/8 a2 ((1 - i k T)^{-2} - 2 (1 - i k T)^{-1} + 1)]^N

    giving <E> = d N T/2, Var E = (d/2) N T^2 (1 + (d+2) a2/2).
    Principal branch of (1 - i k T) (Re > 0); the bracket is raised to the
    integer power N, which is single valued.

    Parameters
    ----------
    k : float or array, conjugate variable (inverse energy), real.
    N : int >= 1, number of particles.
    T : float > 0, temperature.
    alpha : float in (0, 1].
    d : int, 2 or 3.
    thermostat, variant : choice of a2 as in :func:`sigma_E2_uncorrelated`.

    Returns
    -------
    complex array, P_N(k) = <exp(i k E)>.
    """
    k = np.asarray(k, dtype=float)
    if not np.all(np.isfinite(k)):
        raise ValueError(f"k={_fmt(k[~np.isfinite(k)])} outside (-inf, inf)")
    N = _check_posint(N, "N")
    T = float(_check_positive(T, "T"))
    if np.ndim(alpha) != 0:
        raise ValueError(f"alpha={_fmt(alpha)} outside scalars in (0, 1]")
    _check_alpha(alpha)
    d = _check_d(d)
    _check_choice(variant, "variant", _VARIANTS)
    a2 = float(_a2_thermostat(alpha, d, thermostat, variant))
    u = 1.0 / (1.0 - 1j * k * T)
    bracket = 1.0 + d * (d + 2) / 8.0 * a2 * (u**2 - 2.0 * u + 1.0)
    return _scalar_or_array(u ** (0.5 * N * d) * bracket**N)


# --------------------------------------------------------------------------
# Section II: hydrodynamic profile of the vibrated gas
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class TransportCoefficients:
    """Reduced Navier-Stokes coefficients (first Sonine approximation, docs/theory.md §V3).

    All fields dimensionless (float or array, same shape as alpha).
    """

    a2: ArrayLike
    zeta_star: ArrayLike
    nu_kappa_star: ArrayLike
    kappa_star: ArrayLike
    mu_star: ArrayLike


def transport_coefficients(alpha: ArrayLike, d: int) -> TransportCoefficients:
    r"""Reduced cooling rate and heat-flux coefficients of the dilute IHS gas.

    docs/theory.md §V3 (Brey, Dufty, Kim, Santos 1998), with a2 = :func:`a2_hcs`::

        zeta*   = (d+2)/(4d) (1-alpha^2)(1 + 3 a2/16)
        nu_k*   = (1+alpha)/d [ (d-1)/2 + 3(d+8)(1-alpha)/16 + (4 + 5d - 3(4-d) alpha) a2/512 ]
        kappa*  = (d-1)/d (1 + 2 a2) / (nu_k* - 2 zeta*)
        mu*     = 2 zeta*/(2 nu_k* - 3 zeta*) [ kappa* + (d-1) a2/(d zeta*) ]

    Elastic limit: kappa* -> 1, mu* -> 0. (mu* at alpha = 1 is evaluated as its
    limit 0; a2/zeta* is finite there.)

    Parameters
    ----------
    alpha : float or array, domain (0, 1].
    d : int, 2 or 3.

    Returns
    -------
    TransportCoefficients with a2, zeta_star, nu_kappa_star, kappa_star, mu_star
    (kappa = kappa0 kappa*, mu = (T kappa0/n) mu*, zeta = nu0 zeta*).
    """
    a = _check_alpha(alpha)
    d = _check_d(d)
    a2 = np.asarray(a2_hcs(a, d))
    zeta = _zeta_star(a, d, a2)
    nuk = (1.0 + a) / d * (0.5 * (d - 1) + 3.0 * (d + 8) * (1.0 - a) / 16.0
                           + (4.0 + 5.0 * d - 3.0 * (4 - d) * a) * a2 / 512.0)
    kappa = (d - 1.0) / d * (1.0 + 2.0 * a2) / (nuk - 2.0 * zeta)
    elastic = a == 1.0
    zeta_safe = np.where(elastic, 1.0, zeta)
    mu = np.where(elastic, 0.0,
                  2.0 * zeta / (2.0 * nuk - 3.0 * zeta) * (kappa + (d - 1.0) * a2 / (d * zeta_safe)))
    return TransportCoefficients(*(_scalar_or_array(np.asarray(x, dtype=float))
                                   for x in (a2, zeta, nuk, kappa, mu)))


def a_profile(alpha: ArrayLike, d: int) -> ArrayLike:
    r"""Coefficient a(alpha) of the temperature profile, eq. (tempprofile).

    Derived in docs/theory.md §V2-§V3: d^2 sqrt(T)/d ell^2 = a sqrt(T) with::

        a = 16 (d-1) Gamma((d+1)/2)^2 / ((d+2)^3 Gamma(d/2)^2) * zeta* / (kappa* - mu*)

    (d = 2: pi zeta*/(16(kappa*-mu*)); d = 3: 128 zeta*/(125 pi (kappa*-mu*))),
    coefficients from :func:`transport_coefficients`. Check values (d = 2):
    a(0.90) = 2.163e-2, a(0.95) = 1.034e-2, a(0.99) = 1.986e-3; quasi-elastic
    limit pi(1-alpha^2)/32 in 2D; a(1) = 0.

    Parameters
    ----------
    alpha : float or array, domain (0, 1].
    d : int, 2 or 3.

    Returns
    -------
    a : dimensionless (ell is dimensionless, eq. lscale).
    """
    a = _check_alpha(alpha)
    d = _check_d(d)
    tc = transport_coefficients(a, d)
    pref = 16.0 * (d - 1) * math.gamma(0.5 * (d + 1)) ** 2 / ((d + 2) ** 3 * math.gamma(0.5 * d) ** 2)
    return _scalar_or_array(pref * np.asarray(tc.zeta_star)
                            / (np.asarray(tc.kappa_star) - np.asarray(tc.mu_star)))


def a_profile_alpha_min(d: int) -> float:
    r"""The restitution below which a(alpha) (:func:`a_profile`) is not positive.

    kappa* - mu* (:func:`transport_coefficients`, the first Sonine approximation) changes
    sign at this alpha (d = 2: 0.3449, d = 3: 0.1878): a(alpha) falls from +inf above it to
    -inf below, so that eq. (tempprofile), cosh(sqrt(a) ...), has no real profile below it
    (temperature_profile raises).  Found by bisection to 1e-15.

    Parameters
    ----------
    d : int, 2 or 3.
    """
    d = _check_d(d)
    if d not in _ALPHA_MIN_CACHE:
        def positive(alpha):
            tc = transport_coefficients(alpha, d)
            return float(tc.kappa_star - tc.mu_star) > 0.0

        lo, hi = 1e-6, 0.99  # not positive at lo, positive at hi (checked)
        if positive(lo) or not positive(hi):
            raise RuntimeError(f"kappa* - mu* has no sign change in ({lo}, {hi}) for d={d}")
        while hi - lo > 1e-15:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if positive(mid) else (mid, hi)
        _ALPHA_MIN_CACHE[d] = hi
    return _ALPHA_MIN_CACHE[d]


_ALPHA_MIN_CACHE: dict = {}


def ell_scale_constant(d: int) -> float:
    r"""Constant c_d of the ell scale, eq. (lscale): lambda^{-1} = c_d sigma^{d-1} n.

    docs/theory.md §V1.

    c_d = sqrt(2) pi^{(d-1)/2} / Gamma((d+1)/2)  (c_2 = 2 sqrt 2, c_3 = sqrt(2) pi);
    the paper's C.

    Parameters
    ----------
    d : int, 2 or 3.
    """
    d = _check_d(d)
    return math.sqrt(2.0) * math.pi ** (0.5 * (d - 1)) / math.gamma(0.5 * (d + 1))


def mean_free_path(density: float, d: int = 2, sigma: float = 1.0) -> float:
    r"""Mean free path of a Maxwellian gas, lambda = 1/(c_d sigma^{d-1} n) (docs/theory.md §V1).

    Paper eq. (lscale): dl = dx/lambda; c_d = :func:`ell_scale_constant` (c_2 = 2 sqrt 2).

    Parameters
    ----------
    density : number density n, > 0 (sigma^-d).
    d : int, 2 or 3.   sigma : diameter, > 0.

    Returns
    -------
    lambda : length (sigma).
    """
    n = float(_check_positive(density, "density"))
    d = _check_d(d)
    sigma = float(_check_positive(sigma, "sigma"))
    return 1.0 / (ell_scale_constant(d) * sigma ** (d - 1) * n)


#: the equilibration rule (docs/theory.md §M5), in mean free times: (floor, the
#: coefficient c of c/(1 - alpha^2), the coefficient of (H/lambda)^2 or 0), and its text
EQUILIBRATION_RULE = {"homogeneous": (20.0, 2.0, 0.0, "max(20, 2/(1-alpha^2))"),
                      "vibrated": (0.0, 5.0, 2.0, "max(5/(1-alpha^2), 2 (H/lambda)^2)")}


def equilibration_time(alpha: float, kind: str, H_over_lambda: float = 0.0) -> float:
    r"""Mean free times a run discards as its transient (docs/theory.md §M5).

    The homogeneous gas relaxes its energy in ~1/(1 - alpha^2) mean free times:
    max(20, 2/(1 - alpha^2)) (20 when alpha = 1).  The gas between walls also needs the
    heat to diffuse across the gap, ~(H/lambda)^2 mean free times:
    max(5/(1 - alpha^2), 2 (H/lambda)^2).

    Parameters
    ----------
    alpha : restitution, 0 < alpha <= 1.
    kind : "homogeneous" or "vibrated" (:data:`EQUILIBRATION_RULE`).
    H_over_lambda : the gap in mean free paths at the mean density (vibrated), >= 0.

    Returns
    -------
    mean free times (dimensionless).
    """
    return max(equilibration_terms(alpha, kind, H_over_lambda).values())


def equilibration_terms(alpha: float, kind: str, H_over_lambda: float = 0.0) -> dict:
    """The terms of eq. equilibration (docs/theory.md §M5) whose largest is
    :func:`equilibration_time`: ``floor``, ``relaxation`` (c/(1 - alpha^2), 0 at
    alpha = 1) and ``diffusion`` (c' (H/lambda)^2), in mean free times."""
    floor, c, diffusion, _ = EQUILIBRATION_RULE[kind]
    return {"floor": floor, "relaxation": c / (1.0 - alpha**2) if alpha < 1 else 0.0,
            "diffusion": diffusion * H_over_lambda**2}


def ell_max(N: ArrayLike, L: ArrayLike, d: int, sigma: float = 1.0) -> ArrayLike:
    r"""Maximal ell value, ell_m = c_d sigma^{d-1} N_x, N_x = N / L^{d-1} (docs/theory.md §V1).

    Paper equation after eq. (lscale); c_d = :func:`ell_scale_constant`.

    Parameters
    ----------
    N : number of particles, > 0 (float allowed for scans).
    L : lateral box size (length), > 0; the heated wall has area L^{d-1}.
    d : int, 2 or 3.   sigma : diameter, > 0.

    Returns
    -------
    ell_m : dimensionless (number of mean free paths across the gas).
    """
    N = _check_positive(N, "N")
    L = _check_positive(L, "L")
    d = _check_d(d)
    sigma = float(_check_positive(sigma, "sigma"))
    return _scalar_or_array(ell_scale_constant(d) * sigma ** (d - 1) * N / L ** (d - 1))


def temperature_profile(ell: ArrayLike, T0: float, alpha: float, ell_m: float, d: int) -> ArrayLike:
    r"""Hydrodynamic temperature profile of the vibrated gas, eq. (tempprofile).

    Derived in docs/theory.md §V2.

    T(ell) = T0 [ cosh(sqrt(a) (ell_m - ell)) / cosh(sqrt(a) ell_m) ]^2,
    a = :func:`a_profile`; T(0) = T0, dT/dell(ell_m) = 0.

    Parameters
    ----------
    ell : float or array in [0, ell_m].
    T0 : wall temperature, > 0.
    alpha : float in (0, 1] (scalar).
    ell_m : > 0.
    d : int, 2 or 3.

    Returns
    -------
    T(ell) : energy units, same shape as ell.
    """
    ell = np.asarray(ell, dtype=float)
    T0 = float(_check_positive(T0, "T0"))
    ell_m = float(_check_positive(ell_m, "ell_m"))
    # tolerance for grid end points computed in floating point
    if not np.all(np.isfinite(ell) & (ell >= 0.0) & (ell <= ell_m * (1 + 1e-12))):
        raise ValueError(f"ell={_fmt(ell)} outside [0, ell_m={ell_m}]")
    if np.ndim(alpha) != 0:
        raise ValueError(f"alpha={_fmt(alpha)} outside scalars in (0, 1]")
    d = _check_d(d)
    return temperature_profile_a(ell, T0, float(a_profile(alpha, d)), ell_m)


def temperature_profile_a(ell: ArrayLike, T0: float, a: float, ell_m: float) -> ArrayLike:
    r"""Eq. (tempprofile) for a given coefficient a (>= 0) instead of a(alpha).

    T(ell) = T0 [cosh(sqrt(a) (ell_m - ell))/cosh(sqrt(a) ell_m)]^2: the form fitted with a
    free (``analysis.vibrated.fit_T0_a``).  Domain: ell finite (any real: the fit's model),
    T0 real, a >= 0, ell_m > 0.  Returns T(ell) in the units of T0.
    """
    ell = np.asarray(ell, dtype=float)
    if not (a >= 0.0):
        raise ValueError(f"a={_fmt(a)} is invalid: valid range is a >= 0")
    sa = math.sqrt(a)
    # ratio of cosh written with exponentials to avoid overflow at large ell_m
    u = sa * (ell_m - ell)
    X = sa * ell_m
    # (cosh is even: cosh u = e^|u| (1 + e^-2|u|)/2)
    au = np.abs(u)
    ratio = np.exp(au - X) * (1.0 + np.exp(-2.0 * au)) / (1.0 + math.exp(-2.0 * X))
    return _scalar_or_array(T0 * ratio**2)


# ---- cumulants of the total energy ---------------------------------------

ProfileLike = Union[Callable[[np.ndarray], np.ndarray], np.ndarray]


@functools.lru_cache(maxsize=8)
def _leggauss(n_nodes: int):
    """Gauss-Legendre nodes and weights (numpy's, computed once per ``n_nodes``: the
    workflow evaluates the profile's quadrature for every vibrated run it validates)."""
    x, w = np.polynomial.legendre.leggauss(n_nodes)
    x.flags.writeable = w.flags.writeable = False
    return x, w


def _profile_nodes_weights(T_of_ell, ell, n_nodes: int = 256):
    """Quadrature nodes (temperatures) and weights (ell measure) of a profile.

    ``T_of_ell`` callable: ``ell`` is ell_m (> 0), Gauss-Legendre with ``n_nodes``
    nodes on [0, ell_m]. Otherwise ``T_of_ell`` and ``ell`` are sampled arrays of
    equal length >= 2, ell strictly increasing, trapezoid weights; the span
    ell[-1] - ell[0] plays the role of ell_m.
    Returns (T_nodes, weights, span).
    """
    if callable(T_of_ell):
        ell_m = float(_check_positive(ell, "ell"))
        x, w = _leggauss(n_nodes)
        nodes = 0.5 * ell_m * (x + 1.0)
        weights = 0.5 * ell_m * w
        T = np.asarray(T_of_ell(nodes), dtype=float) * np.ones_like(nodes)
        span = ell_m
    else:
        T = np.asarray(T_of_ell, dtype=float)
        ell = np.asarray(ell, dtype=float)
        if T.ndim != 1 or ell.shape != T.shape or T.size < 2:
            raise ValueError(f"T_of_ell shape {T.shape} and ell shape {ell.shape} outside "
                             "equal 1-d shapes with >= 2 samples")
        dl = np.diff(ell)
        if not np.all(np.isfinite(ell)) or np.any(dl <= 0):
            raise ValueError(f"ell={_fmt(ell)} outside strictly increasing finite grids")
        weights = np.zeros_like(ell)
        weights[:-1] += 0.5 * dl
        weights[1:] += 0.5 * dl
        span = float(ell[-1] - ell[0])
    if not np.all(np.isfinite(T) & (T > 0)):
        raise ValueError(f"T_of_ell={_fmt(T[~(np.isfinite(T) & (T > 0))])} outside (0, inf)")
    return T, weights, span


def _cumulant_prefactor(p: int, variant: str) -> float:
    """(p-1)! of correction C1 ("corrected") or 1 as printed in eq. (energymom)."""
    return float(math.factorial(p - 1)) if variant == "corrected" else 1.0


def cumulant_energy(p: int, T_of_ell: ProfileLike, ell, N: float, d: int,
                    variant: str = "corrected", n_nodes: int = 256) -> float:
    r"""p-th cumulant of the total kinetic energy for an arbitrary profile T(ell).

    From eq. (charfunen), with correction C1 of eq. (energymom) (docs/theory.md §V4, §C1)::

        <E^p>_c = (p-1)! (N d / (2 ell_m)) int_0^{ell_m} T(ell)^p d ell

    ``variant="printed"`` drops (p-1)! (identical for p = 1, 2).

    Parameters
    ----------
    p : int >= 1.
    T_of_ell : callable T(ell) (vectorised) or array of sampled temperatures (> 0).
    ell : ell_m (float > 0) if ``T_of_ell`` is callable (Gauss-Legendre,
        ``n_nodes`` nodes), else the sample grid (strictly increasing; its span
        is ell_m; trapezoid rule).
    N : number of particles (> 0).
    d : quadratic degrees of freedom per particle: 2 or 3 (space dimension),
        or 1 for the energy of one Cartesian component (sum v_y^2/2).
    variant : {"corrected", "printed"}.

    Returns
    -------
    <E^p>_c : energy^p.
    """
    p = _check_posint(p, "p")
    N = float(_check_positive(N, "N"))
    d = _check_d(d, allowed=(1, 2, 3))
    variant = _check_choice(variant, "variant", _VARIANTS)
    T, w, span = _profile_nodes_weights(T_of_ell, ell, n_nodes)
    return _cumulant_prefactor(p, variant) * 0.5 * N * d / span * float(np.sum(w * T**p))


def effective_parameters(T_of_ell: ProfileLike, ell, N: float, d: int, n_nodes: int = 256) -> dict:
    r"""Aumaitre et al. effective parameters from the first two cumulants (docs/theory.md §V4).

    Paper equations after eq. (energymom): N_f = 2 <E>_c^2/<E^2>_c,
    T_E = <E^2>_c/<E>_c, and the granular temperature T_g = <E>/(N d/2)
    (eq. tgran), with cumulants from :func:`cumulant_energy`.

    Returns
    -------
    dict with "N_f" (dimensionless), "T_E", "T_g" (energy units).
    """
    k1 = cumulant_energy(1, T_of_ell, ell, N, d, n_nodes=n_nodes)
    k2 = cumulant_energy(2, T_of_ell, ell, N, d, n_nodes=n_nodes)
    return {"N_f": 2.0 * k1**2 / k2, "T_E": k2 / k1, "T_g": k1 / (0.5 * float(N) * d)}


def _scaled_profile_integrals(X: np.ndarray):
    r"""Integrals of the cosh^2 profile, scaled to avoid overflow (docs/theory.md §V5).

    I1 = X/2 + sinh(2X)/4 = e^{2X} J1,  I2 = 3X/8 + sinh(2X)/4 + sinh(4X)/32 = e^{4X} J2,
    cosh^2 X = e^{2X} C.  Returns (J1, J2, C).
    """
    e2 = np.exp(-2.0 * X)
    J1 = 0.5 * X * e2 - np.expm1(-4.0 * X) / 8.0
    J2 = 0.375 * X * e2**2 - e2 * np.expm1(-4.0 * X) / 8.0 - np.expm1(-8.0 * X) / 64.0
    C = 0.25 * (1.0 + e2) ** 2
    return J1, J2, C


def _check_X(X):
    return _check_positive(X, "X", allow_zero=True)


def nf_over_Nd(X: ArrayLike) -> ArrayLike:
    r"""N_f/(N d) for the profile (tempprofile): I1^2 / (X I2), X = sqrt(a) ell_m.

    docs/theory.md §V5. Domain X >= 0 (value 1 at X = 0).
    """
    X = _check_X(X)
    J1, J2, _ = _scaled_profile_integrals(X)
    Xs = np.where(X == 0, 1.0, X)
    J2s = np.where(X == 0, 1.0, J2)
    return _scalar_or_array(np.where(X == 0, 1.0, J1**2 / (Xs * J2s)))


def te_over_t0(X: ArrayLike) -> ArrayLike:
    r"""T_E/T0 for the profile (tempprofile): I2 / (cosh^2 X I1), X = sqrt(a) ell_m.

    docs/theory.md §V5. Domain X >= 0 (value 1 at X = 0); minimum 0.4871 at
    X = 2.239, limit 1/2.
    """
    X = _check_X(X)
    J1, J2, C = _scaled_profile_integrals(X)
    J1s = np.where(X == 0, 1.0, J1)
    return _scalar_or_array(np.where(X == 0, 1.0, J2 / (C * J1s)))


def tg_over_t0(X: ArrayLike) -> ArrayLike:
    r"""T_g/T0 for the profile (tempprofile): I1 / (X cosh^2 X), X = sqrt(a) ell_m.

    docs/theory.md §V5, eq. (tgran). Domain X >= 0 (value 1 at X = 0).
    """
    X = _check_X(X)
    J1, _, C = _scaled_profile_integrals(X)
    Xs = np.where(X == 0, 1.0, X)
    return _scalar_or_array(np.where(X == 0, 1.0, J1 / (Xs * C)))


def integral_tp_asymptote(p: int, T0: float, a: ArrayLike) -> ArrayLike:
    r"""Large-ell_m limit of int_0^{ell_m} T^p d ell = T0^p / (2 p sqrt(a)) (docs/theory.md §V6).

    Paper equation before eq. (asympt). Domain: p int >= 1, T0 > 0, a > 0.
    """
    p = _check_posint(p, "p")
    T0 = float(_check_positive(T0, "T0"))
    a = _check_positive(a, "a")
    return _scalar_or_array(T0**p / (2.0 * p * np.sqrt(a)))


def far_wall_density_ratio(X: ArrayLike) -> ArrayLike:
    r"""Density at the elastic wall over the mean density, n(ell_m)/nbar = I1/X.

    docs/theory.md §V6, eq. (farwall): at uniform pressure p = n T (no mean flow), the
    profile (tempprofile) gives n(ell) = p/T(ell), and H = int dx = int T d ell/(c_d p)
    fixes p, so that n(ell_m)/nbar = 1/2 + sinh(2X)/(4X) with X = sqrt(a) ell_m and
    nbar = N/(H L^{d-1}).  It grows as e^{2X}/(8X): the dilute gas the profile assumes
    reaches close packing at the far wall once nbar sigma^d times this ratio reaches the
    close-packed density (2/sqrt 3 in 2D).

    Parameters
    ----------
    X : float or array, >= 0 (value 1 at X = 0).

    Returns
    -------
    n(ell_m)/nbar : dimensionless, >= 1.
    """
    X = _check_X(X)
    J1, _, _ = _scaled_profile_integrals(X)
    Xs = np.where(X == 0, 1.0, X)
    with np.errstate(over="ignore"):
        ratio = np.exp(2.0 * X) * J1 / Xs
    return _scalar_or_array(np.where(X == 0, 1.0, ratio))


def nf_over_Nd_asymptote(X: ArrayLike) -> ArrayLike:
    r"""Eq. (asympt): N_f ~ N d / (sqrt(a) ell_m), i.e. N_f/(N d) ~ 1/X. Domain X > 0."""
    X = _check_positive(X, "X")
    return _scalar_or_array(1.0 / X)


def te_over_t0_asymptote(X: ArrayLike) -> ArrayLike:
    r"""Eq. (asympt): T_E ~ T0/2 (independent of X). Domain X > 0."""
    X = _check_positive(X, "X")
    return _scalar_or_array(np.full_like(X, 0.5))


def tg_over_t0_asymptote(X: ArrayLike) -> ArrayLike:
    r"""Large-X limit of T_g/T0 = 1/(2X) (from the integral asymptote, p = 1). Domain X > 0."""
    X = _check_positive(X, "X")
    return _scalar_or_array(0.5 / X)


# ---- energy pdf by inverse Fourier transform of eq. (charfunen) ---------


#: the default cap on the k grid of :func:`pdf_energy_charfun`
CHARFUN_MAX_K_POINTS = 2**21


def _charfun_grid(T: np.ndarray, nu: np.ndarray, nu_tot: float, Emax: float,
                  rtol: float) -> tuple:
    """(mean, dk, n_k): the k grid of :func:`pdf_energy_charfun` for the slices of
    temperatures ``T`` and gamma shapes ``nu`` (sum ``nu_tot``) and energies up to
    ``Emax``."""
    mean = float(np.sum(nu * T))
    std = math.sqrt(float(np.sum(nu * T**2)))
    Tmax = float(np.max(T))
    log_Tgeo = float(np.sum(nu * np.log(T))) / nu_tot
    # period of the aliasing (Poisson summation)
    period = Emax + mean + 40.0 * (std + Tmax)
    dk = 2.0 * math.pi / period
    # truncation: (1/pi) int_kmax^inf (k T_geo)^{-nu} dk <= target
    target = rtol / (math.sqrt(2.0 * math.pi) * std)
    R = math.log(target) + log_Tgeo + math.log(nu_tot - 1.0) + math.log(math.pi)
    y = -R / (nu_tot - 1.0)                    # log(k_max T_geo)
    k_max = math.exp(min(y - log_Tgeo, 700.0))
    return mean, dk, int(min(math.ceil(k_max / dk), 2**62))


def charfun_k_points(E_max: float, T_of_ell: ProfileLike, ell, N: float, d: int,
                     rtol: float = 1e-12, n_nodes: int = 256) -> int:
    r"""The k points :func:`pdf_energy_charfun` needs for energies up to ``E_max`` (it
    refuses more than its ``max_k_points``, default CHARFUN_MAX_K_POINTS): few for a flat
    profile, about N e^X for the profile of eq. (tempprofile), X = sqrt(a) ell_m.

    Parameters as for :func:`pdf_energy_charfun`; ``E_max`` >= 0 (energy units).  A profile
    whose temperatures leave (0, inf) in the double range is a ValueError, as there.
    """
    N = float(_check_positive(N, "N"))
    d = _check_d(d, allowed=(1, 2, 3))
    nu_tot = 0.5 * N * d
    if nu_tot <= 2.0:
        raise ValueError(f"N={N} outside N*d/2 > 2 (d={d})")
    T, w, span = _profile_nodes_weights(T_of_ell, ell, n_nodes)
    return _charfun_grid(T, nu_tot * w / span, nu_tot, max(float(E_max), 0.0), float(rtol))[2]


def pdf_energy_charfun(E: ArrayLike, T_of_ell: ProfileLike, ell, N: float, d: int,
                       rtol: float = 1e-12, n_nodes: int = 256,
                       max_k_points: int = CHARFUN_MAX_K_POINTS) -> ArrayLike:
    r"""Total-energy pdf: numerical inverse Fourier transform of eq. (charfunen).

    docs/theory.md §V4.

    P~(k) = exp( -(N d/(2 ell_m)) int_0^{ell_m} log(1 - i k T(ell)) d ell ),
    P(E) = (1/pi) Re int_0^inf e^{-i k E} P~(k) dk.

    Method: the ell integral is replaced by the quadrature of
    :func:`cumulant_energy` (Gauss-Legendre for a callable, trapezoid for
    samples), so P~ is exactly the product of gamma characteristic functions of
    eq. (prod). The k integral uses the trapezoid rule, which for this analytic
    integrand is exact up to (i) aliasing: the result is sum_m P(E + 2 pi m/dk),
    made negligible by choosing the period 2 pi/dk >= max(E) + <E> + 40 (std + T_max);
    (ii) truncation at k_max, bounded rigorously by
    |P~(k)| <= (k T_geo)^{-N d/2}, T_geo the geometric mean temperature, so that
    the truncation error is <= rtol/(sqrt(2 pi) std) (rtol times a Gaussian peak
    density). A flat profile T = T0 reproduces the gamma law of shape N d/2 and
    scale T0 (docs/theory.md §V4, §K).

    Parameters
    ----------
    E : float or array, energies (energy units); P = 0 is returned for E <= 0.
    T_of_ell, ell : profile, as in :func:`cumulant_energy`.
    N : number of particles (> 0) with N d/2 > 2 (integrable, fast-decaying P~).
    d : 1, 2 or 3 (1: energy of one Cartesian component, sum v_y^2/2).
    rtol : target error relative to the peak density, in (0, 1).
    n_nodes : Gauss-Legendre nodes for a callable profile.
    max_k_points : cap on the k grid size; a ValueError is raised if the
        requested ``rtol`` would need more (small N d/2).

    Returns
    -------
    P(E) : probability density (1/energy), same shape as E.
    """
    E = np.asarray(E, dtype=float)
    if not np.all(np.isfinite(E)):
        raise ValueError(f"E={_fmt(E[~np.isfinite(E)])} outside (-inf, inf)")
    N = float(_check_positive(N, "N"))
    d = _check_d(d, allowed=(1, 2, 3))
    nu_tot = 0.5 * N * d
    if nu_tot <= 2.0:
        raise ValueError(f"N={N} outside N*d/2 > 2 (d={d})")
    rtol = float(rtol)
    if not (0.0 < rtol < 1.0):
        raise ValueError(f"rtol={rtol} outside (0, 1)")
    T, w, span = _profile_nodes_weights(T_of_ell, ell, n_nodes)
    nu = nu_tot * w / span                     # gamma shapes of the slices, sum = N d/2
    Emax = max(float(np.max(E)) if E.size else 0.0, 0.0)
    mean, dk, n_k = _charfun_grid(T, nu, nu_tot, Emax, rtol)
    if n_k > max_k_points:
        raise ValueError(f"rtol={rtol} outside reach for N*d/2={nu_tot}: needs {n_k} k points "
                         f"> max_k_points={max_k_points}")
    Ef = E.ravel()
    out = np.zeros(Ef.shape)
    shift = Ef - mean
    # k = 0 term (weight 1/2, P~(0) = 1)
    out += 0.5
    chunk = max(1, int(2**22 // max(T.size, Ef.size, 1)))
    for start in range(1, n_k + 1, chunk):
        kk = dk * np.arange(start, min(n_k, start + chunk - 1) + 1)
        logphi = -(np.log1p(-1j * np.outer(kk, T)) @ nu) - 1j * kk * mean  # e^{-ik<E>} P~(k)
        phi = np.exp(logphi)
        out += np.real(np.exp(-1j * np.outer(shift, kk)) @ phi)
    out *= dk / math.pi
    out = np.where(Ef > 0.0, out, 0.0)
    return _scalar_or_array(out.reshape(E.shape))


# ---- local (strip) energy ---------------------------------------------------


def strip_empty_probability(n_dx: ArrayLike, variant: str = "corrected") -> ArrayLike:
    r"""Weight of the point mass delta(eps) of the strip-energy pdf.

    Correction C3 (docs/theory.md §C3) of eq. (eq:pdfstripe2): the probability of an empty
    strip, P_d(0) = exp(-n dx) (eq. pdfstripe1 with Poisson occupation).
    ``variant="printed"`` returns the printed 2 exp(-n dx), which
    over-normalises the pdf.

    Parameters
    ----------
    n_dx : mean occupation n(x) dx of the strip, >= 0.
    variant : {"corrected", "printed"}.
    """
    n = _check_positive(n_dx, "n_dx", allow_zero=True)
    variant = _check_choice(variant, "variant", _VARIANTS)
    return _scalar_or_array((1.0 if variant == "corrected" else 2.0) * np.exp(-n))


def _strip_pdf_bessel_2d(eps, n, T):
    r"""eq. (eq:pdfstripe2), continuous part (d = 2), via I1(z) = ive(1, z) e^z."""
    e = np.where(eps > 0, eps, 1.0)
    z = 2.0 * np.sqrt(n * e / T)
    val = np.exp(-n - e / T + z) * np.sqrt(n / (T * e)) * special.ive(1, z)
    val = np.where(eps > 0, val, np.where(eps == 0, np.exp(-n) * n / T, 0.0))
    return val


def _strip_pdf_poisson(eps, n, T, d, tol):
    r"""eq. (eq:pdfstripe1), continuous part: sum_{i>=1} Poisson(i; n) gamma(eps; i d/2, T).

    The terms t_i are log-concave in i (log Poisson and -log Gamma(i d/2) are
    concave), so the ratios t_{i+1}/t_i decrease and the neglected tail beyond
    i_max is <= t_{i_max} r/(1-r), r = t_{i_max}/t_{i_max-1}. i_max is doubled
    until this bound is <= tol times the partial sum at every eps (relative
    truncation error <= tol).
    """
    if n == 0.0:
        return np.zeros_like(eps)
    imax = max(2, int(math.ceil(n + 10.0 * math.sqrt(n) + 20.0)))
    while True:
        i = np.arange(1, imax + 1)
        from scipy import stats  # imported here: scipy.stats costs 2 s at start-up

        logp = stats.poisson.logpmf(i, n)
        with np.errstate(divide="ignore", invalid="ignore"):
            logt = logp[None, :] + stats.gamma.logpdf(eps[:, None], a=0.5 * d * i[None, :], scale=T)
        logsum = special.logsumexp(logt, axis=1)
        with np.errstate(invalid="ignore"):
            logr = logt[:, -1] - logt[:, -2]
            r = np.exp(np.minimum(logr, 0.0))
            tail_ok = (logr < 0.0) & (logt[:, -1] + np.log(r) - np.log1p(-r) - logsum <= math.log(tol))
        tail_ok |= ~np.isfinite(logsum) | (logt[:, -1] == -np.inf)
        if np.all(tail_ok):
            return np.exp(logsum)
        imax *= 2


def strip_energy_pdf(eps: ArrayLike, n_dx: float, T: float, d: int = 2, method: str = "auto",
                     tol: float = 1e-15) -> ArrayLike:
    r"""Continuous part of the pdf of the energy in a strip of mean occupation n dx.

    Derived in docs/theory.md §V8.

    Paper eq. (eq:pdfstripe1) with Poisson occupation: the continuous part is
    sum_{i>=1} e^{-n dx} (n dx)^i/i! f_{1/T, i d/2}(eps); the point mass
    :func:`strip_empty_probability` delta(eps) is excluded, so the continuous
    part integrates to 1 - exp(-n dx). For d = 2 it equals eq. (eq:pdfstripe2)::

        e^{-n dx - eps/T} sqrt(n dx/(T eps)) I_1(2 sqrt(n dx eps/T))

    ``method``: "bessel" (d = 2 only), "poisson" (any d), "auto" (bessel for
    d = 2, else poisson). The Poisson sum is truncated adaptively so that the
    relative truncation error is <= ``tol`` at every eps (log-concavity bound
    on the neglected terms).

    Parameters
    ----------
    eps : float or array, strip energy (energy units); 0 for eps < 0.
    n_dx : mean number of particles in the strip, n(x) dx, >= 0 (scalar).
    T : local temperature, > 0 (scalar).
    d : 1, 2 or 3 (1: one Cartesian component).
    method : {"auto", "bessel", "poisson"}.
    tol : Poisson tail tolerance, in (0, 1).

    Returns
    -------
    pdf (1/energy), same shape as eps.
    """
    eps = np.asarray(eps, dtype=float)
    n = float(_check_positive(n_dx, "n_dx", allow_zero=True))
    T = float(_check_positive(T, "T"))
    d = _check_d(d, allowed=(1, 2, 3))
    method = _check_choice(method, "method", ("auto", "bessel", "poisson"))
    if not (0.0 < tol < 1.0):
        raise ValueError(f"tol={tol} outside (0, 1)")
    if method == "bessel" and d != 2:
        raise ValueError(f"d={d} outside {{2}} for method='bessel'")
    if method == "auto":
        method = "bessel" if d == 2 else "poisson"
    flat = eps.ravel()
    if method == "bessel":
        out = _strip_pdf_bessel_2d(flat, n, T)
    else:
        out = np.where(flat >= 0, _strip_pdf_poisson(np.where(flat >= 0, flat, 0.0), n, T, d, tol), 0.0)
    return _scalar_or_array(out.reshape(eps.shape))


def strip_energy_cumulant(p: int, n_dx: ArrayLike, T: ArrayLike, d: int) -> ArrayLike:
    r"""Cumulants of the strip energy, eq. (eq:localcumulant) (correct as printed).

    docs/theory.md §V8.

    <eps^p>_c = n dx T^p d(d+2)...(d+2p-2) / 2^p = n dx T^p Gamma(d/2+p)/Gamma(d/2)
    (compound Poisson: n dx times the p-th moment of one particle's energy).

    Parameters
    ----------
    p : int >= 1.   n_dx : >= 0.   T : > 0.
    d : 1, 2 or 3 (1: one Cartesian component).

    Returns
    -------
    <eps^p>_c : energy^p.
    """
    p = _check_posint(p, "p")
    n = _check_positive(n_dx, "n_dx", allow_zero=True)
    T = _check_positive(T, "T")
    d = _check_d(d, allowed=(1, 2, 3))
    return _scalar_or_array(n * T**p * special.poch(0.5 * d, p))


#: the occupation laws of :func:`strip_energy_covariance` (docs/theory.md §V10)
OCCUPATIONS = ("fixed", "poisson", "multinomial")


def strip_energy_covariance(n_dx: ArrayLike, T: ArrayLike, d: int,
                            occupation: Union[str, np.ndarray] = "poisson",
                            N: Optional[float] = None) -> np.ndarray:
    r"""Covariance matrix of the strip energies of independent particles, eq. (stripcov).

    docs/theory.md §V10.  Every particle's velocity is independent of every other and of
    the positions, Maxwellian at its strip's temperature; the occupations N_s may
    fluctuate.  Given the occupations, strip s holds a sum of N_s gamma variables of
    mean m_s = (d/2) T_s and variance v_s = (d/2) T_s^2, so (law of total covariance)::

        Cov(E_s, E_s') = delta_ss' <N_s> v_s + m_s m_s' K_ss',   K_ss' = Cov(N_s, N_s')

    with the occupation covariance K of

    - ``"fixed"``: K = 0, the paper's uncorrelated gas (eqs. prod, charfunen: each layer
      holds exactly its mean number); the sum of the matrix is the discrete eq.
      (energymom) at p = 2, sum_s <N_s> (d/2) T_s^2;
    - ``"poisson"``: independent strips, K = diag(<N_s>); the diagonal is eq.
      (localcumulant) at p = 2 (:func:`strip_energy_cumulant`), the rest zero;
    - ``"multinomial"``: N particles placed independently, in strip s with probability
      <N_s>/N: K = diag(<N_s>) - <N_s><N_s'>/N.  The sum of the matrix is then
      sum_s <N_s><e^2>_s - <E>^2/N, N times the variance of one particle's energy;
    - an (S, S) array: a given (e.g. measured) occupation covariance K.

    Parameters
    ----------
    n_dx : array of shape (S,), >= 0
        Mean occupation <N_s> of every strip (disks per strip, as in eq. localcumulant).
    T : array of shape (S,), > 0
        Temperature of every strip (energy units, k_B = 1).
    d : {1, 2, 3}
        Quadratic degrees of freedom per particle (space dimension; 1: one component).
    occupation : {"fixed", "poisson", "multinomial"} or array of shape (S, S)
        The law of the occupations (see above); an array must be symmetric.
    N : float, optional
        Number of particles of ``"multinomial"`` (> 0; default: the sum of ``n_dx``).

    Returns
    -------
    ndarray of shape (S, S)
        Cov(E_s, E_s'), energy^2.

    Raises
    ------
    ValueError
        Outside the domain: n_dx < 0, T <= 0, shapes that differ, an unknown occupation, a
        non-symmetric or wrongly shaped array, N <= 0.
    """
    n = np.atleast_1d(_check_positive(n_dx, "n_dx", allow_zero=True))
    T = np.atleast_1d(_check_positive(T, "T"))
    d = _check_d(d, allowed=(1, 2, 3))
    if n.ndim != 1 or n.shape != T.shape:
        raise ValueError(f"n_dx and T must be 1-D of one length; got shapes {n.shape} and {T.shape}")
    mean, var = 0.5 * d * T, 0.5 * d * T**2   # one particle's energy: gamma(d/2, T)
    if isinstance(occupation, str):
        _check_choice(occupation, "occupation", OCCUPATIONS)
        K = np.diag(n) if occupation != "fixed" else np.zeros((n.size, n.size))
        if occupation == "multinomial":
            total = float(n.sum()) if N is None else float(_check_positive(N, "N"))
            K = K - np.outer(n, n) / total
    else:
        K = np.asarray(occupation, dtype=float)
        if K.shape != (n.size, n.size) or not np.allclose(K, K.T, rtol=1e-12, atol=0.0):
            raise ValueError(f"occupation: a symmetric ({n.size}, {n.size}) array or one of "
                             f"{OCCUPATIONS}; got shape {K.shape}")
    return np.diag(n * var) + np.outer(mean, mean) * K


def cm_frame_factor(N: int) -> float:
    r"""Finite-N factor N/(N-1) of sigma_E^2 measured in the centre-of-mass frame.

    A momentum-conserving gas of N particles has (N-1) d kinetic degrees of
    freedom (docs/theory.md §M3, §H7). For uncorrelated velocities the
    centre-of-mass-frame energy is a sum of (N-1) d/2 independent gamma
    variables, so eq. (eq:sigmae), which normalises by N, gives
    sigma_E^2 = (2/d) N/(N-1) instead of 2/d. The analytic sigma_E^2 of the paper
    (eqs. sigmauncorr, eq:sigmaegauss) are N -> infinity limits; multiplying them
    by this factor is the leading finite-N correction for comparison with
    simulations (it is exact for the uncorrelated gas, and the O(1/N) correlation
    corrections of Brey et al. are not included).

    Parameters
    ----------
    N : int, number of particles, >= 2.

    Returns
    -------
    float, N/(N-1) (dimensionless).
    """
    N = _check_posint(N, "N", minimum=2)
    return N / (N - 1.0)


def sigma_E2_stochastic_elastic_limit(d: int, N: Optional[int] = None) -> float:
    r"""sigma_E^2 of the white-noise-driven gas in the elastic limit alpha -> 1.

    Derived in docs/theory.md §H8 (correction C5, §C5: the paper's "~ d/sqrt(2)" cannot be
    right). As alpha -> 1 at fixed T the collisions relax the velocity
    distribution at fixed energy much faster than the energy itself relaxes
    (rate ~ (1 - alpha^2) nu), so the centre-of-mass-frame energy E obeys the
    one-dimensional Ito equation

        dE = [ (N-1) d xi0^2 / 2 - B E^{3/2} ] dt + sqrt(2 xi0^2 E) dW,

    the injection of momentum-conserving white noise (drift and the martingale
    sum_i c_i . dW_i) against the collisional loss of hard spheres, which for a
    distribution of fixed shape scales as E^{3/2}. Its stationary density is a
    generalised gamma law, P(E) ~ E^{k-1} exp(-(2B/(3 xi0^2)) E^{3/2}) with
    k = (N-1) d/2, i.e. Y = const E^{3/2} ~ Gamma(a), a = 2k/3 = (N-1) d/3, and

        sigma_E^2 = N [ Gamma(a + 4/3) Gamma(a) / Gamma(a + 2/3)^2 - 1 ]
                  -> (4/(3d)) N/(N-1) -> 4/(3d)  (N -> infinity),

    that is 2/3 in 2D: (2/3) of the equilibrium value 2/d, because the loss
    grows as E^{3/2} and pulls fluctuations back faster than a linear restoring
    force would. Without the noise term (Gaussian thermostat) the same
    argument gives sigma_E^2 -> 0, as eq. (eq:b) does.

    Parameters
    ----------
    d : int, 2 or 3.
    N : int >= 2, optional. None gives the N -> infinity limit 4/(3d).

    Returns
    -------
    float, sigma_E^2 (dimensionless, eq. sigmae normalisation with N).
    """
    d = _check_d(d)
    if N is None:
        return 4.0 / (3.0 * d)
    N = _check_posint(N, "N", minimum=2)
    from scipy.special import poch  # Gamma(a+m)/Gamma(a), accurate for large a

    a = (N - 1) * d / 3.0
    return N * (poch(a, 4.0 / 3.0) / poch(a, 2.0 / 3.0) ** 2 - 1.0)
