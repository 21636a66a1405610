"""Nothing is lost: a run killed at any moment, by any signal, resumes to the same numbers.

The kill matrix runs ``granfluct run`` as a user (a process-group leader, as a batch job
is) and kills it

* signals: SIGKILL of the process group (a cluster's time limit, ``scancel``), SIGKILL of
  the granfluct process only, SIGTERM of the granfluct process, SIGKILL of LAMMPS only;
* moments: during equilibration, during production, during the analysis, and during the
  automatic extension of a production too short for its error bars (each run is chosen
  to need one);
* runs: homogeneous DSMC, vibrated DSMC, MD; EDMD (event-driven MD, fix edmd) at each
  moment once, each signal once (its restarts are bit-identical like the DSMC's).

Every case checks that no LAMMPS outlives granfluct (the run's lock is free at once), then
reruns the same command until it succeeds and compares the summary with an uninterrupted
run's: bit-identical for DSMC and EDMD, within the statistical error for MD (whose resume
rebuilds neighbour lists, so its trajectory departs from the uninterrupted one at round-off).
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from workflow import paths, rundir

RUNS = {
    # each: the command line, and the numbers of its summary that must agree
    # seed 2: a realisation whose production is extended once (seed 1's is not, with DSMC
    # steps of 16 samples)
    "dsmc": ["dsmc", "--N", "2000", "--alpha", "0.9", "--thermostat", "gaussian", "--seed", "2",
             "--production", "2500", "--equilibrate", "1500", "--restart-every", "100"],
    "dsmc-vibrated": ["dsmc-vibrated", "--N", "200", "--H", "30", "--alpha", "0.9", "--wall",
                      "thermal", "--seed", "2", "--production", "600", "--equilibrate",
                      "400", "--sample-every", "0.5", "--dump-every", "5", "--restart-every", "20"],
    "md-homogeneous": ["md-homogeneous", "--N", "40", "--alpha", "0.5", "--thermostat", "gaussian",
                       "--density", "0.2", "--overlap", "0.05", "--steps-per-contact", "20",
                       # seed 2: a realisation whose production is extended once (seed 1
                       # needs two since thermostat/gaussian's exact centre-of-mass sums)
                       "--seed", "2", "--production", "600", "--equilibrate", "60",
                       "--restart-every", "6"],
    "edmd-homogeneous": ["edmd-homogeneous", "--N", "400", "--alpha", "0.9", "--thermostat",
                         "gaussian", "--seed", "1", "--production", "1500",
                         "--equilibrate", "800", "--restart-every", "50"],
    "edmd-vibrated": ["edmd-vibrated", "--N", "200", "--H", "30", "--alpha", "0.9", "--wall",
                      "thermal", "--seed", "2", "--production", "600", "--equilibrate",
                      "400", "--sample-every", "0.5", "--dump-every", "5", "--restart-every", "20"],
}
SIGNALS = ("group-kill", "parent-kill", "parent-term", "lammps-kill")
MOMENTS = ("equilibration", "production", "analysis", "extension")
POLL = 0.002


def granfluct(args, out: Path, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "granfluct", "run", *args, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=paths.lammps_environment(), start_new_session=True, **kw)


def finish(args, out: Path, tries: int = 4) -> dict:
    """Rerun the command until it succeeds; the summary."""
    for _ in range(tries):
        proc = granfluct(args, out)
        _, err = proc.communicate(timeout=300)
        assert "Traceback" not in err, err
        if proc.returncode == 0:
            return json.loads((out / rundir.SUMMARY).read_text())
    raise AssertionError(f"no success after {tries} reruns: {err}")


@pytest.fixture(scope="module")
def references(tmp_path_factory):
    """Uninterrupted runs, once per kind (made on demand)."""
    cache = {}

    def get(kind):
        if kind not in cache:
            out = tmp_path_factory.mktemp("ref") / kind
            cache[kind] = finish(RUNS[kind], out, tries=1)
            assert cache[kind]["launches"] == 2, "the reference run must extend its production"
        return cache[kind]
    return get


def _lammps_pid(out: Path) -> int | None:
    try:
        m = re.search(r"LAMMPS pid (\d+)", (out / rundir.LOCK).read_text())
    except FileNotFoundError:
        return None
    return int(m.group(1)) if m else None


def _meta(out: Path) -> dict | None:
    try:
        return json.loads((out / rundir.RUN_JSON).read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def _at(moment: str, out: Path) -> bool:
    """Is the run in ``moment`` now (and far enough in it for a kill to cost something)?"""
    meta = _meta(out)
    if meta is None:
        return False
    v, eq = meta["lammps_variables"], meta["derived"]["equilibrate_steps"]
    extended = "nsteps_extended" in v
    try:
        last = rundir.series_last_step(out / rundir.SERIES) or 0
    except Exception:
        return False
    running = _lammps_pid(out) is not None
    if moment == "equilibration":
        return running and not extended and 0.2 * eq < last < 0.8 * eq
    if moment == "production":
        prod = v["nsteps"] - eq
        return running and not extended and eq + 0.2 * prod < last < eq + 0.8 * prod
    if moment == "analysis":
        return ((out / rundir.DONE).exists() and not (out / rundir.SUMMARY).exists()
                and not running)
    return running and extended and last > v["nsteps"]


def _kill(how: str, proc: subprocess.Popen, out: Path) -> None:
    if how == "group-kill":
        os.killpg(proc.pid, signal.SIGKILL)
    elif how == "parent-kill":
        os.kill(proc.pid, signal.SIGKILL)
    elif how == "parent-term":
        os.kill(proc.pid, signal.SIGTERM)
    else:
        os.kill(_lammps_pid(out), signal.SIGKILL)


def _interrupt(kind: str, moment: str, how: str, out: Path) -> str:
    """Start the run, kill it at ``moment``; returns its stderr.  Fails if the moment passed
    without being seen (the run is then rerun from scratch by the caller)."""
    proc = granfluct(RUNS[kind], out)
    t0 = time.monotonic()
    while not _at(moment, out):
        if proc.poll() is not None:
            raise MomentMissed(f"{kind}: the run ended before the {moment} was seen")
        if time.monotonic() - t0 > 120:
            proc.kill()
            raise AssertionError(f"{kind}: no {moment} within 120 s")
        time.sleep(POLL)
    lammps = _lammps_pid(out)
    _kill(how, proc, out)
    _, err = proc.communicate(timeout=60)
    # nothing of the run lives on: LAMMPS died with granfluct (or was the one killed)
    t1 = time.monotonic()
    while rundir.lock_holder(out) is not None:
        assert time.monotonic() - t1 < 5, f"the lock is still held: {rundir.lock_holder(out)}"
        time.sleep(0.01)
    if lammps is not None:
        with pytest.raises(ProcessLookupError):
            for _ in range(500):
                os.kill(lammps, 0)
                time.sleep(0.01)
    assert "Traceback" not in err, err
    if how == "parent-term":
        assert proc.returncode == 128 + signal.SIGTERM and "interrupted by SIGTERM" in err, err
    if how == "lammps-kill":
        assert proc.returncode == 1 and "killed by SIGKILL" in err, err
    return err


class MomentMissed(Exception):
    pass


#: the kinds that get the reduced matrix (each moment once, each signal once)
REDUCED = ("edmd-homogeneous", "edmd-vibrated")
CASES = [(k, m, s) for k in RUNS if k not in REDUCED for m in MOMENTS for s in SIGNALS
         if not (s == "lammps-kill" and m == "analysis")]  # no LAMMPS runs during the analysis
CASES += [(k, m, s) for k in REDUCED for m, s in zip(MOMENTS, SIGNALS)]


@pytest.mark.slow  # the kill matrix: 53 runs killed and resumed (make test-all)
@pytest.mark.parametrize("kind, moment, how", CASES)
def test_kill_at_any_moment_resumes_to_the_same_numbers(kind, moment, how, tmp_path, references):
    ref = references(kind)
    for attempt in range(3):
        out = tmp_path / f"run{attempt}"
        try:
            _interrupt(kind, moment, how, out)
            break
        except MomentMissed:
            continue
    else:
        pytest.fail(f"{kind}: the {moment} was never caught in 3 attempts")
    got = finish(RUNS[kind], out)
    if moment != "analysis":  # it was interrupted, and resumed
        assert got["launches"] > ref["launches"]
    if kind == "md-homogeneous":
        for k in ("sigma_E2", "mean_E"):
            err = np.hypot(got[k + "_err"], ref[k + "_err"])
            assert abs(got[k] - ref[k]) < 4 * err, (k, got[k], ref[k], err)
        return
    for k in ("sigma_E2", "sigma_E2_err", "N_f", "T_E", "mean_E", "tau_int", "n_samples",
              "collisions", "cell_crossings", "wall_collisions"):
        assert got.get(k) == ref.get(k), k
    if kind.endswith("-vibrated"):
        assert got["fit"] == ref["fit"]
        assert got["profile"] == ref["profile"]
    else:
        assert got["a2"] == ref["a2"]


def test_sigterm_stops_every_run_of_a_sweep_and_the_sweep_resumes(tmp_path):
    """SIGTERM to ``granfluct sweep`` with two runs under way: both LAMMPS stop at once, the
    command exits 128 + 15 with one line, and the same command finishes both runs."""
    cfg = tmp_path / "sweep.toml"
    cfg.write_text('[base]\nmethod = "dsmc"\nN = 2000\nalpha = 0.9\nthermostat = "gaussian"\n'
                   'production = 2500.0\nequilibrate = 1500.0\nrestart_every = 100.0\n'
                   '[grid]\nseed = [1, 2]\n')
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "granfluct", "sweep", "--config", str(cfg), "--out", str(out),
           "--jobs", "2"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=paths.lammps_environment(), start_new_session=True)
    t0 = time.monotonic()
    while len([d for d in out.glob("*") if d.is_dir() and _lammps_pid(d)]) < 2:
        assert proc.poll() is None and time.monotonic() - t0 < 120
        time.sleep(POLL)
    dirs = [d for d in out.glob("*") if d.is_dir()]
    pids = [_lammps_pid(d) for d in dirs]
    os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM and "Traceback" not in err, err
    assert "granfluct: interrupted by SIGTERM" in err
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert all(rundir.lock_holder(d) is None for d in dirs)
    done = subprocess.run(cmd, capture_output=True, text=True, env=paths.lammps_environment(),
                          timeout=300)
    assert done.returncode == 0, done.stderr
    for d in dirs:
        assert json.loads((d / rundir.SUMMARY).read_text())["launches"] >= 2  # stopped, resumed
