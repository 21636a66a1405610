"""``granfluct reproduce`` / ``make reproduce``: every run behind the paper, then one report.

Layout of ``OUT`` (default ``results/<preset>``)::

    OUT/preset.toml          the preset as read (a copy: what this report used)
    OUT/runs/<group>/<slug>_<key>/   run directories, the cache: <key> hashes the full
                             parameter set and the code version, so a finished run is
                             reused, an interrupted one resumes from its restart files,
                             and a changed parameter makes a new directory
    OUT/view/<group>/        symbolic links to this preset's runs only (figures read these,
                             so stale runs of an edited preset never enter a figure)
    OUT/figures/...          PNG + PDF of every figure, with JSON indices of their data
    OUT/report/index.html    the report (PNG figures copied beside it: readable offline)
    OUT/report/report.json   the comparison table as data
    OUT/report/theory.md     the theory document (docs/theory.md) the report cites

Groups: ``section3`` (homogeneous DSMC + MD), ``profiles`` (the Fig. profiles system, every
wall mode, DSMC and MD), ``scan_square`` / ``scan_L`` / ``scan_H``, ``localenergy``.
Runs of all groups share one pool of workers (threads, or mpi4py ranks under mpirun).
"""
from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from analysis.results import summary_from_dict

from .io import atomic_write_text, directory_problem, make_directory
from .preset import load_preset
from .runner import RunError
from .schema import ParameterError
from .checks import check_runs
from .sweep import is_root, run_dir, run_sweep

PRESET_DIR = Path(__file__).resolve().parents[1] / "presets"


def resolve_preset(name_or_path: str) -> Path:
    """A preset name of ``presets/`` ("quick", "paper") or a path to a TOML file."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        return p
    return PRESET_DIR / f"{name_or_path}.toml"


#: the directories reproduce writes into below OUT (each made, and marked, by granfluct)
OUTPUT_DIRS = ("runs", "view", "figures", "report")


def check_outputs(out: Path) -> None:
    """Refuse, before anything runs, an ``OUT`` whose ``view``, ``runs``, ``figures`` or
    ``report`` is not granfluct's (a link, a file, or a directory holding files but not the
    mark :data:`analysis.io.MARK`): they are written into, and ``view`` is rebuilt."""
    for name in OUTPUT_DIRS:
        sub = Path(out) / name
        if not os.path.lexists(sub):
            continue
        problem = directory_problem(sub)
        if problem is not None:
            raise ParameterError(f"out={str(out)!r} is invalid: {sub} {problem}; valid is a new "
                                 "directory or an earlier reproduce output")


def _make_view(out: Path, groups: dict, dirs: dict) -> Path:
    """OUT/view/<group>/<run> -> OUT/runs/<group>/<run>, rebuilt from scratch in a new
    directory of its own, then renamed into place."""
    view = out / "view"
    tmp = Path(tempfile.mkdtemp(dir=out, prefix=".view.", suffix=".tmp"))
    try:
        make_directory(tmp)
        for g in groups:  # inside the new view, which is marked: plain directories of links
            (tmp / g).mkdir()
            for d in dirs[g]:
                os.symlink(os.path.relpath(d, tmp / g), tmp / g / d.name)
        check_outputs(out)  # still ours (checked before the runs, again before it is replaced)
        if os.path.lexists(view):
            shutil.rmtree(view)
        os.rename(tmp, view)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return view


def _records(root: Path, keep: set | None = None) -> list:
    """The records of the runs at or below ``root`` (:func:`rundir.runs_below`), only those
    whose directory name is in ``keep`` when given; a damaged run is named on stderr and
    left out."""
    from . import rundir

    records, damaged = rundir.runs_below(root)
    for path, problem in damaged:
        print(f"granfluct: note: {path} {problem}: left out of the figures", file=sys.stderr)
    return [r for r in records if keep is None or Path(r.name).name in keep]


def covariance_rows(view: Path, groups: dict) -> list[dict]:
    """The strip covariances (docs/theory.md §V10) of the square-box scan's finished runs
    (``groups`` as for :func:`figures`): :func:`analysis.covariance.covariance_table`'s rows;
    a run whose frames (strips.dat) cannot be used, or are too few for the error bars of
    the covariances (the runs are not extended for them), is named on stderr and left out."""
    from analysis.covariance import covariance_table

    if "scan_square" not in groups:
        return []
    rows, damaged = covariance_table(_records(view / "scan_square",
                                              keep={d.name for _, d in groups["scan_square"]}))
    damaged += [(r["name"], f"has no error bars for its strip covariances ({r['errors_problem']})")
                for r in rows if r["errors_problem"] is not None]
    for path, problem in damaged:
        print(f"granfluct: note: {path} {problem}: left out of the strip covariances",
              file=sys.stderr)
    return [r for r in rows if r["errors_problem"] is None]


def figures(view: Path, fig_root: Path, groups: dict, covariance=()) -> dict:
    """Draw every figure the finished runs allow; returns {figure name: (png, caption)}.

    ``groups``: {group: [(run, run_dir)]} of the finished runs.  The figures of a group are
    drawn from the runs of ``view/<group>`` (this preset's only) that finished.
    ``covariance``: the rows of :func:`covariance_rows` (the figure ``covariance_scan``)."""
    import json

    from analysis.figures import homogeneous_figures
    from analysis.figures_vibrated import (covariance_scan_figure, effectivedensity_scan,
                                                     scan_figures, vibrated_figures)

    def finished(g):
        return _records(view / g, keep={d.name for _, d in groups[g]})

    made = {}
    if "section3" in groups:
        sub = fig_root / "section3"
        homogeneous_figures(finished("section3"), sub)
        index = sub / "figures.json"
        if index.exists():
            for name, e in json.loads(index.read_text()).items():
                made[name] = (sub / e["png"], e["caption"])
    for run, d in groups.get("profiles", []):
        sub = fig_root / f"profiles_{run.method}_{run.wall}"
        for record in _records(d):
            vibrated_figures(record, sub)
            e = json.loads((sub / "figures_vibrated.json").read_text())
            for name in ("profiles", "figenpdf"):
                made[f"{name}:{run.method}:{run.wall}"] = (sub / e[name]["png"], e[name]["caption"])
    for kind in ("square", "L", "H"):
        g = f"scan_{kind}"
        if g in groups:
            records = finished(g)
            files = scan_figures(records, fig_root / "scans", kind)
            if files:
                cap = json.loads(files[-1].read_text())["caption"]
                made[f"scan_{kind}"] = (files[0], cap)
            if kind == "square":
                files = effectivedensity_scan(records, fig_root / "scans")
                if files:
                    cap = json.loads((fig_root / "scans" / "effectivedensity.json").read_text())
                    made["effectivedensity"] = (files[0], cap["caption"])
                files = covariance_scan_figure(covariance, fig_root / "scans")
                if files:
                    made["covariance_scan"] = (files[0],
                                               json.loads(files[-1].read_text())["caption"])
    for run, d in groups.get("localenergy", []):
        sub = fig_root / "localenergy"
        for record in _records(d):
            vibrated_figures(record, sub)
            e = json.loads((sub / "figures_vibrated.json").read_text())
            if "localenergypdf" in e:
                made["localenergypdf"] = (sub / e["localenergypdf"]["png"],
                                          e["localenergypdf"]["caption"])
    return made


#: the preset sections behind each group of runs (for messages)
GROUP_SOURCES = {"section3": "[homogeneous], [md_homogeneous] and [edmd_homogeneous]",
                 "profiles": "[vibrated]",
                 "scan_square": "[scans] square", "scan_L": "[scans] L", "scan_H": "[scans] H",
                 "localenergy": "[localenergy]"}


def plan_preset(preset) -> list:
    """The plans of every run of the preset (:class:`workflow.preset.Preset`), group by
    group in the order of its ``groups()`` (:func:`workflow.checks.check_runs`; a refused
    run is named with the preset section that made it)."""
    plans = []
    for g, runs in preset.groups().items():
        source = GROUP_SOURCES.get(g, g)
        plans += check_runs(runs, context=lambda r: f"preset {preset.source}: {source} gives "
                                                    f"the run {r.label()}")
    return plans


def reproduce(preset: str, out: Path | None = None, jobs: int | None = None,
              plans: list | None = None) -> Path:
    """Run (or reuse) every run of the preset, draw the figures, write the report.

    ``plans``: :func:`plan_preset` of the preset (made here when not given).  Returns the
    path of ``report/index.html``.  Raises ParameterError (bad preset) before anything runs;
    RunError when runs fail, after writing the report of the runs that finished (marked
    incomplete, naming the failures; the finished runs stay cached).
    """
    from analysis.report import write_report

    path = resolve_preset(preset)
    p = load_preset(path)
    out = Path(out or f"results/{p.name}")
    check_outputs(out)
    t0 = time.perf_counter()
    groups = p.groups()
    plans = plan_preset(p) if plans is None else plans
    flat, dirs = [], {}
    for g, runs in groups.items():
        dirs[g] = [run_dir(out / "runs" / g, r) for r in runs]
        flat += list(zip(runs, dirs[g]))
    if is_root():
        make_directory(out)
        atomic_write_text(out / "preset.toml", path.read_text())
        print(f"reproduce, preset {p.name} ({path}): {len(flat)} runs in {out / 'runs'}",
              file=sys.stderr, flush=True)
    failed = {}
    summaries = run_sweep([r for r, _ in flat], out / "runs", jobs=jobs,
                          dirs=[d for _, d in flat], failed=failed, name="reproduce",
                          plans=plans)
    if not is_root():
        if failed:
            raise RunError(f"{len(failed)} of {len(flat)} runs failed (see rank 0's report)")
        return out / "report" / "index.html"
    # the report shows what finished, and names what failed; the command still fails
    by_group, failures, i = {}, [], 0
    for g, runs in groups.items():
        by_group[g] = []
        for k, (r, d) in enumerate(zip(runs, dirs[g])):
            if i + k in failed:
                failures.append({"group": g, "run": r.label(), "dir": str(d),
                                 "error": failed[i + k]})
            else:
                by_group[g].append((r, d, summary_from_dict(summaries[i + k])))
        i += len(runs)
    by_group = {g: v for g, v in by_group.items() if v}
    view = _make_view(out, groups, dirs)
    finished = {g: [(r, d) for r, d, _ in v] for g, v in by_group.items()}
    cov = covariance_rows(view, finished)
    made = figures(view, out / "figures", finished, covariance=cov)
    report = write_report(out / "report", p, by_group, made, wall_seconds=time.perf_counter() - t0,
                          failed=failures, covariance=cov)
    print(f"report: {report}", file=sys.stderr)
    if failures:
        raise RunError(f"{len(failures)} of {len(flat)} runs failed; the report ({report}) shows "
                       "the others and names these:\n" + "\n".join(
                           f"- [{f['group']}] {f['run']}: {f['error']}" for f in failures))
    return report
