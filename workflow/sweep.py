"""Sweeps: many independent systems, each in its own run directory, run in parallel.

Parallelism is the operating system's and MPI's, nothing home-made:

* on one machine, up to ``jobs`` runs at once (a thread pool whose threads wait for
  their LAMMPS child process, then analyse the run);
* under ``mpirun -np P granfluct sweep ...`` (mpi4py), rank r takes the runs
  r, r+P, r+2P, ... of the sorted list and rank 0 gathers the summaries.

A run directory is named by the run's cache key, so a second sweep, or an
interrupted one started again, reuses finished runs and resumes the others.
"""
from __future__ import annotations

import itertools
import numbers
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from . import progress as progress_line
from . import provenance
from .errors import InputError, RunError
from .io import DamagedFileError, atomic_write_json, describe_os_error, make_directory
from .checks import check_jobs, check_runs, estimated_seconds
from .rundir import SUMMARY
from .runner import run_system
from .schema import MISSING, THERMOSTATS, HomogeneousParameters, fail, load_toml

GRID_KEYS = ("alpha", "N", "xi2", "gamma", "seed", "thermostat", "method", "d", "density")
#: most runs one sweep file may expand to
MAX_SWEEP_RUNS = 100_000
#: grid keys that apply only under one thermostat
_THERMOSTAT_OF = {"xi2": "stochastic", "gamma": "gaussian"}


def _value_key(x):
    """A grid value as a key under which values that give the same parameter are one: equal
    numbers (``100`` and ``100.0``, ``0.0`` and ``-0.0``; a bool is no number), else equal
    reprs."""
    if isinstance(x, numbers.Real) and not isinstance(x, bool):
        return ("number", x)
    return ("repr", repr(x))


def expand_grid(base: dict, grid: dict) -> list[HomogeneousParameters]:
    """Cartesian product of ``grid`` (lists) over ``base``; every point validated first.

    A grid key overrides the same key of ``base``.  Errors (ParameterError, one line): a grid
    key that is not sweepable, or not a non-empty list; a grid key that does not
    apply to some run (``xi2`` beside the Gaussian thermostat, ``gamma`` beside the
    stochastic one: sweep the thermostats in separate files); more than MAX_SWEEP_RUNS runs.
    """
    if not isinstance(base, dict):
        fail("base", base, "a table [base] of run parameters")
    if not isinstance(grid, dict) or not grid:  # an empty grid would be [base] alone
        fail("grid", grid, "a table [grid] of lists of parameter values, at least one")
    unknown = sorted(k for k in grid if k not in GRID_KEYS)
    if unknown:
        k = unknown[0]
        fail(f"[grid] {k}", grid[k], f"a list over one of {', '.join(GRID_KEYS)} (a sweep over "
              f"{k} is not supported)")
    names = sorted(grid)
    values, size = [], 1
    for k in names:
        v = grid[k]
        if not isinstance(v, list) or len(v) == 0:
            fail(f"[grid] {k}", v, f"a non-empty list of {k} values")
        seen = set()
        for x in v:
            if _value_key(x) in seen:
                fail(f"[grid] {k}", v, f"a list of distinct {k} values ({x!r} repeats an "
                     "earlier value: the same run twice)")
            seen.add(_value_key(x))
        values.append(list(v))
        size *= len(v)
    if size > MAX_SWEEP_RUNS:
        fail("[grid]", {k: len(v) for k, v in zip(names, values)},
              f"at most {MAX_SWEEP_RUNS} runs (the lists give {size})")
    runs = []
    for combo in itertools.product(*values):
        params = dict(base, **dict(zip(names, combo)))
        # a thermostat parameter only applies to its own thermostat: never drop it silently
        for k, thermostat in _THERMOSTAT_OF.items():
            if k in grid and params.get("thermostat") in THERMOSTATS and (
                    params["thermostat"] != thermostat):
                fail(f"[grid] {k}", grid[k], f"unset when thermostat = "
                      f"{params.get('thermostat')!r} ({k} applies to the {thermostat} thermostat "
                      "only; sweep each thermostat in its own file)")
        runs.append(HomogeneousParameters.from_mapping(params))
    return list(dict.fromkeys(runs))  # drop duplicates, keep order


def run_dir(root: Path, run) -> Path:
    """ROOT/<readable slug>_<cache key> for a HomogeneousParameters or a VibratedParameters."""
    if isinstance(run, HomogeneousParameters):
        slug = f"{run.method}_d{run.d}_N{run.N}_a{run.alpha:g}_{run.thermostat}_s{run.seed}"
    else:
        slug = f"{run.method}_N{run.N}_H{run.H:g}_a{run.alpha:g}_{run.wall}_s{run.seed}"
    return Path(root) / f"{slug}_{run.key(provenance.code_version(run.template))}"


def mpi_comm():
    """The MPI world communicator when launched under mpirun with several ranks, else None."""
    if not any(k in os.environ for k in ("PMI_RANK", "OMPI_COMM_WORLD_RANK", "PMI_SIZE")):
        return None
    from mpi4py import MPI

    return MPI.COMM_WORLD if MPI.COMM_WORLD.Get_size() > 1 else None


def is_root() -> bool:
    """True on rank 0 under mpirun (and always without it): the rank that writes shared files
    (figures, reports, copies of inputs) once the ranks have shared out the runs."""
    comm = mpi_comm()
    return comm is None or comm.Get_rank() == 0


def load_sweep_file(path) -> dict:
    """The tables of a sweep file (``--config`` of ``granfluct sweep``): ``{"base": {...},
    "grid": {...}}``, both present and nothing else (ParameterError naming the key)."""
    cfg = load_toml(path)
    extra = sorted(k for k in cfg if k not in ("base", "grid"))
    if extra:
        fail(extra[0], cfg[extra[0]], "unset: a sweep file holds the tables [base] and [grid] "
             "only (this key would be ignored)")
    for table in ("base", "grid"):
        if table not in cfg:
            fail(table, MISSING, f"a table [{table}] in {path}")
        if not isinstance(cfg[table], dict):
            fail(table, cfg[table], f"a table [{table}] in {path}")
    return cfg


#: the list of a sweep's runs, written in its root before the first run starts
SWEEP_PLAN = "sweep.json"


def run_sweep(runs: list, root: Path, jobs: int | None = None,
              progress="stderr", dirs: list | None = None,
              failed: dict | None = None, name: str = "sweep",
              plans: list | None = None) -> list[dict]:
    """Run every parameter set (reusing finished ones); return their summaries in order.

    Run i goes to ``dirs[i]`` if given, else to :func:`run_dir` (root, run).  A failed run
    does not stop the others; the failures are raised together at the end (RunError), or,
    when ``failed`` is a dict, put there ({index: message}) with None as their summaries.
    A line per finished run goes to ``progress`` (a stream; "stderr": sys.stderr as it is
    when called; None: none); the runs done and the ETA
    are shown on stderr as ``granfluct: <name>: ...`` (:mod:`workflow.progress`).
    ``plans``: the runs' plans from :func:`workflow.checks.check_runs` (made here when not
    given).
    """
    root = Path(root)
    if progress == "stderr":  # the stream of the moment (not the one at import)
        progress = sys.stderr
    dirs = [Path(d) for d in dirs] if dirs is not None else [run_dir(root, r) for r in runs]
    if len(dirs) != len(runs):
        raise ValueError(f"dirs has {len(dirs)} entries for {len(runs)} runs")
    comm = mpi_comm()
    rank, size = (comm.Get_rank(), comm.Get_size()) if comm else (0, 1)
    # longest first (an estimate, workflow.checks.estimated_seconds): a long run started
    # last would leave the other cores idle; under mpirun each rank takes every size-th
    # run of that order (from the plans, which are the same on every rank)
    plans = check_runs(runs) if plans is None else plans
    if len(plans) != len(runs):
        raise ValueError(f"plans has {len(plans)} entries for {len(runs)} runs")
    cost = [estimated_seconds(r, p) for r, p in zip(runs, plans)]
    order = sorted(range(len(runs)), key=lambda i: (-cost[i], i))
    mine = order[rank::size]
    jobs = check_jobs(jobs) or (1 if comm else (os.cpu_count() or 1))
    results, failures = {}, {}
    t0 = time.perf_counter()
    if rank == 0:  # the plan first: `granfluct status` counts the runs not started yet
        make_directory(root)
        for d in sorted({p for d in dirs for p in Path(d).parents if root in p.parents}):
            make_directory(d)  # the directories between the root and the runs (groups)
        atomic_write_json(root / SWEEP_PLAN, {"runs": [
            {"dir": os.path.relpath(d, root), "params": r.as_dict()} for r, d in zip(runs, dirs)]},
            seal=True)
    if comm:
        comm.Barrier()  # the directories exist before any rank's run is made in them

    def one(i):
        meter.start(i)
        try:
            return i, run_system(runs[i], dirs[i], plan=plans[i])
        finally:
            meter.finish(i)

    done = 0
    label = name if size == 1 else f"{name} (rank 0's share, {size} ranks)"
    found = [i for i in mine if (dirs[i] / SUMMARY).exists()]  # shown as done from the start
    with progress_line.Sweep(label, len(mine), jobs, found) as meter, \
            ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(one, i): i for i in mine}
        for fut in as_completed(futures):
            i = futures[fut]
            done += 1
            try:
                _, summary = fut.result()
                results[i] = summary
                msg = (f"sigma_E2 = {summary['sigma_E2']:.4f} +- {summary['sigma_E2_err']:.4f}, "
                       f"N_f = {summary['N_f']:.1f} +- {summary['N_f_err']:.1f}, "
                       f"{summary['wall_seconds']:.1f} s")
            except (RunError, InputError, DamagedFileError, OSError) as exc:  # not a bug
                failures[i] = describe_os_error(exc) if isinstance(exc, OSError) else str(exc)
                msg = f"FAILED: {str(exc).splitlines()[0]}"
            if progress:
                progress_line.println(
                    f"[{done}/{len(mine)}{'' if size == 1 else f' rank {rank}'}] "
                    f"{runs[i].label()}: {msg} (elapsed {time.perf_counter() - t0:.0f} s)", progress)
    if comm:
        gathered = comm.allgather((results, failures))
        results, failures = {}, {}
        for r, f in gathered:
            results.update(r)
            failures.update(f)
    if failures and failed is None:
        raise RunError(f"{len(failures)} of {len(runs)} runs failed:\n" + "\n".join(
            f"- {runs[i].label()}: {msg}" for i, msg in sorted(failures.items())))
    if failed is not None:
        failed.update(failures)
    summaries = [results.get(i) for i in range(len(runs))]
    return summaries
