"""`granfluct run dsmc-vibrated` with fix dsmc's grid on several MPI ranks (the grid seen
from the workflow): the same numbers on 1 and 2 ranks, a run resumed on another rank count, the
grid's temperature profile against the slabs', and the bad inputs of the grid and of np.

Real LAMMPS on small systems.  The runs start from the rank-independent initial state of
workflow/initial_state.py; fix dsmc's grid makes the trajectory rank-independent bit for
bit, so the summaries are compared value by value, exactly (execution details aside: the
provenance, wall times, launches, the integrity record and params.np).
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import granfluct
from workflow import initial_state, paths, rundir
from workflow.schema import CELL_SHAPES, DEFAULT_CELL_SHAPE, ParameterError, VibratedParameters

from test_interruptions import finish, granfluct as start_granfluct

#: a small grid run: N = 200 in H = 15 (2.1 mean free paths) x L = 267, 2 x 32 cells at the
#: default cell_size; the production is extended once (a second launch, from restart.final)
GRID = ["dsmc-vibrated", "--N", "200", "--H", "15", "--alpha", "0.9", "--wall", "thermal",
        "--seed", "2", "--production", "500", "--equilibrate", "50",
        "--sample-every", "0.5", "--dump-every", "5", "--cell-shape", "grid"]

#: what a summary records about how it was computed, not what it computed (repairs: the
#: dump parts a kill cut, sealed)
EXECUTION = ("provenance", "wall_seconds", "launches", "integrity", "repairs")


def numbers(summary: dict) -> dict:
    """A summary without its execution details (and without params.np)."""
    out = {k: v for k, v in summary.items() if k not in EXECUTION}
    out["params"] = {k: v for k, v in summary["params"].items() if k != "np"}
    return out


def assert_same_numbers(got: dict, want: dict) -> None:
    """Every value of the two summaries equal, floats bit for bit (NaN: null in JSON)."""
    a, b = numbers(got), numbers(want)
    assert sorted(a) == sorted(b)
    for k in a:
        assert a[k] == b[k], k
    assert isinstance(a["sigma_E2"], float) and a["profile"]["T"]


def cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "granfluct", *args], capture_output=True,
                          text=True, env=paths.lammps_environment(), timeout=timeout)


@pytest.fixture(scope="module")
def one_rank(tmp_path_factory) -> dict:
    """The grid run on one rank, uninterrupted: its summary."""
    out = tmp_path_factory.mktemp("np1") / "run"
    proc = cli("run", *GRID, "--np", "1", "--out", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads((out / rundir.SUMMARY).read_text())


def launch_ranks(out: Path) -> list[int]:
    return [rec["mpi_ranks"] for rec in json.loads((out / rundir.RUN_JSON).read_text())["launches"]]


def test_grid_run_on_two_ranks_gives_the_numbers_of_one(one_rank, tmp_path):
    """--np 2 (processors 1 2 1: the 32 cells along y cut in two): the same key and the same
    summary as --np 1, every value; each launch on 2 ranks."""
    out = tmp_path / "np2"
    proc = cli("run", *GRID, "--np", "2", "--out", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    two = json.loads((out / rundir.SUMMARY).read_text())
    assert two["derived"]["cells"] == "2 32" and two["derived"]["cell_shape"] == "grid"
    assert two["key"] == one_rank["key"]
    assert_same_numbers(two, one_rank)
    assert two["launches"] == one_rank["launches"] == 2  # the production was extended
    assert launch_ranks(out) == [2, 2] and two["provenance"]["mpi_ranks"] == 2
    assert "1 by 2 by 1 MPI processor grid" in (out / rundir.LOG).read_text()
    assert (out / rundir.INITIAL_STATE).exists()
    # the excluded-volume check of this dilute gas (n sigma^2 = 0.05): no warning
    pk = two["packing"]
    assert 0 < pk["max_count"] <= pk["bound"] and pk["frames_beyond"] == 0.0
    assert pk["phi_max_profile"] < 0.2 and "warnings" not in two
    assert "warning" not in proc.stderr


def test_run_killed_on_one_rank_resumes_on_two_to_the_same_numbers(one_rank, tmp_path):
    """The grid run on one rank, killed (SIGKILL of its process group) in the production,
    then resumed by the same command with --np 2: the numbers of the uninterrupted run."""
    out = tmp_path / "run"
    args = GRID + ["--np", "1"]
    proc = start_granfluct(args, out)
    t0 = time.monotonic()
    while True:  # the production under way, LAMMPS running, a restart file written
        assert proc.poll() is None, "the run ended before it was killed"
        assert time.monotonic() - t0 < 120
        try:
            meta = json.loads((out / rundir.RUN_JSON).read_text())
            eq, nsteps = meta["derived"]["equilibrate_steps"], meta["lammps_variables"]["nsteps"]
            last = rundir.series_last_step(out / rundir.SERIES) or 0
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            time.sleep(0.002)
            continue
        if (eq + 0.3 * (nsteps - eq) < last < eq + 0.8 * (nsteps - eq)
                and rundir.lock_holder(out) and "LAMMPS pid" in rundir.lock_holder(out)):
            break
        time.sleep(0.002)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=60)
    assert not (out / rundir.SUMMARY).exists() and rundir.restart_candidates(out)
    got = finish(GRID + ["--np", "2"], out)
    assert got["key"] == one_rank["key"]
    assert_same_numbers(got, one_rank)
    ranks = launch_ranks(out)
    assert ranks[0] == 1 and ranks[1:] == [2] * (len(ranks) - 1) and len(ranks) >= 3, ranks
    assert got["provenance"]["mpi_ranks"] == 1  # the first launch's; each launch has its own


def test_grid_and_slab_temperature_profiles_agree(tmp_path):
    """A vibrated gas of N = 260, alpha = 0.8, H = 4.3 mean free paths (T falls by half
    across it), L = 0.67 lambda: T(x) of the workflow's profile analysis (10 bins) with 13
    slabs (20 atoms each) and with a 13 x 2 grid (10 each), independent seeds, agree in
    every bin: |difference| below the two-sided Student-t quantile of a family-wise false
    alarm probability of 1e-3 over the bins (Bonferroni: 1e-3/10 per bin), with the
    degrees of freedom of the blocked jackknife (blocks - 1), in units of the combined
    error.  The errors resolve 5 % of T in every bin."""
    from scipy import stats

    common = dict(N=260, H=1085.0, density=0.0014, alpha=0.8, wall="thermal",
                  production=2500.0, equilibrate=100.0, sample_every=0.5,
                  dump_every=10.0)
    third = 1.0 / 3.0
    granfluct.run("dsmc-vibrated", tmp_path / "grid", seed=3, cell_shape="grid",
                  cell_size=third, **common)
    granfluct.run("dsmc-vibrated", tmp_path / "slab", seed=4, cell_shape="slab",
                  cell_width=third, **common)
    grid, slab = (json.loads((tmp_path / name / rundir.SUMMARY).read_text())
                  for name in ("grid", "slab"))
    dg, ds = grid["derived"], slab["derived"]
    assert (dg["cells_x"], dg["cells_y"], ds["cells_x"], ds["cells_y"]) == (13, 2, 13, 1)
    pg, ps = grid["profile"], slab["profile"]
    Tg, Ts = np.asarray(pg["T"]), np.asarray(ps["T"])
    err = np.hypot(pg["T_err"], ps["T_err"])
    assert len(Tg) == len(Ts) == 10
    assert Tg[-1] < 0.7 * Tg[0] and Ts[-1] < 0.7 * Ts[0], (Tg, Ts)  # a gradient
    assert np.all(err < 0.05 * Ts), (err, Ts)
    dof = min(pg["n_blocks"], ps["n_blocks"]) - 1
    threshold = stats.t.ppf(1.0 - 1e-3 / (2 * len(Tg)), dof)
    z = (Tg - Ts) / err
    assert np.all(np.abs(z) < threshold), (z, threshold, Tg, Ts)
    # the energy balance of the series: what the wall injected less what the collisions
    # dissipated (fix dsmc vector 1) is the change of the kinetic energy, row by row (the
    # far wall is elastic); the production's pair collisions are counted (vector 2)
    for name in ("grid", "slab"):
        run = granfluct.open_run(tmp_path / name)
        series = run.series()
        E, inj, diss = series["E"], series["energy_injected"], series["energy_dissipated"]
        np.testing.assert_allclose(E - E[0], inj - diss, rtol=0,
                                   atol=1e-9 * (E[0] + diss[-1]))
        c = series["collisions"][series.production]
        assert run.summary.production_collisions_per_particle == 2 * (c[-1] - c[0]) / run.params.N
        assert run.summary.collisions == series["collisions"][-1] > 0


# ---------------------------------------------------------------------------
# bad input: one line naming the parameter and its value, exit 2, nothing written

BAD = [
    pytest.param(["dsmc", "--N", "100", "--alpha", "0.5", "--thermostat", "gaussian",
                  "--seed", "1", "--production", "1000", "--np", "2"],
                 ["np=2 is invalid", "1 for dsmc", "one cell on one rank",
                  "mpirun -np P granfluct sweep"], id="np-homogeneous-dsmc"),
    pytest.param(GRID + ["--cell-size", "0.2"],
                 ["cell_size=0.2 is invalid", "11 x 176 = 1936 cells for N = 200 atoms",
                  "a cell grid finer than the atoms can fill", "<= cell_size <= 10"],
                 id="cell-size-too-fine"),
    pytest.param(GRID + ["--np", "3"],
                 ["np=3 is invalid", "a divisor of NY = 32", "np = 1, 2, 4, 8, 16, 32"],
                 id="np-not-dividing-NY"),
    pytest.param(GRID + ["--cell-width", "0.2"],
                 ["cell_width=0.2 is invalid", "unset", "cell_shape slab"],
                 id="cell-width-of-a-grid"),
    pytest.param([a for a in GRID if a != "grid" and a != "--cell-shape"]
                 + ["--cell-shape", "slab", "--cell-size", "2"],
                 ["cell_size=2 is invalid", "unset", "cell_shape grid"], id="cell-size-of-slabs"),
]


@pytest.mark.parametrize("argv, expect", BAD)
def test_bad_input_is_one_line_and_writes_nothing(argv, expect, tmp_path):
    out = tmp_path / "out"
    proc = cli("run", *argv, "--out", str(out), timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("granfluct: error: "), proc.stderr
    for text in expect:
        assert text in lines[0], (text, lines[0])
    assert not out.exists()


# ---------------------------------------------------------------------------
# the parts, without LAMMPS

def test_the_default_cell_shape_is_the_constant():
    """The one test that reads the default: an unset cell_shape of dsmc-vibrated is
    DEFAULT_CELL_SHAPE, resolved in the parameters (run.json records it, so that a run made
    before a change of the default reads back as what it was); md and edmd leave it unset,
    and their run.json reads back."""
    base = dict(N=200, H=15.0, alpha=0.9, wall="thermal", seed=2, production=500.0)
    run = VibratedParameters(method="dsmc-vibrated", **base)
    assert DEFAULT_CELL_SHAPE in CELL_SHAPES and run.cell_shape == DEFAULT_CELL_SHAPE
    stored = json.loads(json.dumps(run.as_dict()))
    assert stored["cell_shape"] == DEFAULT_CELL_SHAPE
    assert VibratedParameters.from_mapping(stored).key("v") == run.key("v")
    for method in ("md-vibrated", "edmd-vibrated"):
        other = VibratedParameters(method=method, **base)
        assert other.cell_shape is None and "cell_shape" not in other.identity()
        assert VibratedParameters.from_mapping(json.loads(json.dumps(other.as_dict()))) == other


@pytest.mark.parametrize("H, L_cells, want", [
    (15.0, 37.7, (2, 32)),    # NY >= 32: a multiple of 16
    (15.0, 31.4, (2, 28)),    # 8 <= NY < 32: a multiple of 4
    (15.0, 7.4, (2, 7)),      # NY < 8: as rounded
    (1.0, 0.3, (1, 1)),       # at least one cell each way
])
def test_grid_cells(H, L_cells, want):
    from workflow.schema import grid_cells

    lam = 7.0710678118654755
    assert grid_cells(H, L_cells * lam, lam) == want


def test_np_is_no_part_of_the_key_of_dsmc_vibrated_only():
    def key(method, np_, **kw):
        return VibratedParameters(method=method, N=200, H=15.0, alpha=0.9, wall="thermal", seed=2,
                                  production=500.0, np=np_, **kw).key("v")
    assert key("dsmc-vibrated", 1, cell_shape="grid") == key("dsmc-vibrated", 2, cell_shape="grid")
    assert key("dsmc-vibrated", 1, cell_shape="grid") != key("dsmc-vibrated", 1, cell_shape="slab")
    assert key("md-vibrated", 1) != key("md-vibrated", 2)


def test_initial_state_file(tmp_path):
    """The data file: N atoms, ids 1..N, in the inner region and the box, zero momentum,
    temperature T0, every double read back exactly, the same bytes for the same seed."""
    v = dict(N=300, H=30.0, L=200.0, xlo=-0.25, T0=2.5, seed=7)
    path = initial_state.write(tmp_path / rundir.INITIAL_STATE, v)
    text = path.read_text()
    assert initial_state.write(tmp_path / "again.data", v).read_text() == text
    assert "300 atoms" in text and "-0.25 30 xlo xhi" in text and "0 200 ylo yhi" in text
    atoms = text.split("Atoms # atomic\n\n")[1].split("\n\nVelocities")[0].splitlines()
    vel = text.split("Velocities\n\n")[1].splitlines()
    a = np.array([[float(w) for w in ln.split()] for ln in atoms])
    u = np.array([[float(w) for w in ln.split()] for ln in vel])
    assert list(a[:, 0]) == list(range(1, 301)) == list(u[:, 0])
    assert np.all((a[:, 2] >= 0.6) & (a[:, 2] <= 29.4) & (a[:, 3] >= 0) & (a[:, 3] < 200))
    pos, velocities = initial_state.make_state(300, 30.0, 200.0, 2.5, 7)
    assert np.array_equal(a[:, 2:4], pos) and np.array_equal(u[:, 1:3], velocities)
    assert np.all(a[:, 4] == 0) and np.all(u[:, 3] == 0)
    assert np.allclose(velocities.sum(axis=0), 0, atol=1e-12)
    assert math.isclose(float(np.sum(velocities**2)) / (2 * 299), 2.5, rel_tol=1e-14)
    assert not np.array_equal(initial_state.make_state(300, 30.0, 200.0, 2.5, 8)[0], pos)


def test_bad_cell_parameters_in_the_schema():
    base = dict(method="dsmc-vibrated", N=200, H=15.0, alpha=0.9, wall="thermal", seed=2,
                production=500.0)
    for kw, text in [({"cell_shape": "hex"}, "cell_shape='hex' is invalid: valid range is grid | slab"),
                     ({"cell_shape": "grid", "cell_size": 0.01}, "cell_size=0.01 is invalid: "
                      "valid range is 0.05 <= cell_size <= 10"),
                     ({"cell_shape": "grid", "cell_size": 20}, "cell_size=20"),
                     ({"method": "md-vibrated", "cell_shape": "slab"}, "cell_shape='slab' is "
                      "invalid: valid range is unset"),
                     ({"method": "edmd-vibrated", "np": 2}, "np=2 is invalid: valid range is 1 "
                      "for edmd-vibrated")]:
        with pytest.raises(ParameterError, match=text.replace("(", r"\(")):
            VibratedParameters(**dict(base, **kw))
    # the bound a too-fine grid's message gives is valid as typed, and just so
    with pytest.raises(ParameterError) as exc:
        VibratedParameters(**dict(base, cell_shape="grid", cell_size=0.2))
    finest = float(str(exc.value).split("valid range is ")[1].split(" <=")[0])
    VibratedParameters(**dict(base, cell_shape="grid", cell_size=finest))
    below = finest - 10.0 ** (math.floor(math.log10(finest)) - 3)  # the 4-digit one below
    with pytest.raises(ParameterError, match="a cell grid finer than the atoms can fill"):
        VibratedParameters(**dict(base, cell_shape="grid", cell_size=below))
