"""What a run will cost, and the checks that refuse an absurd plan or output path before
anything is written.

:func:`check_plan` takes a validated run and the output of
:func:`workflow.plan.make_plan` and refuses (:class:`ParameterError`, one line naming
the user's parameter, its value and its valid range) a run that LAMMPS could not do in
reasonable time and disk: more than ``MAX_STEPS`` LAMMPS steps, a ``series.dat`` above
``MAX_SERIES_MEMORY`` in memory, dumps (the gzipped text and their H5MD copy) above ``MAX_DUMP_BYTES``,
more than ``MAX_COLLISIONS`` DSMC or EDMD collisions or ``MAX_ATOM_STEPS`` MD atom-steps, more than
``MAX_RESTART_FILES`` restart writes or ``MAX_CELLS`` DSMC cells.  The parameter it names is
the one that makes the run long: the default equilibration (then ``alpha``, or ``H`` for the
vibrated gas's heat-diffusion time), ``equilibrate``, ``production``, or, when
not even ``MIN_RUN`` mean free times would fit, the interval or time step that
makes each collision expensive.  :func:`check_runs` applies it to a list of runs (the
commands call it before anything runs); :func:`check_output_dir` checks an output directory
for every command.  The limits and their reasons are in docs/bad_inputs.md.
"""
from __future__ import annotations

import dataclasses
import math
import os
import re
from pathlib import Path

from analysis import seriesfile, strips, theory
from analysis.homogeneous import MIN_PRODUCTION_SAMPLES

from . import paths
from .schema import EXTEND_MAX_FACTOR, ParameterError, VibratedParameters, fail, short_number, shown, typed

#: LAMMPS steps of one run (LAMMPS's own limit for one `run` is 2^31 - 1 steps); 1e9 steps
#: is days of one core even for the smallest systems
MAX_STEPS = 10**9
#: series.dat of one run in memory (8 bytes a value: the analysis holds it there); its file
#: may then be MAX_SERIES_MEMORY * bytes per value / 8: 10 GB of text, 3.2 GB of binary
MAX_SERIES_MEMORY = 3.2e9
#: bytes of a text series.dat per value (shortest exact decimals of doubles, with the
#: separator; a binary one: 8)
BYTES_PER_VALUE = 25
#: the frames and snapshots of one vibrated run: strips.dat, dump*.lammpstrj.gz and the
#: snapshots' H5MD copy traj.h5md
MAX_DUMP_BYTES = 20e9
#: bytes per disk and snapshot: measured 23 (gzipped dump text) + 26 (H5MD copy)
DUMP_BYTES_PER_DISK = 50
#: DSMC (or EDMD) collisions of one run: about a core-year at the measured 4-10e6 DSMC
#: collisions/s
MAX_COLLISIONS = 1e14
#: MD atom-steps of one run: months of a 64-rank job
MAX_ATOM_STEPS = 1e14
#: restart files written during one run (each rewrites the whole system)
MAX_RESTART_FILES = 10_000
#: DSMC cells along x (fix dsmc keeps per-cell arrays)
MAX_CELLS = 10**6
#: shortest run worth the name: if the limits leave less, blame what makes a collision costly
MIN_RUN = 100.0
#: LAMMPS integer arguments (run N, every N, cells N) are 32-bit
INT_MAX = 2**31 - 1


def _series_fix(template: str) -> list[str]:
    """The words of the template's fix sample/series command."""
    text = (paths.INPUTS_DIR / template).read_text()
    text = re.sub(r"&\s*\n", " ", text)
    for line in text.splitlines():
        words = line.split("#")[0].split()
        if len(words) > 3 and words[3] == "sample/series":
            return words
    raise RuntimeError(f"{template}: no fix sample/series")


def series_bytes_per_value(template: str) -> int:
    """Bytes of series.dat per value: :data:`BYTES_PER_VALUE`, or 8 for ``format binary``."""
    words = _series_fix(template)
    binary = any(a == "format" and b == "binary" for a, b in zip(words, words[1:]))
    return 8 if binary else BYTES_PER_VALUE


def _size(nbytes: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes:.3g} bytes"


def _count(x: float) -> str:
    return f"{x:.3g}"


def cost(run, plan) -> dict:
    """The cost of a run: LAMMPS steps, series rows and bytes, dump frames and bytes,
    collisions (DSMC, EDMD) or atom-steps (soft MD), restart writes, cells; each resource as
    (amount, limit, amount per mean free time of the run)."""
    variables = plan.variables
    spc = float(plan.derived.steps_per_mean_free_time)
    total = run.equilibration + run.production
    nsteps, nsample = int(variables["nsteps"]), int(variables["nsample"])
    cols = len(seriesfile.columns(run.template))
    rows = nsteps // nsample + 1
    per = series_bytes_per_value(run.template)
    nbytes = rows * cols * per
    res = {"steps": (nsteps, MAX_STEPS, nsteps / total),
           "series": (nbytes, MAX_SERIES_MEMORY * per / 8, nbytes / total)}
    dump_parts: dict = {}
    if isinstance(run, VibratedParameters):
        frames = nsteps // int(variables["ndump"]) + 1
        layout = strips.nominal_layout(run.H, run.L, int(plan.derived.frame_bins),
                                       int(plan.derived.frame_modes))
        frames_b = frames * (layout.size + 1) * 8
        nsnap = int(variables["nsnapshot"])
        snap_b = (nsteps // nsnap + 1) * run.N * DUMP_BYTES_PER_DISK if nsnap else 0
        b = frames_b + snap_b
        res["dumps"] = (b, MAX_DUMP_BYTES, b / total)
        dump_parts = {"dump_every": frames_b, "snapshot_every": snap_b}
    if not run.method.startswith("md"):  # the cost of DSMC and EDMD is per collision
        res["collisions"] = (run.N * total / 2.0, MAX_COLLISIONS, run.N / 2.0)
    else:
        res["atom_steps"] = (run.N * nsteps, MAX_ATOM_STEPS, run.N * nsteps / total)
    return {"resources": res, "total_collisions": total, "steps_per_collision": spc, "series_columns": cols,
            "rows": rows, "dump_parts": dump_parts}


#: collisions per second of one core by method, as run by the workflow on the development
#: VMs (docs/validation/performance.md: DSMC 2.6-3.9e6 at N = 100, vibrated DSMC 1.2-3e5, EDMD
#: 1-3e5 vibrated and 0.3-2e5 homogeneous with its kicks); soft MD: atom-steps per second
#: (7e6 at N = 1000).  Only the order of runs depends on them (estimated_seconds).
COLLISIONS_PER_SECOND = {"dsmc": 3e6, "dsmc-vibrated": 2e5, "edmd-homogeneous": 5e4,
                         "edmd-vibrated": 1.5e5}
MD_ATOM_STEPS_PER_SECOND = 5e6


def estimated_seconds(run, plan) -> float:
    """Rough core-seconds of ``run`` (a validated HomogeneousParameters or VibratedParameters): its
    collisions (DSMC, EDMD) or atom-steps (soft MD) over the measured rates above.

    Within a factor of ~3 on these machines; a sweep starts its runs longest first with it,
    so that its wall time approaches max(longest run, total/cores) instead of ending on a
    long run started last.
    """
    res = cost(run, plan)["resources"]
    if "collisions" in res:
        return res["collisions"][0] / COLLISIONS_PER_SECOND[run.method]
    return res["atom_steps"][0] / MD_ATOM_STEPS_PER_SECOND / max(1, run.np)


_LABELS = {"steps": lambda a, m: f"{_count(a)} LAMMPS steps (> {_count(m)})",
           "series": lambda a, m: f"{_size(a)} of series.dat (> {_size(m)})",
           "dumps": lambda a, m: f"{_size(a)} of frames and snapshots (> {_size(m)})",
           "collisions": lambda a, m: f"{_count(a)} collisions (> {_count(m)})",
           "atom_steps": lambda a, m: f"{_count(a)} MD atom-steps (> {_count(m)})"}


def _alpha_max(coefficient: float, eq_max: float) -> float:
    """Largest alpha whose default equilibration coefficient/(1 - alpha^2) is <= eq_max."""
    return math.sqrt(1.0 - coefficient / eq_max)


def _alpha_text(a: float) -> str:
    digits = max(3, math.ceil(-math.log10(max(1.0 - a, 1e-17))) + 2)
    return f"{a:.{digits}f}".rstrip("0")


def _md_rate_blame(run, p: dict, exceeded: list, needs: str) -> None:
    """Blame the MD parameter that makes a collision cost most steps (steps per mean free
    time ~ steps_per_contact/(density overlap)), against its default, when a value
    within its range would fit the run; else return."""
    res, spc = p["resources"], p["steps_per_collision"]
    factor = max(res[k][0] / res[k][1] for k in exceeded if k in ("steps", "atom_steps"))
    default = {f.name: f.default for f in dataclasses.fields(run)}
    deviation = {"density": default["density"] / run.density,
                 "overlap": default["overlap"] / run.overlap,
                 "steps_per_contact": run.steps_per_contact / default["steps_per_contact"]}
    name = max(deviation, key=deviation.get)
    if deviation[name] <= 1.0:
        return
    value = getattr(run, name)
    if name == "steps_per_contact":
        bound, ok = value / factor, value / factor >= 20.0
        valid = f"20 <= steps_per_contact <= {short_number(bound)}"
    else:
        bound = value * factor
        ok = bound <= (0.05 if name == "overlap" else 0.3)
        valid = f"{name} >= {short_number(bound)}"
    if ok:
        fail(name, typed(run, name), f"{valid} for this run: with density={run.density:g}, "
              f"overlap={run.overlap:g}, steps_per_contact={run.steps_per_contact:g} one "
              f"mean free time costs {_count(spc)} MD steps, so the run ({_count(p['total_collisions'])} "
              f"mean free times) needs {needs}")


def _given(run, name: str, default: float):
    """The value of ``name`` as given, or its default (``default``) when it was not."""
    return typed(run, name) if getattr(run, name) is not None else default


def _join(parts: list) -> str:
    return parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]


def _refuse(run, p: dict, exceeded: list) -> None:
    res, total, spc = p["resources"], p["total_collisions"], p["steps_per_collision"]
    needs = _join([_LABELS[k](res[k][0], res[k][1]) for k in exceeded])
    total_max = min(res[k][1] / res[k][2] for k in exceeded)
    eq, prod = run.equilibration, run.production
    binding = min(exceeded, key=lambda k: res[k][1] / res[k][2])
    snap_b = p["dump_parts"].get("snapshot_every", 0)
    if exceeded == ["dumps"] and snap_b and p["dump_parts"]["dump_every"] < MAX_DUMP_BYTES:
        # the frames fit: fewer snapshots (or none) make the run fit
        every = run.snapshot_interval
        lo = every * snap_b / (MAX_DUMP_BYTES - p["dump_parts"]["dump_every"])
        fail("snapshot_every", _given(run, "snapshot_every", every), f"snapshot_every >= "
             f"{short_number(lo)}, or 0 (no snapshots), for this run ({run.N} disks, "
             f"{_count(total)} mean free times, snapshots of every disk every {every:g} "
             f"mean free times, need {needs})")
    if total_max < MIN_RUN:
        if binding in ("steps", "atom_steps") and run.method.startswith("md"):
            _md_rate_blame(run, p, exceeded, needs)
        if binding == "steps" and run.method == "dsmc-vibrated":
            lo = run.dsmc_step * res["steps"][0] / MAX_STEPS
            if lo <= 0.5:
                fail("dsmc_step", typed(run, "dsmc_step"), f"dsmc_step >= {short_number(lo)} for this "
                      f"run ({_count(total)} mean free times need {needs})")
        if binding in ("steps", "series"):
            lo = run.sample_interval * res[binding][0] / res[binding][1]
            if lo <= prod * EXTEND_MAX_FACTOR / MIN_PRODUCTION_SAMPLES:
                fail("sample_every", _given(run, "sample_every", run.sample_interval),
                     f"sample_every >= {short_number(lo)} "
                      f"for this run ({_count(total)} mean free times sampled every "
                      f"{run.sample_interval:g} need {needs})")
        if binding == "dumps":
            every = run.dump_interval
            lo = every * p["dump_parts"]["dump_every"] / MAX_DUMP_BYTES
            if lo <= prod / 10:
                fail("dump_every", _given(run, "dump_every", every), f"dump_every >= "
                     f"{short_number(lo)} for this run ({run.N} disks, {_count(total)} mean free "
                     f"times, frames every {every:g}, need {needs})")
    how = (f"{_count(spc)} LAMMPS steps per mean free time"
           + (f", {p['series_columns']} values per sample" if "series" in exceeded else ""))
    if eq >= prod:
        eq_max = total_max - prod
        if run.equilibrate is not None:
            valid = (f"equilibrate <= {short_number(eq_max)} here" if eq_max > 0 else
                     f"equilibrate + production <= {short_number(total_max)} here")
            fail("equilibrate", typed(run, "equilibrate"), f"{valid}: the run ({short_number(eq)} + "
                  f"{short_number(prod)} mean free times, {how}) needs {needs}")
        kind = "vibrated" if isinstance(run, VibratedParameters) else "homogeneous"
        _, coefficient, per_diffusion, law = theory.EQUILIBRATION_RULE[kind]
        if per_diffusion:
            terms = theory.equilibration_terms(run.alpha, kind, run.H / run.mean_free_path)
            if terms["diffusion"] >= terms["relaxation"]:
                h_max = run.mean_free_path * math.sqrt(eq_max / per_diffusion)
                valid = f"H <= {short_number(h_max)}" if eq_max > 0 else "a smaller H"
                fail("H", typed(run, "H"), f"{valid} with the default equilibration "
                      f"{per_diffusion:g} (H/lambda)^2 = {short_number(eq)} mean free "
                      f"times (the heat-diffusion time across H), which with the production "
                      f"needs {needs}: give --equilibrate or a smaller H")
        valid = (f"alpha <= {_alpha_text(_alpha_max(coefficient, eq_max))}"
                 if eq_max > coefficient else "a smaller alpha")
        fail("alpha", typed(run, "alpha"), f"{valid} with the default equilibration {law} = "
              f"{short_number(eq)} mean free times (the energy relaxation time), which with the "
              f"production needs {needs}: give --equilibrate or a smaller alpha")
    valid = (f"production <= {short_number(total_max - eq)} here" if total_max - eq >= 1 else
             f"equilibrate + production <= {short_number(total_max)} here")
    fail("production", typed(run, "production"), f"{valid}: the run "
          f"({short_number(eq)} + {short_number(prod)} mean free times, {how}) needs {needs}")


def _check_finite(run, plan, ints: bool) -> None:
    """Every derived number finite, every LAMMPS integer within 32 bits, dt > 0 (a safety net:
    the bounds of workflow.schema make these hold)."""
    for source in (plan.variables, plan.derived.as_dict()):
        for k, v in source.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                continue
            bad = (not math.isfinite(v)) if isinstance(v, float) else ints and abs(v) > INT_MAX
            if bad or (k == "dt" and not v > 0):
                raise ParameterError(f"{run.label()}: the derived LAMMPS value {k}={v!r} is "
                                     "invalid: valid range is a finite number (32-bit for "
                                     "integers); please report this input")


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity: a batch job's allocation)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def check_plan(run, plan) -> dict:
    """Refuse a run whose plan (:func:`workflow.plan.make_plan`) exceeds the limits of this
    module; returns :func:`cost`.  Call it before anything of the run is written.
    """
    variables = plan.variables
    _check_finite(run, plan, ints=False)
    cores = usable_cores()
    if run.np > cores:
        fail("np", typed(run, "np"), f"1 <= np <= {cores} (the cores this process may use: "
              "LAMMPS's mpirun starts every rank on this machine)")
    p = cost(run, plan)
    exceeded = [k for k, (amount, limit, _) in p["resources"].items() if amount > limit]
    if exceeded:
        _refuse(run, p, exceeded)
    nsteps, nrestart = int(variables["nsteps"]), int(variables["nrestart"])
    if nrestart and nsteps / nrestart > MAX_RESTART_FILES:
        lo = p["total_collisions"] / MAX_RESTART_FILES
        fail("restart_every", typed(run, "restart_every") if run.restart_every is not None
              else run.restart_every_collisions, f"0 (none) or restart_every >= {short_number(lo)} "
              f"for this run (it would write {_count(nsteps / nrestart)} restart files, > "
              f"{MAX_RESTART_FILES})")
    cells = variables.get("cells")  # slabs: NX; a grid "NX NY" has at most N cells (schema)
    if isinstance(cells, int) and cells > MAX_CELLS:
        lo = run.H / (MAX_CELLS * run.mean_free_path)
        if lo <= 1.0 / 3.0:
            fail("cell_width", typed(run, "cell_width"), f"{short_number(lo)} <= cell_width <= 1/3 at "
                  f"H={run.H:g} (it gives {_count(cells)} DSMC cells along x, > {MAX_CELLS:g})")
        fail("H", typed(run, "H"), f"H <= {short_number(MAX_CELLS * run.mean_free_path / 3.0)} at density="
              f"{run.density:g} (H/lambda = {_count(run.H / run.mean_free_path)} needs more than "
              f"{MAX_CELLS:g} DSMC cells along x)")
    _check_finite(run, plan, ints=True)
    return p


def check_runs(runs, context=None) -> list:
    """The plan of every run (:func:`workflow.plan.make_plan`: an MD plan measures its
    realised restitution with a two-disk LAMMPS run, about a second), checked by
    :func:`check_plan`; returns the plans, which the caller passes on to
    :func:`workflow.sweep.run_sweep` or :func:`workflow.runner.run_system`.  ``context(run)``,
    if given, prefixes the error message (which study or preset entry made the run)."""
    from .plan import make_plan

    plans = []
    for run in runs:
        try:
            plan = make_plan(run)
            check_plan(run, plan)
            plans.append(plan)
        except ParameterError as exc:
            if context is None:
                raise
            raise ParameterError(f"{context(run)}: {exc}") from None
    return plans


def check_output_dir(name: str, path, owned: bool = True) -> None:
    """An output directory (option ``name``): a directory or a new path that could be made,
    not under a file, writable, not a symbolic link (a dangling one included); with
    ``owned`` (every output but a run directory, whose own rule is
    :func:`workflow.rundir.check_directory`), new, empty or made by granfluct
    (:func:`analysis.io.directory_problem`).  Nothing is created."""
    from .io import directory_problem

    if path is None:
        return
    text = str(path)
    if not text.strip():
        fail(name, path, "a directory path (it is empty)")
    from .schema import check_path

    check_path(name, text)  # no NUL, a name the system accepts
    p = Path(text)
    if p.is_symlink():
        try:
            target = os.readlink(p)
        except OSError:
            target = "?"
        fail(name, text, f"a directory path that is not a symbolic link ({text} is a link to "
             f"{target}{'' if p.exists() else ', which does not exist'}: give the target's path)")
    if owned and (problem := directory_problem(p)) is not None:
        fail(name, text, f"a new or empty directory, or one granfluct made ({text} {problem})")
    try:
        if p.exists():
            if not p.is_dir():
                fail(name, text, f"a directory ({text} is a file)")
            target = p
        else:
            target = p.parent
            while not target.exists() and target != target.parent:
                if target.is_symlink():  # a dangling link on the way: nothing can be made
                    fail(name, text, f"a directory path ({text} lies under {target}, a "
                         f"symbolic link to {os.readlink(target)}, which does not exist)")
                target = target.parent
            if not target.is_dir():
                fail(name, text, f"a directory path ({text} lies under the file {target})")
    except OSError as exc:
        fail(name, text, f"a directory path ({exc.strerror})")
    target = target.resolve()
    writable = os.access(target, os.W_OK | os.X_OK)
    try:
        writable &= not os.statvfs(target).f_flag & os.ST_RDONLY
    except OSError:
        pass
    if not writable:
        fail(name, text, f"a writable directory ({target} is not writable)")


def check_jobs(value) -> int | None:
    """--jobs: None (default: the number of cores) or 1 <= jobs <= 10000."""
    from .schema import check_int

    return None if value is None else check_int("jobs", value, 1, 10_000)


__all__ = ["check_jobs", "check_output_dir", "check_plan", "check_runs", "cost", "shown"]
