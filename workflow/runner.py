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

import dataclasses
import errno
import math
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from . import checks, initial_state, launch, paths, provenance, rundir
from .errors import RunError
from .io import (DamagedFileError, UnsafePathError, atomic_copy, atomic_write_json,
                 atomic_write_text, json_clean, read_json)
from .plan import Plan, make_plan
from .schema import EXTEND_MAX_FACTOR, VibratedParameters

from analysis import results
from analysis.estimators import SeriesTooShortError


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
    next); a fresh start only when there is none.  A fresh start of a plan whose variables
    name an ``initial_state`` file first writes it (:mod:`workflow.initial_state`).
    LAMMPS gets ``-var np np_ranks``: the launch's rank count, which may differ from the
    first launch's (dsmc-vibrated resumes on any).  LAMMPS is a child that dies with this
    process and holds ``lock`` while it lives (:mod:`workflow.launch`).  With ``meta``
    (the run's ``run.json``), each launch is appended to its ``launches`` and the file
    rewritten before and after the launch; its progress is shown on stderr while LAMMPS
    runs (:mod:`workflow.progress`).  RunError when LAMMPS fails or is killed;
    :class:`workflow.launch.Stopped` when the command is being stopped.
    """
    from . import progress

    out = Path(out)
    base = {k: v for k, v in variables.items() if k != "nsteps_extended"}
    # np: the launch's rank count (an input may lay out its ranks by it; never in the plan)
    base.update(plugin=paths.plugin_path(), series=rundir.SERIES, restart=rundir.RESTART_STEM,
                np=np_ranks)
    if "ndump" in base:  # the vibrated gas's frames
        base["frames"] = rundir.FRAMES
    attempts = ([Path(restart_in)] if restart_in is not None
                else (rundir.restart_candidates(out) or [None]))
    t0 = time.perf_counter()
    errors, kinds = [], []
    rundir.check_no_links(out)  # LAMMPS opens its files by name: no link may be there
    i = 0
    while i < len(attempts):
        restart = attempts[i]
        i += 1
        stamp = time.time_ns()
        fresh = restart is None
        if fresh:  # parts of an earlier trajectory must not be read after this one
            for p in rundir.resumed_dump_parts(out):
                p.unlink()
            for rec in (meta or {}).get("launches", []):
                rec["superseded"] = True
            if "initial_state" in base:  # the input reads a state made here (dsmc-vibrated)
                initial_state.write(out / base["initial_state"], base)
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
            rundir.write_meta(out, meta)
        t_launch = time.perf_counter()
        meter = progress.RunMeter(out / rundir.SERIES, v, meta)  # display only (stderr)
        proc = launch.start(cmd, out, paths.lammps_environment(),
                            keep_fds=lock.child_fds() if lock else (),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        if lock:
            lock.set_child(proc.pid)
        try:
            rc, _, stderr = launch.wait(proc, tick=meter.tick)
        finally:  # also when the command is interrupted while it waits
            meter.close()
            if lock:
                lock.set_child(None)
            record.update(seconds=time.perf_counter() - t_launch, exit=proc.poll(),
                          dump=dumpfile if (out / dumpfile).exists() else None)
            unrecorded = None
            if meta is not None:
                try:
                    rundir.write_meta(out, meta)
                except OSError as exc:  # a full disk: LAMMPS's own failure says more
                    unrecorded = exc
        if rc == 0 or launch.stopping():
            if unrecorded is not None:
                raise unrecorded
        _check_links_after(out)
        if rc == 0:
            return time.perf_counter() - t0
        if launch.stopping():
            raise launch.Stopped(f"{out}: LAMMPS stopped because the command was interrupted; "
                                 "the same command resumes it")
        if rc < 0:  # killed by a signal: the restart files are not at fault
            raise RunError(f"{out}: LAMMPS was killed by {signal.Signals(-rc).name}; the same "
                           "command resumes the run from its newest restart file")
        lines = _failure_lines(out / log, stderr)
        full = _write_failure(lines, out)
        if full is not None:  # no other restart file can help: one line, and it resumes
            code, name = full
            raise OSError(code, f"{os.strerror(code)} (LAMMPS stopped; once there is room the "
                          "same command resumes the run)", str(out / name))
        errors.append(f"[{'fresh start' if fresh else 'from ' + restart.name}] exit {rc}: "
                      + lines)
        kinds.append("changed" if SERIES_CHANGED in lines
                     else "unreadable" if UNREADABLE_RESTART.search(lines) else "other")
        if i == len(attempts) and not fresh and restart_in is None and \
                set(kinds) == {"unreadable"}:
            # every restart file cut (a full disk, a kill while it was written): nothing to
            # resume from, and a fresh start is the same trajectory (the seed's)
            print(f"granfluct: note: {out}: no restart file can be read "
                  f"({', '.join(a.name for a in attempts)}): the run starts again",
                  file=sys.stderr)
            attempts.append(None)
    if set(kinds) == {"changed"}:
        raise DamagedFileError(out / rundir.SERIES, "was changed after the restart files were "
                               "written (its first bytes are not those LAMMPS wrote): the run "
                               "cannot resume; `--force` simulates it again")
    text = "\n".join(errors)
    hints = [h for k, h in FAILURE_HINTS.items() if k in text]
    raise RunError(f"LAMMPS failed in {out}:\n" + "\n".join([text] + hints))


#: fix sample/series's error when the series it would append to is not the one its restart
#: file sealed
SERIES_CHANGED = "was changed after the restart file was written"
#: LAMMPS's errors for a restart file that is cut or empty
UNREADABLE_RESTART = re.compile(r"(Invalid|Incomplete or corrupted) LAMMPS restart file")


def _check_links_after(out: Path) -> None:
    """A link made in the run directory while LAMMPS ran (LAMMPS opens its files by name and
    follows it): named, the launch's data are not used."""
    links = rundir.foreign_links(out)
    if links:
        raise UnsafePathError(links[0], f"is a symbolic link (to {os.readlink(links[0])}) made "
                              "while LAMMPS ran, which LAMMPS may have written through: the "
                              "launch is not sealed; remove the link, and the same command "
                              "resumes from the restart files of the directory")


#: the system's refusals of a write, as LAMMPS's styles and ours print them (strerror)
WRITE_FAILURES = {os.strerror(c): c for c in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)}


#: free bytes below which a LAMMPS failure is taken for a full disk (the log that would
#: say so may itself be cut)
FULL_DISK_BYTES = 1 << 20


def _write_failure(lines: str, out: Path) -> tuple[int, str] | None:
    """(errno, file name or "") of a LAMMPS failure that is a failed write: its error names
    the system's reason ("cannot write to file series.dat: No space left on device"), or the
    file system of ``out`` is (nearly) full; else None."""
    for reason, code in WRITE_FAILURES.items():
        if reason in lines:
            m = re.search(r"(?:file|to) (\S+?):? " + re.escape(reason), lines)
            return code, (m.group(1) if m else "")
    try:
        st = os.statvfs(out)
    except OSError:
        return None
    if st.f_bavail * st.f_frsize < FULL_DISK_BYTES:
        m = re.search(r"cannot write to file (\S+?):", lines)
        return errno.ENOSPC, (m.group(1) if m else "")
    return None


#: what a LAMMPS error asks for, in the words of granfluct's parameters
FAILURE_HINTS = {"keyword tc t_c": "granfluct: the TC model of fix edmd is the run parameter "
                                   "tc, in mean free times (e.g. --tc 1e-4)"}


# ---------------------------------------------------------------------------
# one run

def run_system(run, out: Path, force: bool = False, plan: Plan | None = None) -> dict:
    """Run one system (HomogeneousParameters or VibratedParameters) in ``out``; return its summary.

    A finished run with the same key is returned as is unless ``force``.  Before anything
    is written, ``out`` must be new, empty or this run's directory
    (:func:`workflow.rundir.check_directory`) and the plan must be sane.  Anything that
    writes holds the directory's lock (:class:`workflow.rundir.RunLock`): a second process
    given the same directory gets a RunError naming the holder.  ``plan``: the run's plan
    from :func:`workflow.checks.check_runs` (made here when not given; a run that exists
    reads its own from run.json).
    """
    out = Path(out)
    key = run.key(provenance.code_version(run.template))
    summary = None if force else current_summary(out, key)
    if summary is None:
        meta = rundir.check_directory(out, key, run.as_dict(), force)
        # the plan is made once, before anything is written, and read back from run.json
        if meta is not None and not force:
            plan = Plan.from_meta(meta)
        elif plan is None:
            plan = make_plan(run)
        checks.check_plan(run, plan)
        with rundir.RunLock(out) as lock:
            summary = _run_locked(run, out, key, force, plan, lock)
    report_warnings(out, summary)
    return summary


def report_warnings(out: Path, summary: dict) -> None:
    """One ``granfluct: warning:`` line on stderr per warning of the summary (e.g. the packing
    check's), each time the run is asked for: a cached run warns as the fresh one did."""
    for warning in summary.get("warnings", []):
        print(f"granfluct: warning: {warning} ({out})", file=sys.stderr)


def current_summary(out: Path, key: str) -> dict | None:
    """:meth:`workflow.rundir.RunDirectory.current_summary` of ``out``."""
    return rundir.RunDirectory(out).current_summary(key)


def _run_locked(run, out: Path, key: str, force: bool, plan: Plan,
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
        meta = {"key": key, "params": run.as_dict(), **plan.as_meta(),
                "provenance": provenance.collect(run.np, run.template),
                "created": time.strftime("%Y-%m-%dT%H:%M:%S"), "launches": []}
        rundir.write_meta(out, meta)
    else:
        damage = _stored_problem(out, meta)  # before anything reads or continues the data
        if damage is not None:
            raise RunError(f"{damage}: the stored simulation is not analysed; `--force` "
                           "simulates the run again")
        if (out / rundir.SUMMARY).exists():
            try:
                old = read_json(out / rundir.SUMMARY)
                problem = (rundir.summary_problem(out, old) if old.get("key") == meta["key"]
                           else f"{out / rundir.SUMMARY} belongs to another run")
            except DamagedFileError as exc:
                problem = str(exc)
            if problem:
                notes.append(f"{problem}: recomputed from the stored data")
    atomic_copy(paths.INPUTS_DIR / run.template, out / rundir.INPUT)
    _simulate(out, run, meta, lock)
    return _write_summary(out, run, meta, lock, notes)


def _stored_problem(out: Path, meta: dict) -> str | None:
    """Why the stored simulation of ``out`` cannot be analysed (None: it can): data missing
    from a finished simulation (:func:`workflow.rundir.missing_data`, the most precise
    message), else damage against the seals (:func:`workflow.rundir.stored_damage`)."""
    if rundir.RunDirectory(out).simulated(meta):
        missing = rundir.missing_data(out, meta)
        if missing is not None:
            return missing
    return rundir.stored_damage(out)


def _simulate(out: Path, run, meta: dict, lock: rundir.RunLock) -> None:
    """Run LAMMPS until the run's last step, unless ``lammps.done.json`` says it is there."""
    target = rundir.target_step(meta)
    if rundir.simulated_step(out) == target:  # DamagedFileError when it was edited
        return
    # the record of a shorter run (before an extension) no longer seals what LAMMPS appends
    (out / rundir.DONE).unlink(missing_ok=True)
    run_lammps(out, run.np, dict(meta["lammps_variables"], nsteps=target), lock=lock, meta=meta)
    rundir.seal_cut_dumps(out, meta)
    rundir.write_done(out, meta["key"], target, _lammps_seconds(meta))


def _lammps_seconds(meta: dict) -> float:
    """Wall time of the run's LAMMPS launches (killed ones included)."""
    return float(sum(rec.get("seconds", 0.0) for rec in meta.get("launches", [])))


# a production too short for a reliable error bar (20 blocks of 10 tau_int) is extended,
# from the final restart file, up to this factor times the requested production
EXTEND_MARGIN = 1.25
LAMMPS_MAX_STEP = 2**31 - 1  # "run N upto" refuses a larger N


def _extend(out: Path, run, meta: dict, lock: rundir.RunLock, exc: SeriesTooShortError) -> None:
    """Continue a finished run until its production holds ``EXTEND_MARGIN`` times the samples
    ``exc`` asks for (at most ``EXTEND_MAX_FACTOR`` times the requested production).

    The new last step is written to ``run.json`` before LAMMPS starts, so that a run killed
    during its extension resumes the extension (and ends where an uninterrupted run ends).
    """
    v, der = meta["lammps_variables"], results.Derived.from_dict(meta["derived"])
    nsample, eq = int(v["nsample"]), der.equilibrate_steps
    last = rundir.target_step(meta)
    requested = int(v["nsteps"]) - eq
    want = eq + math.ceil(EXTEND_MARGIN * exc.n_needed) * nsample
    # the last step is a sample (and, for the vibrated gas, a dump; for the homogeneous DSMC, a
    # LAMMPS step of `substeps` DSMC steps) like every planned one
    unit = int(v.get("ndump", nsample)) or nsample
    unit *= int(v.get("substeps", 1))
    limit = min(eq + int(EXTEND_MAX_FACTOR * requested), LAMMPS_MAX_STEP)
    limit -= limit % unit
    spc = der.steps_per_mean_free_time
    if last >= limit or want > limit + (limit - last):
        # already at the limit, or so far from enough that even the limit would not do (an
        # estimate from this production): stop now rather than simulate it for nothing
        need = (want - eq) / spc / EXTEND_MARGIN
        raise RunError(f"{out}: {exc}; the production needs about {need:.3g} mean free "
                       f"times, more than {EXTEND_MAX_FACTOR:g} times the requested "
                       f"{requested / spc:.3g}: raise production to at least "
                       f"{need:.2g}") from exc
    target = min(unit * math.ceil(max(want, last + nsample) / unit), limit)
    v["nsteps_extended"] = target
    meta["derived"] = dataclasses.replace(der, production_extended=(target - eq) / spc
                                          ).as_dict()
    rundir.write_meta(out, meta)
    (out / rundir.SUMMARY).unlink(missing_ok=True)  # it sealed the data before the extension
    _simulate(out, run, meta, lock)


def _write_summary(out: Path, run, meta: dict, lock: rundir.RunLock, notes: list) -> dict:
    """Analyse the run (extending it when it is too short for its error bars); write summary."""
    while True:
        try:
            return _summary(out, run, meta, notes)
        except SeriesTooShortError as exc:
            _extend(out, run, meta, lock, exc)


def _summary(out: Path, run, meta: dict, notes: list) -> dict:
    from analysis import homogeneous

    problem = _stored_problem(out, meta)
    if problem:
        raise RunError(f"{problem}; `--force` simulates the run again")
    if (out / rundir.H5MD).exists() and not rundir.trusted_trajectory(out):
        (out / rundir.H5MD).unlink()  # not the sealed copy: rebuilt from the sealed dump parts
        notes.append(f"{out / rundir.H5MD} is not the copy a summary sealed: rebuilt from the "
                     "dump parts")
    derived = dataclasses.replace(results.Derived.from_dict(meta["derived"]),
                                  last_step=rundir.target_step(meta))
    # the analysis is given arrays and paths; the run directory's file names are rundir's
    data = homogeneous.load_series(out / rundir.SERIES, derived.last_step)
    if isinstance(run, VibratedParameters):
        from analysis import vibrated  # MDAnalysis: imported when needed

        summary = vibrated.summarize_run(data, run, derived, parts=rundir.dump_parts(out),
                                         h5md=out / rundir.H5MD, frames=out / rundir.FRAMES)
    else:
        summary = homogeneous.summarize_run(data, run, derived)
    notes = notes + summary.get("repairs", [])
    summary.update(kind=results.kind_of_method(run.method),
                   schema_version=results.SCHEMA_VERSION, key=meta["key"],
                   wall_seconds=_lammps_seconds(meta), provenance=meta["provenance"],
                   launches=len(meta.get("launches", [])),
                   analysis_code_hash=provenance.analysis_code_hash())
    summary = rundir.seal_summary(out, json_clean(summary))
    atomic_write_json(out / rundir.SUMMARY, summary)
    for note in notes:
        print(f"granfluct: note: {note}", file=sys.stderr)
    return summary
