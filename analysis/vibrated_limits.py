"""What the analysis of the vibrated gas (:mod:`analysis.vibrated`) needs of a run's
parameters, as its own constants and functions: the profile's bins and the bins of the T0
fit, the k grid of the E_y pdf, the frames in which the paper's strip holds a disk, the
fewest production frames.  numpy and the theory only (no MDAnalysis), so that the schema
(workflow/schema.py) checks them before a run at no import cost.
"""
from __future__ import annotations

import math

import numpy as np

from . import estimators, theory

#: Fig. localenergypdf: a strip of width 1.66 sigma at x = H/2
PAPER_STRIP_WIDTH = 1.66


#: the bins of the T0 fit (analysis.vibrated.fit_T0): those whose centre lies at
#: l >= FIT_ELL_MIN (the hydrodynamic bulk, outside the layer next to the driving wall), at
#: least FIT_MIN_BINS
FIT_ELL_MIN = 1.0
FIT_MIN_BINS = 3


#: the profile of a run has at least PROFILE_MIN_BINS bins (:func:`profile_bins`)
PROFILE_MIN_BINS = 10
#: the centres of the disks keep half a diameter from the driving wall (fix wall/vibrating's
#: contact at |x - x_w| = sigma/2): the profile's first bins are empty.  The far wall is
#: taken at x = H (the DSMC's reflects the centres there), which packs the gas the most
DRIVING_WALL_GAP = 0.5
#: bins beyond FIT_MIN_BINS that the gas at its mean density must give the T0 fit
#: (:func:`min_fit_wall_distance`): the real gas is denser towards the far wall, whose bins
#: then hold more of l (measured, the three methods, every wall, alpha 0.4 to 0.9: the
#: third last bin up to 20 % below the l of the mean density)
FIT_BINS_MARGIN = 1


def profile_bins(H: float, mean_free_path: float) -> int:
    """The bins (strips) of a run's profile (analysis.vibrated.summarize_run): about half a
    mean free path ``mean_free_path`` (at the mean density) wide, at least 1 sigma, and at
    least :data:`PROFILE_MIN_BINS` of them: max(10, round(H / max(1, lambda/2)))."""
    return max(PROFILE_MIN_BINS, int(round(H / max(1.0, 0.5 * mean_free_path))))


def predicted_fit_bins(H: float, density: float, wall_top: float = 0.0) -> int:
    """How many bins of the profile of a run (:func:`profile_bins`) the T0 fit would use
    (centre at l >= FIT_ELL_MIN, :func:`fit_T0`) if the gas filled g < x < H at a uniform
    density, g = ``wall_top`` (the driving wall's highest position: A for the sine wall,
    else 0) + DRIVING_WALL_GAP: l = c_2 n' (x - g) (analysis.vibrated.ell_transform,
    theory.ell_scale_constant), n' = density H/(H - g), so that l_m = c_2 density H =
    H/lambda.  The real gas is denser towards the far wall, whose bins then lie at smaller
    l (FIT_BINS_MARGIN)."""
    c = theory.ell_scale_constant(2)
    nbins = profile_bins(H, 1.0 / (c * density))
    x = H * (np.arange(nbins) + 0.5) / nbins
    gap = wall_top + DRIVING_WALL_GAP
    if H <= gap:
        return 0
    ell = c * density * H * np.clip(x - gap, 0.0, None) / (H - gap)
    return int(np.count_nonzero(ell >= FIT_ELL_MIN))


def min_fit_wall_distance(density: float, wall_top: float = 0.0) -> float:
    """The smallest wall distance H (sigma) at the mean ``density`` whose profile gives the T0
    fit FIT_MIN_BINS + FIT_BINS_MARGIN bins (:func:`predicted_fit_bins`, non-decreasing in
    H; ``wall_top`` as there), to a relative 1e-12: with a smaller H the fit of the measured
    profile may lack bins (:func:`fit_T0`, a ValueError after the simulation)."""
    need = FIT_MIN_BINS + FIT_BINS_MARGIN
    lam = 1.0 / (theory.ell_scale_constant(2) * density)
    lo, hi = FIT_ELL_MIN * lam, 2.0 * FIT_ELL_MIN * lam + wall_top + DRIVING_WALL_GAP
    while predicted_fit_bins(hi, density, wall_top) < need:
        lo, hi = hi, 2.0 * hi
    while hi - lo > 1e-12 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if predicted_fit_bins(mid, density, wall_top) >= need else (mid, hi)
    return hi


#: the E_y/2 up to which :func:`energy_y_pdf_k_points` counts the k points: this many times
#: the theory's mean + 6 standard deviations (the histogram of a measured E_y, in units of
#: the fitted T0, stays within it unless the theory's mean is 50 % off)
PDF_ENERGY_FACTOR = 1.5


def _theory_profile(N: int, H: float, density: float, alpha: float):
    """(T(l) at T0 = 1, l_m) of a run of N disks between walls H apart at ``density``."""
    ell_m = float(theory.ell_max(N, N / (H * density), 2))
    return (lambda ell: theory.temperature_profile(ell, 1.0, alpha, ell_m, 2)), ell_m


def energy_y_pdf_k_points(N: int, H: float, density: float, alpha: float) -> int:
    """The k points that the characteristic-function pdf of E_y (analysis.vibrated.energy_y_pdf,
    theory.pdf_energy_charfun on the fitted profile) of a run needs, by
    theory.charfun_k_points at T0 = 1 (the count does not depend on T0) up to
    PDF_ENERGY_FACTOR (mean + 6 std) of the theory's E_y/2 (theory.cumulant_energy);
    about N e^X, X = sqrt(a) l_m.  The analysis fails above theory.CHARFUN_MAX_K_POINTS;
    a profile whose far-wall temperature T0/cosh^2 X is no positive double counts 2^62."""
    T, ell_m = _theory_profile(N, H, density, alpha)
    if not float(T(np.array([ell_m]))[0]) > 0.0:
        return 2**62
    mean = float(theory.cumulant_energy(1, T, ell_m, N, 1))
    std = math.sqrt(float(theory.cumulant_energy(2, T, ell_m, N, 1)))
    return theory.charfun_k_points(PDF_ENERGY_FACTOR * (mean + 6.0 * std), T, ell_m, N, 1)


def max_pdf_wall_distance(N: int, density: float, alpha: float, hi: float) -> float | None:
    """The largest H <= ``hi`` whose :func:`energy_y_pdf_k_points` are within
    theory.CHARFUN_MAX_K_POINTS (they grow with H), to a relative 1e-6; None if not even H
    = 2 sigma is."""
    def ok(H):
        return energy_y_pdf_k_points(N, H, density, alpha) <= theory.CHARFUN_MAX_K_POINTS

    if ok(hi):
        return hi
    lo = 2.0
    if not ok(lo):
        return None
    while hi - lo > 1e-6 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


#: analysis.vibrated.strip_pdf histograms the samples (series rows) in which the paper's strip
#: holds a disk: it needs estimators.TAU_MIN_SAMPLES of them; a run is refused unless the theory's profile expects
#: STRIP_SAMPLES_MARGIN times as many (:func:`strip_samples_needed`)
STRIP_SAMPLES_MARGIN = 4.0


def paper_strip_occupation(N: int, H: float, density: float, alpha: float) -> float:
    """<N> of the paper's strip (PAPER_STRIP_WIDTH wide at x = H/2, analysis.vibrated.summarize_run)
    by the theory's profile: n = p/T(l) at uniform pressure (theory.far_wall_density_ratio),
    x(l)/H = 1 - G(u)/G(X), u = sqrt(a) (l_m - l), G(u) = 2u + sinh 2u, so that at x = H/2,
    G(u) = G(X)/2, and n/nbar = G(X)/(4 X cosh^2 u) (1 at X = 0)."""
    L = N / (H * density)
    X = math.sqrt(float(theory.a_profile(alpha, 2))) * float(theory.ell_max(N, L, 2))
    if X < 1e-8:
        ratio = 1.0
    else:
        def scaled_G(u):  # e^{-2X} G(u), u <= X
            return 2.0 * u * math.exp(-2.0 * X) + 0.5 * (math.exp(2.0 * (u - X))
                                                         - math.exp(-2.0 * (u + X)))
        half = 0.5 * scaled_G(X)
        lo, hi = 0.0, X
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if scaled_G(mid) < half else (lo, mid)
        u = 0.5 * (lo + hi)
        # cosh^2 u e^{-2X} = (e^{u - X} + e^{-u - X})^2 / 4
        ratio = scaled_G(X) / (X * (math.exp(u - X) + math.exp(-u - X)) ** 2)
    return PAPER_STRIP_WIDTH * L * density * ratio


def strip_samples_needed(N: int, H: float, density: float, alpha: float) -> float:
    """The production samples in which the theory's profile expects STRIP_SAMPLES_MARGIN x
    estimators.TAU_MIN_SAMPLES non-empty paper strips (:func:`paper_strip_occupation`, empty
    with probability theory.strip_empty_probability); inf if the strip is never occupied."""
    full = 1.0 - float(theory.strip_empty_probability(paper_strip_occupation(N, H, density,
                                                                             alpha)))
    return STRIP_SAMPLES_MARGIN * estimators.TAU_MIN_SAMPLES / full if full > 0 else math.inf


def fewest_production_frames() -> int:
    """The fewest production frames whose profile gets error bars (20 blocks of the
    shortest block length, estimators.block_length at tau_int <= 1/2): a run with fewer is
    extended (workflow.runner) before anything else of the analysis runs."""
    return estimators.JACKKNIFE_MIN_BLOCKS * estimators.block_length(0.0, 1)
