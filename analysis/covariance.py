"""Where the fluctuations of the total energy of the vibrated gas come from: the covariances
of the strip energies (docs/theory.md §V10).

The gas between the walls is cut into S strips along x, the bins of the run's profile
(:func:`analysis.vibrated.summarize_run`: width about half a mean free path at the run's
density).  With E_s the energy of strip s in a frame,

    Var E = sum_s Var E_s + sum_{s != s'} Cov(E_s, E_s')           (exact, frame by frame)
    C(Delta) = sum_{|s - s'| <= Delta} Cov(E_s, E_s'),  C(0) = sum_s Var E_s,  C(S-1) = Var E

and the transverse Fourier modes of the energy density of every strip,
ê_s(k_m) = sum_{i in s} e_i exp(i k_m y_i), k_m = 2 pi m/L, m = 0..M (ê_s(0) = E_s), have the
spectrum S_s(k_m) = <|ê_s(k_m) - <ê_s(k_m)>|^2> (S_s(0) = Var E_s).  Each is set beside
independent particles (eq. stripcov, :func:`analysis.theory.strip_energy_covariance`) at the
measured mean occupations and temperatures of the strips: with fixed occupations (the
paper's uncorrelated theory), with independent Poisson strips (eq. localcumulant), and with
N particles placed independently (multinomial occupations, the number being fixed).

- :class:`EnergyCovariance` (an MDAnalysis ``AnalysisBase``): one pass over the frames of
  an H5MD copy of the dumps; its ``results`` hold every number above with its error bar;
- :func:`covariance_of_run`: the same for one run (a :class:`analysis.records.RunRecord`
  whose ``trajectory`` the workflow supplies), on the run's own strips and production;
- :func:`covariance_row`, :func:`covariance_table`: the numbers of one run, of a scan;
- :func:`saturation_separation`: from which separation C(Delta) no longer changes.

The figures are drawn by :mod:`analysis.figures_vibrated` (``covariance_figures``,
``covariance_scan_figure``) from these results; nothing here draws.

Errors: every error bar is the blocked jackknife of :func:`analysis.estimators.blocked_jackknife`
(mode "means") over the per-frame sums the estimates are functions of, with one block
length for all of them, :func:`analysis.estimators.block_length` of the largest tau_int
(:func:`analysis.estimators.series_tau`) of those sums (the slowest is the total energy's).

Units: m = sigma = k_B = 1 (energies in units of the wall's T0 = 1); x, dx in sigma.
The analysis is 2D (the vibrated gas of the paper): e_i = (v_x^2 + v_y^2)/2.
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterable, Sequence

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase, Results

from . import estimators, theory
from .io import DamagedFileError
from .records import RunRecord, as_records
from .results import Summary, VibratedSummary
from .strips import (FRAME_MODES, StripFrames, StripLayout, reduce_particles,  # noqa: F401
                     transverse_modes)  # transverse_modes: part of this module's API

__all__ = ["EnergyCovariance", "transverse_modes", "saturation_separation",
           "covariance_of_run", "covariance_row", "covariance_table", "scan_groups",
           "DEFAULT_MODES", "ROW_MEASUREMENTS"]

#: transverse modes m = 1..DEFAULT_MODES of :func:`covariance_of_run` (wavelengths L/m):
#: those of a run's frames (analysis.strips.FRAME_MODES)
DEFAULT_MODES = FRAME_MODES
D = 2  # the vibrated gas is two-dimensional


def _cumulative(matrix: np.ndarray, sep: np.ndarray) -> np.ndarray:
    """C(Delta) = sum over |s - s'| <= Delta of ``matrix``, Delta = 0..S-1."""
    return np.cumsum(np.bincount(sep.ravel(), matrix.ravel(), sep.shape[0]))


class EnergyCovariance(AnalysisBase):
    """Strip-energy covariances and transverse spectrum of a 2D gas between walls, one pass.

    Parameters
    ----------
    atomgroup : MDAnalysis AtomGroup (with velocities), every particle of the gas.
    H : float, distance between the walls (the gas occupies 0 < x < H), sigma.
    L : float, width of the periodic direction y, sigma.
    nbins : int, number of strips S (>= 2) of width dx = H/S.
    xlo : float, the box's lower x (added back to MDAnalysis positions,
        :func:`analysis.vibrated.box_xlo`).
    modes : int, the transverse modes m = 1..M (>= 0) besides m = 0.
    block_len : int or None, the jackknife block length in frames; None (default): the rule
        of every error bar, :func:`analysis.estimators.block_length`.

    A particle outside [0, H] (none, in a run that keeps its gas between the walls) counts in
    the first or last strip, so that sum_s E_s is the total energy in every frame; the
    largest number outside in a frame is ``results.n_outside``.

    Results (``self.results``; every ``X`` with an error bar has ``X_err``)
    ---------------------------------------------------------------------
    Strips: ``x`` (centres, sigma), ``dx``, ``delta`` (separations 0..S-1, strips),
    ``mean_N``, ``mean_E`` (per strip), ``T`` = <E_s>/<N_s> (the strip temperature in 2D).
    Per frame: ``N_s``, ``E_s`` (F, S), ``E`` (F,) the total energy summed over particles,
    ``modes`` (F, S, M+1) ê_s(k_m).
    Covariances: ``cov`` (S, S), ``corr`` = Cov/sqrt(Var Var); ``var_E`` (direct, from E);
    ``diag_sum`` = sum_s Var E_s, ``off_sum``, ``diag_fraction`` and ``off_fraction`` (of
    ``var_E``); ``C`` = C(Delta) and ``C_fraction`` = C/Var E; ``rest`` = Var E - C(Delta)
    (the separations beyond Delta); ``identity_residual`` = var_E - sum of ``cov`` (round-off).
    Occupations: ``cov_N`` (S, S), Cov(N_s, N_s').
    Independent particles (eq. stripcov) at the measured <N_s>, T_s: ``poisson`` (S,) the
    Poisson-strip Var E_s (eq. localcumulant), ``poisson_diag_sum``, ``diag_over_poisson``;
    ``var_fixed`` (the paper's fixed occupations; ``var_fixed_by_strip`` its terms),
    ``var_over_fixed``; ``cov_ind`` (S, S),
    ``var_ind``, ``ind_diag_sum``, ``ind_off_sum``, ``var_over_ind`` (multinomial
    occupations), ``C_ind`` its C(Delta); ``var_occupation``, ``var_over_occupation`` (eq. stripcov with the
    measured ``cov_N``); ``self_excess`` = <sum_i e_i^2> - sum_s ``poisson`` (the part of
    the diagonal from non-Maxwellian one-particle energies), ``var_ind_self`` = ``var_ind``
    + ``self_excess`` (the multinomial gas with the measured <e^2>_s) and
    ``var_over_ind_self``: what remains is the correlations between particles; the excess
    over the multinomial gas: ``excess_diag``, ``excess_off``, ``C_excess`` (C(Delta) of
    Cov - Cov_ind), ``rest_excess``.
    Where along x: ``cov_with_E`` (S,) = Cov(E_s, E) (they sum to Var E), ``cov_with_E_ind``
    the same for the multinomial gas, ``excess_by_strip`` their difference;
    ``var_far_half`` and ``excess_far_half``, the sums of ``cov_with_E`` and
    ``excess_by_strip`` over the strips of the half next to the far wall (x > H/2).
    Spectrum: ``m``, ``k`` = 2 pi m/L; ``S_strip`` (S, M+1), S_s(k_m); ``S_sum`` (M+1),
    summed over strips; ``S_total`` (M+1), of the whole box's mode sum_s ê_s(k_m)
    (S_total[0] = Var E); ``self_sum`` = <sum_i e_i^2>, the value of both at k != 0 for
    independent particles; ``S_strip_over_poisson``, ``S_sum_over_poisson``,
    ``S_sum_over_self``, ``S_total_over_self``.
    Blocking: ``n_frames``, ``tau_int`` (frames), ``block_len``, ``n_blocks``,
    ``errors_problem`` (None, or why there are no error bars: every ``_err`` is then NaN),
    ``n_frames_needed``; ``units``.
    """

    def __init__(self, atomgroup, H, L, nbins, xlo=0.0, modes=DEFAULT_MODES, block_len=None,
                 **kwargs):
        from .vibrated import check_strips

        super().__init__(atomgroup.universe.trajectory, **kwargs)
        check_strips(self, atomgroup, H, L, nbins, xlo, block_len, min_bins=2)
        if int(modes) < 0:
            raise ValueError(f"modes={modes} is invalid: valid range is modes >= 0")
        self.M = int(modes)

    def _prepare(self):
        self.layout = StripLayout(0.0, self.H, self.nbins, self.L, self.M)
        self._rows = np.zeros((self.n_frames, self.layout.size))

    def _single_frame(self):
        pos = self.ag.positions.astype(float)
        v = self.ag.velocities.astype(float)
        self._rows[self._frame_index] = reduce_particles(self.layout, pos[:, 0] + self.xlo,
                                                         pos[:, 1], v[:, 0], v[:, 1])

    def _conclude(self):
        self.results = covariance_from_frames(StripFrames(self.layout, self._rows),
                                              self.block_len)


def covariance_from_frames(frames: StripFrames, block_len: int | None = None) -> Results:
    """The results of :class:`EnergyCovariance` from frames of per-strip sums
    (:class:`analysis.strips.StripFrames` with M >= 0 modes: compute strip/sums' frames of a
    run, or a trajectory's frames reduced by :func:`analysis.strips.reduce_particles`); the
    disks outside [xlo, xhi] count in the first or last strip."""
    if frames.layout.nbins < 2:
        raise ValueError(f"nbins={frames.layout.nbins} is invalid: valid range is nbins >= 2")
    return _Covariances(frames, block_len).results


class _Covariances:
    """The computation of :func:`covariance_from_frames` (see :class:`EnergyCovariance`)."""

    def __init__(self, frames: StripFrames, block_len):
        lay = frames.layout
        self.nbins, self.M, self.L = lay.nbins, lay.modes, lay.L
        self.H, self.block_len, self.n_frames = lay.xhi - lay.xlo, block_len, len(frames)
        self.dx = self.H / self.nbins
        self._N, self._E, self._self, self._modes = frames.clamped()
        self._Etot = self._E.sum(axis=1)
        self._outside = int(frames.outside.max(initial=0))
        self._conclude()

    # the per-frame series the estimates are functions of, and the estimates from their means
    def _series(self):
        """The per-frame series (each centred by its mean over every frame, so that no
        covariance is a difference of large numbers): a list, in :meth:`_estimates`' order."""
        N, E, Et, md = self._N, self._E, self._Etot, self._modes[:, :, 1:]
        dN, dE, dEt = N - self._cN, E - self._cE, Et - self._cEt
        tot = md.sum(axis=1)
        return [dN, dE, self._self, dE[:, :, None] * dE[:, None, :],
                dN[:, :, None] * dN[:, None, :], dEt, dEt * dEt,
                np.abs(md) ** 2, md.real, md.imag, np.abs(tot) ** 2, tot.real, tot.imag]

    def _estimates(self, mdN, mdE, mself, mEE, mNN, mdEt, mdEt2, mP, mR, mI, mPt, mRt, mIt):
        """Every estimate (a dict of arrays) from the means of :meth:`_series`."""
        S = self.nbins
        mN, mE = self._cN + mdN, self._cE + mdE
        cov = mEE - np.outer(mdE, mdE)
        cov_N = mNN - np.outer(mdN, mdN)
        var_E = mdEt2 - mdEt * mdEt
        T = mE / mN                                   # 2D: <e>_s = T_s
        total = cov.sum()
        diag = np.trace(cov)
        sd = np.sqrt(np.diag(cov))
        C = _cumulative(cov, self._sep)
        poisson = theory.strip_energy_cumulant(2, mN, T, D)
        cov_ind = theory.strip_energy_covariance(mN, T, D, "multinomial", N=self._n_particles)
        fixed = np.diag(theory.strip_energy_covariance(mN, T, D, "fixed"))
        var_occ = theory.strip_energy_covariance(mN, T, D, 0.5 * (cov_N + cov_N.T)).sum()
        excess = cov - cov_ind
        C_exc = _cumulative(excess, self._sep)
        spec = np.empty((S, self.M + 1))
        spec[:, 0] = np.diag(cov)
        spec[:, 1:] = mP - (mR * mR + mI * mI)
        S_sum = spec.sum(axis=0)
        S_total = np.concatenate([[var_E], mPt - (mRt * mRt + mIt * mIt)])
        self_sum = mself.sum()
        return {
            "mean_N": mN, "mean_E": mE, "T": T, "cov": cov, "corr": cov / np.outer(sd, sd),
            "cov_N": cov_N, "var_E": var_E, "diag_sum": diag, "off_sum": total - diag,
            "diag_fraction": diag / var_E, "off_fraction": (total - diag) / var_E,
            "C": C, "C_fraction": C / var_E, "rest": total - C,
            "identity_residual": var_E - total,
            "poisson": poisson, "poisson_diag_sum": poisson.sum(),
            "diag_over_poisson": diag / poisson.sum(),
            "var_fixed": fixed.sum(), "var_over_fixed": var_E / fixed.sum(),
            "var_fixed_by_strip": fixed,
            "cov_ind": cov_ind, "var_ind": cov_ind.sum(), "ind_diag_sum": np.trace(cov_ind),
            "ind_off_sum": cov_ind.sum() - np.trace(cov_ind), "var_over_ind": var_E / cov_ind.sum(),
            "C_ind": _cumulative(cov_ind, self._sep), "var_occupation": var_occ,
            "var_over_occupation": var_E / var_occ,
            "cov_with_E": cov.sum(axis=1), "cov_with_E_ind": cov_ind.sum(axis=1),
            "excess_by_strip": excess.sum(axis=1),
            "excess_far_half": excess.sum(axis=1)[self._far].sum(),
            "var_far_half": cov.sum(axis=1)[self._far].sum(),
            "self_excess": self_sum - poisson.sum(),
            "var_ind_self": cov_ind.sum() + self_sum - poisson.sum(),
            "var_over_ind_self": var_E / (cov_ind.sum() + self_sum - poisson.sum()),
            "excess_diag": np.trace(excess), "excess_off": excess.sum() - np.trace(excess),
            "C_excess": C_exc, "rest_excess": excess.sum() - C_exc,
            "S_strip": spec, "S_sum": S_sum, "S_total": S_total, "self_sum": self_sum,
            "S_strip_over_poisson": spec / poisson[:, None],
            "S_sum_over_poisson": S_sum / poisson.sum(), "S_sum_over_self": S_sum / self_sum,
            "S_total_over_self": S_total / self_sum,
        }

    def _conclude(self):
        F, S = self.n_frames, self.nbins
        if F < 2:
            raise ValueError(f"{F} frame(s): the covariances need at least 2")
        self._cN, self._cE, self._cEt = self._N.mean(axis=0), self._E.mean(axis=0), self._Etot.mean()
        empty = np.flatnonzero(self._cN == 0)
        if empty.size:
            raise ValueError(f"strip(s) {empty.tolist()} of {S} hold no particle in any frame: "
                             "valid are strips that are occupied (fewer strips)")
        self._n_particles = float(self._cN.sum())   # N of the multinomial gas (fixed: N)
        i, j = np.indices((S, S))
        self._sep = np.abs(i - j)
        self._far = np.arange(S) >= S / 2   # the strips of the half next to the far wall
        series = self._series()
        est = self._estimates(*[a.mean(axis=0) for a in series])
        keys = list(est)
        shapes = [np.shape(est[k]) for k in keys]

        def flat(*means):
            out = self._estimates(*means)
            return np.concatenate([np.ravel(out[k]) for k in keys])

        b = estimators.blocked_errors(flat, *series, block_len=self.block_len,
                                      name="the covariances' production (frames)")
        err = np.full(sum(int(np.prod(s)) for s in shapes), np.nan) if b.err is None else b.err
        r = Results()
        at = 0
        for k, shape in zip(keys, shapes):
            n = int(np.prod(shape))
            r[k] = est[k]
            r[k + "_err"] = err[at:at + n].reshape(shape) if shape else float(err[at])
            at += n
        r.x = (np.arange(S) + 0.5) * self.dx
        r.dx, r.delta = self.dx, np.arange(S)
        r.m = np.arange(self.M + 1)
        r.k = 2.0 * np.pi * r.m / self.L
        r.N_s, r.E_s, r.E, r.modes = self._N, self._E, self._Etot, self._modes
        r.n_particles, r.n_outside = self._n_particles, int(self._outside)
        r.n_frames, r.tau_int, r.block_len, r.n_blocks = int(F), b.tau, b.block_len, b.n_blocks
        r.errors_problem, r.n_frames_needed = b.problem, int(b.n_needed)
        r.units = {"x": "sigma", "dx": "sigma", "delta": "strips", "k": "sigma^-1",
                   "energy": "m = k_B = 1 (T0 = 1 at the wall)", "cov": "energy^2",
                   "T": "energy",
                   "mean_N": "disks per strip", "tau_int": "frames",
                   "block_len": "frames", "fractions and ratios": "dimensionless"}
        self.results = r


def saturation_separation(rest, rest_err, z: float = 2.0):
    """The smallest separation Delta from which ``rest`` (the contribution of the separations
    beyond Delta, e.g. Var E - C(Delta)) is within ``z`` error bars of 0 for every larger
    Delta: where C(Delta) has saturated.  None when the errors are unknown (NaN)."""
    rest, rest_err = np.asarray(rest, dtype=float), np.asarray(rest_err, dtype=float)
    if not np.all(np.isfinite(rest_err)):
        return None
    ok = np.abs(rest) <= z * rest_err + 1e-12 * np.max(np.abs(rest), initial=0.0)
    bad = np.flatnonzero(~ok)
    return int(bad[-1] + 1) if bad.size else 0


def covariance_of_run(run: RunRecord, modes: int = DEFAULT_MODES, block_len=None) -> Results:
    """:class:`EnergyCovariance` of one vibrated run, on the strips of its summary (the
    profile's bins) and its production's frames.

    Parameters
    ----------
    run : RunRecord of a vibrated run (its summary holds ``strips`` and ``derived``); its
        ``frames()`` (given by the workflow) returns the production's frames.
    modes : int, transverse modes besides m = 0.   block_len : as :class:`EnergyCovariance`.

    Returns
    -------
    The results, with ``name`` (the run's), ``N``, ``method`` and ``mean_free_path`` (of the
    run's density, sigma) added.

    Raises
    ------
    DamagedFileError
        naming the run's ``strips.dat`` when it is missing or damaged.
    """
    if not isinstance(run, RunRecord):
        raise TypeError(f"covariance_of_run takes a RunRecord, not {type(run).__name__}")
    s = run.summary
    if not isinstance(s, VibratedSummary):
        raise TypeError(f"covariance_of_run takes a vibrated run; {run.name} is {s.kind}")
    p, der = s.params, s.derived
    frames = run.frames()
    if modes != frames.layout.modes:
        frames = frames.with_modes(modes)
    r = covariance_from_frames(frames, block_len=block_len)
    r.name, r.N, r.method = run.name, int(p["N"]), p["method"]
    r.mean_free_path = float(der.mean_free_path)
    return r


#: the numbers of :func:`covariance_row` that carry an error bar (and the row's ``_err``)
ROW_MEASUREMENTS = ("var_E", "diag_sum", "off_sum", "diag_fraction", "off_fraction",
                    "poisson_diag_sum", "diag_over_poisson", "var_fixed", "var_over_fixed",
                    "var_ind", "ind_diag_sum", "var_over_ind", "var_occupation",
                    "var_over_occupation",
                    "self_excess", "var_ind_self", "var_over_ind_self", "excess_diag",
                    "excess_off", "var_far_half", "excess_far_half")


def covariance_row(r: Results, summary: Summary | None = None) -> dict:
    """The numbers of one run's :class:`EnergyCovariance` results as a flat dict (JSON-ready).

    Keys: name, method, N, S (strips), dx, mean_free_path, n_frames, block_len, n_blocks;
    every name of :data:`ROW_MEASUREMENTS` with ``_err``; ``saturation_C`` and
    ``saturation_excess`` (:func:`saturation_separation` of Var E - C(Delta) and of the
    excess over independent particles, in strips, with ``_sigma`` in sigma); ``peak_C`` and
    ``peak_excess``, the Delta of the largest C(Delta) and C_excess(Delta) (strips; ``_sigma``;
    ``_over_var`` the value there over Var E, with ``_err``: the error of the value alone, not
    of the ratio); the transverse
    spectrum at m = 1 and averaged over m >= 1 (``S_sum_k1_over_self``,
    ``S_sum_mean_over_self``, ``S_total_k1_over_self``, with errors); ``var_E_series`` and
    its error (the series' Var E, the cumulant of order 2 of ``summary``, a typed vibrated
    summary, when given).
    """
    row = {k: getattr(r, k, None) for k in ("name", "method", "N", "mean_free_path")}
    row.update(S=len(r.x), dx=float(r.dx), n_frames=r.n_frames, block_len=r.block_len,
               n_blocks=r.n_blocks, errors_problem=r.errors_problem)
    for k in ROW_MEASUREMENTS:
        row[k], row[k + "_err"] = float(r[k]), float(r[k + "_err"])
    for k, rest in (("saturation_C", "rest"), ("saturation_excess", "rest_excess")):
        sat = saturation_separation(r[rest], r[rest + "_err"])
        row[k], row[k + "_sigma"] = sat, None if sat is None else sat * float(r.dx)
    for k, c in (("peak_C", "C"), ("peak_excess", "C_excess")):
        at = int(np.argmax(r[c]))
        row[k], row[k + "_sigma"] = at, at * float(r.dx)
        row[k + "_over_var"] = float(r[c][at] / r.var_E)
        row[k + "_over_var_err"] = float(r[c + "_err"][at] / r.var_E)
    if len(r.m) > 1:
        row["S_sum_k1_over_self"] = float(r.S_sum_over_self[1])
        row["S_sum_k1_over_self_err"] = float(r.S_sum_over_self_err[1])
        row["S_total_k1_over_self"] = float(r.S_total_over_self[1])
        row["S_total_k1_over_self_err"] = float(r.S_total_over_self_err[1])
        row["S_sum_mean_over_self"] = float(np.mean(r.S_sum_over_self[1:]))
        row["self_over_poisson"] = float(r.self_sum / r.poisson_diag_sum)
    cumulants = getattr(summary, "cumulants", None)
    if cumulants is not None:
        m = cumulants.measured[2]
        row["var_E_series"], row["var_E_series_err"] = m.value, m.error
    return row


def covariance_table(runs: Iterable[RunRecord], modes: int = DEFAULT_MODES
                     ) -> tuple[list[dict], list[tuple[Path, str]]]:
    """:func:`covariance_row` of every vibrated run of ``runs`` (those with a profile fit),
    sorted by method and N; each run's row through its ``memo`` (computed from its frames
    once, then read back while the run's summary and the analysis code are the same).

    Returns ``(rows, damaged)``: ``damaged`` the ``(file, problem)`` of every run whose H5MD
    copy cannot be used (:class:`analysis.io.DamagedFileError`), which the caller reports
    while the others are tabulated.
    """
    rows, damaged = [], []
    for run in as_records(runs, "covariance_table"):
        s = run.summary
        if not isinstance(s, VibratedSummary) or s.fit is None or s.strips is None:
            continue
        try:
            rows.append(run.memo("covariance", {"modes": modes}, lambda run=run: covariance_row(
                covariance_of_run(run, modes=modes), run.summary)))
        except DamagedFileError as exc:
            damaged.append((exc.path, exc.problem))
    return sorted(rows, key=lambda r: (r["method"], r["N"])), damaged


def scan_groups(rows: Sequence[dict]) -> dict:
    """``rows`` of :func:`covariance_table` grouped by method: {method: [rows sorted by N]}."""
    out: dict = {}
    for row in rows:
        out.setdefault(row["method"], []).append(row)
    return {k: sorted(v, key=lambda r: r["N"]) for k, v in out.items()}
