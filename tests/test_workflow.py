"""The workflow end to end on small real runs: validation, run directories, cache, resume."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import keep_series_rows
from analysis import seriesfile, theory
from analysis.homogeneous import load_series
from workflow.runner import RunError, run_system
from workflow.schema import HomogeneousParameters, ParameterError
from workflow.sweep import expand_grid, run_dir, run_sweep


def small(**kw):
    base = dict(method="dsmc", N=50, alpha=0.5, thermostat="stochastic", seed=3,
                production=400, sample_every=0.5)
    base.update(kw)
    return HomogeneousParameters(**base)


@pytest.mark.parametrize("kw, name", [
    ({"alpha": 1.2}, "alpha=1.2"), ({"alpha": 0.0}, "alpha=0.0"), ({"N": 1}, "N=1"),
    ({"thermostat": "andersen"}, "thermostat='andersen'"), ({"xi2": -1.0}, "xi2=-1.0"),
    ({"gamma": 0.1}, "gamma=0.1"), ({"seed": 0}, "seed=0"), ({"d": 4}, "d=4"),
    ({"np": 2}, "np=2"), ({"density": -0.1}, "density=-0.1"),
    ({"production": 0}, "production=0"),
    ({"sample_every": 100.0}, "sample_every=100.0"),
    ({"method": "md-homogeneous", "d": 3}, "d=3"),
    ({"method": "md-homogeneous", "density": 0.5}, "density=0.5"),
])
def test_bad_parameters_named(kw, name):
    with pytest.raises(ParameterError, match=name.replace("(", r"\(")):
        small(**kw)


def test_cli_rejects_bad_input_before_running(tmp_path):
    out = tmp_path / "never"
    proc = subprocess.run([sys.executable, "-m", "granfluct", "run", "dsmc", "--N", "100",
                           "--alpha", "1.5", "--thermostat", "stochastic", "--seed", "1",
                           "--production", "100", "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "alpha=1.5" in proc.stderr and "0.0 < alpha < 1.0" in proc.stderr
    assert not out.exists()


def test_cli_theory_prints_brey_variants():
    proc = subprocess.run([sys.executable, "-m", "granfluct", "theory", "sigma_E2",
                           "--thermostat", "gaussian", "--alpha", "0.5", "--d", "2"],
                          capture_output=True, text=True, check=True)
    assert "1.511601" in proc.stdout and "1.588156" in proc.stdout


def test_run_directory_contents_and_reuse(tmp_path):
    run = small()
    out = tmp_path / "r"
    s = run_system(run, out)
    for f in ("run.json", "in.lammps", "command.txt", "log.lammps", "series.dat", "summary.json"):
        assert (out / f).is_file(), f
    for k in ("sigma_E2", "sigma_E2_err", "N_f", "T_E", "mean_E", "a2", "a2_err", "tau_int",
              "n_samples", "collisions", "wall_seconds"):
        assert k in s, k
    assert s["collisions"] > 0.9 * run.N * (run.production + run.equilibration) / 2
    assert s["candidates"] > s["collisions"] and 0 <= s["majorant_violations"] <= 1e-4 * s["candidates"]
    meta = json.loads((out / "run.json").read_text())
    assert meta["provenance"]["lammps_version"].startswith("22 Jul 2025")
    assert meta["params"]["seed"] == 3
    # a second call reuses the finished run (no LAMMPS)
    mtime = (out / "series.dat").stat().st_mtime_ns
    s2 = run_system(run, out)
    assert s2["sigma_E2"] == s["sigma_E2"] and (out / "series.dat").stat().st_mtime_ns == mtime
    # another parameter set may not overwrite this directory
    with pytest.raises(ParameterError, match="different run"):
        run_system(small(seed=4), out)


def test_resume_after_interruption_gives_the_same_numbers(tmp_path):
    """A run stopped after a restart file resumes from it and ends on the same trajectory.

    The interrupted state is made by hand: no summary, no final restart, only the
    older rolling restart file, and a series that runs past it (as LAMMPS flushes
    every row); the rows after the restart step are superseded by the continuation.
    """
    run = small(restart_every=100)
    ref = run_system(run, tmp_path / "ref")
    ref_series = load_series(tmp_path / "ref" / "series.dat")
    # fake an interruption: keep restart files and a series truncated mid-way, no summary
    out = tmp_path / "cut"
    run_system(run, out)
    (out / "summary.json").unlink()
    (out / "restart.final").unlink()
    (out / "lammps.done.json").unlink()
    newer = max((out / "restart.1", out / "restart.2"), key=lambda f: f.stat().st_mtime)
    newer.unlink()      # keep the older rolling restart: more rows to supersede
    resumed = run_system(run, out)
    assert any(p.name.startswith("log.resume") for p in out.iterdir())
    np.testing.assert_array_equal(load_series(out / "series.dat"), ref_series)
    assert resumed["sigma_E2"] == ref["sigma_E2"]
    # a series with a hole (rows lost before the restart step) is an error, not a silent gap
    start, _, ncol = seriesfile.binary_layout(out / "series.dat")  # the DSMC's: binary
    raw, row = (out / "series.dat").read_bytes(), 8 * ncol
    (out / "series.dat").write_bytes(raw[:start + 100 * row] + raw[start + 200 * row:])
    with pytest.raises(ValueError, match="gap"):
        load_series(out / "series.dat")


def test_dsmc_plan_samples_inside_the_lammps_steps():
    """The homogeneous DSMC's plan: K = substeps DSMC steps (a sample each) per LAMMPS step,
    a power of 2 (the LAMMPS timestep step_dt = K dt and the fix's dt = step_dt/K exact), at
    most DSMC_STEP_COLLISIONS collisions per LAMMPS step; the last step, restarts and thermo
    lines on LAMMPS steps; the plan's steps and times mean what they meant with K = 1."""
    from workflow import plan

    for N, sample_every in ((100, 0.5), (1000, 0.5), (50, 0.1), (2, 0.5)):
        run = small(N=N, sample_every=sample_every, production=4000)
        the = plan.make_plan(run)
        v, der = the.variables, the.derived
        K = v["substeps"]
        assert K >= 1 and K & (K - 1) == 0, K
        # the largest such power of 2 below the collisions, the restart interval and 1/20 of
        # the run (in samples)
        total = (run.production + run.equilibration) / sample_every
        bound = min(plan.DSMC_STEP_COLLISIONS / (N / 2 * sample_every),
                    run.restart_every_collisions / sample_every, total / 20)
        assert (K <= bound or K == 1) and 2 * K > bound, (K, bound)
        assert v["step_dt"] == K * v["dt"] and v["step_dt"] / K == v["dt"] == der.dt
        assert v["nsample"] == 1 and der.sample_dt == der.dt
        for k in ("nsteps", "nrestart", "nthermo"):
            assert v[k] % K == 0 and v[k] >= K, (k, v[k], K)
    assert plan.make_plan(small(N=100, production=4000)).variables["substeps"] == 256
    # the Gaussian thermostat: DSMC steps of GAUSSIAN_SAMPLES samples, whole in a LAMMPS step
    for N in (100, 20000):
        v = plan.make_plan(small(N=N, thermostat="gaussian",
                                    production=4000)).variables
        M, K = v["samples"], v["substeps"]
        assert M == plan.GAUSSIAN_SAMPLES == 16 and K % M == 0 and K & (K - 1) == 0, (M, K)
        assert (K == 256) if N == 100 else (K == M)
        assert plan.make_plan(small(N=N, production=4000)).variables["samples"] == 1


@pytest.mark.parametrize("thermostat, K_one", [("stochastic", 1), ("gaussian", 16)])
def test_dsmc_run_gives_the_same_series_whatever_its_substeps(tmp_path, monkeypatch,
                                                              thermostat, K_one):
    """`granfluct run dsmc` with its planned substeps (32 samples per LAMMPS step here) and
    with the fewest (one DSMC step per LAMMPS step: one sample, or the Gaussian thermostat's
    GAUSSIAN_SAMPLES): the same rows, bit for bit (the longer run only has the rows of its
    last LAMMPS steps beyond: each rounds its end, and that of an extension, up to its own
    LAMMPS step)."""
    from workflow import plan

    run = small(thermostat=thermostat)
    run_system(run, tmp_path / "sub")
    monkeypatch.setattr(plan, "DSMC_STEP_COLLISIONS", 1.0)
    run_system(run, tmp_path / "one")
    K = [json.loads((tmp_path / d / "run.json").read_text())["lammps_variables"]["substeps"]
         for d in ("sub", "one")]
    assert K == [32, K_one]
    sub, one = (load_series(tmp_path / d / "series.dat") for d in ("sub", "one"))
    n = min(len(sub), len(one))
    planned = min(json.loads((tmp_path / d / "run.json").read_text())["lammps_variables"]["nsteps"]
                  for d in ("sub", "one"))
    assert n > planned
    np.testing.assert_array_equal(sub[:n], one[:n])


def test_sweep_parallel_and_cached(tmp_path):
    runs = expand_grid({"method": "dsmc", "N": 40, "thermostat": "gaussian", "seed": 1,
                        "production": 6000.0, "sample_every": 1.0},
                       {"alpha": [0.5, 0.8], "seed": [1, 2]})
    assert len(runs) == 4
    first = run_sweep(runs, tmp_path, jobs=2, progress=None)
    again = run_sweep(runs, tmp_path, jobs=2, progress=None)
    assert [s["sigma_E2"] for s in first] == [s["sigma_E2"] for s in again]
    assert len({run_dir(tmp_path, r) for r in runs}) == 4
    with pytest.raises(ParameterError, match="sweep over"):
        expand_grid({}, {"colour": [1]})


def test_sweep_starts_the_longest_runs_first(tmp_path, monkeypatch):
    """A sweep submits its runs in decreasing estimated cost (workflow.checks.estimated_seconds)
    and returns the summaries in the order of the runs given."""
    import workflow.sweep as sweep
    from workflow.checks import estimated_seconds
    from workflow.plan import make_plan

    runs = expand_grid({"method": "dsmc", "thermostat": "gaussian", "alpha": 0.5, "seed": 1,
                        "production": 6000.0, "sample_every": 1.0},
                       {"N": [40, 400, 100]})
    started = []

    def fake(run, out, plan):
        started.append(run.N)
        return {"sigma_E2": float(run.N), "sigma_E2_err": 0.0, "N_f": 0.0, "N_f_err": 0.0,
                "wall_seconds": 0.0}
    monkeypatch.setattr(sweep, "run_system", fake)
    got = run_sweep(runs, tmp_path, jobs=1, progress=None)
    assert started == [400, 100, 40]
    assert [s["sigma_E2"] for s in got] == [40.0, 400.0, 100.0]
    costs = [estimated_seconds(r, make_plan(r)) for r in runs]
    assert costs[1] > costs[2] > costs[0] > 0
    # soft MD costs more per collision than DSMC
    md = HomogeneousParameters(method="md-homogeneous", N=100, alpha=0.5, thermostat="gaussian",
                               seed=1, production=6000.0, sample_every=1.0)
    assert estimated_seconds(md, make_plan(md)) > 100 * costs[2]


@pytest.mark.parametrize("d, production", [(2, 30000), (3, 30000)])
def test_dsmc_gaussian_sigma2_against_brey(tmp_path, d, production):
    """DSMC, Gaussian thermostat, alpha = 0.5, N = 100: sigma_E^2 against Brey et al.

    Theory: eq. (eq:sigmaegauss) with the corrected a2 (correction C4, docs/theory.md), in the
    normalisation of eq. (eq:sigmae) ((2/d)^2 times the printed expression, which
    matters for d = 3), times N/(N-1) (centre-of-mass frame); tolerance three standard
    errors of the run.  In d = 3 the printed normalisation (2.28) is excluded.
    """
    run = HomogeneousParameters(method="dsmc", N=100, alpha=0.5, thermostat="gaussian", seed=7, d=d,
                                production=production, sample_every=0.5)
    s = run_system(run, tmp_path / "brey")
    expected = theory.sigma_E2_brey(0.5, d) * theory.cm_frame_factor(100)
    assert s["sigma_E2_err"] < 0.03
    assert abs(s["sigma_E2"] - expected) < 3 * s["sigma_E2_err"], (s["sigma_E2"], expected)
    if d == 3:
        printed = theory.sigma_E2_brey(0.5, d, normalisation="printed") * theory.cm_frame_factor(100)
        assert abs(s["sigma_E2"] - printed) > 10 * s["sigma_E2_err"]
    # and the a2 of the corrected Montanero-Santos closure within 5 % + 3 errors
    assert abs(s["a2"] - theory.a2_gaussian(0.5, d)) < 0.05 * s["a2"] + 3 * s["a2_err"]


def test_dsmc_stochastic_a2_against_van_noije_ernst(tmp_path):
    """DSMC, white noise, alpha = 0.5, N = 100: a2 against van Noije & Ernst (first Sonine
    approximation) within 3 % of it (the approximation's accuracy here: the mean of 24 seeds,
    `granfluct study replicas` (docs/validation/error-bars.md), lies 1.0 +- 0.4 % below it)
    plus 3 standard errors.

    This catches the bias of the thinning fixed at stop 3 (a candidate tested against the
    majorant raised by its own kicks): the fast atoms collided too rarely and a2 came out
    6.5 % high (0.0384 +- 0.0003 in this run), which exceeds the tolerance by 2 errors.
    """
    run = HomogeneousParameters(method="dsmc", N=100, alpha=0.5, thermostat="stochastic", seed=7,
                                production=200000)
    s = run_system(run, tmp_path / "a2")
    expected = theory.a2_stochastic(0.5, 2)
    assert s["a2_err"] < 0.0004
    assert abs(s["a2"] - expected) < 0.03 * expected + 3 * s["a2_err"], (s["a2"], expected)


def test_run_from_toml_config_with_override(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text('[run]\nmethod = "dsmc"\nN = 40\nalpha = 0.6\nthermostat = "gaussian"\n'
                   'seed = 5\nproduction = 2000.0\n')
    out = tmp_path / "cfg"
    proc = subprocess.run([sys.executable, "-m", "granfluct", "run", "--config", str(cfg),
                           "--seed", "6", "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    meta = json.loads((out / "run.json").read_text())
    assert meta["params"]["alpha"] == 0.6 and meta["params"]["seed"] == 6
    bad = tmp_path / "bad.toml"
    bad.write_text('[run]\nmethod = "dsmc"\nN = 40\ncolour = 3\n')
    proc = subprocess.run([sys.executable, "-m", "granfluct", "run", "--config", str(bad),
                           "--out", str(tmp_path / "never")], capture_output=True, text=True)
    assert proc.returncode == 2 and "colour" in proc.stderr


def test_finished_simulation_is_not_rerun_for_a_missing_summary(tmp_path):
    """LAMMPS finished but the analysis did not: the next call only analyses."""
    run = small()
    out = tmp_path / "r"
    first = run_system(run, out)
    (out / "summary.json").unlink()
    mtime = (out / "series.dat").stat().st_mtime_ns
    again = run_system(run, out)
    assert (out / "series.dat").stat().st_mtime_ns == mtime
    assert again["sigma_E2"] == first["sigma_E2"]


def test_sweep_under_mpirun_splits_runs_over_ranks(tmp_path, cli_on_two_ranks):
    """mpirun -np 2 granfluct sweep: each rank runs its share; every run directory is complete."""
    cfg = tmp_path / "sweep.toml"
    cfg.write_text('[base]\nmethod = "dsmc"\nthermostat = "gaussian"\nN = 40\nseed = 1\n'
                   'production = 4000.0\nsample_every = 1.0\n'
                   '[grid]\nalpha = [0.5, 0.8]\nseed = [1, 2]\n')
    out = tmp_path / "sweep"
    cli_on_two_ranks("sweep", "--config", str(cfg), "--out", str(out), timeout=300)
    assert len(list(out.glob("*/summary.json"))) == 4
    assert json.loads((out / "sweep.json").read_text())["runs"][0]["params"]["N"] == 40


def test_busy_run_directory_is_refused_and_left_intact(tmp_path):
    """Two processes given one run directory: the second gets a RunError naming the holder and
    writes nothing; once the first is done the directory runs and is then reused."""
    from workflow import paths
    from workflow.rundir import RunLock as run_lock

    run, out = small(), tmp_path / "busy"
    holder = subprocess.Popen([sys.executable, "-c",
                               "import sys, time; from pathlib import Path\n"
                               "from workflow.rundir import RunLock as run_lock\n"
                               "with run_lock(Path(sys.argv[1])):\n"
                               "    print('locked', flush=True); time.sleep(60)\n", str(out)],
                              stdout=subprocess.PIPE, text=True, cwd=paths.REPO_ROOT)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(RunError, match=f"in use by another granfluct process \\(pid {holder.pid} "):
            run_system(run, out)
        assert sorted(p.name for p in out.iterdir()) == [".lock"]
    finally:
        holder.kill()
        holder.wait()
    first = run_system(run, out)
    with run_lock(out):  # a finished run is read without the lock
        assert run_system(run, out)["sigma_E2"] == first["sigma_E2"]


def test_status_reports_every_state(tmp_path, capsys):
    """granfluct status: finished, running (lock held, holder named), simulated (analysis
    pending) and interrupted (with its progress and the restart it resumes from)."""
    from workflow.cli import main
    from workflow.rundir import RunLock as run_lock
    from workflow.status import run_states

    root = tmp_path / "runs"
    for name, seed in (("done", 1), ("busy", 2), ("simulated", 3), ("cut", 4)):
        run_system(small(seed=seed, restart_every=100), root / name)
    for name in ("busy", "simulated", "cut"):
        (root / name / "summary.json").unlink()
    for f in ("lammps.done.json", "restart.final"):
        (root / "cut" / f).unlink()
    series = root / "cut" / "series.dat"
    keep_series_rows(series, len(seriesfile.read_rows(series)) // 2)
    with run_lock(root / "busy"):
        states = {Path(s["dir"]).name: s for s in run_states(root)}
        assert main(["status", str(root)]) == 0
    assert {k: s["state"] for k, s in states.items()} == {
        "done": "finished", "busy": "running", "simulated": "simulated", "cut": "interrupted"}
    assert states["busy"]["detail"].startswith("pid ")
    assert 0.3 < states["cut"]["progress"] < 0.7
    assert states["cut"]["detail"].startswith("resumes from restart.")
    out = capsys.readouterr().out
    assert "4 run(s) under" in out and "1 finished, 1 interrupted, 1 running, 1 simulated" in out
    assert main(["status", str(tmp_path / "nowhere")]) == 2


def test_run_under_mpirun_is_refused_before_anything_runs(tmp_path):
    """mpirun -np 2 granfluct run would start one system twice into one directory: every rank
    stops with the same error, pointing to --np and to sweeps."""
    from workflow import paths

    out = tmp_path / "twice"
    proc = subprocess.run([str(paths.mpirun()), "-np", "2", sys.executable, "-m", "granfluct",
                           "run", "dsmc", "--N", "50", "--alpha", "0.5", "--thermostat",
                           "gaussian", "--seed", "1", "--production", "100",
                           "--out", str(out)], capture_output=True, text=True,
                          env=paths.lammps_environment(), cwd=paths.REPO_ROOT, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.count("started on 2 MPI ranks") == 2 and "--np P" in proc.stderr
    assert not out.exists()


def test_exception_on_one_rank_aborts_every_rank(tmp_path, script_on_two_ranks):
    """Under mpirun an unexpected exception on one rank must not leave the other waiting in a
    collective forever: main() prints it and aborts the job (this hung CI once, when two ranks
    raced on one temporary file)."""
    proc = script_on_two_ranks(
        "import sys\n"
        "from mpi4py import MPI\n"
        "from workflow import cli, sweep\n"
        "def boom(args):\n"
        "    if MPI.COMM_WORLD.Get_rank() == 1:\n"
        "        raise OSError('injected failure on rank 1')\n"
        "    MPI.COMM_WORLD.barrier()\n"
        "    return 0\n"
        "cli.cmd_demo = boom\n"
        "sys.exit(cli.main(['demo', '--out', sys.argv[1]]))\n",
        tmp_path / "fail_on_rank1.py", str(tmp_path / "out"), timeout=90)
    assert proc.returncode != 0
    assert "injected failure on rank 1" in proc.stderr


def test_too_short_run_is_extended_from_its_final_restart(tmp_path):
    """A production too short for 20 blocks of 10 tau_int is continued from restart.final
    (at most 4x the requested length): the series is the prefix-continuation of one
    uninterrupted trajectory, and the extension is recorded.  A run that 4x cannot save
    is an error naming the way out."""
    from workflow.runner import EXTEND_MAX_FACTOR

    run = small(production=150)
    out = tmp_path / "short"
    s = run_system(run, out)
    meta = json.loads((out / "run.json").read_text())
    ext = meta["derived"]["production_extended"]
    assert 150 < ext <= EXTEND_MAX_FACTOR * 150
    assert s["n_samples"] >= 20 * s["block_len"]
    assert any(p.name.startswith("log.resume") for p in out.iterdir())
    # the same trajectory as one run asked for the extended length from the start
    steps = meta["lammps_variables"]["nsteps_extended"]
    direct = small(production=ext)
    ref = run_system(direct, tmp_path / "direct")
    ref_meta = json.loads((tmp_path / "direct" / "run.json").read_text())
    n = min(steps, ref_meta["lammps_variables"]["nsteps"]) // meta["lammps_variables"]["nsample"]
    np.testing.assert_array_equal(load_series(out / "series.dat")[:n],
                                  load_series(tmp_path / "direct" / "series.dat")[:n])
    assert abs(ref["sigma_E2"] - s["sigma_E2"]) < 3 * s["sigma_E2_err"]
    # reused as is on a second call
    assert run_system(run, out)["sigma_E2"] == s["sigma_E2"]
    with pytest.raises(RunError, match="more than 4 times the requested 30: raise "
                                       "production to at least"):
        run_system(small(production=30, equilibrate=20), tmp_path / "hopeless")


def test_a_cached_run_repeats_its_warnings(tmp_path, monkeypatch, capsys):
    """The warnings of a summary (e.g. the packing check's) are printed each time the run is
    asked for, not only when the summary is computed."""
    import workflow.runner as runner

    cached = {"warnings": ["dsmc-vibrated: 6999 disks in one cell of 8.84 x 9.02 sigma^2"]}
    monkeypatch.setattr(runner, "current_summary", lambda out, key: cached)
    for _ in range(2):
        assert runner.run_system(small(), tmp_path / "r") is cached
    err = capsys.readouterr().err.splitlines()
    assert err == [f"granfluct: warning: {cached['warnings'][0]} ({tmp_path / 'r'})"] * 2
