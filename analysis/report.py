"""The report of ``granfluct reproduce``: figures with captions, and measured against paper
and theory, as one offline HTML page (``report/index.html``, PNGs beside it) and JSON.

The comparison table has one row per quantity: the paper's value (where it prints one or
draws a curve from a formula), the theory of this project (the corrected formula,
``analysis.theory``), the measurement with its error bar (blocked jackknife over blocks of
10 tau_int, see ``analysis.estimators``), and the agreement z = (measured - reference)/error
for both references.  The corrections of the paper that the project makes are listed with
what each one changes, from the one list in ``analysis.corrections`` (derived in
docs/theory.md §C, which the report copies beside the page as ``theory.md``).

Numbers: a value with its error bar as :func:`analysis.formatting.format_measurement` prints
it (two significant digits of the error, the value rounded to match, a shared power of ten
for very small or large numbers); values without errors with four significant digits; z
with one decimal below 10 (:func:`analysis.formatting.format_z`).

The report reads no run directory: the caller gives the runs' summaries (``by_group``) and
the figures it drew.
"""
from __future__ import annotations

import html
import math
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from . import corrections as paper_corrections
from . import theory
from .formatting import format_like, format_measurement, format_ratio, format_value, format_z
from .io import atomic_copy, atomic_write_json, atomic_write_text, make_directory
from .records import RunRecord
from .results import HomogeneousSummary, Measurement, Summary, VibratedSummary

#: one finished run as the report gets it: (its parameters, its directory (only named), its
#: summary); the parameters are workflow.schema's typed run (method, N, alpha, ...)
Item = tuple[Any, Path, Summary]
from .scans import scan_exponent, scan_rows

# the project's theory document (derivations and corrections), copied beside the report
THEORY_MD = Path(__file__).resolve().parent.parent / paper_corrections.THEORY_DOC

# the paper's captions (abridged) of the figures it shows, by our figure names
PAPER_FIGURES = [
    ("profiles:dsmc-vibrated:thermal", "Fig. profiles",
     "Temperature profile on the l scale, N = 1000, H = 200 sigma, n sigma^2 = 0.05, alpha = 0.99, "
     "scaled by the wall temperature T0; inset T_x, T_y against x (isotropic except near the wall)."),
    ("profiles:edmd-vibrated:thermal", "Fig. profiles (EDMD)",
     "The same system by event-driven MD of hard disks (fix edmd), the paper's own method."),
    ("profiles:md-vibrated:thermal", "Fig. profiles (MD)", "The same system by LAMMPS MD."),
    ("profiles:dsmc-vibrated:sawtooth", "Fig. profiles, sawtooth wall", "The same system, sawtooth wall."),
    ("profiles:edmd-vibrated:sawtooth", "Fig. profiles, sawtooth wall (EDMD)",
     "The same system, sawtooth wall, by event-driven MD."),
    ("profiles:dsmc-vibrated:sine", "Fig. profiles, sine wall", "The same system, sine wall."),
    ("profiles:edmd-vibrated:sine", "Fig. profiles, sine wall (EDMD)",
     "The same system, sine wall, by event-driven MD."),
    ("figenpdf:dsmc-vibrated:thermal", "Fig. figenpdf",
     "pdf of E_y = sum v_y^2 of the Fig. profiles system: inverse Fourier transform of eq. "
     "(charfunen), chi^2 law of the same mean and variance, chi^2 law with T_g and N; inset "
     "kurtosis excess of v_x, v_y."),
    ("figenpdf:edmd-vibrated:thermal", "Fig. figenpdf (EDMD)", "The same by event-driven MD."),
    ("figenpdf:md-vibrated:thermal", "Fig. figenpdf (MD)", "The same by LAMMPS MD."),
    ("effectivedensity", "Fig. effectivedensity",
     "n_f(x)/n(x) in square boxes at rho sigma^2 = 0.04, alpha = 0.99, several sizes; the paper "
     "quotes N_f/(N d) = 0.99, 0.77, 0.63, 0.47."),
    ("localenergypdf", "Fig. localenergypdf",
     "pdf of the energy of a strip of width 1.66 sigma at x = H/2, N = 100, square box, "
     "rho sigma^2 = 0.04, alpha = 0.95, against eq. (pdfstripe2)."),
    ("scan_square", "N_f, T_E against N (square boxes)",
     "Sec. II.C: N_f ~ sqrt(N) for square boxes (Aumaitre et al.: N^0.4)."),
    ("covariance_scan", "Strip-energy covariances against N (square boxes)",
     "Not in the paper: Var E against independent particles at the measured strip "
     "occupations and temperatures, the paper's fixed occupations among them "
     "(docs/theory.md §V10)."),
    ("scan_L", "N_f, T_E against N (L grows)", "Sec. II.C: extensive N_f when only L grows."),
    ("scan_H", "N_f, T_E against N (H grows)", "Sec. II.C: N_f constant when only H grows."),
    ("figenpdfdriv", "Fig. figenpdfdriv",
     "pdf of the energy, DSMC, N = 100, alpha = 0.5, white noise, against the gamma law of the "
     "same mean and variance."),
    ("ealphadriven", "Fig. ealphadriven",
     "sigma_E^2 against alpha, white noise, N = 100 and 1000, against eq. (sigmauncorr)."),
    ("allrescaled", "Fig. allrescaled",
     "Rescaled energy pdfs, N = 100, alpha = 0.5, several xi0^2, DSMC and MD, against the Gaussian."),
    ("allrescalebis", "Fig. allrescalebis",
     "The same at N = 1000, against the rescaled chi^2 law with N_f = 2N/sigma_E^2 ~ 1759 and "
     "the Gaussian."),
    ("ealphacooling", "Fig. ealphacooling",
     "sigma_E^2 against alpha, Gaussian thermostat, N = 100 and 1000, against Brey et al. eq. "
     "(sigmaegauss)."),
    ("figenpdfcool", "Fig. figenpdfcool", "Rescaled energy pdfs, Gaussian thermostat, against the Gaussian."),
]


def _z(measured: Optional[float], reference: Optional[float],
       err: Optional[float]) -> Optional[float]:
    if reference is None or err is None or not err > 0 or measured is None:
        return None
    return (measured - reference) / err


def _row(section: str, quantity: str, measured: Optional[float], err: Optional[float],
         theory_value: Optional[float] = None, paper: Optional[str] = None,
         paper_value: Optional[float] = None, note: str = "") -> dict[str, Any]:
    """One table row; paper is the text shown, paper_value the number z is taken against."""
    return {"section": section, "quantity": quantity, "paper": paper,
            "paper_value": paper_value, "theory": theory_value, "measured": measured, "err": err,
            "z_theory": _z(measured, theory_value, err), "z_paper": _z(measured, paper_value, err),
            "note": note}


def _measured(m: Optional[Measurement]) -> tuple[Optional[float], Optional[float]]:
    """(value, error) of a measurement, (None, None) when absent."""
    return (None, None) if m is None else (m.value, m.error)


def _homogeneous_rows(items: Sequence[Item]) -> list[dict[str, Any]]:
    rows = []
    dsmc = [(r, s) for r, _, s in items if r.method == "dsmc" and r.d == 2]
    default = [(r, s) for r, s in dsmc if r.xi2 is None and r.gamma is None]
    for r, s in sorted(default, key=lambda t: (t[0].thermostat, t[0].N, t[0].alpha)):
        th = _homogeneous(s).theory
        if r.thermostat == "gaussian":
            rows.append(_row("III", f"sigma_E^2, Gaussian thermostat, N={r.N}, alpha={r.alpha:g}",
                             *_measured(s.sigma_E2), th.sigma_E2_brey_finiteN,
                             f"{format_value(th.sigma_E2_brey_printed_finiteN)} (eq. "
                             "sigmaegauss, a2 as "
                             "printed)", th.sigma_E2_brey_printed_finiteN,
                             "theory: eq. sigmaegauss with the corrected a2 "
                             f"({paper_corrections.cite('C4')}), x N/(N-1)"))
        else:
            rows.append(_row("III", f"sigma_E^2, white noise, N={r.N}, alpha={r.alpha:g}",
                             *_measured(s.sigma_E2), th.sigma_E2_uncorrelated_finiteN,
                             "figure only", None, "theory: eq. sigmauncorr x N/(N-1) (the paper "
                             "shows the simulations depart from it)"))
    for r, s in default:
        if r.thermostat == "stochastic" and r.alpha == 0.5 and r.N == 1000:
            h = _homogeneous(s)
            nf_th = 2 * r.N / h.theory.sigma_E2_uncorrelated_finiteN
            rows.append(_row("III", "N_f = 2N/sigma_E^2, white noise, N=1000, alpha=0.5",
                             *_measured(h.N_f), nf_th, "1759 (Fig. allrescalebis)", 1759.0,
                             "theory: uncorrelated, eq. sigmauncorr"))
            rows.append(_row("III", "a2 (kurtosis), white noise, N=1000, alpha=0.5",
                             *_measured(h.a2), h.theory.a2, None, None, "van Noije-Ernst a2"))
    stoch = [(r, s) for r, s in default if r.thermostat == "stochastic" and r.alpha >= 0.99]
    for r, s in sorted(stoch, key=lambda t: (t[0].N, t[0].alpha)):
        rows.append(_row("III", f"sigma_E^2 as alpha -> 1, white noise, N={r.N}, alpha={r.alpha:g}",
                         *_measured(s.sigma_E2),
                         theory.sigma_E2_stochastic_elastic_limit(2, r.N),
                         f"~ d/sqrt(2) = {format_value(2 / math.sqrt(2))} (sec. IV)",
                         2 / math.sqrt(2),
                         "theory: elastic limit 4/(3d) with its finite-N form "
                         f"({paper_corrections.cite('C5')})"))
    for r, s in [(r, s) for r, _, s in items if r.method in MD_METHODS]:
        ref = [t for t in default if t[0].N == r.N and t[0].alpha == r.alpha
               and t[0].thermostat == r.thermostat]
        if ref:
            sd, label = ref[0][1], MD_METHODS[r.method]
            a, b = s.sigma_E2, sd.sigma_E2
            rows.append(_row("III", f"sigma_E^2 {label} - DSMC, {r.thermostat}, N={r.N}, "
                             f"alpha={r.alpha:g}", a.value - b.value,
                             math.hypot(a.error, b.error), 0.0, None, None,
                             f"{label} {format_measurement(a.value, a.error)}, "
                             f"DSMC {format_measurement(b.value, b.error)}; "
                             + _restitution(s)))
    return rows


#: the MD methods compared with the DSMC of the same system, with their labels
MD_METHODS = {"md-homogeneous": "MD", "edmd-homogeneous": "EDMD", "md-vibrated": "MD",
              "edmd-vibrated": "EDMD"}


def _homogeneous(s: Summary) -> HomogeneousSummary:
    """``s`` as the summary of a homogeneous run (TypeError naming it otherwise)."""
    if not isinstance(s, HomogeneousSummary):
        raise TypeError(f"a homogeneous run's summary expected, not {type(s).__name__}")
    return s


def _vibrated(s: Summary) -> VibratedSummary:
    """``s`` as the summary of a run of the gas between walls."""
    if not isinstance(s, VibratedSummary):
        raise TypeError(f"a vibrated run's summary expected, not {type(s).__name__}")
    return s


def _restitution(s: Summary) -> str:
    """The restitution an MD run realised: measured for the soft contact, exactly alpha for
    event-driven MD."""
    if s.params["method"].startswith("edmd"):
        return (f"EDMD restitution exactly alpha, {s.collisions or 0:.4g} collisions in "
                f"{_seconds(s.wall_seconds)} s")
    return ("MD restitution realised "
            f"{format_value(s.derived.restitution_realised, 5)}")


def _vibrated_rows(group: str, items: Sequence[Item]) -> list[dict[str, Any]]:
    rows = []
    for r, _, summary in items:
        s = _vibrated(summary)
        mt, th, fit, free = s.measured_over_theory, s.theory, s.fit, s.fit_free_a
        tag = f"{r.method}, {r.wall} wall, N={r.N}, H={r.H:g}, rho={r.density:g}, alpha={r.alpha:g}"
        if group in ("profiles", "localenergy"):
            a, a_err = _measured(None if free is None else free.a)
            rows.append(_row("II", f"T(l): fitted T0 and rms deviation, {tag}", *_measured(fit.T0),
                             None, None, None,
                             f"rms relative deviation {100 * fit.rms_relative_deviation:.1f} % on "
                             f"l >= {fit.ell_min:g}, chi2/dof {format_ratio(fit.chi2_dof)}; "
                             "free-a fit: a = " + format_measurement(a, a_err)
                             + " against a(alpha) = " + format_like(th.a, a_err)))
        rows.append(_row("II", f"N_f/(N d), {tag}", *_measured(mt.N_f_over_Nd),
                         th.N_f_over_Nd, None, None,
                         f"X = sqrt(a) l_m = {format_value(th.X)}"))
        rows.append(_row("II", f"T_E/T0, {tag}", *_measured(mt.T_E_over_T0),
                         th.T_E_over_T0, None, None, "T0 fitted"))
        if group == "profiles":
            p = s.profile
            ratio = p.T_x[0] / p.T_y[0]
            err = abs(ratio) * math.hypot(p.T_x_err[0] / p.T_x[0], p.T_y_err[0] / p.T_y[0])
            rows.append(_row("II", f"T_x/T_y at the driving wall, {tag}", ratio, err, None,
                             None, None, f"the first bin, of width "
                             f"{format_value(p.x[1] - p.x[0])} (error: those of T_x and "
                             "T_y combined as if independent)"))
        if group == "localenergy" and s.strips is not None and s.strips.pdf_mid is not None:
            q = s.strips.pdf_mid
            p_th = q.empty_theory  # binomial error at the predicted probability (defined
            err = math.sqrt(p_th * (1 - p_th) / max(1, s.profile.n_frames))  # at 0 counts)
            rows.append(_row("II", f"empty-strip probability at x = H/2, {tag}",
                             q.empty_fraction, err, q.empty_theory,
                             f"{format_value(2 * q.empty_theory)} (eq. pdfstripe2, weight 2)",
                             2 * q.empty_theory,
                             f"<N> = {format_value(q.mean_N)}; binomial error over frames "
                             "at the predicted probability (frames correlated: a lower bound); "
                             + paper_corrections.cite("C3")))
    if group == "profiles":
        rows += _against_dsmc(items)
    return rows


def _vibrated_numbers(s: Summary) -> dict[str, Measurement]:
    """The numbers the methods of the vibrated gas are compared by."""
    v = _vibrated(s)
    return {"fitted T0": v.fit.T0, "N_f/(N d)": v.measured_over_theory.N_f_over_Nd,
            "T_E/T0": v.measured_over_theory.T_E_over_T0}


def _against_dsmc(items: Sequence[Item]) -> list[dict[str, Any]]:
    """A row per number of :func:`_vibrated_numbers` and MD or EDMD run: its difference
    from the DSMC run of the same system and wall (z against 0, errors combined)."""
    rows = []
    dsmc = {(r.wall, r.N, r.H, r.alpha): s for r, _, s in items if r.method == "dsmc-vibrated"}
    for r, _, s in items:
        sd = dsmc.get((r.wall, r.N, r.H, r.alpha))
        if r.method not in MD_METHODS or sd is None:
            continue
        label = MD_METHODS[r.method]
        for name, m in _vibrated_numbers(s).items():
            ref = _vibrated_numbers(sd)[name]
            a, ea, b, eb = m.value, m.error, ref.value, ref.error
            rows.append(_row("II", f"{name} {label} - DSMC, {r.wall} wall, N={r.N}, H={r.H:g}, "
                             f"alpha={r.alpha:g}", a - b, math.hypot(ea, eb), 0.0, None, None,
                             f"{label} {format_measurement(a, ea)}, DSMC "
                             f"{format_measurement(b, eb)}; " + _restitution(s)))
    return rows


def _scan_rows(kind: str, items: Sequence[Item]) -> list[dict[str, Any]]:
    """Rows of a size scan from its runs' ``(run, run_dir, summary)``."""
    rows = scan_rows(RunRecord(name=str(d), summary=s) for _, d, s in items)
    out = []
    paper_sq = "0.99, 0.77, 0.63, 0.47 (Fig. effectivedensity, sizes not stated)"
    for r in rows:
        te = r.T_E_over_T0
        out.append(_row("II", f"N_f/(N d), {kind} scan, N={r.N} (H={r.H:.4g}, L={r.L:.4g})",
                        *_measured(r.N_f_over_Nd), r.theory_N_f_over_Nd,
                        paper_sq if kind == "square" else None, None,
                        f"T_E/T0 = {format_measurement(te.value, te.error)} (theory "
                        f"{format_like(r.theory_T_E_over_T0, te.error)})"))
    if len(rows) >= 2:
        fit = scan_exponent(rows)
        N, beta_th = np.array(fit["N"], float), fit["theory_beta"]
        # the paper's exponents are large-size limits: no z against them at finite N
        paper = {"square": ("1/2 for large N (sqrt N); Aumaitre et al. 0.4", None),
                 "L": ("1 (extensive)", None), "H": ("0 for large H (N_f constant)", None)}[kind]
        out.append(_row("II", f"exponent beta of N_f ~ N^beta, {kind} scan, N = "
                        f"{int(N.min())}..{int(N.max())}", fit["beta"], fit["beta_err"],
                        beta_th, paper[0], paper[1],
                        f"theory: the same fit to the uncorrelated-profile N_f at these N; "
                        f"chi2/dof {format_ratio(fit['chi2_dof'])}"))
    return out


def _covariance_rows(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Rows of the strip covariances (docs/theory.md §V10) of the square scan's runs, from
    :func:`analysis.covariance.covariance_table`: Var E against independent particles, and
    the strip variances against independent Poisson strips (both 1 without correlations)."""
    out = []
    for r in rows:
        tag = f"{r['method']}, square scan, N={r['N']}, {r['S']} strips of {r['dx']:.3g} sigma"
        sat = r.get("saturation_excess_sigma")
        out.append(_row("II", f"Var E / independent particles (strip covariances), {tag}",
                        r["var_over_ind"], r["var_over_ind_err"], 1.0, None, None,
                        f"Var E = {format_measurement(r['var_E'], r['var_E_err'])} "
                        f"({r['n_frames']} frames): diagonal "
                        f"{format_measurement(r['diag_fraction'], r['diag_fraction_err'])}, "
                        f"off-diagonal {format_measurement(r['off_fraction'], r['off_fraction_err'])}"
                        f" of it; excess over independent particles: diagonal "
                        f"{format_measurement(r['excess_diag'], r['excess_diag_err'])}, "
                        f"off-diagonal {format_measurement(r['excess_off'], r['excess_off_err'])}"
                        + ("" if sat is None else f", its C(Delta) within two errors of its "
                                                  f"total from Delta = {sat:.3g} sigma")
                        + "; Var E / fixed occupations (the paper's) "
                        f"{format_measurement(r['var_over_fixed'], r['var_over_fixed_err'])}"))
        out.append(_row("II", f"sum of strip variances / Poisson strips, {tag}",
                        r["diag_over_poisson"], r["diag_over_poisson_err"], 1.0, None, None,
                        "eq. localcumulant at each strip's <N> and T (docs/theory.md §V10); "
                        "independent particles at fixed N: "
                        f"{format_value(r['ind_diag_sum'] / r['poisson_diag_sum'])} of it"))
    return out


def corrections() -> list[dict[str, Any]]:
    """The paper's corrections (``analysis.corrections.CORRECTIONS``) as report rows."""
    return [c.as_dict() for c in paper_corrections.CORRECTIONS]


def _fmt(x: object, digits: int = 4) -> str:
    """An HTML table cell's text: "" for None, text escaped, a number by format_value."""
    if x is None:
        return ""
    if isinstance(x, str):
        return html.escape(x)
    return format_value(x, digits, style="html")


def _seconds(x: Optional[float]) -> str:
    """A wall time in seconds, to 0.1 s ("" when unknown)."""
    return "" if x is None else f"{x:.1f}"


#: the event counts of a run shown in the Runs table (DSMC, EDMD; vibrated gas: wall events)
EVENT_COUNTS = ("collisions", "wall_collisions", "cell_crossings")


def _events(r: Mapping[str, Any]) -> str:
    """The Runs table's events cell: collisions (per second of LAMMPS), wall events, cell
    crossings, those the run counted."""
    parts = []
    if r["collisions"] is not None:
        rate = (f" ({r['collisions'] / r['wall_seconds']:.3g}/s)" if r["wall_seconds"] else "")
        parts.append(f"{r['collisions']:.4g} collisions{rate}")
    parts += [f"{r[k]:.4g} {k.replace('_', ' ')}" for k in EVENT_COUNTS[1:] if r[k] is not None]
    return "; ".join(parts)


def _provenance(by_group: Mapping[str, Sequence[Item]]
                ) -> tuple[dict[str, list[str]], list[dict[str, Any]]]:
    runs = []
    for g, items in by_group.items():
        for r, d, s in items:
            pv = s.provenance
            h = s if isinstance(s, HomogeneousSummary) else None
            v = s if isinstance(s, VibratedSummary) else None
            runs.append({"group": g, "run": r.label(), "dir": d.name, "seed": r.seed,
                         "mpi_ranks": pv.mpi_ranks, "wall_seconds": s.wall_seconds,
                         "git_commit": pv.git_commit, "lammps_version": pv.lammps_version,
                         "plugin_sha256": pv.plugin_sha256,
                         "granfluct_version": pv.granfluct_version,
                         "candidates": None if h is None else h.candidates,
                         "majorant_violations": None if h is None else h.majorant_violations,
                         "collisions": s.collisions, "cell_crossings": s.cell_crossings,
                         "wall_collisions": None if v is None else v.wall_collisions})
    keys = ("git_commit", "lammps_version", "plugin_sha256", "granfluct_version")
    common = {k: sorted({str(r[k]) for r in runs}) for k in keys}
    return common, runs


def write_report(out: Path, preset: Any, by_group: Mapping[str, Sequence[Item]],
                 figures: Mapping[str, tuple[Path, str]], wall_seconds: float,
                 failed: Optional[list[dict[str, str]]] = None,
                 covariance: Sequence[Mapping[str, Any]] = ()) -> Path:
    """Write ``out/index.html`` (figures copied into ``out/``) and ``out/report.json``.

    by_group : {group: [(run, run_dir, summary)]} of the finished runs (``run`` the
    parameter set, ``run_dir`` only named, never read; the size-scan rows come from the
    ``scan_<kind>`` groups' summaries); figures : {name: (png path, caption)} (the PNGs are
    copied beside the page); failed : [{"group", "run", "dir", "error"}] of the runs that
    failed, shown at the top of an incomplete report; covariance : the rows of
    :func:`analysis.covariance.covariance_table` of the square scan (strip covariances).
    """
    failed = list(failed or [])
    out = make_directory(Path(out))
    rows = []
    if "section3" in by_group:
        rows += _homogeneous_rows(by_group["section3"])
    for g in ("profiles", "localenergy"):
        if g in by_group:
            rows += _vibrated_rows(g, by_group[g])
    for kind in ("square", "L", "H"):
        if f"scan_{kind}" in by_group:
            rows += _scan_rows(kind, by_group[f"scan_{kind}"])
    rows += _covariance_rows(covariance)
    common, runs = _provenance(by_group)
    fixes = corrections()

    shown = []
    for name, title, paper_caption in PAPER_FIGURES:
        if name not in figures:
            continue
        png, caption = figures[name]
        target = f"{name.replace(':', '_')}.png"
        atomic_copy(png, out / target)
        shown.append({"name": name, "title": title, "paper_caption": paper_caption,
                      "caption": caption, "png": target})

    def zcell(z: Optional[float]) -> str:
        if z is None:
            return "<td></td>"
        cls = "ok" if abs(z) <= 2 else ("warn" if abs(z) <= 3 else "bad")
        return f'<td class="{cls}">{format_z(z, style="html")}</td>'

    table = "\n".join(
        f"<tr><td>{r['section']}</td><td>{html.escape(r['quantity'])}</td>"
        f"<td>{_fmt(r['paper']) if isinstance(r['paper'], str) else _fmt(r['paper_value'])}</td>"
        f"<td>{_fmt(r['theory'])}</td><td>{format_measurement(r['measured'], r['err'], 'html')}</td>"
        f"{zcell(r['z_theory'])}{zcell(r['z_paper'])}<td>{html.escape(r['note'])}</td></tr>"
        for r in rows)
    figs = "\n".join(
        f'<figure><h3>{html.escape(f["title"])}</h3><img src="{f["png"]}" alt="{f["name"]}">'
        f'<figcaption><b>Paper:</b> {html.escape(f["paper_caption"])}<br><b>Here:</b> '
        f'{html.escape(f["caption"])}</figcaption></figure>' for f in shown)
    # the theory document beside the page, so that its link works offline
    doc = paper_corrections.THEORY_DOC
    if THEORY_MD.is_file():
        atomic_copy(THEORY_MD, out / "theory.md")
        doc_link = f'<a href="theory.md">{doc}</a>'
    else:
        doc_link = f"<code>{doc}</code> of the granfluct repository"
    fixrows = "\n".join(
        f'<tr><td id="{c["id"]}">{c["id"]}</td><td>{html.escape(c["paper"])}</td>'
        f'<td>{html.escape(c["printed"])}</td><td>{html.escape(c["corrected"])}</td>'
        f'<td>{html.escape(c["consequence"])}</td><td>{html.escape(c["section"])}</td></tr>'
        for c in fixes)
    provrows = "\n".join(
        f"<tr><td>{html.escape(r['group'])}</td><td>{html.escape(r['run'])}</td><td>{r['seed']}</td>"
        f"<td>{r['mpi_ranks']}</td><td>{_seconds(r['wall_seconds'])}</td>"
        f"<td>{html.escape(_events(r))}</td>"
        f"<td>{html.escape(str(r['git_commit'])[:12])}</td><td>{html.escape(r['dir'])}</td></tr>"
        for r in runs)
    missing = [t for n, t, _ in PAPER_FIGURES if n not in figures]
    dsmc = [r for r in runs if r["candidates"] is not None]
    thinning = (f"<p>DSMC thinning: {sum(r['majorant_violations'] for r in dsmc)} of "
                f"{sum(r['candidates'] for r in dsmc):.4g} candidate pairs of the homogeneous "
                "runs exceeded the majorant they were drawn with (possible with white noise "
                "only; each lacks less than one collision).</p>" if dsmc else "")
    incomplete = ("" if not failed else
                  f'<div class="failed"><h2>INCOMPLETE: {len(failed)} run(s) failed</h2><p>Their '
                  "numbers and figures are missing below; fix the cause and run the same command "
                  "again (finished runs are reused).</p><table><tr><th>group</th><th>run</th>"
                  "<th>error</th><th>directory</th></tr>" + "\n".join(
                      f"<tr><td>{html.escape(f['group'])}</td><td>{html.escape(f['run'])}</td>"
                      f"<td><pre>{html.escape(f['error'][-1500:])}</pre></td>"
                      f"<td>{html.escape(f['dir'])}</td></tr>" for f in failed)
                  + "</table></div>")
    warned = [(f"{g}, {run.label()}", w) for g, items in by_group.items()
              for run, _dir, summ in items if isinstance(summ, VibratedSummary)
              for w in summ.warnings or []]
    cautions = ("" if not warned else
                '<div class="note"><h2>Warnings of the runs</h2><ul>' + "\n".join(
                    f"<li>{html.escape(g)}: {html.escape(w)}</li>" for g, w in warned)
                + "</ul></div>")
    now = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>granfluct report: preset {html.escape(preset.name)}</title>
<style>
body {{ font-family: sans-serif; max-width: 1200px; margin: 1em auto; padding: 0 1em; }}
table {{ border-collapse: collapse; font-size: 0.85em; margin: 1em 0; }}
td, th {{ border: 1px solid #bbb; padding: 2px 6px; vertical-align: top; }}
th {{ background: #eee; }} td.ok {{ background: #d9f2d9; }} td.warn {{ background: #fff2cc; }}
td.bad {{ background: #f8d0d0; }} figure {{ display: inline-block; width: 46%; margin: 1%;
vertical-align: top; }} img {{ width: 100%; }} figcaption {{ font-size: 0.8em; }}
.note {{ background: #fff8e0; padding: 0.5em; border-left: 4px solid #e0a000; }}
.failed {{ background: #f8d0d0; padding: 0.5em; border-left: 4px solid #c00000; }}
pre {{ white-space: pre-wrap; margin: 0; font-size: 0.9em; }}
</style></head><body>
<h1>Energy fluctuations in vibrated and driven granular gases: reproduction report</h1>
{incomplete}
{cautions}
<p>Visco, Puglisi, Barrat, van Wijland, Trizac, Eur. Phys. J. B 51, 377 (2006), regenerated by
<b>granfluct</b> with preset <b>{html.escape(preset.name)}</b> ({html.escape(preset.source)}), {now};
{sum(len(v) for v in by_group.values())} runs, {wall_seconds:.0f} s of wall time for this call
(cached runs cost nothing).</p>
<p class="note">{html.escape(preset.note) or "&nbsp;"}</p>
<p>Provenance: git commit {html.escape(", ".join(common["git_commit"]))}; LAMMPS
{html.escape(", ".join(common["lammps_version"]))}; plugin sha256
{html.escape(", ".join(common["plugin_sha256"]))}; granfluct {html.escape(", ".join(common["granfluct_version"]))}.
Each run directory holds its exact LAMMPS input, log, series, <code>run.json</code> and
<code>summary.json</code> with the full provenance.</p>

<h2>Measured against paper and theory</h2>
<p>Errors: blocked jackknife over blocks of 10 integrated autocorrelation times. z columns:
(measured &minus; reference)/error; green |z| &le; 2, yellow &le; 3, red &gt; 3.
"Theory" is this project's formula with the corrections below.</p>
<table><tr><th>sec.</th><th>quantity</th><th>paper</th><th>theory</th><th>measured</th>
<th>z (theory)</th><th>z (paper)</th><th>note</th></tr>
{table}
</table>

<h2>Corrections to the printed paper</h2>
<p>Each one is derived, with why the printed form cannot hold, in {doc_link} &sect;C.</p>
<table><tr><th>id</th><th>where</th><th>printed</th><th>corrected</th><th>what it changes</th>
<th>derivation</th></tr>
{fixrows}
</table>

<h2>Figures</h2>
{figs}
{"<p>Not in this preset: " + html.escape(", ".join(missing)) + ".</p>" if missing else ""}

<h2>Runs</h2>
{thinning}
<table><tr><th>group</th><th>run</th><th>seed</th><th>MPI ranks</th><th>wall [s]</th>
<th>events</th><th>git commit</th><th>directory</th></tr>
{provrows}
</table>
</body></html>
"""
    atomic_write_json(out / "report.json", {"preset": preset.name, "note": preset.note,
                                            "failed": failed,
                                            "rows": rows, "corrections": fixes,
                                            "figures": shown, "provenance": common, "runs": runs,
                                            "wall_seconds": wall_seconds})
    atomic_write_text(out / "index.html", page)
    return out / "index.html"
