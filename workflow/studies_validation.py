"""The studies behind the tables of docs/validation/: each runs its systems (cached and
resumable, :func:`workflow.sweep.run_sweep`) and prints its table.

    granfluct study kick-interval [--sizes N] [--production C] --out DIR
    granfluct study homogeneous-methods [--sizes N,N] [--production C] --out DIR
    granfluct study vibrated-runs --config FILE.toml --out DIR
    granfluct study replicas --config FILE.toml --out DIR

``kick-interval``: white noise by EDMD at several kick intervals beside the DSMC's exact
white noise (:func:`kick_interval`).  ``homogeneous-methods``: section III's systems by
DSMC and EDMD side by side (:func:`homogeneous_methods`).  ``vibrated-runs``: the vibrated
runs a TOML file lists, with fix dsmc's cells replaced where an entry asks, in one table
(:func:`vibrated_runs`).  ``replicas``: a sweep over seeds; the mean over seeds and the
seed-to-seed scatter against the quoted error bars (:func:`replicas`).

Every table is printed as markdown on stdout and written, with all its numbers, to
``DIR/<study>.json``.  Errors follow :mod:`workflow.errors`: a bad input is one line and
exit 2 before anything is written; a failed run is named and the command exits 1 after
the table of the others.

Every study reads its runs' results as typed summaries
(:func:`analysis.results.summary_from_dict`, once per run, as the sweep hands them back)
and the derived values of a run's plan as ``Plan.from_meta(run.json).derived``
(:meth:`workflow.plan.Plan.from_meta`).
"""
from __future__ import annotations

import dataclasses
import math
import re
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import ParameterError

if TYPE_CHECKING:  # annotations only: the command imports analysis (numpy) when it runs
    from analysis.results import Derived, Measurement, Summary, VibratedSummary

#: the names of the validation studies (``granfluct study NAME``)
VALIDATION_STUDIES = ("kick-interval", "homogeneous-methods", "vibrated-runs", "replicas")

#: the options of ``granfluct study`` each validation study takes (the others must be unset)
STUDY_OPTIONS = {"kick-interval": ("sizes", "production", "seed"),
                 "homogeneous-methods": ("sizes", "production", "seed"),
                 "vibrated-runs": ("config",), "replicas": ("config",)}

#: options of ``granfluct study`` that no validation study takes
_OTHER_OPTIONS = ("statistics", "preset", "scan", "relax_factor", "method", "overlap",
                  "no_figures")

#: the keys of a ``vibrated-runs`` file and of one of its ``[[run]]`` entries beside the
#: run parameters
FILE_KEYS = ("base", "run", "exponent_min_N")
ENTRY_KEYS = ("name", "cells", "compare")
#: a [[run]] entry's name, its directory below --out: at most 64 characters, and no name
#: of the files granfluct writes there (the sweep's list, a study's table, the mark)
_NAME = re.compile(r"(?!.*\.json\Z)[A-Za-z0-9][A-Za-z0-9._-]{0,63}\Z")


# ---------------------------------------------------------------------------
# numbers and their text

def z_score(a, b) -> float:
    """(a - b) in combined standard errors of two independent measurements.

    Parameters
    ----------
    a, b : sequence of two floats
        (value, error) each.

    Returns
    -------
    float
        (a[0] - b[0]) / hypot(a[1], b[1]); NaN when both errors are zero.
    """
    err = math.hypot(a[1], b[1])
    return (a[0] - b[0]) / err if err > 0 else float("nan")


def _pm(m) -> str:
    """value +- error (two significant digits of the error), or blank for None."""
    from analysis.formatting import format_measurement

    if m is None:
        return ""
    return format_measurement(m[0], m[1]).replace(" ± ", " +- ")


def _z(x) -> str:
    return "" if x is None or not math.isfinite(x) else f"{x:+.1f}"


def _g(x, fmt=".3g") -> str:
    return "" if x is None else format(x, fmt)


def _short(x: float) -> str:
    """Two significant digits, a power of ten as e3 (not e+03)."""
    return re.sub(r"e\+?0*(\d)", r"e\1", f"{x:.2g}")


def _pair(m: Measurement) -> list:
    """[value, error] of a measurement (the tables' JSON form, :func:`z_score`'s input).

    Parameters
    ----------
    m : analysis.results.Measurement
        The measurement.

    Returns
    -------
    list of two floats
        ``[m.value, m.error]``.
    """
    return [m.value, m.error]


def _rate(summary: Summary) -> float:
    """Collisions per second of LAMMPS wall time of a run's summary (NaN without them).

    Parameters
    ----------
    summary : analysis.results.Summary
        The run's typed summary.

    Returns
    -------
    float
        ``collisions / wall_seconds`` (wall seconds at least 1e-9).
    """
    collisions = float("nan") if summary.collisions is None else summary.collisions
    wall = 0.0 if summary.wall_seconds is None else summary.wall_seconds
    return collisions / max(wall, 1e-9)


def _sweep(runs, out: Path, jobs, name: str, dirs=None,
           plans=None) -> tuple[list[Any], dict]:
    """Run ``runs`` (:func:`workflow.sweep.run_sweep`) and read their summaries, typed.

    Parameters
    ----------
    runs : list
        The validated parameter sets.
    out : Path
        Root of the run directories.
    jobs : int
        Runs at once.
    name : str
        The sweep's name (progress and messages).
    dirs : list of Path, optional
        The runs' directories (default: the sweep's names below ``out``).
    plans : list of workflow.plan.Plan, optional
        The runs' plans (:func:`workflow.checks.check_runs`; made by the sweep if not given).

    Returns
    -------
    summaries : list of analysis.results.Summary or None
        The typed summary of each run (:func:`analysis.results.summary_from_dict`: a
        HomogeneousSummary or a VibratedSummary, as the study's runs are), None for a
        failed one.
    failed : dict
        The failures, {index: message}.
    """
    from analysis.results import summary_from_dict

    from .sweep import run_sweep

    failed: dict = {}
    summaries = run_sweep(runs, out, jobs=jobs, dirs=dirs, failed=failed, name=name,
                          plans=plans)
    return [None if s is None else summary_from_dict(s) for s in summaries], failed


def _write(out: Path, name: str, data: dict) -> None:
    from .io import atomic_write_json
    from .sweep import is_root

    if is_root():
        atomic_write_json(out / f"{name}.json", data)


# ---------------------------------------------------------------------------
# the kick interval of the event-driven MD's white noise

def _scaled_runs(make, cpp: float) -> list:
    """``make()``, the runs of a study whose production ``cpp`` (at alpha = 0.5) each run
    scales by its energy relaxation time; a run it makes invalid is one line naming the
    user's ``production`` and that run's own bound."""
    try:
        return make()
    except ParameterError as exc:
        raise ParameterError(f"production={cpp:g} is invalid: valid range is a "
                             "production (at alpha = 0.5) that every run, scaled by its energy "
                             f"relaxation time, keeps within its bounds: here {exc}") from None


def _common_options(production, seed, jobs, out) -> tuple[float, int, int]:
    """The options kick-interval and homogeneous-methods share, checked (one line naming the
    bad one): ``(production, seed, jobs)``; ``out`` a usable output directory."""
    from .checks import check_jobs, check_output_dir
    from .schema import SEED_MAX, check_float, check_int

    cpp = check_float("production", production, 1.0, 1e9,
                      lo_open=False, why="mean free times at alpha = 0.5")
    seed = check_int("seed", seed, 1, SEED_MAX)
    jobs = check_jobs(jobs)
    check_output_dir("out", out)
    return cpp, seed, jobs


def _scaled_study(name: str, what: str, make, cpp: float, out, jobs, note) -> tuple:
    """The runs ``make()`` of the study ``name`` (:func:`_scaled_runs`), planned once
    (:func:`workflow.checks.check_runs`), announced by ``note`` and run: ``(runs,
    summaries, failed)`` as :func:`_sweep` gives them."""
    from .checks import check_runs

    runs = _scaled_runs(make, cpp)
    plans = check_runs(runs, context=lambda r: f"study {name}: the run {r.label()}")
    if note is not None:
        note(f"{what}: {len(runs)} runs in {out}")
    summaries, failed = _sweep(runs, Path(out), jobs, f"study {name}", plans=plans)
    return runs, summaries, failed


def kick_interval(out, N: int = 100, production: float = 10000.0, seed: int = 1,
                  jobs: int | None = None, note=None) -> dict:
    """White noise by EDMD at several kick intervals tau_k, beside the DSMC's exact white noise.

    The runs of :func:`workflow.studies.kick_interval_runs`: alpha = 0.3, 0.5, 0.9, 0.99 at
    density 0.04, each kick injecting the fraction h (``KICK_HEATINGS``) of the kinetic
    energy.  Per EDMD run: sigma_E^2 and a2 with their errors (the summaries' blocked
    jackknife), the difference to the smallest h and to the DSMC in combined standard
    errors, and the collisions per second.

    Parameters
    ----------
    out : path-like
        Root of the run directories; the table goes to ``out/kick_interval.json``.
    N : int
        Particles, 10 <= N <= N_MAX.
    production : float
        Production at alpha = 0.5 (mean free times), scaled by the energy's
        relaxation time at the other alphas; 1 to 1e9.
    seed : int
        Random seed of every run.
    jobs : int, optional
        Runs at once (default: the number of cores).
    note : callable, optional
        Called with one line before the runs start.

    Returns
    -------
    dict
        ``{"N", "production", "rows"}``, a row per EDMD run.

    Raises
    ------
    ParameterError
        For a bad parameter, before anything is written.
    RunError
        When a run fails (the others are finished first).
    """
    from .plan import heating_interval
    from .schema import N_MAX, check_int
    from .studies import kick_interval_runs

    N = check_int("N", N, 10, N_MAX)
    cpp, seed, jobs = _common_options(production, seed, jobs, out)
    runs, summaries, failed = _scaled_study(
        "kick-interval", "kick interval of the EDMD white noise",
        lambda: kick_interval_runs(N=N, production=cpp, seed=seed), cpp, out,
        jobs, note)
    out = Path(out)
    if failed:
        from .errors import RunError

        raise RunError(f"{len(failed)} of {len(runs)} runs failed:\n" + "\n".join(
            f"- {runs[i].label()}: {msg}" for i, msg in sorted(failed.items())))
    rows = []
    for alpha in sorted({r.alpha for r in runs}):
        group = [(r, s) for r, s in zip(runs, summaries) if r.alpha == alpha]
        dsmc = next(s for r, s in group if r.method == "dsmc")
        edmd = sorted(((r, s) for r, s in group if r.method != "dsmc"),
                      key=lambda rs: rs[0].kick_interval)
        per_heating = heating_interval(edmd[0][0], 1.0)  # mean free times per unit heating
        ref = edmd[0][1]
        for r, s in edmd:
            rows.append({
                "alpha": alpha, "tau_k_mean_free_times": r.kick_interval,
                "heating_per_kick": r.kick_interval / per_heating,
                "collisions_per_second": _rate(s),
                "sigma_E2": _pair(s.sigma_E2), "a2": _pair(s.a2),
                "z_sigma_E2_vs_smallest_tau": z_score(_pair(s.sigma_E2),
                                                      _pair(ref.sigma_E2)),
                "z_sigma_E2_vs_dsmc": z_score(_pair(s.sigma_E2), _pair(dsmc.sigma_E2)),
                "z_a2_vs_dsmc": z_score(_pair(s.a2), _pair(dsmc.a2)),
                "dsmc_sigma_E2": _pair(dsmc.sigma_E2), "dsmc_a2": _pair(dsmc.a2)})
    result = {"N": N, "production": cpp, "rows": rows}
    _write(out, "kick_interval", result)
    return result


def kick_interval_table(result: dict) -> str:
    """The markdown table of :func:`kick_interval`'s result (a DSMC row before each alpha)."""
    lines = ["| alpha | h | tau_k (mft) | sigma_E^2 | z vs smallest h | z vs DSMC | a2 | "
             "z vs DSMC | coll/s |", "|---|---|---|---|---|---|---|---|---|"]
    alpha = None
    for r in result["rows"]:
        if r["alpha"] != alpha:
            alpha = r["alpha"]
            lines.append(f"| {alpha:g} | DSMC | | {_pm(r['dsmc_sigma_E2'])} | | | "
                         f"{_pm(r['dsmc_a2'])} | | |")
        lines.append(f"| {alpha:g} | {r['heating_per_kick']:.3g} | "
                     f"{r['tau_k_mean_free_times']:.2g} | {_pm(r['sigma_E2'])} | "
                     f"{r['z_sigma_E2_vs_smallest_tau']:.2f} | {r['z_sigma_E2_vs_dsmc']:.2f} | "
                     f"{_pm(r['a2'])} | {r['z_a2_vs_dsmc']:.2f} | "
                     f"{_short(r['collisions_per_second'])} |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------
# the homogeneous gas by EDMD beside DSMC

def homogeneous_methods(out, sizes=(100, 1000), production: float = 4000.0,
                        seed: int = 1, jobs: int | None = None, note=None) -> dict:
    """Section III's systems by DSMC and by EDMD at the same production, side by side.

    N in ``sizes``, alpha = 0.3, 0.5, 0.7, 0.9, 0.99, white noise and the Gaussian
    thermostat (:func:`workflow.studies.section3_runs` with these statistics and the
    default noise strength only).  Per system: sigma_E^2 and a2 of each method with their
    errors and the EDMD - DSMC difference in combined standard errors (z).  A run that
    fails (an inelastic collapse of the EDMD, whose message names ``tc``) is a row with
    its message.

    Parameters
    ----------
    out : path-like
        Root of the run directories; the table goes to ``out/homogeneous_methods.json``.
    sizes : sequence of int
        The N, each 10 <= N <= N_MAX, distinct.
    production : float
        Production at alpha = 0.5 (mean free times), scaled by the energy's
        relaxation time at the other alphas (1.5 times more for the Gaussian thermostat);
        1 to 1e9.
    seed : int
        Random seed of every run.
    jobs : int, optional
        Runs at once (default: the number of cores).
    note : callable, optional
        Called with one line before the runs start.

    Returns
    -------
    dict
        ``{"statistics", "rows", "failed"}``; ``failed`` counts the failed runs.

    Raises
    ------
    ParameterError
        For a bad parameter, before anything is written.
    """
    from .schema import N_MAX, check_int, fail
    from .studies import ALPHAS, section3_runs

    sizes = tuple(check_int("sizes", n, 10, N_MAX) for n in sizes)
    if not sizes or len(set(sizes)) != len(sizes):
        fail("sizes", list(sizes), "a non-empty list of distinct N")
    cpp, seed, jobs = _common_options(production, seed, jobs, out)
    statistics = {"production": cpp, "sizes": sizes, "alphas": ALPHAS,
                  "xi2_factors": (1.0,), "elastic": {}}
    runs, summaries, failed = _scaled_study(
        "homogeneous-methods", "the homogeneous gas by DSMC and EDMD",
        lambda: [r for m in ("dsmc", "edmd-homogeneous")
                 for r in section3_runs(statistics, seed=seed, method=m)], cpp, out, jobs, note)
    dsmc = [r for r in runs if r.method == "dsmc"]
    out = Path(out)
    by_key = {(r.method, r.thermostat, r.N, r.alpha): (i, s)
              for i, (r, s) in enumerate(zip(runs, summaries))}
    rows = []
    for r in dsmc:
        (i, d), (j, e) = (by_key[(m, r.thermostat, r.N, r.alpha)]
                          for m in ("dsmc", "edmd-homogeneous"))
        row = {"thermostat": r.thermostat, "N": r.N, "alpha": r.alpha,
               "production": r.production}
        if d is None or e is None:
            m, k = ("dsmc", i) if d is None else ("edmd-homogeneous", j)
            rows.append(dict(row, failed=m, message=failed[k].splitlines()[0],
                             dsmc_sigma_E2=None if d is None else _pair(d.sigma_E2)))
            continue
        rows.append(dict(
            row, dsmc_sigma_E2=_pair(d.sigma_E2), edmd_sigma_E2=_pair(e.sigma_E2),
            z_sigma_E2=z_score(_pair(e.sigma_E2), _pair(d.sigma_E2)),
            dsmc_a2=_pair(d.a2), edmd_a2=_pair(e.a2),
            z_a2=z_score(_pair(e.a2), _pair(d.a2)),
            edmd_collisions_per_second=_rate(e), dsmc_collisions_per_second=_rate(d)))
    result = {"statistics": {k: v for k, v in statistics.items() if k != "elastic"},
              "rows": rows, "failed": len(failed)}
    _write(out, "homogeneous_methods", result)
    return result


def homogeneous_methods_table(result: dict) -> str:
    """The markdown table of :func:`homogeneous_methods`'s result."""
    lines = ["| thermostat | N | alpha | sigma_E^2 DSMC | sigma_E^2 EDMD | z | a2 DSMC | "
             "a2 EDMD | z |", "|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        head = f"| {r['thermostat']} | {r['N']} | {r['alpha']:g} | "
        if "failed" in r:
            lines.append(head + f"{_pm(r['dsmc_sigma_E2'])} | {r['failed']} failed: "
                         f"{r['message']} | | | | |")
            continue
        lines.append(head + f"{_pm(r['dsmc_sigma_E2'])} | {_pm(r['edmd_sigma_E2'])} | "
                     f"{_z(r['z_sigma_E2'])} | {_pm(r['dsmc_a2'])} | {_pm(r['edmd_a2'])} | "
                     f"{_z(r['z_a2'])} |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------
# vibrated runs listed in a file

def _cells_of(text, run) -> tuple[int, int]:
    """The (NX, NY) of an entry's ``cells`` ("NX" or "NX NY"), checked against its run."""
    from .schema import fail

    valid = ("fix dsmc's cells argument, \"NX\" (slabs) or \"NX NY\" (a grid): positive "
             f"integers with NX NY <= N = {run.N} (at least one atom per cell)")
    parts = text.split() if isinstance(text, str) else []
    if len(parts) not in (1, 2) or not all(re.fullmatch(r"[0-9]+", p) and int(p) > 0
                                           for p in parts):
        fail("cells", text, valid)
    nx, ny = int(parts[0]), int(parts[1]) if len(parts) == 2 else 1
    if nx * ny > run.N:
        fail("cells", text, valid)
    return nx, ny


def _cells_text(cells: tuple[int, int]) -> str:
    """fix dsmc's cells argument of (NX, NY): "NX" for slabs, "NX NY" for a grid."""
    return f"{cells[0]}" if cells[1] == 1 else f"{cells[0]} {cells[1]}"


def _entries(data: dict, source) -> list[dict]:
    """The checked entries of a vibrated-runs file: ``{"name", "run", "cells", "compare"}``."""
    from .errors import ParameterError
    from .schema import VIBRATED_METHODS, fail, run_from_mapping

    extra = sorted(k for k in data if k not in FILE_KEYS)
    if extra:
        fail(extra[0], data[extra[0]], f"unset: a vibrated-runs file holds {', '.join(FILE_KEYS)}"
             " only (this key would be ignored)")
    base = data.get("base", {})
    if not isinstance(base, dict):
        fail("base", base, "a table [base] of run parameters")
    items = data.get("run")
    if not isinstance(items, list) or not items or not all(isinstance(x, dict) for x in items):
        fail("run", items, f"one [[run]] table or more in {source}")
    out, names = [], set()
    for item in items:
        name = item.get("name")
        if not isinstance(name, str) or not _NAME.match(name) or name in names:
            fail("[[run]] name", name, "a name of at most 64 letters, digits, '.', '_' and '-', "
                 "starting with a letter or digit, not ending in .json, distinct (the run's "
                 "directory below --out)")
        names.add(name)
        params = dict(base, **{k: v for k, v in item.items() if k not in ENTRY_KEYS})
        try:
            run = run_from_mapping(params)
        except ParameterError as exc:  # name the entry
            raise ParameterError(f"{source}, run {name}: {exc}") from None
        if run.method not in VIBRATED_METHODS:
            fail(f"[[run]] {name} method", run.method, " | ".join(VIBRATED_METHODS))
        cells = item.get("cells")
        if cells is not None:
            if run.method != "dsmc-vibrated" or run.np != 1:
                fail(f"[[run]] {name} cells", cells, "unset unless method = dsmc-vibrated on "
                     "one rank (np = 1): it replaces fix dsmc's cells")
            cells = _cells_of(cells, run)
        compare = item.get("compare", [])
        if not isinstance(compare, list) or not all(isinstance(c, str) for c in compare):
            fail(f"[[run]] {name} compare", compare, "a list of names of other [[run]] entries")
        out.append({"name": name, "run": run, "cells": cells, "compare": compare})
    for e in out:
        for c in e["compare"]:
            if c not in names or c == e["name"]:
                fail(f"[[run]] {e['name']} compare", c, "the name of another [[run]] entry ("
                     + ", ".join(sorted(names - {e['name']})) + ")")
    return out


def _override_plan(run, cells: tuple[int, int], plan):
    """``plan``, the plan of ``run``, with fix dsmc's cells replaced by ``cells`` (checked)."""
    from .checks import check_plan

    var = dict(plan.variables)
    nx, ny = cells
    text, shape = _cells_text(cells), "grid" if ny > 1 else "slab"
    var.update(cells=text if ny > 1 else nx, cell_shape=shape)
    der = dataclasses.replace(
        plan.derived, cells=var["cells"], cell_shape=shape, cells_x=nx, cells_y=ny,
        cell_dx=(run.H - var["xlo"]) / nx, cell_dy=run.L / ny, atoms_per_cell=run.N / (nx * ny),
        cells_override={"cells": text, "by": "granfluct study vibrated-runs",
                        "params_cells": list(run.cells)})
    plan = dataclasses.replace(plan, variables=var, derived=der)
    check_plan(run, plan)
    return plan


def _check_stored_cells(out: Path, entry: dict) -> dict | None:
    """The run.json of an entry's directory (None: none yet), after checking that it holds
    the entry's cells: a stored plan with other cells would be run as stored."""
    from . import provenance, rundir
    from .plan import Plan
    from .schema import fail

    run = entry["run"]
    meta = rundir.check_directory(out, run.key(provenance.code_version(run.template)),
                                  run.as_dict())
    if meta is None:
        return None
    stored = Plan.from_meta(meta).derived.cells_override
    want = None if entry["cells"] is None else _cells_text(entry["cells"])
    have = None if stored is None else stored["cells"]
    if have != want:
        fail(f"[[run]] {entry['name']} cells", want, f"the cells of the run in {out} ("
             f"{'its own plan' if have is None else repr(have)}): give another name, or "
             "delete that directory")
    return meta


def _row(entry: dict, summary: VibratedSummary, der: Derived) -> dict:
    """One row of the vibrated-runs table.

    Parameters
    ----------
    entry : dict
        The file's entry (:func:`_entries`, with its ``dir``).
    summary : analysis.results.VibratedSummary
        The run's typed summary.
    der : analysis.results.Derived
        The derived values of the run's plan as its run.json holds them
        (``Plan.from_meta(meta).derived``: with the cells an entry replaced).

    Returns
    -------
    dict
        The row (:func:`vibrated_runs`'s ``rows``), without ``compare``.
    """
    run = entry["run"]
    p, mt, th = summary.profile, summary.measured_over_theory, summary.theory
    txy = float(p.T_x[0] / p.T_y[0])
    txy_err = abs(txy) * math.hypot(float(p.T_x_err[0] / p.T_x[0]),
                                    float(p.T_y_err[0] / p.T_y[0]))
    method = {"edmd-vibrated": "EDMD", "md-vibrated": "soft MD"}.get(run.method)
    if method is None:
        shape = "slab" if der.cell_shape is None else der.cell_shape
        method = f"DSMC {shape}" + (", Enskog" if run.enskog else "")
    pk = summary.packing
    return {
        "name": entry["name"], "method": run.method, "group": method, "N": run.N, "H": run.H,
        "L": der.L, "wall": run.wall, "X": th.X,
        "cells": None if der.cells_x is None else f"{der.cells_x} x {der.cells_y}",
        "cells_override": der.cells_override is not None,
        "atoms_per_cell": der.atoms_per_cell,
        "dsmc_step": run.dsmc_step if run.method == "dsmc-vibrated" else None,
        "dt": der.dt, "production": run.production,
        "production_extended": der.production_extended,
        "tau_int_time": summary.tau_int_time,
        "T_g": _pair(summary.T_g),
        "T0_fit": None if summary.fit is None else _pair(summary.fit.T0),
        "N_f_over_Nd": _pair(mt.N_f_over_Nd), "theory_N_f_over_Nd": th.N_f_over_Nd,
        "T_E_over_T0": _pair(mt.T_E_over_T0), "theory_T_E_over_T0": th.T_E_over_T0,
        "T_x_over_T_y_wall": [txy, txy_err],
        "phi_max_profile": None if pk is None else pk.phi_max_profile,
        "phi_far_wall_theory": None if pk is None else pk.phi_far_wall_theory,
        "max_cell": (None if pk is None or pk.max_count is None
                     else [pk.max_count, pk.bound]),
        "wall_seconds": summary.wall_seconds, "dir": str(entry["dir"])}


#: the quantities of a row compared in combined standard errors
_COMPARED = ("T_g", "T0_fit", "N_f_over_Nd", "T_E_over_T0")


def vibrated_runs(config, out, jobs: int | None = None, note=None) -> dict:
    """The vibrated runs a TOML file lists, run below ``out`` and set in one table.

    The file holds a table ``[base]`` of run parameters shared by every entry, one
    ``[[run]]`` table per run (its ``name``, the directory below ``out``, and the
    parameters that differ from ``[base]``), and optionally ``exponent_min_N``.  An entry
    may also give:

    * ``cells`` (dsmc-vibrated on one rank): fix dsmc's cells argument, ``"NX"`` slabs or an
      ``"NX NY"`` grid, in place of the cells of its parameters.  The run keeps the cache key
      of its parameters, and its plan, with these cells (``derived.cells_override``), is
      written to its ``run.json`` before it starts: the runner reads every run's plan from
      there, also on a resume.  Cells that no run parameter expresses (slabs wider than 1/3
      mean free path, grids of any NX x NY) are measured this way;
    * ``compare``: names of other entries, against which T_g, the fitted T0, N_f/(Nd) and
      T_E/T0 are given in combined standard errors (z).

    Per run: the method and cells, T_g, the fitted T0, N_f/(Nd) and T_E/T0 with the theory
    at the run's X (docs/theory.md §V5), T_x/T_y in the first profile bin at the driving
    wall, the largest packing fraction of the profile, the densest cell against Groemer's
    bound (``packing``), the LAMMPS wall seconds; errors are the summaries' blocked
    jackknife.  With ``exponent_min_N``, the exponent of N_f ~ N^beta of each method (and
    cell shape) over its runs with N >= exponent_min_N (:func:`analysis.scans.scan_exponent`).

    Parameters
    ----------
    config : path-like
        The TOML file.
    out : path-like
        Root of the run directories; the table goes to ``out/vibrated_runs.json``.
    jobs : int, optional
        Runs at once (default: the number of cores).
    note : callable, optional
        Called with one line before the runs start.

    Returns
    -------
    dict
        ``{"config", "rows", "exponents", "failed"}``; ``failed`` maps the names of the
        failed runs to their messages.

    Raises
    ------
    ParameterError
        For a bad file or entry, before anything is written.
    """
    from . import provenance, rundir
    from .io import read_json
    from .checks import check_jobs, check_output_dir, check_runs
    from .plan import Plan
    from .schema import check_int, load_toml

    jobs = check_jobs(jobs)
    data = load_toml(config)
    entries = _entries(data, config)
    min_N = data.get("exponent_min_N")
    if min_N is not None:
        min_N = check_int("exponent_min_N", min_N, 1)
    check_output_dir("out", out)
    out = Path(out)
    runs = [e["run"] for e in entries]
    checked = check_runs(runs, context=lambda r: f"{config}: the run {r.label()}")
    plans = {}
    for i, e in enumerate(entries):
        e["dir"] = out / e["name"]
        if _check_stored_cells(e["dir"], e) is None and e["cells"] is not None:
            plans[e["name"]] = checked[i] = _override_plan(e["run"], e["cells"],
                                                            checked[i])
    from .sweep import is_root

    if is_root() and plans:  # every input checked: the overridden plans are written now
        from .io import make_directory

        make_directory(out)  # the root of the runs, granfluct's (as a sweep makes it)
        for e in entries:
            if e["name"] in plans:
                plan, run = plans[e["name"]], e["run"]
                with rundir.RunLock(e["dir"]):
                    rundir.write_meta(e["dir"], {
                        "key": run.key(provenance.code_version(run.template)),
                        "params": run.as_dict(), **plan.as_meta(),
                        "provenance": provenance.collect(run.np, run.template),
                        "created": time.strftime("%Y-%m-%dT%H:%M:%S"), "launches": []})
    if note is not None:
        note(f"vibrated runs of {config}: {len(runs)} runs in {out}")
    summaries, failed = _sweep(runs, out, jobs, "study vibrated-runs",
                               dirs=[e["dir"] for e in entries], plans=checked)
    rows = {}
    for e, s in zip(entries, summaries):
        if s is not None:
            der = Plan.from_meta(read_json(e["dir"] / rundir.RUN_JSON)).derived
            rows[e["name"]] = _row(e, s, der)
    for e in entries:
        if e["name"] in rows:
            row = rows[e["name"]]
            row["compare"] = {c: {q: None if row[q] is None or rows[c][q] is None
                                  else z_score(row[q], rows[c][q]) for q in _COMPARED}
                              | {"dT_g": [row["T_g"][0] - rows[c]["T_g"][0],
                                          math.hypot(row["T_g"][1], rows[c]["T_g"][1])]}
                              for c in e["compare"] if c in rows}
    result = {"config": str(config), "rows": list(rows.values()),
              "exponents": _exponents(list(rows.values()), min_N),
              "failed": {entries[i]["name"]: m for i, m in sorted(failed.items())}}
    _write(out, "vibrated_runs", result)
    return result


def _exponents(rows: list[dict], min_N) -> dict:
    """The exponent of N_f ~ N^beta per group (method and cells) over N >= min_N, as
    :func:`analysis.scans.scan_exponent` fits it: the weighted log-log fit
    (:func:`analysis.vibrated.fit_power_law`) and ``theory_beta``, the least-squares slope of
    the theory's N_f over the same N; or ``{"problem": ...}`` when the group's runs do not
    make a size scan (fewer than two sizes, or two runs of one N)."""
    import numpy as np

    from analysis.vibrated import fit_power_law

    if min_N is None:
        return {}
    out = {}
    for group in sorted({r["group"] for r in rows}):
        big = [r for r in rows if r["group"] == group and r["N"] >= min_N]
        Ns = [r["N"] for r in big]
        if len(set(Ns)) < 2 or len(set(Ns)) != len(Ns):
            out[group] = {"problem": f"runs of N = {sorted(Ns)}: not one run for each of "
                                     "two sizes or more"}
            continue
        big.sort(key=lambda r: r["N"])
        N = np.array([r["N"] for r in big], dtype=float)
        fit = fit_power_law(N, [r["N_f_over_Nd"][0] * 2 * r["N"] for r in big],  # d = 2
                            [r["N_f_over_Nd"][1] * 2 * r["N"] for r in big])
        theory = [r["theory_N_f_over_Nd"] * 2 * r["N"] for r in big]
        fit["theory_beta"] = float(np.polyfit(np.log(N), np.log(theory), 1)[0])
        out[group] = dict(fit, N=[int(n) for n in N])
    return out


def vibrated_runs_table(result: dict) -> str:
    """The markdown tables of :func:`vibrated_runs`'s result: the runs, the comparisons,
    the exponents."""
    lines = ["| run | method | N | X | cells | atoms/cell | dsmc_step | T_g | T0 (fit) | "
             "N_f/(Nd) | theory | T_E/T0 | theory | T_x/T_y at the wall | largest packing "
             "fraction | densest cell / bound | wall s |", "|" + "---|" * 17]
    for r in result["rows"]:
        cell = "" if r["max_cell"] is None else f"{r['max_cell'][0]} / {r['max_cell'][1]}"
        lines.append(
            f"| {r['name']} | {r['group']} | {r['N']} | {r['X']:.2f} | {r['cells'] or ''} | "
            f"{_g(r['atoms_per_cell'])} | {_g(r['dsmc_step'], 'g')} | {_pm(r['T_g'])} | "
            f"{_pm(r['T0_fit'])} | {_pm(r['N_f_over_Nd'])} | {r['theory_N_f_over_Nd']:.3f} | "
            f"{_pm(r['T_E_over_T0'])} | {r['theory_T_E_over_T0']:.3f} | "
            f"{_pm(r['T_x_over_T_y_wall'])} | {_g(r['phi_max_profile'])} | {cell} | "
            f"{_g(r['wall_seconds'], '.0f')} |")
    compared = [(r, c, z) for r in result["rows"] for c, z in r.get("compare", {}).items()]
    if compared:
        lines += ["", "| run | against | z T_g | z T0 | z N_f/(Nd) | z T_E/T0 | "
                      "T_g difference |", "|---|---|---|---|---|---|---|"]
        for r, c, z in compared:
            lines.append(f"| {r['name']} | {c} | " + " | ".join(_z(z[q]) for q in _COMPARED)
                         + f" | {_pm(z['dT_g'])} |")
    for group, f in result["exponents"].items():
        lines.append("")
        if "problem" in f:
            lines.append(f"{group}: no exponent ({f['problem']})")
        else:
            lines.append(f"{group}: N_f ~ N^beta over N = {', '.join(map(str, f['N']))}: "
                         f"beta = {_pm([f['beta'], f['beta_err']])} (chi2/dof "
                         f"{f['chi2_dof']:.2g}); the theory's slope over the same N: "
                         f"{f['theory_beta']:.3f}")
    for name, msg in result["failed"].items():
        lines += ["", f"{name}: FAILED: {msg.splitlines()[0]}"]
    return "\n".join(lines)


# ---------------------------------------------------------------------------
# independent replicas over seeds

def replicas(config, out, jobs: int | None = None, note=None) -> dict:
    """A sweep over seeds (a sweep file: ``[base]`` and ``[grid]``, whose ``seed`` list has
    two seeds or more); per system (the parameters but the seed): the mean over seeds.

    Seeds are independent, so the standard error of the mean over seeds needs no
    autocorrelation analysis.  The ratio of the seed-to-seed scatter of sigma_E^2 (the
    standard deviation over seeds) to the mean error the runs quote (blocked jackknife)
    checks the error bars: 1 within about 1/sqrt(2 (n - 1)) for n seeds.  With
    ``GRANFLUCT_PLUGIN`` naming another build of the plugin (another cache key), the same
    command compares two builds at a precision no single run gives.

    Parameters
    ----------
    config : path-like
        The sweep file (``granfluct sweep``'s format).
    out : path-like
        Root of the run directories; the table goes to ``out/replicas.json``.
    jobs : int, optional
        Runs at once (default: the number of cores).
    note : callable, optional
        Called with one line before the runs start.

    Returns
    -------
    dict
        ``{"config", "systems", "failed"}``: per system its parameters, ``seeds``, the means
        and their errors (``sigma_E2``, ``a2``, ``T_g``: ``{"mean", "err"}``) and
        ``scatter_over_quoted_error`` with its relative uncertainty ``ratio_rel_err``.

    Raises
    ------
    ParameterError
        For a bad file, before anything is written.
    """
    import numpy as np

    from .checks import check_jobs, check_output_dir, check_runs
    from .schema import MISSING, fail
    from .sweep import expand_grid, load_sweep_file

    jobs = check_jobs(jobs)
    cfg = load_sweep_file(config)
    seeds = cfg["grid"].get("seed") if isinstance(cfg["grid"], dict) else None
    if not isinstance(seeds, list) or len(seeds) < 2:
        fail("[grid] seed", MISSING if seeds is None else seeds,
             f"a list of two seeds or more in {config} (the replicas)")
    runs = expand_grid(cfg["base"], cfg["grid"])
    check_output_dir("out", out)
    plans = check_runs(runs, context=lambda r: f"{config}: the run {r.label()}")
    if note is not None:
        note(f"replicas of {config}: {len(runs)} runs in {out}")
    out = Path(out)
    summaries, failed = _sweep(runs, out, jobs, "study replicas", plans=plans)
    groups: dict = {}
    for r, s in zip(runs, summaries):
        params = r.as_dict()
        params.pop("seed")
        key = tuple(sorted((k, repr(v)) for k, v in params.items()))
        groups.setdefault(key, (params, []))[1].append((r.seed, s))
    systems = []
    for params, members in groups.values():
        done = [(seed, s) for seed, s in members if s is not None]
        system = {"params": params, "seeds": [seed for seed, _ in done]}
        if len(done) >= 2:
            data = np.array([[s.sigma_E2.value, s.sigma_E2.error, s.a2.value, s.T_g.value]
                             for _, s in done])
            n = len(done)
            for col, name in ((0, "sigma_E2"), (2, "a2"), (3, "T_g")):
                system[name] = {"mean": float(data[:, col].mean()),
                                "err": float(data[:, col].std(ddof=1) / math.sqrt(n))}
            system["scatter_over_quoted_error"] = float(data[:, 0].std(ddof=1)
                                                        / data[:, 1].mean())
            system["ratio_rel_err"] = 1.0 / math.sqrt(2.0 * (n - 1))
        systems.append(system)
    result = {"config": str(config), "systems": systems,
              "failed": {runs[i].label(): m for i, m in sorted(failed.items())}}
    _write(out, "replicas", result)
    return result


def replicas_table(result: dict) -> str:
    """The markdown table of :func:`replicas`'s result."""
    lines = ["| method | thermostat | N | alpha | seeds | sigma_E^2 | a2 | T_g | scatter / "
             "quoted error |", "|---|---|---|---|---|---|---|---|---|"]
    for s in result["systems"]:
        p = s["params"]
        head = (f"| {p['method']} | {p['thermostat']} | {p['N']} | {p['alpha']:g} | "
                f"{len(s['seeds'])} | ")
        if "sigma_E2" not in s:
            lines.append(head + "(fewer than two finished runs) | | | |")
            continue
        mean = [_pm([s[k]["mean"], s[k]["err"]]) for k in ("sigma_E2", "a2", "T_g")]
        lines.append(head + " | ".join(mean) + f" | {s['scatter_over_quoted_error']:.2f} "
                     f"(+- {100 * s['ratio_rel_err']:.0f} %) |")
    for label, msg in result["failed"].items():
        lines += ["", f"{label}: FAILED: {msg.splitlines()[0]}"]
    return "\n".join(lines)


# ---------------------------------------------------------------------------
# the command

def _check_options(args, name: str) -> None:
    """Options of ``granfluct study`` that ``name`` does not take are errors."""
    from .schema import fail

    takes = STUDY_OPTIONS[name]
    for option in _OTHER_OPTIONS + ("sizes", "production", "config"):
        value = getattr(args, option, None)
        if option not in takes and value is not None and value is not False:
            fail(option, value, f"unset for study {name} (it takes "
                 + ", ".join("--" + o.replace("_", "-") for o in takes) + ")")
    if "seed" not in takes and getattr(args, "seed", 1) != 1:
        fail("seed", args.seed, f"unset for study {name} (the seeds are the config file's)")


def study_command(args, sizes, note) -> int:
    """``granfluct study NAME`` for a name of :data:`VALIDATION_STUDIES`: the runs, then the
    table on stdout (rank 0 under mpirun).  ``sizes`` is ``--sizes`` as parsed by the
    command (a tuple of N, or None); ``note`` prints a note on stderr.  Returns the exit
    code: 0, or 1 when a run failed (named on stderr; the table holds the others)."""
    from .sweep import is_root

    name = args.name
    _check_options(args, name)
    cpp = getattr(args, "production", None)
    if name == "kick-interval":
        if sizes is not None and len(sizes) != 1:
            from .schema import fail

            fail("sizes", ",".join(map(str, sizes)), "one N for study kick-interval")
        result = kick_interval(args.out, N=100 if sizes is None else sizes[0],
                               production=10000.0 if cpp is None else cpp,
                               seed=args.seed, jobs=args.jobs, note=note)
        table, failed = kick_interval_table(result), {}
    elif name == "homogeneous-methods":
        result = homogeneous_methods(args.out, sizes=(100, 1000) if sizes is None else sizes,
                                     production=4000.0 if cpp is None else cpp,
                                     seed=args.seed, jobs=args.jobs, note=note)
        table = homogeneous_methods_table(result)
        failed = {f"{r['thermostat']} N={r['N']} alpha={r['alpha']:g} ({r['failed']})":
                  r["message"] for r in result["rows"] if "failed" in r}
    else:
        from .schema import MISSING, fail

        if args.config is None:
            fail("config", MISSING, f"a TOML file for study {name} (docs/validation/*.toml)")
        study, show = {"vibrated-runs": (vibrated_runs, vibrated_runs_table),
                       "replicas": (replicas, replicas_table)}[name]
        result = study(args.config, args.out, jobs=args.jobs, note=note)
        table, failed = show(result), result["failed"]
    if is_root():
        print(table)
        for label, msg in failed.items():
            print(f"granfluct: error: study {name}: the run {label} failed: "
                  f"{msg.splitlines()[0]}", file=sys.stderr)
    return 1 if failed else 0


__all__ = ["VALIDATION_STUDIES", "homogeneous_methods", "homogeneous_methods_table",
           "kick_interval", "kick_interval_table", "replicas", "replicas_table",
           "study_command", "vibrated_runs", "vibrated_runs_table", "z_score"]
