r"""Figures of paper section III (homogeneously driven gases) from the records of finished runs.

:func:`homogeneous_figures` is given the finished runs as
:class:`analysis.records.RunRecord` (the workflow finds and reads the run directories:
``workflow.rundir.runs_below``), pools the runs that share their parameters, and draws
the paper's Figs. figenpdfdriv, ealphadriven, allrescaled, allrescalebis, ealphacooling
and figenpdfcool (named by their ``\label``), each as PNG (dpi 150) and PDF, with a
caption stored in ``out_dir/figures.json``.  The pooling (the runs table, :func:`_pool`)
is computed apart from the drawing (:func:`_pdf_figure`, :func:`_sigma_figure`).

Pooling
-------
* A *parameter set* is (method, N, alpha, thermostat, d, density, thermostat
  strength), the strength being ``summary.derived.thermostat_parameter`` (the xi0^2
  or gamma actually used); its runs differ only by their seed.
* sigma_E^2 of several runs is the inverse-variance weighted mean of the
  per-run ``summary.sigma_E2`` (weights 1/sigma_E2.error^2), error
  (sum of weights)^(-1/2); chi^2 per degree of freedom of the runs about the
  mean is recorded as a consistency check. In the sigma_E^2-vs-alpha figures
  the runs at one (method, N, density, alpha) are pooled over seeds *and*
  thermostat strengths: the strength only sets the temperature and time scales
  (paper sec. III), so sigma_E^2 does not depend on it.
* Pdfs pool the production samples (rows with step >= first step +
  ``summary.derived.equilibrate_steps``, as in :func:`analysis.homogeneous.summarize_series`)
  of the runs of one parameter set (``RunRecord.series``, read only for these figures);
  the histogram error bars use the
  sample-weighted mean of the runs' ``tau_int`` when every summary has it.

Units: m = sigma = k_B = 1 (energies in these units). All formulas and
estimators come from :mod:`analysis.theory` and :mod:`analysis.estimators`; numbers with
errors are printed by :func:`analysis.formatting.format_measurement`, legends and insets
placed by :mod:`analysis.plotting`.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Callable, Iterable, Optional

import numpy as np

from . import estimators, theory
from .corrections import cite
from .formatting import format_measurement
from .io import atomic_write_json
from .plotting import new_axes, place_legend, save_figure
from .records import RunRecord, as_records
from .results import HomogeneousSummary

__all__ = ["homogeneous_figures", "FIGURES"]

#: Figure names (the paper's labels), in the order they are drawn.
FIGURES = ("figenpdfdriv", "ealphadriven", "allrescaled", "allrescalebis",
           "ealphacooling", "figenpdfcool")

PDF_BINS = 40
ALPHA_PDF = 0.5  # restitution coefficient of the paper's pdf figures
METHOD_LABEL = {"dsmc": "DSMC", "md-homogeneous": "MD", "edmd-homogeneous": "EDMD"}
#: a parameter set: runs with equal values differ only by the seed
PARAM_KEYS = ("method", "N", "alpha", "thermostat", "d", "density", "strength")
#: one point of a sigma_E^2-vs-alpha figure (thermostat and d are selected first)
POINT_KEYS = ("method", "N", "density", "alpha")
MARKERS = ("o", "s", "^", "v", "D", "p", "h", "<", ">")
MARKER_NAMES = dict(zip(MARKERS, ("circles", "squares", "up-triangles", "down-triangles",
                                  "diamonds", "pentagons", "hexagons", "left-triangles",
                                  "right-triangles")))
COLOURS = ("k", "tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown")
ENERGY_LABEL = r"$E$ (energy, $m=\sigma=k_B=1$)"
RESCALED_LABEL = r"$\widetilde{E} = (E-\langle E\rangle)/\sqrt{\langle E^2\rangle-\langle E\rangle^2}$"
SIGMA_LABEL = r"$\sigma_E^2 = N\,(\langle E^2\rangle-\langle E\rangle^2)/\langle E\rangle^2$"


def _note(msg: str) -> None:
    print(f"[granfluct figures] {msg}")


# ---------------------------------------------------------------------------
# the runs table and pooling
# ---------------------------------------------------------------------------

def _gather_runs(runs: Iterable[RunRecord]) -> list[dict]:
    """One row per homogeneous run of ``runs`` (the runs table the figures pool).

    Keys: ``name`` (for messages), ``series`` (the record's loader), the parameters of
    :data:`PARAM_KEYS` (``strength`` = derived thermostat_parameter), ``seed``,
    ``equilibrate_steps``, ``sigma_E2``, ``sigma_E2_err`` (NaN when the summary has no
    error bar), ``n_samples``, ``tau_int`` (the last two None when absent).  Summaries
    lacking a value, or not homogeneous, are skipped (the former with a note).
    """
    table = []
    for run in runs:
        s = run.summary
        if not isinstance(s, HomogeneousSummary):
            continue
        try:
            p, der = s.params, s.derived
            if p["method"] not in METHOD_LABEL:
                continue
            table.append({
                "name": run.name, "series": run.series, "method": p["method"], "N": int(p["N"]),
                "alpha": float(p["alpha"]), "thermostat": p["thermostat"], "d": int(p["d"]),
                "density": float(p["density"]), "strength": float(der.thermostat_parameter),
                "seed": p.get("seed"), "equilibrate_steps": int(der.equilibrate_steps),
                "sigma_E2": float(s.sigma_E2.value), "sigma_E2_err": float(s.sigma_E2.error),
                "n_samples": None if s.n_samples is None else int(s.n_samples),
                "tau_int": None if s.tau_int is None else float(s.tau_int),
            })
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            _note(f"skipping {run.name}: {type(exc).__name__}: {exc}")
    return table


def _select(table: list[dict], **crit) -> list[dict]:
    """Rows matching every criterion (floats compared with a relative tolerance of 1e-9)."""
    def ok(row):
        for k, v in crit.items():
            if isinstance(v, float) and not math.isclose(row[k], v, rel_tol=1e-9):
                return False
            if not isinstance(v, float) and row[k] != v:
                return False
        return True
    return [r for r in table if ok(r)]


def _groups(rows: list[dict], keys) -> list[list[dict]]:
    """Rows split by their values of ``keys``, groups sorted by those values."""
    out: dict[tuple, list[dict]] = {}
    for r in rows:
        out.setdefault(tuple(r[k] for k in keys), []).append(r)
    return [out[k] for k in sorted(out)]


def _production_energy(row: dict) -> Optional[np.ndarray]:
    """E of the run's production samples, or None (with a note) if unreadable."""
    try:
        data = np.asarray(row["series"]())
    except (OSError, ValueError, LookupError) as exc:
        _note(f"skipping series of {row['name']}: {exc}")
        return None
    step = data[:, 0]
    return data[step >= step[0] + row["equilibrate_steps"], 1]


def _pool(rows: list[dict], series: bool = False) -> Optional[dict]:
    """Combine runs: weighted sigma_E^2 and, with ``series``, the pooled production energies.

    Returns a dict with ``sigma_E2``, ``sigma_E2_err``, ``chi2_dof`` (None
    when undefined), ``n_runs``, ``n_samples``, ``seeds``, ``strengths``, the
    values of :data:`PARAM_KEYS` shared by all rows, and with ``series`` also
    ``E`` (concatenated samples) and ``tau`` (samples, or None). None if
    ``series`` and fewer than 16 samples could be read.
    """
    out = {k: rows[0][k] for k in PARAM_KEYS if all(r[k] == rows[0][k] for r in rows)}
    good = [r for r in rows if math.isfinite(r["sigma_E2"]) and math.isfinite(r["sigma_E2_err"])
            and r["sigma_E2_err"] > 0]
    for r in rows:
        if r not in good:
            _note(f"{r['name']}: sigma_E2_err={r['sigma_E2_err']!r} not usable as a weight; "
                  "run left out of the pooled sigma_E^2")
    out.update(sigma_E2=None, sigma_E2_err=None, chi2_dof=None)
    if good:
        s = np.array([r["sigma_E2"] for r in good])
        w = 1.0 / np.array([r["sigma_E2_err"] for r in good]) ** 2
        mean = float(np.sum(w * s) / np.sum(w))
        out.update(sigma_E2=mean, sigma_E2_err=float(np.sum(w) ** -0.5),
                   chi2_dof=float(np.sum(w * (s - mean) ** 2) / (len(good) - 1))
                   if len(good) > 1 else None)
    out.update(n_runs=len(rows), seeds=sorted({r["seed"] for r in rows}, key=str),
               strengths=sorted({r["strength"] for r in rows}),
               n_samples=sum(r["n_samples"] or 0 for r in rows))
    if not series:
        return out
    parts, used = [], []
    for r in rows:
        E = _production_energy(r)
        if E is not None and E.size:
            parts.append(E)
            used.append(r)
    n = sum(e.size for e in parts)
    if n < estimators.TAU_MIN_SAMPLES:
        _note(f"only {n} production samples in {[r['name'] for r in rows]}: pdf skipped")
        return None
    taus = [r["tau_int"] for r in used]
    tau = (float(np.average(taus, weights=[e.size for e in parts]))
           if all(t is not None and t > 0 for t in taus) else None)
    out.update(E=np.concatenate(parts), tau=tau, n_samples=n, n_runs=len(used))
    return out


def _stats_text(pools: list[dict]) -> str:
    runs = sum(p["n_runs"] for p in pools)
    samples = sum(p["n_samples"] for p in pools)
    return f"{runs} run{'s' if runs != 1 else ''}, {samples} production samples"


def _record(pool: dict) -> dict:
    """JSON-serialisable summary of a pool (no sample arrays)."""
    return {k: v for k, v in pool.items() if k not in ("E", "x")}


def _describe(items: list[dict], name: Callable[[dict], str], stats: Callable[[dict], str]) -> str:
    """'name, filled circles (stats); ...' for the caption."""
    return "; ".join(f"{name(s)}, {'filled' if s['filled'] else 'open'} "
                     f"{MARKER_NAMES[s['marker']]} ({stats(s)})" for s in items)


def _pdf_data(sets: list[dict], **extra) -> dict:
    return dict(sets=[_record(s) for s in sets], **extra)


def _sigma_data(series: list[dict]) -> dict:
    return {"points": [_record(p) for s in series for p in s["points"]]}


# ---------------------------------------------------------------------------
# drawing (shared by all figures)
# ---------------------------------------------------------------------------

def _pdf_figure(out_dir: Path, name: str, title: str, xlabel: str, ylabel: str,
                sets: list[dict], curves: list[dict], logy: bool) -> tuple[Path, Path]:
    """Histogram pdfs (points with error bars) of ``sets`` and analytic ``curves``.

    sets : dicts with ``x`` (samples), ``tau`` (or None), ``label``,
        ``marker``, ``colour``, ``filled``.
    curves : dicts with ``f`` (callable of x), ``label``, ``ls``, ``colour``.
    """
    fig, ax = new_axes(title)
    lo, hi, ymin, ymax = np.inf, -np.inf, np.inf, 0.0
    for s in sets:
        h = estimators.histogram_pdf(s["x"], bins=PDF_BINS, tau=s["tau"])
        m = h.density > 0
        # on a log axis a bar reaching 0 is drawn down to the bottom of the axes
        lower = np.minimum(h.err, (1.0 - 1e-6) * h.density) if logy else h.err
        ax.errorbar(h.centres[m], h.density[m], yerr=(lower[m], h.err[m]), fmt=s["marker"], ms=4,
                    color=s["colour"], mfc=s["colour"] if s["filled"] else "none",
                    capsize=2, lw=0.8, label=s["label"])
        lo, hi = min(lo, h.edges[0]), max(hi, h.edges[-1])
        ymin, ymax = min(ymin, h.density[m].min()), max(ymax, (h.density + h.err)[m].max())
    grid = np.linspace(lo, hi, 600)
    for c in curves:
        ax.plot(grid, c["f"](grid), ls=c["ls"], color=c["colour"], lw=1.3, label=c["label"])
    if logy:
        ax.set_yscale("log", nonpositive="mask")
        ax.set_ylim(0.3 * ymin, 2.0 * ymax)
    else:
        ax.set_ylim(0.0, 1.3 * ymax)  # room for the legend
    ax.set_xlim(lo, hi)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    place_legend(ax)
    return save_figure(fig, out_dir, name)


def _sigma_figure(out_dir: Path, name: str, title: str, series: list[dict],
                  curves: list[dict], marks: tuple = ()) -> tuple[Path, Path]:
    """sigma_E^2 versus alpha: measured ``series`` (with error bars) and theory ``curves``.

    series : dicts with ``points`` (pools with alpha, sigma_E2, sigma_E2_err),
        ``label``, ``marker``, ``colour``, ``filled``.
    curves : dicts with ``f`` (callable of alpha), ``label``, ``ls``, ``colour``.
    marks : dicts with ``x``, ``y``, ``marker``, ``colour``, ``label`` (single theory values).
    """
    fig, ax = new_axes(title)
    for s in series:
        pts = [p for p in s["points"] if p["sigma_E2"] is not None]
        ax.errorbar([p["alpha"] for p in pts], [p["sigma_E2"] for p in pts],
                    yerr=[p["sigma_E2_err"] for p in pts], fmt=s["marker"], ms=6,
                    color=s["colour"], mfc=s["colour"] if s["filled"] else "none",
                    capsize=2, lw=0.8, label=s["label"])
    alphas = [p["alpha"] for s in series for p in s["points"]]
    grid = np.linspace(max(0.02, min(alphas) - 0.05), 1.0, 400)
    for c in curves:
        ax.plot(grid, c["f"](grid), ls=c["ls"], color=c["colour"], lw=1.3, label=c["label"])
    for m in marks:
        ax.plot([m["x"]], [m["y"]], m["marker"], ms=11, color=m["colour"], mfc="none", mew=1.5,
                clip_on=False, label=m["label"])
    ax.set_xlim(grid[0], 1.0)
    ax.set_xlabel(r"restitution coefficient $\alpha$")
    ax.set_ylabel(SIGMA_LABEL)
    place_legend(ax)
    return save_figure(fig, out_dir, name)


def _style_by_N(N: int, method: str, colours: dict) -> dict:
    """Paper convention: N=100 circles, N=1000 squares; DSMC filled, MD (soft or EDMD) open."""
    i = {100: 0, 1000: 1}.get(N, 2 + (N % (len(MARKERS) - 2)))
    return {"marker": MARKERS[i], "colour": colours.get(N, COLOURS[i % len(COLOURS)]),
            "filled": method == "dsmc"}


# ---------------------------------------------------------------------------
# the figures: each returns (png, pdf, caption, data) or None when its runs are missing
# ---------------------------------------------------------------------------

def _fig_figenpdfdriv(table, out_dir, d):
    name = "figenpdfdriv"
    rows = _select(table, method="dsmc", thermostat="stochastic", alpha=ALPHA_PDF, N=100, d=d)
    pools = [p for p in (_pool(g, series=True) for g in _groups(rows, PARAM_KEYS)) if p]
    if not pools:
        return None
    pool = max(pools, key=lambda p: p["n_samples"])  # one temperature scale per panel
    others = ", ".join(f"{p['strength']:.4g}" for p in pools if p is not pool)
    if others:
        _note(f"{name}: {len(pools)} noise strengths; plotting xi0^2={pool['strength']:.4g} "
              "(most samples)")
    E = pool["E"]
    law = estimators.gamma_same_moments(E.mean(), E.var())
    n_f = 2.0 * E.mean() ** 2 / E.var()
    sets = [{"x": E, "tau": pool["tau"], "marker": "o", "colour": "k", "filled": True,
             "label": rf"DSMC, $\xi_0^2={pool['strength']:.3g}$"}]
    curves = [{"f": law.pdf, "ls": "-", "colour": "tab:red",
               "label": rf"gamma, same mean and variance ($N_f={n_f:.0f}$)"}]
    png, pdf = _pdf_figure(out_dir, name, rf"Energy pdf, stochastic thermostat, "
                           rf"$\alpha={ALPHA_PDF}$, $N=100$", ENERGY_LABEL, r"$P(E)$",
                           sets, curves, logy=False)
    caption = (f"Pdf of the total kinetic energy E (centre-of-mass frame) from DSMC of N = 100 "
               f"particles, d = {d}, driven by the stochastic thermostat (xi0^2 = "
               f"{pool['strength']:.4g}) at alpha = {ALPHA_PDF} ({_stats_text([pool])} pooled); "
               f"points: histogram with autocorrelation-corrected error bars. Solid line: gamma "
               f"distribution with the same mean and variance as the samples "
               f"(N_f = 2<E>^2/Var E = {n_f:.1f})."
               + (f" Runs at xi0^2 = {others} (other energy scales) are not shown." if others
                  else ""))
    return png, pdf, caption, _pdf_data([pool], N_f=n_f)


def _sigma_series(table, thermostat: str, d: int, colours: dict) -> list[dict]:
    """Pooled sigma_E^2 per (method, N, density, alpha), as plot series per (method, N, density)."""
    rows = _select(table, thermostat=thermostat, d=d)
    by_series: dict[tuple, list[dict]] = {}
    for p in (_pool(g) for g in _groups(rows, POINT_KEYS)):
        by_series.setdefault((p["N"], p["method"], p["density"]), []).append(p)
    densities = {k[2] for k in by_series}
    out = []
    for (N, method, density), pts in sorted(by_series.items()):
        label = f"{METHOD_LABEL[method]}, $N={N}$" + (
            f", $n={density:g}$" if len(densities) > 1 else "")
        out.append(dict(_style_by_N(N, method, colours), points=pts, label=label, N=N,
                        method=method, density=density))
    return out


def _sigma_caption(series: list[dict], thermostat_text: str, pooled_over: str) -> str:
    def stats(s):
        n = len(s["points"])
        return f"{n} alpha value{'s' if n != 1 else ''}, {_stats_text(s['points'])}"
    text = _describe(series, lambda s: f"{METHOD_LABEL[s['method']]} N = {s['N']}"
                     + (f" n = {s['density']:g}" if len({x['density'] for x in series}) > 1
                        else ""), stats)
    return (f"Relative energy fluctuations sigma_E^2 = N Var(E)/<E>^2 versus the restitution "
            f"coefficient alpha for gases driven by the {thermostat_text}: {text}. Each point is "
            f"the inverse-variance weighted mean of the runs' sigma_E^2 over seeds and "
            f"{pooled_over}, with its error.")


def _fig_ealphadriven(table, out_dir, d):
    name = "ealphadriven"
    series = _sigma_series(table, "stochastic", d, {100: "k", 1000: "tab:red"})
    if not series:
        return None
    N0 = 100
    curves = [
        {"f": lambda a: theory.sigma_E2_uncorrelated(a, d, thermostat="stochastic"), "ls": "--",
         "colour": "0.3", "label": "uncorrelated velocities, eq. (sigmauncorr)"},
        {"f": lambda a: theory.sigma_E2_uncorrelated(a, d, thermostat="stochastic") * N0 / (N0 - 1),
         "ls": ":", "colour": "0.3",
         "label": rf"eq. (sigmauncorr)$\times N/(N-1)$, $N={N0}$ (CM frame)"},
    ]
    marks = [
        {"x": 1.0, "y": theory.sigma_E2_stochastic_elastic_limit(d), "marker": "*", "colour": "tab:green",
         "label": rf"$\alpha\to 1$: $4/(3d)$ (derived here)"},
        {"x": 1.0, "y": d / np.sqrt(2.0), "marker": "x", "colour": "tab:purple",
         "label": r"$\alpha\to 1$: $d/\sqrt{2}$ as stated in the paper"},
    ]
    png, pdf = _sigma_figure(out_dir, name, rf"Energy fluctuations, stochastic thermostat, $d={d}$",
                             series, curves, marks)
    caption = (_sigma_caption(series, f"stochastic thermostat (d = {d})", "noise strengths")
               + f" Dashed line: uncorrelated Sonine gas, eq. (sigmauncorr); dotted line: the same "
               f"times N/(N-1) for N = {N0}, the energy being measured in the centre-of-mass "
               f"frame with (N-1)d degrees of freedom. Star: the elastic limit 4/(3d) of the "
               f"energy's Langevin equation (analysis.theory.sigma_E2_stochastic_elastic_limit); "
               f"cross: the paper's stated limit d/sqrt(2), which the data exclude ({cite('C5')}).")
    return png, pdf, caption, _sigma_data(series)


def _fig_ealphacooling(table, out_dir, d):
    name = "ealphacooling"
    series = _sigma_series(table, "gaussian", d, {100: "k", 1000: "tab:blue"})
    if not series:
        return None
    curves = [
        {"f": lambda a: theory.sigma_E2_brey(a, d, variant="corrected"), "ls": "-",
         "colour": "tab:blue", "label": r"Brey et al., eq. (eq:sigmaegauss), $a_2$ corrected"},
        {"f": lambda a: theory.sigma_E2_brey(a, d, variant="printed"), "ls": "--",
         "colour": "tab:blue", "label": r"eq. (eq:sigmaegauss), $a_2$ as printed (a2gauss)"},
    ]
    png, pdf = _sigma_figure(out_dir, name, rf"Energy fluctuations, Gaussian thermostat, $d={d}$",
                             series, curves)
    caption = (_sigma_caption(series, f"Gaussian thermostat (d = {d})", "thermostat rates gamma")
               + " Solid line: Brey et al., eq. (eq:sigmaegauss), with a2 of eq. (a2gauss) "
               f"corrected to 16(1-alpha)(1-2alpha^2) ({cite('C4')}); dashed line: the same "
               "with a2 as printed, 16(1-alpha^2)(1-2alpha^2).")
    return png, pdf, caption, _sigma_data(series)


def _rescaled_sets(rows: list[dict], style: Callable[[int, dict], dict]) -> list[dict]:
    """Pooled production energies of each parameter set in ``rows``, rescaled to E~."""
    pools = [p for p in (_pool(g, series=True) for g in _groups(rows, PARAM_KEYS)) if p]
    return [dict(p, x=estimators.rescaled(p["E"]), **style(i, p)) for i, p in enumerate(pools)]


def _fig_allrescaled(table, out_dir, d, N, name):
    rows = _select(table, thermostat="stochastic", alpha=ALPHA_PDF, N=N, d=d)
    densities = {r["density"] for r in rows}

    def set_name(p):
        return f"{METHOD_LABEL[p['method']]} xi0^2 = {p['strength']:.4g}" + (
            f" n = {p['density']:g}" if len(densities) > 1 else "")

    def style(i, p):
        label = rf"{METHOD_LABEL[p['method']]}, $\xi_0^2={p['strength']:.3g}$" + (
            f", $n={p['density']:g}$" if len(densities) > 1 else "")
        return {"marker": MARKERS[i % len(MARKERS)], "colour": COLOURS[i % len(COLOURS)],
                "filled": p["method"] == "dsmc", "label": label}

    sets = _rescaled_sets(rows, style)
    if not sets:
        return None
    ref_rows = [r for r in rows if r["method"] == "dsmc"] or rows
    ref = _pool(ref_rows)
    curves = []
    n_f = None if ref["sigma_E2"] is None else 2.0 * N / ref["sigma_E2"]
    if n_f is not None:
        curves.append({"f": lambda y: estimators.rescaled_gamma_pdf(y, n_f), "ls": "-",
                       "colour": "tab:red",
                       "label": rf"rescaled gamma, $N_f=2N/\sigma_E^2={n_f:.0f}$"})
        nf_text = (f"Solid line: rescaled gamma distribution with N_f = 2N/sigma_E^2 = "
                   f"{n_f:.1f} degrees of freedom, sigma_E^2 = "
                   f"{format_measurement(ref['sigma_E2'], ref['sigma_E2_err'])} the weighted "
                   "mean of the "
                   f"{METHOD_LABEL[ref_rows[0]['method']]} runs; dashed")
    else:
        _note(f"{name}: no usable sigma_E2 errors, rescaled gamma line omitted")
        nf_text = "No gamma line (no usable sigma_E^2 errors). Dashed"
    curves.append({"f": estimators.unit_gaussian_pdf, "ls": "--", "colour": "0.3",
                   "label": "unit Gaussian"})
    png, pdf = _pdf_figure(out_dir, name, rf"Rescaled energy pdf, stochastic thermostat, "
                           rf"$\alpha={ALPHA_PDF}$, $N={N}$", RESCALED_LABEL,
                           r"$P(\widetilde{E})$", sets, curves, logy=True)
    caption = (f"Pdf of the rescaled energy E~ = (E - <E>)/sqrt(Var E) for N = {N} particles "
               f"(d = {d}) driven by the stochastic thermostat at alpha = {ALPHA_PDF}: "
               f"{_describe(sets, set_name, lambda s: _stats_text([s]))}; histograms of the "
               f"pooled production samples of each set with autocorrelation-corrected error "
               f"bars. {nf_text} line: unit Gaussian.")
    return png, pdf, caption, _pdf_data(sets, N_f=n_f, sigma_E2_pooled=_record(ref))


def _fig_figenpdfcool(table, out_dir, d):
    name = "figenpdfcool"
    rows = [r for r in _select(table, thermostat="gaussian", alpha=ALPHA_PDF, d=d)
            if r["N"] in (100, 1000)]
    colours = {100: "k", 1000: "tab:blue"}
    multi = {N: len({r["strength"] for r in rows if r["N"] == N}) > 1 for N in (100, 1000)}

    def set_name(p):
        return f"{METHOD_LABEL[p['method']]} N = {p['N']}" + (
            f" gamma = {p['strength']:.4g}" if multi[p["N"]] else "")

    def style(i, p):
        label = f"{METHOD_LABEL[p['method']]}, $N={p['N']}$" + (
            rf", $\gamma={p['strength']:.3g}$" if multi[p["N"]] else "")
        return dict(_style_by_N(p["N"], p["method"], colours), label=label)

    sets = _rescaled_sets(rows, style)
    if not sets:
        return None
    s2 = float(theory.sigma_E2_brey(ALPHA_PDF, d))
    n_fs = {N: 2.0 * N / s2 for N in sorted({s["N"] for s in sets})}
    curves = [{"f": (lambda y, nf=nf: estimators.rescaled_gamma_pdf(y, nf)), "ls": "-",
               "colour": colours[N],
               "label": rf"rescaled gamma, $N_f=2N/\sigma_E^2({ALPHA_PDF})={nf:.0f}$ ($N={N}$)"}
              for N, nf in n_fs.items()]
    curves.append({"f": estimators.unit_gaussian_pdf, "ls": "--", "colour": "0.3",
                   "label": "unit Gaussian"})
    png, pdf = _pdf_figure(out_dir, name, rf"Rescaled energy pdf, Gaussian thermostat, "
                           rf"$\alpha={ALPHA_PDF}$", RESCALED_LABEL, r"$P(\widetilde{E})$",
                           sets, curves, logy=True)
    caption = (f"Pdf of the rescaled energy E~ = (E - <E>)/sqrt(Var E) for gases (d = {d}) driven "
               f"by the Gaussian thermostat at alpha = {ALPHA_PDF}: "
               f"{_describe(sets, set_name, lambda s: _stats_text([s]))}. Solid lines: rescaled "
               f"gamma distributions with N_f = 2N/sigma_E^2, sigma_E^2 = {s2:.4f} from Brey et "
               f"al., eq. (eq:sigmaegauss) with the corrected a2 ("
               + ", ".join(f"N_f = {nf:.1f} for N = {N}" for N, nf in n_fs.items())
               + "); dashed line: unit Gaussian.")
    return png, pdf, caption, _pdf_data(sets, sigma_E2_brey=s2,
                                        N_f={str(N): nf for N, nf in n_fs.items()})


# ---------------------------------------------------------------------------
# public entry point
# ---------------------------------------------------------------------------

def homogeneous_figures(runs: Iterable[RunRecord], out_dir: Path, *, d: int = 2) -> list[Path]:
    """Draw the figures of paper sec. III whose runs are among ``runs``.

    Parameters
    ----------
    runs : the finished runs (:class:`analysis.records.RunRecord`; the workflow gives
        ``workflow.rundir.runs_below(root)[0]``); runs of other kinds are ignored, and the
        time series are read (``RunRecord.series``) only by the pdf figures.
    out_dir : where ``<label>.png`` (dpi 150), ``<label>.pdf`` and ``figures.json``
        are written (created if needed).
    d : space dimension of the runs to use (the paper's figures are 2D).

    Returns
    -------
    list of Path : the PNG and PDF of every figure written (in :data:`FIGURES`
        order), then ``figures.json``; ``[]`` (nothing written) when no figure
        has data. A figure whose runs are missing is skipped with a printed note.

    ``figures.json`` maps each figure name to ``{"png", "pdf"}`` (file names in
    ``out_dir``), ``"caption"`` and ``"data"`` (the pooled values drawn: sigma_E^2
    points with errors, run and sample counts, seeds, N_f of the lines). Entries
    of other figure names already in the file are kept; those of :data:`FIGURES`
    are replaced by this call's. The file is replaced atomically.
    """
    out_dir = Path(out_dir)
    table = [r for r in _gather_runs(as_records(runs, "homogeneous_figures")) if r["d"] == d]
    if not table:
        _note(f"no homogeneous d={d} runs: no figures")
        return []
    builders = {
        "figenpdfdriv": lambda: _fig_figenpdfdriv(table, out_dir, d),
        "ealphadriven": lambda: _fig_ealphadriven(table, out_dir, d),
        "allrescaled": lambda: _fig_allrescaled(table, out_dir, d, 100, "allrescaled"),
        "allrescalebis": lambda: _fig_allrescaled(table, out_dir, d, 1000, "allrescalebis"),
        "ealphacooling": lambda: _fig_ealphacooling(table, out_dir, d),
        "figenpdfcool": lambda: _fig_figenpdfcool(table, out_dir, d),
    }
    written, entries = [], {}
    for name in FIGURES:
        result = builders[name]()
        if result is None:
            _note(f"{name}: no runs with its parameters; skipped")
            continue
        png, pdf, caption, data = result
        written += [png, pdf]
        entries[name] = {"png": png.name, "pdf": pdf.name, "caption": caption, "data": data}
    if not entries:
        return []
    index = out_dir / "figures.json"
    old = {}
    if index.exists():
        try:
            old = json.loads(index.read_text())
        except (OSError, ValueError):
            _note(f"{index} unreadable: replaced")
        old = old if isinstance(old, dict) else {}
    merged = {k: v for k, v in old.items() if k not in FIGURES}
    merged.update(entries)
    atomic_write_json(index, merged)
    return written + [index]
