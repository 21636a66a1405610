"""Figures of the vibrated gas (paper sec. II) from the summaries of its runs.

The runs arrive as :class:`analysis.records.RunRecord` (the workflow reads the run
directories: ``workflow.rundir.runs_below``); only the summaries are used, and the
covariance figures are given :mod:`analysis.covariance`'s results.

- ``profiles``: T(l)/T0 against eq. (tempprofile) with the fitted T0; inset T_x, T_y
  against x (Fig. profiles);
- ``figenpdf``: pdf of E_y = sum v_y^2 (no factor 1/2) in units of T0 with the inverse
  Fourier transform of eq. (charfunen), the chi^2 law of the same mean and variance and
  the chi^2 law with T_g and N degrees of freedom; inset kurtosis excess of v_x, v_y;
- ``effectivedensity`` (one run, or every run of a square-box scan), ``localenergypdf``;
- ``scan_<kind>``: N_f/(N d) and T_E/T0 against N for a size scan;
- ``covariance_matrix``, ``covariance_cumulative``, ``covariance_spectrum`` of one run and
  ``covariance_scan`` (docs/theory.md §V10), drawn from the results of
  :mod:`analysis.covariance` (which reads the frames; nothing here does).

Legends and insets are placed where they hide no data (:mod:`analysis.plotting`); numbers
with errors are printed by :func:`analysis.formatting.format_measurement`.
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.ticker import NullLocator

from . import theory
from .corrections import cite
from .formatting import format_like, format_measurement, format_ratio, format_value
from .io import atomic_write_json
from .plotting import add_inset, new_axes, place_legend, save_figure
from .records import RunRecord, as_records
from .results import VibratedSummary
from .scans import ScanRow, scan_rows


def _inset(ax, x, curves, size=(0.34, 0.34), zero_line=False):
    """An inset against x/sigma, placed where it hides no data of ``ax``:
    curves = [(y, style, label), ...] (and a grey line at 0 with ``zero_line``); returns
    its axes."""
    def draw(ins):
        if zero_line:
            ins.axhline(0, color="0.5", lw=0.5)
        for y, style, label in curves:
            ins.plot(np.asarray(x), np.asarray(y), style, lw=1, label=label)
        ins.set_xlabel(r"$x/\sigma$", fontsize=7, labelpad=1)
        ins.tick_params(labelsize=6, pad=1.5)
        ins.legend(fontsize=6, frameon=False, loc="best", handlelength=1.5)
    return add_inset(ax, draw, size=size)


def _profiles(s: VibratedSummary, out_dir: Path):
    p, fit, th = s.profile, s.fit, s.theory
    alpha = s.params["alpha"]
    fig, ax = new_axes(rf"Temperature profile, $N={s.params['N']}$, "
                        rf"$H={s.params['H']:g}$, $\alpha={alpha:g}$")
    ell, T, Te = map(np.asarray, (p.ell, p.T, p.T_err))
    T0 = fit.T0.value
    ax.errorbar(ell, T / T0, yerr=Te / T0, fmt="o", ms=3, color="k", capsize=1.5, lw=0.7,
                label=f"{s.params['method']}")
    grid = np.linspace(0, th.ell_m, 300)
    ax.plot(grid, theory.temperature_profile(grid, 1.0, alpha, th.ell_m, 2), "r-",
            label=rf"eq. (tempprofile), $a(\alpha)={th.a:.3g}$," "\n"
                  rf"fitted $T_0={format_measurement(T0, fit.T0.error, 'tex')}$")
    if s.fit_free_a is not None:
        fa = s.fit_free_a
        ax.plot(grid, theory.temperature_profile_a(grid, fa.T0.value, fa.a.value, th.ell_m) / T0,
                "b--", lw=1, label=rf"$T_0$ and $a$ fitted: "
                                   rf"$a={format_measurement(fa.a.value, fa.a.error, 'tex')}$")
    ax.set_xlabel(r"$\ell$ (eq. lscale)")
    ax.set_ylabel(r"$T(\ell)/T_0$")
    ins = _inset(ax, p.x, [(np.asarray(p.T_x) / T0, "b-", r"$T_x/T_0$"),
                           (np.asarray(p.T_y) / T0, "g--", r"$T_y/T_0$")])
    place_legend(ax, avoid_axes=[ins])
    png, pdf = save_figure(fig, out_dir, "profiles")
    caption = (f"Temperature on the l scale (eq. lscale), {p.n_frames} frames; line: eq. "
               f"(tempprofile) with a(alpha) of docs/theory.md §V3 and T0 = "
               f"{format_measurement(T0, fit.T0.error)} "
               f"fitted on l >= {fit.ell_min:g} (chi2/dof {format_ratio(fit.chi2_dof)}, "
               f"rms relative deviation {100 * fit.rms_relative_deviation:.1f} %). Inset: T_x "
               "and T_y over T0 against x.")
    return png, pdf, caption


def _figenpdf(s: VibratedSummary, out_dir: Path):
    q, p = s.pdf_E_y, s.profile
    fig, ax = new_axes(r"pdf of $E_y=\sum_i v_{y,i}^2$")
    E = np.asarray(q.E_over_T0)
    ax.errorbar(E, q.density_T0, yerr=q.err_T0, fmt="o", ms=3, color="k", capsize=1.5,
                lw=0.7, label="simulation")
    ax.plot(E, q.charfun_T0, "r-", label="inverse FT of eq. (charfunen), fitted $T_0$")
    ax.plot(E, q.gamma_same_moments_T0, "b--", label=r"$\chi^2$, same mean and variance")
    ax.plot(E, q.gamma_Tg_T0, "g:", label=r"$\chi^2$, $T_g$ and $N$ degrees of freedom")
    ax.set_xlabel(r"$E_y/T_0$")
    ax.set_ylabel(r"$P(E_y/T_0)$")
    ins = _inset(ax, p.x, [(p.kappa_x, "b-", r"$\kappa_x$"),
                           (p.kappa_y, "g--", r"$\kappa_y$")], zero_line=True)
    place_legend(ax, avoid_axes=[ins])
    png, pdf = save_figure(fig, out_dir, "figenpdf")
    caption = ("pdf of E_y = sum v_y^2 in units of the fitted T0; solid: numerical inverse "
               "Fourier transform of eq. (charfunen) on the fitted hydrodynamic profile (d = 1 per "
               "component); dashed: chi^2 law with the measured mean and variance; dotted: chi^2 "
               "law with the granular temperature and N degrees of freedom. Inset: kurtosis "
               "excess of v_x and v_y against x.")
    return png, pdf, caption


def _effectivedensity(s: VibratedSummary, out_dir: Path):
    st = s.strips
    fig, ax = new_axes(r"Effective density $n_f(x)/n(x)$")
    ax.errorbar(st.x, st.n_f_over_n, yerr=st.n_f_over_n_err, fmt="o", ms=3, color="k",
                capsize=1.5, lw=0.7, label=f"{s.params['method']}, strips of width "
                                           f"{st.dx:.2g}")
    ax.axhline(1.0, color="r", lw=1, label="uncorrelated Gaussian velocities, eq. (localcumulant)")
    ax.set_xlabel(r"$x/\sigma$")
    ax.set_ylabel(r"$n_f(x)/n(x)$")
    place_legend(ax)
    png, pdf = save_figure(fig, out_dir, "effectivedensity")
    caption = ("Effective density n_f(x) = (d(d+2)/d^2) <eps>^2/<eps^2>_c of strips across the "
               "width, over the true mean occupation; 1 for uncorrelated Gaussian velocities "
               "(eq. localcumulant). Errors: block jackknife over frames.")
    return png, pdf, caption


def _localenergypdf(s: VibratedSummary, out_dir: Path):
    q = s.strips.pdf_mid
    fig, ax = new_axes(r"Strip energy pdf at $x = H/2$")
    ax.errorbar(q.eps, q.density, yerr=q.err, fmt="o", ms=3, color="k", capsize=1.5,
                lw=0.7, label="simulation (continuous part)")
    ax.plot(q.eps, q.theory, "r-", label=r"eq. (pdfstripe2), $\langle N\rangle = %.2f$"
            % q.mean_N)
    ax.set_yscale("log")
    ax.set_xlabel(r"$\epsilon$")
    ax.set_ylabel(r"$P_l(\epsilon)$")
    place_legend(ax)
    png, pdf = save_figure(fig, out_dir, "localenergypdf")
    dx = float("nan") if q.dx is None else q.dx
    caption = (f"pdf of the energy of the strip of width {dx:.3g} sigma at "
               f"x = H/2 against eq. (pdfstripe2) with the local T and <N>; empty strip: measured "
               f"{format_value(q.empty_fraction)}, theory e^(-<N>) = "
               f"{format_value(q.empty_theory)} ({cite('C3')}: weight 1, not 2).")
    return png, pdf, caption


def vibrated_figures(run: RunRecord, out_dir: Path) -> list[Path]:
    """Figures profiles, figenpdf (and, when its summary has strips, effectivedensity and
    localenergypdf) of one vibrated-gas run, into ``out_dir``, indexed by
    ``out_dir/figures_vibrated.json`` ({name: {"png", "pdf", "caption"}}).

    Returns the PNG and PDF of every figure, then the index."""
    if not isinstance(run, RunRecord):
        raise TypeError("vibrated_figures takes one run's RunRecord (workflow.rundir."
                        f"runs_below(run_dir)[0][0]), not {type(run).__name__}")
    s = run.summary
    if not isinstance(s, VibratedSummary):
        raise TypeError(f"vibrated_figures takes a vibrated run's RunRecord; {run.name} is "
                        f"{s.kind}")
    out_dir = Path(out_dir)
    written, index = [], {}
    makers = [("profiles", _profiles), ("figenpdf", _figenpdf)]
    if s.strips is not None:
        makers += [("effectivedensity", _effectivedensity), ("localenergypdf", _localenergypdf)]
    for name, make in makers:
        png, pdf, caption = make(s, out_dir)
        written += [png, pdf]
        index[name] = {"png": png.name, "pdf": pdf.name, "caption": caption}
    atomic_write_json(out_dir / "figures_vibrated.json", index)
    return written + [out_dir / "figures_vibrated.json"]


def scan_figures(runs: Sequence[RunRecord], out_dir: Path, kind: str) -> list[Path]:
    """N_f/(N d) and T_E/T0 against N for a size scan, beside the closed forms (docs/theory.md §V5).

    ``runs``: the scan's runs (those without a profile fit are ignored).  The theory is
    evaluated at each run's X = sqrt(a) l_m (eq. lscale with the run's N/L); T_E is divided
    by each run's fitted T0.  Also fits N_f ~ N^beta.  Writes ``out_dir/scan_<kind>.png``,
    ``.pdf`` and ``.json`` (rows, power law, caption) and returns them; ``[]`` (nothing
    written) with fewer than two runs.
    """
    from .vibrated import fit_power_law

    rows = scan_rows(as_records(runs, "scan_figures"))
    if len(rows) < 2:
        return []
    N = np.array([r.N for r in rows], dtype=float)
    fit = fit_power_law(N, [r.N_f.value for r in rows], [r.N_f.error for r in rows])
    fig, ax = new_axes(rf"Size scan ({kind}): $N_f/(N d)$ and $T_E/T_0$ against $N$")
    ax.errorbar(N, [r.N_f_over_Nd.value for r in rows],
                yerr=[r.N_f_over_Nd.error for r in rows], fmt="o", color="k", capsize=2,
                label=r"$N_f/(N d)$ measured")
    ax.plot(N, [r.theory_N_f_over_Nd for r in rows], "k--",
            label=r"$N_f/(N d)$ uncorrelated theory")
    ax.errorbar(N, [r.T_E_over_T0.value for r in rows],
                yerr=[r.T_E_over_T0.error for r in rows], fmt="s", color="tab:red", capsize=2,
                label=r"$T_E/T_0$ measured")
    ax.plot(N, [r.theory_T_E_over_T0 for r in rows], "--", color="tab:red",
            label=r"$T_E/T_0$ theory")
    ax.set_xscale("log")
    ax.set_xlim(N.min() / 1.15, N.max() * 1.15)  # the end points off the frame
    ax.set_xticks(N, [f"{n:g}" for n in N])
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xlabel(r"$N$")
    ax.set_ylabel(r"$N_f/(N d)$, $T_E/T_0$")
    place_legend(ax)
    png, pdf = save_figure(fig, Path(out_dir), f"scan_{kind}")
    caption = (f"{kind} scan at fixed density: N_f/(N d) and T_E/T0 (T0 fitted per run) against "
               f"N, with the closed forms of docs/theory.md §V5 at each run's X = sqrt(a) l_m. Fit "
               f"N_f ~ N^beta: beta = {format_measurement(fit['beta'], fit['beta_err'])} "
               f"(chi2/dof {format_ratio(fit['chi2_dof'])}).")
    atomic_write_json(Path(out_dir) / f"scan_{kind}.json",
                       {"rows": [r.to_dict() for r in rows], "power_law": fit,
                        "caption": caption})
    return [png, pdf, Path(out_dir) / f"scan_{kind}.json"]


def effectivedensity_scan(runs: Sequence[RunRecord], out_dir: Path) -> list[Path]:
    """Fig. effectivedensity as in the paper: n_f(x)/n(x) against x/H for every run of a
    square-box scan (``runs``; one curve per N, with its N_f/(N d) in the legend).

    Writes ``out_dir/effectivedensity.png``, ``.pdf`` and ``.json`` (the caption) and returns
    the PNG and PDF; ``[]`` (nothing written) when no run has strips and a profile fit."""
    runs = as_records(runs, "effectivedensity_scan")
    summaries = sorted((r.summary for r in runs if isinstance(r.summary, VibratedSummary)
                        and r.summary.strips is not None and r.summary.fit is not None),
                       key=lambda s: s.params["N"])
    if not summaries:
        return []
    fig, ax = new_axes(r"Effective density $n_f(x)/n(x)$, square boxes")
    for i, s in enumerate(summaries):
        st, nf = s.strips, s.measured_over_theory.N_f_over_Nd
        x = np.asarray(st.x) / s.params["H"]
        ax.errorbar(x, st.n_f_over_n, yerr=st.n_f_over_n_err, fmt="o-", ms=2.5, lw=0.7,
                    capsize=1, color=f"C{i}",
                    label=rf"$N={s.params['N']}$: $N_f/(Nd)="
                          rf"{format_measurement(nf.value, nf.error, 'tex')}$"
                          rf" (theory "
                          rf"{format_like(s.theory.N_f_over_Nd, nf.error)})")
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label="uncorrelated, eq. (localcumulant)")
    ax.set_xlabel(r"$x/H$")
    ax.set_ylabel(r"$n_f(x)/n(x)$")
    place_legend(ax, fontsize=7)
    png, pdf = save_figure(fig, Path(out_dir), "effectivedensity")
    caption = ("Effective density n_f(x)/n(x) of strips across square boxes at rho sigma^2 = 0.04, "
               "alpha = 0.99, for several N; legend: the measured N_f/(N d) of each box with the "
               "uncorrelated-profile theory (docs/theory.md §V5). The paper quotes 0.99, 0.77, 0.63, "
               "0.47 for its (unstated) sizes.")
    atomic_write_json(Path(out_dir) / "effectivedensity.json", {"caption": caption})
    return [png, pdf]


# ---------------------------------------------------------------------------
# strip-energy covariances (docs/theory.md §V10), from analysis.covariance's results

def _points(ax, x, y, err, scale: float, fmt: str, color: str, label: str, ms: float = 2.5):
    """Points y/scale with error bars err/scale against x (the covariance figures' style)."""
    ax.errorbar(np.asarray(x), np.asarray(y) / scale, yerr=np.asarray(err) / scale, fmt=fmt,
                ms=ms, lw=0.8, color=color, capsize=1, label=label)


def _covariance_matrix(r, out_dir: Path, label: str):
    fig, ax = new_axes(f"Strip-energy correlations, {label}")
    ax.set_position((0.1, 0.12, 0.7, 0.8))
    corr = np.array(r.corr, dtype=float)
    np.fill_diagonal(corr, np.nan)  # 1 by definition: the scale is that of the others
    lim = float(np.nanmax(np.abs(corr))) if corr.size > 1 else 1.0
    H = float(r.x[-1] + 0.5 * r.dx)
    im = ax.imshow(corr, origin="lower", cmap="RdBu_r", vmin=-lim, vmax=lim,
                   extent=(0, H, 0, H), interpolation="nearest")
    bar = fig.colorbar(im, cax=fig.add_axes((0.76, 0.12, 0.03, 0.8)))
    bar.set_label(r"$\mathrm{Cov}(E_s,E_{s'})/\sqrt{\mathrm{Var}E_s\,\mathrm{Var}E_{s'}}$")
    ax.set_xlabel(r"$x_{s'}/\sigma$")
    ax.set_ylabel(r"$x_s/\sigma$")
    png, pdf = save_figure(fig, out_dir, "covariance_matrix")
    caption = (f"Correlation coefficients of the energies of the {len(r.x)} strips of width "
               f"{r.dx:.3g} sigma along x ({r.n_frames} frames; the diagonal, 1, left blank). "
               f"Their covariances sum to Var E = {format_measurement(r.var_E, r.var_E_err)}: "
               f"diagonal {format_measurement(r.diag_fraction, r.diag_fraction_err)}, "
               f"off-diagonal {format_measurement(r.off_fraction, r.off_fraction_err)} of it "
               "(docs/theory.md §V10).")
    return png, pdf, caption


def _finish(fig, ax, out_dir: Path, name: str, xlabel: str, ylabel: str):
    """Axis labels, the legend and the saved files (png, pdf) of a covariance figure."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    place_legend(ax, fontsize=7)
    return save_figure(fig, out_dir, name)


def _covariance_cumulative(r, out_dir: Path, label: str):
    fig, ax = new_axes(rf"Cumulative covariance $C(\Delta)/\mathrm{{Var}}E$, {label}")
    v = float(r.var_E)
    d = np.asarray(r.delta)
    _points(ax, d, r.C, r.C_err, v, "o-", "k", r"measured $C(\Delta)$")
    _points(ax, d, r.C_excess, r.C_excess_err, v, "s-", "tab:red",
            r"excess over independent particles, $C-C_{\rm ind}$", ms=2)
    ax.plot(d, np.asarray(r.C_ind) / v, "b--", lw=1,
            label="independent particles (multinomial occupations)")
    ax.axhline(r.poisson_diag_sum / v, color="g", ls=":", lw=1,
               label="independent Poisson strips (eq. localcumulant)")
    ax.axhline(r.var_fixed / v, color="m", ls="-.", lw=1,
               label="fixed occupations (the paper's, eq. charfunen)")
    ax.axhline(1.0, color="0.5", lw=0.6)
    ax.axhline(0.0, color="0.5", lw=0.6)
    mfp = getattr(r, "mean_free_path", None)
    png, pdf = _finish(fig, ax, out_dir, "covariance_cumulative",
                       rf"$\Delta$ (strips of width {r.dx:.3g}$\sigma$"
                       + (rf" $= {r.dx / mfp:.2g}\lambda$, $\lambda$ the mean free path at the "
                          "mean density)" if mfp else ")"),
                       r"$C(\Delta)/\mathrm{Var}\,E$")
    caption = ("C(Delta) = sum of Cov(E_s, E_s') over |s - s'| <= Delta, over Var E: C(0) is the "
               "sum of the strip variances, C(S-1) = Var E exactly. Red: the same sum of the "
               "excess of Cov over independent particles at the measured <N_s> and T_s (eq. "
               "stripcov, multinomial occupations, blue); lines: the totals of independent "
               "Poisson strips and of the paper's fixed occupations (docs/theory.md §V10).")
    return png, pdf, caption


def _covariance_spectrum(r, out_dir: Path, label: str):
    fig, ax = new_axes(rf"Transverse spectrum of the energy density, {label}")
    m = np.asarray(r.m)
    p = float(r.poisson_diag_sum)
    _points(ax, m, r.S_sum, r.S_sum_err, p, "o-", "k",
            r"$\sum_s S_s(k_m)$, each strip's modes", ms=3)
    _points(ax, m + 0.1, r.S_total, r.S_total_err, p, "s--", "tab:red",
            r"$S(k_m)$ of the whole box, $\sum_s \hat e_s(k_m)$", ms=3)
    ax.axhline(r.self_sum / p, color="b", ls="--", lw=1,
               label=r"independent particles at $k\neq 0$: $\langle\sum_i e_i^2\rangle$")
    ax.axhline(1.0, color="g", ls=":", lw=1, label="Poisson strips, Maxwellian (eq. localcumulant)")
    png, pdf = _finish(fig, ax, out_dir, "covariance_spectrum", r"$m$ ($k_m = 2\pi m/L$)",
                       r"$S(k_m)/\sum_s \mathrm{Var}_{\rm Poisson}E_s$")
    caption = ("Spectrum <|ê(k_m) - <ê(k_m)>|^2> of the energy density's Fourier modes along the "
               "walls (y), k_m = 2 pi m/L, summed over the strips (black) and of the whole box "
               "(red), over the sum of the Poisson-strip variances; m = 0: the sum of the strip "
               "variances, and Var E. Independent particles give the blue line at every m != 0.")
    return png, pdf, caption


def _covariance_by_strip(r, out_dir: Path, label: str):
    fig, ax = new_axes(rf"Each strip's share of Var$E$: Cov$(E_s, E)$, {label}")
    v, x = float(r.var_E), np.asarray(r.x)
    _points(ax, x, r.cov_with_E, r.cov_with_E_err, v, "o-", "k", "measured")
    ax.plot(x, np.asarray(r.cov_with_E_ind) / v, "b--", lw=1,
            label="independent particles (multinomial occupations)")
    ax.plot(x, np.asarray(r.var_fixed_by_strip) / v, "m-.", lw=1,
            label="fixed occupations (the paper's)")
    _points(ax, x, r.excess_by_strip, r.excess_by_strip_err, v, "s-", "tab:red",
            "excess over independent particles", ms=2)
    ax.axhline(0.0, color="0.5", lw=0.6)
    png, pdf = _finish(fig, ax, out_dir, "covariance_by_strip", r"$x/\sigma$ (driving wall at 0)",
                       r"Cov$(E_s, E)/$Var$E$")
    caption = ("Cov(E_s, E) = sum over s' of Cov(E_s, E_s'), over Var E, against the strip's x: "
               "the shares of Var E (they sum to 1), beside independent particles at the "
               "measured <N_s> and T_s (eq. stripcov: multinomial, and the paper's fixed "
               "occupations) and the excess of the measured over the multinomial shares.")
    return png, pdf, caption


def covariance_figures(r, out_dir: Path, label: str = "") -> list[Path]:
    """The strip-covariance figures of one run from its :class:`analysis.covariance.EnergyCovariance`
    results ``r`` (:func:`analysis.covariance.covariance_of_run`): ``covariance_matrix``,
    ``covariance_cumulative`` (C(Delta)/Var E), ``covariance_by_strip`` (Cov(E_s, E)/Var E
    against x), ``covariance_spectrum``, indexed by
    ``out_dir/figures_covariance.json`` ({name: {"png", "pdf", "caption"}, "numbers":
    :func:`analysis.covariance.covariance_row`}).  ``label`` names the run in the titles.

    Returns the PNG and PDF of every figure, then the index."""
    from .covariance import covariance_row

    out_dir = Path(out_dir)
    label = label or f"{getattr(r, 'method', '')} N={getattr(r, 'N', '')}".strip()
    written, index = [], {}
    for name, make in (("covariance_matrix", _covariance_matrix),
                       ("covariance_cumulative", _covariance_cumulative),
                       ("covariance_by_strip", _covariance_by_strip),
                       ("covariance_spectrum", _covariance_spectrum)):
        png, pdf, caption = make(r, out_dir, label)
        written += [png, pdf]
        index[name] = {"png": png.name, "pdf": pdf.name, "caption": caption}
    index["numbers"] = covariance_row(r)
    atomic_write_json(out_dir / "figures_covariance.json", index)
    return written + [out_dir / "figures_covariance.json"]


def covariance_scan_figure(rows: Sequence[dict], out_dir: Path) -> list[Path]:
    """Var E against the independent-particle models across a size scan, from the rows of
    :func:`analysis.covariance.covariance_table` (one marker per method).

    Writes ``out_dir/covariance_scan.png``, ``.pdf`` and ``.json`` (rows, caption) and returns
    them; ``[]`` (nothing written) without rows."""
    from .covariance import scan_groups

    if not rows:
        return []
    fig, ax = new_axes(r"Var $E$ against independent particles, square boxes")
    series = (("var_over_fixed", "o", "k", r"Var$E$ / fixed occupations (the paper's)"),
              ("var_over_ind", "s", "tab:red", r"Var$E$ / independent particles"),
              ("diag_over_poisson", "^", "tab:green",
               r"$\sum_s$Var$E_s$ / Poisson strips"))
    groups = scan_groups(rows)
    fills = {m: ("full" if i == 0 else "none") for i, m in enumerate(groups)}
    Ns = sorted({r["N"] for r in rows})
    for method, rs in groups.items():
        N = np.array([r["N"] for r in rs], dtype=float)
        for key, marker, color, text in series:
            ax.errorbar(N, [r[key] for r in rs], yerr=[r[key + "_err"] for r in rs],
                        fmt=marker + "-", color=color, fillstyle=fills[method], ms=5, lw=0.8,
                        capsize=2, label=f"{text}, {method}")
        ax.plot(N, [r["var_ind"] / r["var_fixed"] for r in rs], "b:", lw=1,
                label=f"independent / fixed occupations, {method}" if method == next(iter(groups))
                else None)
    ax.axhline(1.0, color="0.5", lw=0.6)
    ax.set_xscale("log")
    ax.set_xlim(min(Ns) / 1.3, max(Ns) * 1.3)
    ax.set_xticks(Ns, [f"{n:g}" for n in Ns])
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xlabel(r"$N$")
    ax.set_ylabel("ratio")
    place_legend(ax, fontsize=6)
    png, pdf = save_figure(fig, Path(out_dir), "covariance_scan")
    caption = ("Var E of the frames over three independent-particle models at the measured "
               "strip occupations and temperatures (docs/theory.md §V10, eq. stripcov): fixed "
               "occupations (the paper's uncorrelated theory; this ratio is N_f of that theory "
               "on the measured profile over the measured N_f), multinomial occupations "
               "(independent particles; dotted: that model over the paper's), and the sum of "
               "the strip variances over independent Poisson strips (eq. localcumulant).")
    atomic_write_json(Path(out_dir) / "covariance_scan.json", {"rows": list(rows),
                                                               "caption": caption})
    return [png, pdf, Path(out_dir) / "covariance_scan.json"]
