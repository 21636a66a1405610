"""Run one parameter set in its own directory: the plan, LAMMPS, the summary.

The directory's layout, lock and completeness checks are :mod:`workflow.rundir`'s; the
LAMMPS children and clean stops are :mod:`workflow.launch`'s.  A directory whose
``summary.json`` belongs to the run (its ``key``, the current analysis code) and whose data
cover the plan is finished and is reused.  Otherwise LAMMPS runs or resumes (from the
newest readable restart file) up to the planned last step, then the analysis writes the
summary; a production too short for its error bars is extended first (the new last step
is recorded before LAMMPS starts).  Every file is written atomically or by LAMMPS itself,
so a kill at any instant leaves a run the same command finishes with the same numbers.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from . import launch, paths, plan, provenance, rundir
from .calibration import measure_restitution
from .errors import RunError
from .io import DamagedFileError, _clean, atomic_write_json, atomic_write_text, read_json
from .schema import HomogeneousRun, VibratedRun

from granfluct.analysis import theory
from granfluct.analysis.estimators import SeriesTooShortError


#: MD thermostat interval in mean free times (fix thermostat/* keyword every)
THERMOSTAT_INTERVAL = 0.01


# ---------------------------------------------------------------------------
# physical set-up of a homogeneous run

def thermostat_parameter(run: HomogeneousRun) -> float:
    """xi0^2 or gamma of the run; when unset, the value whose theoretical T is 1.

    Uses :func:`analysis.theory.temperature_stochastic` (T ~ xi2^(2/3)) and
    :func:`analysis.theory.temperature_gaussian` (T ~ gamma^2).
    """
    if run.thermostat == "stochastic":
        if run.xi2 is not None:
            return run.xi2
        return theory.temperature_stochastic(1.0, run.alpha, run.d, run.density) ** -1.5
    if run.gamma is not None:
        return run.gamma
    return theory.temperature_gaussian(1.0, run.alpha, run.d, run.density) ** -0.5


def expected_temperature(run: HomogeneousRun) -> float:
    """Stationary temperature predicted by the paper's formulas (with the Sonine factor)."""
    p = thermostat_parameter(run)
    if run.thermostat == "stochastic":
        return theory.temperature_stochastic(p, run.alpha, run.d, run.density)
    return theory.temperature_gaussian(p, run.alpha, run.d, run.density)


def md_contact(run, T: float) -> dict:
    """Spring stiffness, contact time and time step of the MD.

    The stiffness makes the maximal overlap of a head-on collision at relative
    normal speed v_ref = 4 sqrt(T) equal to ``run.overlap`` (sigma = 1): for the
    linear spring with reduced mass m/2, delta_max = v_ref sqrt(m_eff/k_n).
    The contact time of the undamped spring is t_c = pi sqrt(m_eff/k_n) and the
    time step dt = t_c/steps_per_contact.  About 2 % of collisions are faster
    than v_ref in a Maxwellian gas (their overlap is at most ~1.5 times larger).
    """
    m_eff = 0.5
    v_ref = 4.0 * math.sqrt(T)
    kn = m_eff * (v_ref / run.overlap) ** 2
    t_c = math.pi * math.sqrt(m_eff / kn)
    return {"kn": kn, "t_contact": t_c, "dt": t_c / run.steps_per_contact, "v_ref": v_ref}


def lammps_variables(run) -> tuple[dict, dict]:
    """All ``-var`` values of the run's LAMMPS input, with the derived times."""
    if isinstance(run, VibratedRun):
        return _vibrated_variables(run)
    T = expected_temperature(run)
    nu = theory.collision_frequency(T, run.density, run.d)
    p = thermostat_parameter(run)
    total_collisions = run.equilibrate_collisions + run.collisions_per_particle
    common = {"N": run.N, "alpha": run.alpha, "seed": run.seed}
    if run.method == "dsmc":
        dt = run.sample_every / nu          # one step = one sample
        nsample = 1
        thermo = f"{run.thermostat} {p:.17g}"
        v = dict(common, dim=run.d, density=run.density, thermo=thermo, dt=dt)
    else:
        contact = md_contact(run, T)
        dt = contact["dt"]
        nsample = max(1, round(run.sample_every / (nu * dt)))
        # thermostat applied every M steps, M dt <= 1 % of the mean free time 1/nu
        every = max(1, math.floor(THERMOSTAT_INTERVAL / (nu * dt)))
        fix = (f"thermostat/stochastic {p:.17g} {run.seed} every {every}"
               if run.thermostat == "stochastic" else f"thermostat/gaussian {p:.17g} every {every}")
        L = math.sqrt(run.N / run.density)
        v = dict(common, L=L, kn=contact["kn"], thermo_fix=fix, T0=T, dt=dt)
    steps_per_collision = 1.0 / (nu * dt)
    nsteps = nsample * math.ceil(total_collisions * steps_per_collision / nsample)
    nrestart = 0 if run.restart_every_collisions == 0 else max(
        nsample, nsample * round(run.restart_every_collisions * steps_per_collision / nsample))
    v.update(nsteps=nsteps, nsample=nsample, nrestart=nrestart,
             nthermo=max(nsample, nsteps // 20))
    derived = {"template": run.template, "T_expected": T, "collision_frequency": nu,
               "thermostat_parameter": p, "dt": dt, "sample_dt": nsample * dt,
               "steps_per_collision_per_particle": steps_per_collision,
               "equilibrate_steps": math.ceil(run.equilibrate_collisions * steps_per_collision)}
    if run.method == "md-homogeneous":
        derived.update(md_contact(run, T), thermostat_every=int(v["thermo_fix"].split()[-1]))
        derived["restitution_realised"] = measure_restitution(run.alpha, v["kn"], dt, math.sqrt(T))
    return v, derived


def _vibrated_variables(run: VibratedRun) -> tuple[dict, dict]:
    """-var values of md_vibrated.in / dsmc_vibrated.in.

    Times are measured in collisions per particle at the mean density and the wall's
    temperature scale T_ref (collision frequency of a Maxwellian gas,
    analysis.theory.collision_frequency); the gas near the elastic wall is denser and
    colder, so these are nominal rates.
    """
    T = run.T_ref
    nu = theory.collision_frequency(T, run.density, 2)
    total_collisions = run.equilibrate_collisions + run.collisions_per_particle
    v = {"N": run.N, "H": run.H, "L": run.L, "alpha": run.alpha, "seed": run.seed, "T0": T,
         "wall": run.wall_arguments(), "xlo": -run.A if run.wall == "sine" else 0.0}
    derived = {"template": run.template, "T_ref": T, "collision_frequency": nu, "L": run.L,
               "mean_free_path": run.mean_free_path}
    if run.method == "dsmc-vibrated":
        dt = run.dsmc_step / nu
        cells = max(1, math.ceil(run.H / (run.cell_width * run.mean_free_path)))
        v.update(cells=cells, enskog="yes" if run.enskog else "no")
        derived["cells"] = cells
    else:
        contact = md_contact(run, T)
        dt = contact["dt"]
        v["kn"] = contact["kn"]
        derived.update(contact)
        derived["restitution_realised"] = measure_restitution(run.alpha, contact["kn"], dt,
                                                              math.sqrt(T))
    steps_per_collision = 1.0 / (nu * dt)
    nsample = max(1, round(run.sample_every * steps_per_collision))
    ndump = max(nsample, nsample * round(run.dump_every * steps_per_collision / nsample))
    nsteps = ndump * math.ceil(total_collisions * steps_per_collision / ndump)
    nrestart = 0 if run.restart_every_collisions == 0 else max(
        ndump, ndump * round(run.restart_every_collisions * steps_per_collision / ndump))
    v.update(dt=dt, nsteps=nsteps, nsample=nsample, ndump=ndump, nrestart=nrestart,
             nthermo=max(nsample, nsteps // 20))
    derived.update(dt=dt, sample_dt=nsample * dt, dump_dt=ndump * dt,
                   steps_per_collision_per_particle=steps_per_collision,
                   equilibrate_steps=math.ceil(run.equilibrate_collisions * steps_per_collision))
    return v, derived


# ---------------------------------------------------------------------------
# executing LAMMPS

def lammps_command(np_ranks: int, input_file: Path, variables: dict, log: Path) -> list[str]:
    cmd = [] if np_ranks == 1 else [str(paths.mpirun()), "-np", str(np_ranks)]
    cmd += [str(paths.lmp_executable()), "-in", str(input_file), "-log", str(log), "-screen", "none",
            "-nocite"]
    for k, val in variables.items():
        cmd += ["-var", k, str(val)]
    return cmd


def _failure_lines(log: Path, stderr: str, n: int = 15) -> str:
    """The ERROR lines of a LAMMPS log and stderr (else the log's last ``n`` lines)."""
    text = log.read_text(errors="replace") if log.exists() else ""
    errors = [ln.strip() for ln in (text + "\n" + stderr).splitlines()
              if ln.lstrip().startswith("ERROR")]
    if errors:
        return "\n".join(dict.fromkeys(errors))
    return "\n".join(text.splitlines()[-n:] + stderr.splitlines()[-n:])


def run_lammps(out: Path, np_ranks: int, variables: dict, restart_in: Path | None = None,
               lock: rundir.RunLock | None = None, meta: dict | None = None) -> float:
    """Run (or resume) LAMMPS in ``out``; returns the wall time in seconds.

    Resumes from ``restart_in`` if given, else from the newest readable restart file
    (:func:`workflow.rundir.restart_candidates`; an unreadable one falls back to the
    next); a fresh start only when there is none.  LAMMPS is a child that dies with this
    process and holds ``lock`` while it lives (:mod:`workflow.launch`).  With ``meta``
    (the run's ``run.json``), each launch is appended to its ``launches`` and the file
    rewritten before and after the launch.  RunError when LAMMPS fails or is killed;
    :class:`workflow.launch.Stopped` when the command is being stopped.
    """
    out = Path(out)
    base = {k: v for k, v in variables.items() if k != "nsteps_extended"}
    base.update(plugin=paths.plugin_path(), series=rundir.SERIES, restart=rundir.RESTART_STEM)
    attempts = ([Path(restart_in)] if restart_in is not None
                else (rundir.restart_candidates(out) or [None]))
    t0 = time.perf_counter()
    errors = []
    for restart in attempts:
        stamp = time.time_ns()
        fresh = restart is None
        if fresh:  # parts of an earlier trajectory must not be read after this one
            for p in out.glob("dump.resume.*.lammpstrj.gz"):
                p.unlink()
            for rec in (meta or {}).get("launches", []):
                rec["superseded"] = True
        dumpfile = rundir.DUMP if fresh else rundir.resume_dump_name(stamp)
        log = rundir.LOG if fresh else rundir.resume_log_name(stamp)
        v = dict(base, resume=int(not fresh), restart_in="none" if fresh else restart.name,
                 series_mode="file" if fresh else "append", dumpfile=dumpfile)
        cmd = lammps_command(np_ranks, Path(rundir.INPUT), v, Path(log))
        atomic_write_text(out / rundir.COMMAND, " ".join(cmd) + "\n")
        (out / rundir.H5MD).unlink(missing_ok=True)  # no longer a copy of every dump part
        record = {"started": time.strftime("%Y-%m-%dT%H:%M:%S"), "host": socket.gethostname(),
                  "pid": os.getpid(), "plugin_sha256": provenance.plugin_binary_hash(),
                  "granfluct_version": provenance.GRANFLUCT_VERSION, "mpi_ranks": np_ranks,
                  "restart_in": None if fresh else restart.name, "log": log,
                  "target_step": int(v["nsteps"])}
        if meta is not None:
            meta.setdefault("launches", []).append(record)
            atomic_write_json(out / rundir.RUN_JSON, meta)
        t_launch = time.perf_counter()
        proc = launch.start(cmd, out, paths.lammps_environment(),
                            keep_fds=lock.child_fds() if lock else (),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        if lock:
            lock.set_child(proc.pid)
        try:
            rc, _, stderr = launch.wait(proc)
        finally:  # also when the command is interrupted while it waits
            if lock:
                lock.set_child(None)
            record.update(seconds=time.perf_counter() - t_launch, exit=proc.poll(),
                          dump=dumpfile if (out / dumpfile).exists() else None)
            if meta is not None:
                atomic_write_json(out / rundir.RUN_JSON, meta)
        if rc == 0:
            return time.perf_counter() - t0
        if launch.stopping():
            raise launch.Stopped(f"{out}: LAMMPS stopped because the command was interrupted; "
                                 "the same command resumes it")
        if rc < 0:  # killed by a signal: the restart files are not at fault
            raise RunError(f"{out}: LAMMPS was killed by {signal.Signals(-rc).name}; the same "
                           "command resumes the run from its newest restart file")
        errors.append(f"[{'fresh start' if fresh else 'from ' + restart.name}] exit {rc}: "
                      + _failure_lines(out / log, stderr))
    raise RunError(f"LAMMPS failed in {out}:\n" + "\n".join(errors))


# ---------------------------------------------------------------------------
# one run

def run_system(run, out: Path, force: bool = False) -> dict:
    """Run one system (HomogeneousRun or VibratedRun) in ``out``; return its summary.

    A finished run with the same key is returned as is unless ``force``.  Before anything
    is written, ``out`` must be new, empty or this run's directory
    (:func:`workflow.rundir.check_directory`) and the plan must be sane.  Anything that
    writes holds the directory's lock (:class:`workflow.rundir.RunLock`): a second process
    given the same directory gets a RunError naming the holder.
    """
    out = Path(out)
    key = run.key(provenance.code_version(run.template))
    if not force:
        summary = current_summary(out, key)
        if summary is not None:
            return summary
    rundir.check_directory(out, key, run.as_dict(), force)
    variables, derived = lammps_variables(run)
    plan.check_plan(run, variables, derived)
    with rundir.RunLock(out) as lock:
        return _run_locked(run, out, key, force, variables, derived, lock)


def current_summary(out: Path, key: str) -> dict | None:
    """The summary of ``out`` if it belongs to ``key`` and to the current analysis code, and
    the stored data still cover the run (else the next run_system recomputes or reruns it).
    A missing or damaged file gives None."""
    out = Path(out)
    try:
        summary = read_json(out / rundir.SUMMARY)
        if (summary.get("key") != key
                or summary.get("analysis_code_hash") != provenance.analysis_code_hash()):
            return None
        if rundir.missing_data(out, rundir.read_meta(out)) is not None:
            return None
        if rundir.summary_problem(out, summary) is not None:
            return None
    except DamagedFileError:
        return None
    return summary


def _run_locked(run, out: Path, key: str, force: bool, variables: dict, derived: dict,
                lock: rundir.RunLock) -> dict:
    """:func:`run_system` once the lock of ``out`` is held."""
    rundir.remove_temporaries(out)
    meta = rundir.check_directory(out, key, run.as_dict(), force)  # again, under the lock
    if not force:
        done = current_summary(out, key)  # another process may have finished it meanwhile
        if done is not None:
            return done
    notes = []
    if meta is None or force:
        for f in rundir.simulation_files(out):
            f.unlink()
        meta = {"key": key, "params": run.as_dict(), "lammps_variables": variables,
                "derived": derived, "provenance": provenance.collect(run.np, run.template),
                "created": time.strftime("%Y-%m-%dT%H:%M:%S"), "launches": []}
        atomic_write_json(out / rundir.RUN_JSON, meta)
    elif (out / rundir.SUMMARY).exists():
        try:
            problem = rundir.summary_problem(out, read_json(out / rundir.SUMMARY))
        except DamagedFileError as exc:
            problem = str(exc)
        if problem:
            notes.append(f"{problem}: recomputed from the stored data")
    shutil.copyfile(paths.INPUTS_DIR / meta["derived"]["template"], out / rundir.INPUT)
    _simulate(out, run, meta, lock)
    return _write_summary(out, run, meta, lock, notes)


def _simulate(out: Path, run, meta: dict, lock: rundir.RunLock) -> None:
    """Run LAMMPS until the run's last step, unless ``lammps.done.json`` says it is there."""
    target = rundir.target_step(meta)
    try:
        if rundir.simulated_step(out) == target:
            return
    except DamagedFileError:
        pass  # resumed from the newest restart file (restart.final: no step to run)
    run_lammps(out, run.np, dict(meta["lammps_variables"], nsteps=target), lock=lock, meta=meta)
    atomic_write_json(out / rundir.DONE, {"last_step": target,
                                          "wall_seconds": _lammps_seconds(meta)})


def _lammps_seconds(meta: dict) -> float:
    """Wall time of the run's LAMMPS launches (killed ones included)."""
    return float(sum(rec.get("seconds", 0.0) for rec in meta.get("launches", [])))


# a production too short for a reliable error bar (20 blocks of 10 tau_int) is extended,
# from the final restart file, up to this factor times the requested production
EXTEND_MAX_FACTOR = 4.0
EXTEND_MARGIN = 1.25
LAMMPS_MAX_STEP = 2**31 - 1  # "run N upto" refuses a larger N


def _extend(out: Path, run, meta: dict, lock: rundir.RunLock, exc: SeriesTooShortError) -> None:
    """Continue a finished run until its production holds ``EXTEND_MARGIN`` times the samples
    ``exc`` asks for (at most ``EXTEND_MAX_FACTOR`` times the requested production).

    The new last step is written to ``run.json`` before LAMMPS starts, so that a run killed
    during its extension resumes the extension (and ends where an uninterrupted run ends).
    """
    v, der = meta["lammps_variables"], meta["derived"]
    nsample, eq = int(v["nsample"]), int(der["equilibrate_steps"])
    last = rundir.target_step(meta)
    requested = int(v["nsteps"]) - eq
    want = eq + math.ceil(EXTEND_MARGIN * exc.n_needed) * nsample
    # the last step is a sample (and, for the vibrated gas, a dump) like every planned one
    unit = int(v.get("ndump", nsample)) or nsample
    limit = min(eq + int(EXTEND_MAX_FACTOR * requested), LAMMPS_MAX_STEP)
    limit -= limit % unit
    spc = der["steps_per_collision_per_particle"]
    if last >= limit or want > limit + (limit - last):
        # already at the limit, or so far from enough that even the limit would not do (an
        # estimate from this production): stop now rather than simulate it for nothing
        need = (want - eq) / spc / EXTEND_MARGIN
        raise RunError(f"{out}: {exc}; the production needs about {need:.3g} collisions per "
                       f"particle, more than {EXTEND_MAX_FACTOR:g} times the requested "
                       f"{requested / spc:.3g}: raise collisions_per_particle to at least "
                       f"{need:.2g}") from exc
    target = min(unit * math.ceil(max(want, last + nsample) / unit), limit)
    v["nsteps_extended"] = target
    der["production_extended_cpp"] = (target - eq) / spc
    atomic_write_json(out / rundir.RUN_JSON, meta)
    _simulate(out, run, meta, lock)


def _write_summary(out: Path, run, meta: dict, lock: rundir.RunLock, notes: list) -> dict:
    """Analyse the run (extending it when it is too short for its error bars); write summary."""
    while True:
        try:
            return _summary(out, run, meta, notes)
        except SeriesTooShortError as exc:
            _extend(out, run, meta, lock, exc)


def _summary(out: Path, run, meta: dict, notes: list) -> dict:
    if isinstance(run, VibratedRun):
        from granfluct.analysis.vibrated import summarize_run
    else:
        from granfluct.analysis.homogeneous import summarize_run

    problem = rundir.missing_data(out, meta)
    if problem:
        raise RunError(f"{problem}; `--force` simulates the run again")
    derived = dict(meta["derived"], last_step=rundir.target_step(meta))
    summary = summarize_run(out, run, derived)
    notes = notes + summary.get("repairs", [])
    summary.update(key=meta["key"], wall_seconds=_lammps_seconds(meta),
                   provenance=meta["provenance"], launches=len(meta.get("launches", [])),
                   analysis_code_hash=provenance.analysis_code_hash())
    summary = rundir.seal_summary(out, json.loads(json.dumps(_clean(summary), default=str)))
    atomic_write_json(out / rundir.SUMMARY, summary)
    for note in notes:
        print(f"granfluct: note: {note}", file=sys.stderr)
    return summary
