"""Run one parameter set in its own directory: LAMMPS input, log, time series, summary.

Layout of a run directory ``DIR``::

    run.json        parameters, derived LAMMPS variables, provenance (written first)
    in.lammps       the exact LAMMPS input (copy of the template in lammps_inputs/)
    command.txt     the exact command line
    log.lammps      LAMMPS log
    series.dat      raw time series (fix sample/series), one row per sample
    restart.1/.2    rolling restart files; restart.final at the end
    summary.json    results with error bars (written last, atomically)

A directory with a ``summary.json`` whose ``key`` matches is finished and is
reused.  A directory with ``run.json`` but no summary is resumed from its
newest readable restart file.  Every file is written atomically or by LAMMPS
itself; rerunning any step is safe.
"""
from __future__ import annotations

import contextlib
import fcntl
import math
import os
import shutil
import socket
import subprocess
import time
from pathlib import Path

from . import paths, provenance
from .calibration import measure_restitution
from .io import atomic_write_json, atomic_write_text, read_json
from .schema import HomogeneousRun, VibratedRun

from analysis import theory
from analysis.estimators import SeriesTooShortError


#: MD thermostat interval in mean free times (fix thermostat/* keyword every)
THERMOSTAT_INTERVAL = 0.01


class RunError(RuntimeError):
    """LAMMPS failed; the message carries the end of its log."""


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
    total_cpp = run.equilibrate_cpp + run.collisions_per_particle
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
    steps_per_cpp = 1.0 / (nu * dt)
    nsteps = nsample * math.ceil(total_cpp * steps_per_cpp / nsample)
    nrestart = 0 if run.restart_every_cpp == 0 else max(
        nsample, nsample * round(run.restart_every_cpp * steps_per_cpp / nsample))
    v.update(nsteps=nsteps, nsample=nsample, nrestart=nrestart,
             nthermo=max(nsample, nsteps // 20))
    derived = {"template": run.template, "T_expected": T, "collision_frequency": nu,
               "thermostat_parameter": p, "dt": dt, "sample_dt": nsample * dt,
               "steps_per_collision_per_particle": steps_per_cpp,
               "equilibrate_steps": math.ceil(run.equilibrate_cpp * steps_per_cpp)}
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
    total_cpp = run.equilibrate_cpp + run.collisions_per_particle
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
    steps_per_cpp = 1.0 / (nu * dt)
    nsample = max(1, round(run.sample_every * steps_per_cpp))
    ndump = max(nsample, nsample * round(run.dump_every * steps_per_cpp / nsample))
    nsteps = ndump * math.ceil(total_cpp * steps_per_cpp / ndump)
    nrestart = 0 if run.restart_every_cpp == 0 else max(
        ndump, ndump * round(run.restart_every_cpp * steps_per_cpp / ndump))
    v.update(dt=dt, nsteps=nsteps, nsample=nsample, ndump=ndump, nrestart=nrestart,
             nthermo=max(nsample, nsteps // 20))
    derived.update(dt=dt, sample_dt=nsample * dt, dump_dt=ndump * dt,
                   steps_per_collision_per_particle=steps_per_cpp,
                   equilibrate_steps=math.ceil(run.equilibrate_cpp * steps_per_cpp))
    return v, derived


# ---------------------------------------------------------------------------
# executing LAMMPS

def _restart_candidates(out: Path) -> list[Path]:
    files = [f for f in (out / "restart.1", out / "restart.2") if f.exists()]
    return sorted(files, key=lambda f: f.stat().st_mtime, reverse=True)


def lammps_command(np_ranks: int, input_file: Path, variables: dict, log: Path) -> list[str]:
    cmd = [] if np_ranks == 1 else [str(paths.mpirun()), "-np", str(np_ranks)]
    cmd += [str(paths.lmp_executable()), "-in", str(input_file), "-log", str(log), "-screen", "none",
            "-nocite"]
    for k, val in variables.items():
        cmd += ["-var", k, str(val)]
    return cmd


def run_lammps(out: Path, np_ranks: int, variables: dict, restart_in: Path | None = None) -> float:
    """Run (or resume) LAMMPS in ``out``; returns the wall time in seconds.

    Resumes from ``restart_in`` if given, else from the newest readable rolling restart
    file; a fresh start only when there is none.
    """
    base = dict(variables, plugin=paths.plugin_path(), series="series.dat", restart="restart")
    attempts = [Path(restart_in)] if restart_in is not None else (_restart_candidates(out) or [None])
    t0 = time.perf_counter()
    errors = []
    for restart_in in attempts:
        stamp = time.time_ns()
        v = dict(base, resume=0 if restart_in is None else 1,
                 restart_in="none" if restart_in is None else restart_in.name,
                 series_mode="file" if restart_in is None else "append",
                 dumpfile=("dump.lammpstrj.gz" if restart_in is None
                           else f"dump.resume.{stamp}.lammpstrj.gz"))
        log = "log.lammps" if restart_in is None else f"log.resume.{stamp}.lammps"
        cmd = lammps_command(np_ranks, Path("in.lammps"), v, Path(log))
        atomic_write_text(out / "command.txt", " ".join(cmd) + "\n")
        proc = subprocess.run(cmd, cwd=out, env=paths.lammps_environment(), capture_output=True,
                              text=True)
        if proc.returncode == 0:
            return time.perf_counter() - t0
        tail = ""
        if (out / log).exists():
            tail = "\n".join((out / log).read_text(errors="replace").splitlines()[-15:])
        errors.append(f"[{'fresh start' if restart_in is None else restart_in.name}] exit "
                      f"{proc.returncode}\n{tail}\n{proc.stderr[-2000:]}")
    raise RunError(f"LAMMPS failed in {out}:\n" + "\n".join(errors))


# ---------------------------------------------------------------------------

def run_system(run, out: Path, force: bool = False) -> dict:
    """Run one system (HomogeneousRun or VibratedRun) in ``out`` (created); return its summary.

    A finished run with the same key is returned as is unless ``force``.  Anything that writes
    holds the directory's lock (:func:`run_lock`): a second process given the same directory
    gets a RunError naming the holder instead of corrupting the run.
    """
    out = Path(out)
    key = run.key(provenance.code_version(run.template))
    if not force:
        summary = current_summary(out, key)
        if summary is not None:
            return summary
    with run_lock(out):
        return _run_locked(run, out, key, force)


def current_summary(out: Path, key: str) -> dict | None:
    """The summary of ``out`` if it belongs to ``key`` and to the current analysis code
    (else the next run_system recomputes or reruns it)."""
    summary_file = out / "summary.json"
    if summary_file.exists():
        summary = read_json(summary_file)
        if (summary.get("key") == key
                and summary.get("analysis_code_hash") == provenance.analysis_code_hash()):
            return summary
    return None


LOCK_FILE = ".lock"
LOCK_ATTEMPTS = 10  # tries 50 ms apart before a held run lock is an error


@contextlib.contextmanager
def run_lock(out: Path):
    """Hold the exclusive lock of run directory ``out`` (file ``out/.lock``, ``flock``).

    Raises RunError within half a second, naming the holder (pid, host, start time), when
    another process or thread holds it.  The lock goes with the process, so a killed run
    never leaves it stale.
    """
    out.mkdir(parents=True, exist_ok=True)
    fh = open(out / LOCK_FILE, "a+")
    for attempt in range(LOCK_ATTEMPTS):  # a lock_holder() probe holds it for microseconds
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            break
        except BlockingIOError:
            if attempt + 1 < LOCK_ATTEMPTS:
                time.sleep(0.05)
    else:
        fh.seek(0)
        holder = fh.read().strip() or "unknown holder"
        fh.close()
        raise RunError(f"{out} is in use by another granfluct process ({holder}): wait for it to "
                       "finish, or choose another --out")
    try:
        fh.seek(0)
        fh.truncate()
        fh.write(f"pid {os.getpid()} on {socket.gethostname()} since "
                 f"{time.strftime('%Y-%m-%dT%H:%M:%S')}\n")
        fh.flush()
        yield
    finally:
        fh.close()


def lock_holder(out: Path) -> str | None:
    """Who holds the lock of run directory ``out`` (pid, host, start time), or None."""
    lock = Path(out) / LOCK_FILE
    if not lock.exists():
        return None
    with open(lock) as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return fh.read().strip() or "unknown holder"
        fcntl.flock(fh, fcntl.LOCK_UN)
    return None


def _run_locked(run, out: Path, key: str, force: bool) -> dict:
    """:func:`run_system` once the lock of ``out`` is held."""
    summary_file = out / "summary.json"
    if not force and summary_file.exists():
        done = current_summary(out, key)  # another process may have finished it meanwhile
        if done is not None:
            return done
        summary = read_json(summary_file)
        if summary.get("key") == key:
            # same simulation, newer analysis: recompute the summary from the stored series
            return _write_summary(out, run, read_json(out / "run.json"), summary["wall_seconds"])
    if (out / "run.json").exists():
        previous = read_json(out / "run.json")
        if previous.get("key") != key:
            raise RunError(f"{out} holds a different run (key {previous.get('key')}, this one {key}); "
                           "choose another --out or delete it")
    variables, derived = lammps_variables(run)
    if force:
        for f in list(out.glob("restart.*")) + list(out.glob("dump.resume.*")) + [
                                                out / "series.dat", summary_file,
                                                out / "dump.lammpstrj.gz", out / "traj.h5md",
                                                out / "lammps.done.json"]:
            f.unlink(missing_ok=True)
    meta = {"key": key, "params": run.as_dict(), "lammps_variables": variables, "derived": derived,
            "provenance": provenance.collect(run.np, run.template),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S")}
    finished = out / "lammps.done.json"
    if finished.exists() and not force:
        # the simulation finished, only its analysis is missing: do not run LAMMPS again
        return _write_summary(out, run, read_json(out / "run.json"),
                              read_json(finished)["wall_seconds"])
    atomic_write_json(out / "run.json", meta)
    shutil.copyfile(paths.INPUTS_DIR / derived["template"], out / "in.lammps")
    wall = run_lammps(out, run.np, variables)
    atomic_write_json(finished, {"wall_seconds": wall})
    return _write_summary(out, run, meta, wall)


# a production too short for a reliable error bar (20 blocks of 10 tau_int) is extended,
# from the final restart file, up to this factor times the requested production
EXTEND_MAX_FACTOR = 4.0
EXTEND_MARGIN = 1.25


def _extend(out: Path, run, meta: dict, wall: float, exc: SeriesTooShortError) -> float:
    """Continue a finished run until its production holds ``EXTEND_MARGIN`` times the samples
    ``exc`` asks for (at most ``EXTEND_MAX_FACTOR`` times the requested production)."""
    v, der = dict(meta["lammps_variables"]), meta["derived"]
    nsample, eq = int(v["nsample"]), int(der["equilibrate_steps"])
    last = int(v.get("nsteps_extended", v["nsteps"]))
    requested = int(v["nsteps"]) - eq
    want = eq + math.ceil(EXTEND_MARGIN * exc.n_needed) * nsample
    limit = eq + int(EXTEND_MAX_FACTOR * requested)
    if last >= limit:
        raise RunError(f"{out}: {exc}; the production was already extended to "
                       f"{EXTEND_MAX_FACTOR:g} times the requested one: raise "
                       "collisions_per_particle") from exc
    target = min(max(want, last + nsample), limit)
    v["nsteps"] = target
    wall += run_lammps(out, run.np, v, restart_in=out / "restart.final")
    (out / "traj.h5md").unlink(missing_ok=True)  # rebuilt from every dump part
    meta["lammps_variables"]["nsteps_extended"] = target
    meta["derived"]["production_extended_cpp"] = (target - eq) / der["steps_per_collision_per_particle"]
    atomic_write_json(out / "run.json", meta)
    atomic_write_json(out / "lammps.done.json", {"wall_seconds": wall})
    return wall


def _write_summary(out: Path, run, meta: dict, wall: float) -> dict:
    """Analyse the run (extending it when it is too short for its error bars); write summary."""
    while True:
        try:
            return _summary(out, run, meta, wall)
        except SeriesTooShortError as exc:
            wall = _extend(out, run, meta, wall, exc)


def _summary(out: Path, run, meta: dict, wall: float) -> dict:
    if isinstance(run, VibratedRun):
        from analysis.vibrated import summarize_run
    else:
        from analysis.homogeneous import summarize_run

    summary = summarize_run(out, run, meta["derived"])
    summary.update(key=meta["key"], wall_seconds=wall, provenance=meta["provenance"],
                   analysis_code_hash=provenance.analysis_code_hash())
    atomic_write_json(out / "summary.json", summary)
    return summary
