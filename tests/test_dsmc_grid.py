"""fix dsmc with a grid of cells: rank independence, restarts across rank counts,
the Boltzmann collision rate in grid cells, grid against slabs, bad input.

The gas between a thermal wall (xlo) and a hard wall (xhi), periodic in y, streamed by fix
nve, as lammps_inputs/dsmc_vibrated.in.  The initial state is written on one rank and read by
every run: LAMMPS's ``velocity create`` rescales by a double MPI sum, so that its state
depends on the rank count in the last bits; the dynamics itself must not.
Exact identities are checked bit for bit (files compared byte by byte); statistical ones
with a tolerance of five standard errors computed from the runs themselves.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from test_plugin import check_collision_rate_is_boltzmann

# ---------------------------------------------------------------------------
# scripts

def state_script(N=200, H=40.0, L=100.0, d=2, T=1.0, seed=4321):
    """A gas of N atoms in [0, H] x [0, L] (x [0, L] in 3D), written to init.rst."""
    z = "-0.5 0.5" if d == 2 else f"0 {L}"
    return f"""
units lj
dimension {d}
atom_style atomic
atom_modify map array sort 0 0.0
boundary f p p
region box block 0 {H} 0 {L} {z}
create_box 1 box
create_atoms 1 random {N} {seed} box
mass 1 1.0
velocity all create {T} 987 dist gaussian mom yes
write_restart init.rst
"""


def gas_script(restart, cells, nsteps, d=2, alpha=0.9, procs="", nsample=10, mode="file",
               dump="final.dump", write=""):
    """Read ``restart``, drive the gas for ``nsteps``: series.dat every ``nsample`` steps
    (the plugin's outputs), thermo every 100 steps, the final dump (id x y z vx vy vz, %.17g)."""
    twod = "fix twod all enforce2d" if d == 2 else ""
    procs = f"processors {procs}" if procs else ""
    return f"""
{procs}
read_restart {restart}
neighbor 0.0 nsq
neigh_modify every 1000000000 delay 0 check no
comm_modify cutoff 0.0
timestep 0.5
fix stream all nve
fix wall all wall/vibrating xlo thermal 1.0 seed 4
fix top all wall/reflect xhi EDGE
fix gas all dsmc alpha {alpha} cells {cells} seed 17
{twod}
compute lab all peculiar/moments frame lab
fix series all sample/series {nsample} series.dat c_lab[1] c_lab[2] c_lab[3] c_lab[5] c_lab[6] &
    f_wall f_wall[1] f_wall[2] f_gas[1] f_gas[2] f_gas[3] f_gas[5] mode {mode}
thermo_style custom step c_lab[1] c_lab[6] f_wall f_wall[1] f_wall[2] f_gas[1] f_gas[2] f_gas[3] &
    f_gas[5]
thermo_modify norm no format float %.17g
thermo 100
run {nsteps}
write_dump all custom {dump} id x y z vx vy vz modify sort id format float %.17g
{write}
"""


def thermo_rows(log: str) -> list[str]:
    """The thermo lines of a LAMMPS log (between the header and the loop time)."""
    rows, inside = [], False
    for line in log.splitlines():
        if line.split()[:1] == ["Step"]:
            inside = True
        elif line.startswith("Loop time"):
            inside = False
        elif inside:
            rows.append(line)
    return rows


def series_rows(path) -> dict[int, str]:
    """Rows of a series file by step (comment lines dropped)."""
    return {int(r.split()[0]): r for r in path.read_text().splitlines() if not r.startswith("#")}


def the_error(res) -> str:
    """The one ERROR line of a failed LAMMPS run (asserting it failed with exactly one)."""
    assert res.returncode != 0
    errors = [ln for ln in res.log.splitlines() if ln.startswith("ERROR")]
    assert len(errors) == 1, res.log[-1500:]
    return errors[0]


@pytest.fixture
def state(lammps):
    """init.rst of a gas (written on one rank), by its parameters."""
    def _state(name="state", **kw):
        return lammps(state_script(**kw), name=name).cwd / "init.rst"
    return _state


# ---------------------------------------------------------------------------
# rank independence

@pytest.mark.parametrize("d, cells, procs", [
    (2, "4 4", ""),         # a grid; LAMMPS chooses 1 x 2 ranks for this box
    (2, "4 4", "2 1 1"),    # the same grid cut along x
    (2, "10", "2 1 1"),     # slabs, cut between ranks along x
    (3, "2 2 2", ""),       # 3D grid
])
def test_same_trajectory_on_one_and_two_ranks(lammps, state, d, cells, procs):
    """1 and 2 ranks: the same final positions and velocities, the same series and thermo
    values, bit for bit; LAMMPS reneighbours only when an atom changes rank (fix dsmc wraps
    the periodic positions itself): never on one rank, at some steps on two."""
    rst = state(d=d, N=300 if d == 3 else 200, L=20.0 if d == 3 else 100.0)
    script = gas_script(rst, cells, 2000, d=d)
    one = lammps(script, name="np1")
    two = lammps(gas_script(rst, cells, 2000, d=d, procs=procs), name="np2", np_ranks=2)
    assert "1 by 1 by 1 MPI processor grid" in one.log
    assert "1 by 1 by 1 MPI processor grid" not in two.log
    for f in ("final.dump", "series.dat"):
        assert (one.cwd / f).read_bytes() == (two.cwd / f).read_bytes(), f
    assert thermo_rows(one.log) == thermo_rows(two.log)
    assert len(thermo_rows(one.log)) == 21
    last = thermo_rows(one.log)[-1].split()
    assert float(last[7]) > 1000 and float(last[5]) > 100  # collisions, wall collisions
    assert "Neighbor list builds = 0\n" in one.log
    builds = int(two.log.split("Neighbor list builds = ")[1].split()[0])
    assert 0 < builds <= 2000


def test_when_lammps_reneighbours_does_not_matter(lammps, state):
    """fix dsmc wraps the periodic positions at every step itself: LAMMPS reneighbouring at
    every step (neigh_modify every 1) or never (every 1e9) gives the same run, bit for bit,
    on one rank as on two."""
    rst = state()
    never = gas_script(rst, "4 4", 1000)
    always = never.replace("neigh_modify every 1000000000", "neigh_modify every 1")
    runs = [lammps(never, name="never"), lammps(always, name="always"),
            lammps(always, name="always2", np_ranks=2)]
    assert "Neighbor list builds = 0\n" in runs[0].log
    assert "Neighbor list builds = 1000\n" in runs[1].log
    for run in runs[1:]:
        for f in ("final.dump", "series.dat"):
            assert (runs[0].cwd / f).read_bytes() == (run.cwd / f).read_bytes(), f


@pytest.mark.parametrize("axis, procs", [(0, "2 1 1"), (1, "1 2 1")])
def test_atoms_on_the_subdomain_edge(lammps, axis, procs):
    """Atoms at the edge between the two ranks' subdomains, one ulp below it and one above
    (the edge computed as LAMMPS does, boxlo + prd/2): each counts in the cell of its position
    on 1 rank as on 2 (bit-identical runs; a wrong cell would change which pairs collide in
    the first steps).  In these boxes the plain floor((x - boxlo) N/prd) puts the atom at
    the edge (x) or the one an ulp below it (y) in the wrong cell."""
    box = [(-3.656, 47.343), (-4.71, 9.37)]    # x and y ranges
    (lo, hi), (olo, ohi) = box[axis], box[1 - axis]
    edge = lo + (hi - lo) * 0.5
    other = 0.5 * (olo + ohi)
    near = [math.nextafter(edge, -math.inf), edge, math.nextafter(edge, math.inf),
            edge - 0.3, edge + 0.3, math.nextafter(edge, -math.inf)]
    fill = [lo + f * (hi - lo) for f in (0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 0.7, 0.8, 0.9, 0.95)]
    atoms = []
    for k, u in enumerate(near + fill):
        w = other + 0.37 * (k - 8)
        atoms.append((u, w) if axis == 0 else (w, u))
    create = "\n".join(f"create_atoms 1 single {x!r} {y!r} 0 units box" for x, y in atoms)
    # velocities along the edge: the atoms stay on it until they collide
    along = "vy" if axis == 0 else "vx"
    vel = "\n".join(f"set atom {k + 1} vx 0 vy 0 {along} {0.3 * (-1) ** k * (1 + 0.1 * k)!r}"
                     for k in range(len(atoms)))
    def script(p):
        return f"""
{'processors ' + p if p else ''}
units lj
dimension 2
atom_style atomic
atom_modify map array sort 0 0.0
boundary f p p
region box block {box[0][0]} {box[0][1]} {box[1][0]} {box[1][1]} -0.5 0.5
create_box 1 box
{create}
mass 1 1.0
{vel}
neighbor 0.0 nsq
comm_modify cutoff 0.0
timestep 2.0
fix stream all nve
fix top all wall/reflect xlo EDGE xhi EDGE
fix gas all dsmc alpha 0.9 cells 4 4 seed 17
fix twod all enforce2d
thermo_style custom step f_gas[2] f_gas[3]
thermo_modify norm no
thermo 100
run 100
write_dump all custom final.dump id x y vx vy modify sort id format float %.17g
"""
    one = lammps(script(""), name="np1")
    two = lammps(script(procs), name="np2", np_ranks=2)
    assert f"{procs.replace(' ', ' by ')} MPI processor grid" in two.log
    assert (one.cwd / "final.dump").read_bytes() == (two.cwd / "final.dump").read_bytes()
    assert thermo_rows(one.log) == thermo_rows(two.log)
    assert float(thermo_rows(one.log)[-1].split()[1]) > 0  # they collided


# ---------------------------------------------------------------------------
# restarts across a change of rank count

@pytest.mark.parametrize("first, second", [(1, 2), (2, 1)])
def test_restart_continues_on_another_rank_count(lammps, state, first, second):
    """A run of 2000 steps on one rank = 1000 steps on ``first`` ranks, write_restart, and
    1000 more on ``second`` ranks, bit for bit (final dump and every series row)."""
    rst = state()
    whole = lammps(gas_script(rst, "4 4", 2000), name="whole")
    half = lammps(gas_script(rst, "4 4", 1000, dump="half.dump", write="write_restart half.rst"),
                  name="half", np_ranks=first)
    rest = lammps(gas_script(half.cwd / "half.rst", "4 4", 1000), name="rest", np_ranks=second)
    assert (whole.cwd / "final.dump").read_bytes() == (rest.cwd / "final.dump").read_bytes()
    want = series_rows(whole.cwd / "series.dat")
    got = series_rows(half.cwd / "series.dat") | series_rows(rest.cwd / "series.dat")
    assert sorted(got) == sorted(want) == list(range(0, 2001, 10))
    assert got == want
    # the thermo rows after the restart (the row of step 1000, printed by both runs, differs
    # in f_wall[1], the power of the last step, which is not restart state)
    assert thermo_rows(rest.log)[1:] == thermo_rows(whole.log)[11:]


def test_restart_into_another_grid(lammps, state):
    """A restart read with other cells goes on from the saved tallies (a new trajectory):
    the collision count and the dissipated energy continue from the written ones."""
    rst = state()
    half = lammps(gas_script(rst, "4 4", 1000, write="write_restart half.rst"), name="half")
    rest = lammps(gas_script(half.cwd / "half.rst", "8 2", 1000), name="rest")
    first, after = thermo_rows(half.log)[-1].split(), thermo_rows(rest.log)
    assert after[0].split()[6:9] == first[6:9]  # f_gas[1..3] at the restart step
    last = after[-1].split()
    assert float(last[7]) > float(first[7]) + 100  # collisions went on
    assert float(last[6]) > float(first[6])         # and dissipated energy


def test_reset_timestep_does_not_replay_the_streams(lammps, state):
    """The cells' streams are keyed by the fix's own count of collision steps, not by the
    timestep: 500 + 500 steps with a reset_timestep 0 between them are the same trajectory
    as without it, bit for bit (keyed by the timestep, the second half would replay the
    first half's random numbers).  Hard walls only: the thermal wall keys its own draws by
    the timestep."""
    rst = state()
    base = f"""
read_restart {rst}
neighbor 0.0 nsq
neigh_modify every 1000000000 delay 0 check no
comm_modify cutoff 0.0
timestep 0.5
fix stream all nve
fix bottom all wall/reflect xlo EDGE
fix top all wall/reflect xhi EDGE
fix gas all dsmc alpha 0.9 cells 4 4 seed 17
fix twod all enforce2d
run 500
RESET
run 500
write_dump all custom final.dump id x y z vx vy vz modify sort id format float %.17g
"""
    plain = lammps(base.replace("RESET", ""), name="plain")
    reset = lammps(base.replace("RESET", "reset_timestep 0"), name="reset")
    def atoms(run):    # the dump after its header (which holds the timestep)
        text = (run.cwd / "final.dump").read_text()
        return text[text.index("ITEM: ATOMS"):]
    assert atoms(plain) == atoms(reset)
    assert "ITEM: TIMESTEP\n1000" in (plain.cwd / "final.dump").read_text()
    assert "ITEM: TIMESTEP\n500" in (reset.cwd / "final.dump").read_text()


@pytest.mark.parametrize("style", ["stochastic 0.01 5", "gaussian 0.01"])
def test_thermostats_are_rank_independent(lammps, tmp_path, style):
    """The thermostats' momentum sums are exact: an ideal gas (no forces) kicked or
    anti-dragged gives the same final state and moments on 1 and 2 ranks, bit for bit."""
    script = f"""
units lj
dimension 2
atom_style atomic
atom_modify map array sort 0 0.0
boundary p p p
read_data gas.data
mass 1 1.0
neighbor 0.0 nsq
neigh_modify every 50 delay 0 check no
comm_modify cutoff 0.0
timestep 0.01
fix stream all nve
fix heat all thermostat/{style}
fix twod all enforce2d
compute lab all peculiar/moments frame lab
fix series all sample/series 50 series.dat c_lab[1] f_heat mode file
run 1000
write_dump all custom final.dump id x y vx vy modify sort id format float %.17g
"""
    rng = np.random.default_rng(3)
    xy, v = rng.uniform(0, 30, (200, 2)), rng.normal(0, 1, (200, 2))
    v -= v.mean(axis=0)
    atoms = "\n".join(f"{i + 1} 1 {x:.17g} {y:.17g} 0" for i, (x, y) in enumerate(xy))
    vels = "\n".join(f"{i + 1} {a:.17g} {b:.17g} 0" for i, (a, b) in enumerate(v))
    data = (f"gas\n\n200 atoms\n1 atom types\n\n0 30 xlo xhi\n0 30 ylo yhi\n-0.5 0.5 zlo zhi\n"
            f"\nAtoms # atomic\n\n{atoms}\n\nVelocities\n\n{vels}\n")
    runs = []
    for ranks in (1, 2):
        (tmp_path / f"np{ranks}").mkdir()
        (tmp_path / f"np{ranks}" / "gas.data").write_text(data)
        runs.append(lammps(script, name=f"np{ranks}", np_ranks=ranks))
    assert "1 by 2 by 1 MPI processor grid" in runs[1].log or "2 by 1 by 1" in runs[1].log
    for f in ("final.dump", "series.dat"):
        assert (runs[0].cwd / f).read_bytes() == (runs[1].cwd / f).read_bytes(), f


# ---------------------------------------------------------------------------
# statistics: the collision rate and the temperature profile

@pytest.mark.parametrize("cells", ["10 10", "2 2"])
def test_grid_collision_rate_is_boltzmann(lammps, cells):
    """Elastic gas at equilibrium with a thermal wall: collisions per unit time equal the
    Boltzmann rate N(N-1) sqrt(pi T0)/V (2D, sigma = 1) on a grid of cells, within 5 errors
    (blocked over samples), as test_plugin's slabs: 10 x 10 cells hold ~10 atoms each
    (uniform pairs under the exact bound 2 max|v|), 2 x 2 ~250 (speed classes)."""
    check_collision_rate_is_boltzmann(lammps, cells)


def _profile(lammps, rst, cells, name, nbins, H, nsteps=100000, nevery=100, skip=5000):
    """T(x) in nbins bins of the gas driven from init.rst: per frame (every nevery steps) the
    count and the summed v^2 of each bin (fix ave/chunk of one sample), T = sum v^2/(2 n)
    over the frames after ``skip`` steps, with its blocked jackknife error."""
    from analysis.estimators import blocked_jackknife

    script = gas_script(rst, cells, nsteps, nsample=1000).replace("run ", f"""
compute bins all chunk/atom bin/1d x lower {H / nbins} units box bound x 0 {H}
variable v2 atom vx*vx+vy*vy
fix prof all ave/chunk {nevery} 1 {nevery} bins v_v2 norm sample file prof.dat format " %.17g"
run """, 1)
    res = lammps(script, name=name)
    rows = [r.split() for r in (res.cwd / "prof.dat").read_text().splitlines()
            if not r.startswith("#")]
    frames = [rows[i + 1:i + 1 + nbins] for i in range(0, len(rows), nbins + 1)
              if int(rows[i][0]) > skip]
    count = np.array([[float(r[2]) for r in f] for f in frames])
    sum_v2 = count * np.array([[float(r[3]) for r in f] for f in frames])
    jk = blocked_jackknife(lambda s, n: s / (2.0 * n), sum_v2, count, block_len=40)
    return np.asarray(jk.value), np.asarray(jk.err)


def test_grid_and_slab_temperature_profiles_agree(lammps, state):
    """A vibrated gas of N = 200 (alpha = 0.9, H = 40 = 5.7 mean free paths, L = 100):
    T(x) in 10 bins with 10 slabs (20 atoms each) and with a 10 x 2 grid (10 each) agree
    within 5 standard errors of their difference in every bin; the profile has a gradient
    (T falls by > 20 % from the wall) and the errors resolve a 12 % difference.

    Fewer atoms per cell warm the cold (dense) end: at 300000 steps the 10 x 4 grid (5 atoms
    per cell) is 1-3 % warmer there than the slabs (z up to 3.5), 10 x 10 (2 per cell) up to
    4 %, 10 x 2 by 0.2 % on average (z < 2.2), while a 10 x 4 grid agrees with slabs of the
    same 5 atoms each (a box of L = 25, N = 50): a finite-atoms-per-cell effect of DSMC (the
    velocity correlations of a few atoms colliding again), not of the grid.  This test
    compares at 10 atoms per cell, where it is below the resolution."""
    H, nbins = 40.0, 10
    rst = state(H=H)
    slab, slab_err = _profile(lammps, rst, "10", "slab", nbins, H)
    grid, grid_err = _profile(lammps, rst, "10 2", "grid", nbins, H)
    z = (grid - slab) / np.hypot(slab_err, grid_err)
    assert np.all(np.abs(z) < 5), (slab, grid, z)
    assert slab[-1] < 0.8 * slab[0] and grid[-1] < 0.8 * grid[0], (slab, grid)
    assert np.all(np.hypot(slab_err, grid_err) < 0.025 * slab), (slab_err, grid_err)


def test_lone_atoms_draw_nothing(lammps):
    """Four atoms, each alone in its slab (vx = 0: they stay there): no candidate is drawn
    in 1000 steps and their velocities are unchanged bit for bit."""
    res = lammps("""
units lj
dimension 2
atom_style atomic
atom_modify map array sort 0 0.0
boundary f p p
region box block 0 40 0 10 -0.5 0.5
create_box 1 box
create_atoms 1 single 5 2 0
create_atoms 1 single 15 4 0
create_atoms 1 single 25 6 0
create_atoms 1 single 35 8 0
mass 1 1.0
velocity all set 0.0 0.7 0.0
neighbor 0.0 nsq
comm_modify cutoff 0.0
timestep 0.5
fix stream all nve
fix gas all dsmc alpha 0.9 cells 4 seed 17
fix twod all enforce2d
thermo_style custom step f_gas[2] f_gas[3]
run 1000
print "CANDIDATES $(f_gas[3]) VY $(vy[1]:%.17g) $(vy[4]:%.17g)"
""")
    line = [ln for ln in res.log.splitlines() if ln.startswith("CANDIDATES")][-1].split()
    assert float(line[1]) == 0 and line[3] == "0.69999999999999996" == line[4]


@pytest.mark.parametrize("frame", ["lab", "com"])
def test_exact_and_double_moments_agree(lammps, state, frame):
    """compute peculiar/moments sum exact (the default) and sum double: the same moments to
    round-off (1e-13 relative) along a run of the grid; E = E_x + E_y to round-off."""
    rst = state()
    script = gas_script(rst, "4 4", 500).replace(
        "compute lab all peculiar/moments frame lab",
        f"compute lab all peculiar/moments frame {frame}\n"
        f"compute dbl all peculiar/moments frame {frame} sum double\n"
        "fix both all ave/time 10 1 10 c_lab[1] c_lab[2] c_lab[3] c_lab[5] c_lab[6] c_lab[7] "
        "c_lab[8] c_dbl[1] c_dbl[2] c_dbl[3] c_dbl[5] c_dbl[6] c_dbl[7] c_dbl[8] file both.dat "
        'format " %.17g"')
    out = lammps(script).table("both.dat")
    exact, double = out[:, 1:8], out[:, 8:15]
    np.testing.assert_allclose(exact, double, rtol=1e-13, atol=0)
    np.testing.assert_allclose(exact[:, 0], exact[:, 1] + exact[:, 2], rtol=1e-14)
    assert exact[-1, 0] != exact[0, 0]  # the run changed the gas


# ---------------------------------------------------------------------------
# bad input: one clear line naming the parameter

BAD = [
    ("cells 4 0", 1, "", "Fix dsmc: cells NY = 0 is invalid, valid range is NY >= 1"),
    ("cells 4 4 2", 1, "", "Fix dsmc: cells NZ = 2 is invalid in 2D, valid is cells NX [NY]"),
    ("cells 5 2", 2, "2 1 1", "Fix dsmc: cells 5 x 2 is not divisible by the processor grid "
                              "2 x 1 (NX = 5 is not a multiple of the 2 ranks along x)"),
    ("cells 20 20", 1, "", "Fix dsmc: cells 20 x 20 is a grid finer than the atoms can fill: "
                           "400 cells for N = 200 atoms"),
    ("density 0.05", 2, "", "Fix dsmc with keyword density (one homogeneous cell) runs on one "
                            "MPI rank, found 2 ranks"),
    ("cells 2000000 2000000", 1, "", "Fix dsmc: cells 2000000 x 2000000 x 1 = 4e+12 cells is "
                                     "invalid, valid range is NX NY NZ <= 1073741823"),
]


@pytest.mark.parametrize("mode, ranks, procs, message", BAD,
                         ids=["NY<1", "NZ-in-2D", "not-divisible", "too-fine", "density-2-ranks",
                              "overflow"])
def test_bad_grid_input(lammps, state, mode, ranks, procs, message):
    rst = state()
    script = gas_script(rst, "4 4", 10, procs=procs).replace("cells 4 4", mode)
    assert message in the_error(lammps(script, np_ranks=ranks, check=False))


def test_walls_after_fix_dsmc_are_an_error(lammps, state):
    """A wall fix defined after fix dsmc would move atoms after the fix decided on the
    reneighbouring: one line naming that fix."""
    rst = state()
    script = gas_script(rst, "4 4", 10).replace("fix top all wall/reflect xhi EDGE\n", "")
    script = script.replace("seed 17\n", "seed 17\nfix top all wall/reflect xhi EDGE\n")
    error = the_error(lammps(script, check=False))
    assert "Fix dsmc: with cells it must be defined after fix top (style wall/reflect)" in error


def test_respa_is_an_error(lammps, state):
    """run_style respa calls no post_integrate, where fix dsmc wraps the positions: one line."""
    rst = state()
    script = gas_script(rst, "4 4", 10).replace("run 10", "run_style respa 2 2\nrun 10")
    error = the_error(lammps(script, check=False))
    assert "Fix dsmc: cells need run_style verlet (run_style respa" in error


def test_fix_balance_is_an_error(lammps, state):
    """fix balance would move the sub-box edges off the cell edges after init: one line."""
    rst = state()
    script = gas_script(rst, "4 4", 10).replace(
        "run 10", "fix bal all balance 5 1.0 shift x 5 1.0\nrun 10")
    error = the_error(lammps(script, check=False))
    assert "Fix dsmc: cells need a uniform processor grid, which fix bal (style balance)" in error


def test_enskog_beyond_close_packing_is_an_error(lammps, state):
    """enskog yes in cells too small for their atoms (200 atoms in 200 cells of area 1: a
    cell of two atoms is beyond close packing) stops with one line naming the cell."""
    rst = state(N=200, H=10.0, L=20.0)
    script = gas_script(rst, "10 20", 10).replace("cells 10 20", "cells 10 20 enskog yes")
    error = the_error(lammps(script, check=False))
    assert "Fix dsmc: enskog yes: a cell of volume 1 holds" in error
    assert "(close packing)" in error, error


@pytest.mark.parametrize("d, cells", [(2, "4 4"), (3, "2 2 2")])
def test_stream_yes_is_fix_nve(lammps, state, d, cells):
    """stream yes (the fix moves its atoms) gives the trajectory of fix nve (+ enforce2d in
    2D) bit for bit: the final state and every series row."""
    rst = state(d=d, N=300 if d == 3 else 200, L=20.0 if d == 3 else 100.0)
    nve = lammps(gas_script(rst, cells, 2000, d=d), name="nve")
    own = gas_script(rst, cells, 2000, d=d).replace("fix stream all nve\n", "").replace(
        "fix twod all enforce2d\n", "").replace("seed 17", "seed 17 stream yes")
    assert "all nve" not in own and "stream yes" in own
    fused = lammps(own, name="fused")
    for f in ("final.dump", "series.dat"):
        assert (nve.cwd / f).read_bytes() == (fused.cwd / f).read_bytes(), f


def test_stream_needs_cells(lammps, state):
    rst = state()
    script = gas_script(rst, "4 4", 10).replace("cells 4 4", "density 0.05 stream yes")
    error = the_error(lammps(script, check=False))
    assert "Fix dsmc: stream yes moves the atoms of a gas in cells" in error
