"""fix wall/vibrating in small real LAMMPS runs: reflection laws, energy tally, rank independence."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats


def gas_between_walls(wall, N=1, positions="", velocities="", dt=0.001, nsteps=1000, nevery=1,
                      extra="", H=20.0, L=20.0, xlo=0.0, random_atoms=False):
    atoms = (f"create_atoms 1 random {N} 4321 inner" if random_atoms else positions)
    return f"""
units lj
dimension 2
atom_style sphere
atom_modify map array
boundary f p p
comm_modify vel yes
region box block {xlo} {H} 0 {L} -0.5 0.5
region inner block 1.0 {H - 1.0} 0 {L} -0.5 0.5
create_box 1 box
{atoms}
set group all diameter 1.0
set group all mass 1.0
{velocities}
timestep {dt}
fix integrate all nve/sphere disc
fix wall all wall/vibrating xlo {wall}
fix top all wall/reflect xhi EDGE
fix twod all enforce2d
{extra}
compute ke all ke
variable vx1 equal vx[1]
variable x1 equal x[1]
fix out all ave/time {nevery} 1 {nevery} c_ke f_wall f_wall[2] f_wall[3] v_vx1 v_x1 file out.dat format " %.17g"
run {nsteps}
"""


ONE = "create_atoms 1 single 3.0 10.0 0.0\n"


@pytest.mark.parametrize("wall", ["sawtooth 0.7 alpha_w 0.8", "sine 0.5 3.0 alpha_w 0.9 position 0.0",
                                  "thermal 2.0 seed 5"])
def test_injected_energy_equals_kinetic_energy_change(lammps, wall):
    """An isolated disk: the wall's energy tally equals the disk's kinetic-energy change."""
    xlo = -0.5 if wall.startswith("sine") else 0.0
    res = lammps(gas_between_walls(wall, positions=ONE, velocities="set atom 1 vx -2.0 vy 0.3",
                                   nsteps=20000, nevery=100, xlo=xlo, H=6.0))
    out = res.table("out.dat")
    assert out[-1, 3] >= 2  # it hit the wall at least twice
    np.testing.assert_allclose(out[:, 1] - out[0, 1], out[:, 2], rtol=1e-12, atol=1e-12)


def test_sawtooth_reflection_law(lammps):
    """v' = (1 + alpha_w) V - alpha_w v at a wall moving at +V, and the contact at x = sigma/2."""
    V, aw, v = 0.7, 0.8, -2.0
    res = lammps(gas_between_walls(f"sawtooth {V} alpha_w {aw}", positions=ONE,
                                   velocities=f"set atom 1 vx {v}", dt=0.001, nsteps=2000))
    out = res.table("out.dat")
    after = out[out[:, 3] == 1]
    assert len(after) > 0
    assert after[0, 5] == pytest.approx((1 + aw) * V - aw * v, rel=1e-12)
    # x(t) after the bounce: contact at t* = (3 - 0.5)/2 = 1.25, then straight flight
    t = after[0, 0] * 0.001
    assert after[0, 6] == pytest.approx(0.5 + after[0, 5] * (t - 1.25), rel=1e-9)


def test_sine_reflection_uses_wall_velocity_at_impact(lammps):
    """Impact time solves x(t) - A sin(omega t) = 1/2; v' = (1+aw) u_w(t*) - aw v."""
    A, w, aw, v, x0 = 0.4, 2.0, 0.9, -1.5, 3.0
    res = lammps(gas_between_walls(f"sine {A} {w} alpha_w {aw} position 0.0", positions=ONE,
                                   velocities=f"set atom 1 vx {v}", dt=1e-4, nsteps=40000,
                                   xlo=-0.5))
    out = res.table("out.dat")
    after = out[out[:, 3] == 1]
    from scipy.optimize import brentq
    ts = brentq(lambda t: x0 + v * t - A * math.sin(w * t) - 0.5, 0.0, 3.0 / abs(v))
    expected = (1 + aw) * A * w * math.cos(w * ts) - aw * v
    assert after[0, 5] == pytest.approx(expected, rel=1e-9)


def test_thermal_wall_outgoing_flux_distribution(lammps):
    """Outgoing velocities: v_x with density (v/T0) exp(-v^2/2T0), v_y Gaussian of variance T0.

    Free disks start at x in [1, 59] moving at v_x = -3; after t = 20 every disk has hit
    the thermal wall once and none has reached the far wall (H = 400).
    """
    T0, N = 1.5, 4000
    script = gas_between_walls(f"thermal {T0} seed 9", N=N, random_atoms=True, dt=0.01,
                               nsteps=2000, H=400.0, L=60.0,
                               velocities="velocity all set -3.0 0.0 0.0")
    script = script.replace("region inner block 1.0 399.0", "region inner block 1.0 59.0")
    script += "write_dump all custom final.dump id x vx vy modify sort id\n"
    res = lammps(script)
    lines = (res.cwd / "final.dump").read_text().splitlines()
    data = np.array([list(map(float, ln.split())) for ln in lines[9:]])
    vx, vy = data[:, 2], data[:, 3]
    assert np.all(vx > 0) and len(vx) == N
    # v_x^2/(2 T0) is exponential with unit mean; v_y/sqrt(T0) standard normal
    assert stats.kstest(vx**2 / (2 * T0), "expon").pvalue > 1e-3
    assert stats.kstest(vy / math.sqrt(T0), "norm").pvalue > 1e-3
    # and the moments with their iid standard errors (5 sigma)
    assert abs(np.mean(vx**2) - 2 * T0) < 5 * np.std(vx**2) / math.sqrt(N)
    assert abs(np.mean(vy**2) - T0) < 5 * np.std(vy**2) / math.sqrt(N)


def test_thermal_wall_rank_independent(lammps, tmp_path):
    """1 and 2 MPI ranks: the same trajectory of free disks between a thermal and a hard wall.

    Atoms come from a data file so that their tags (the noise's key) do not depend
    on the decomposition (create_atoms random numbers them per rank).
    """
    rng = np.random.default_rng(2)
    N = 500
    rows = "\n".join(f"{i + 1} 1 1.0 1.0 {x:.10f} {y:.10f} 0.0"
                      for i, (x, y) in enumerate(zip(rng.uniform(1, 39, N), rng.uniform(0, 40, N))))
    vels = "\n".join(f"{i + 1} {vx:.10f} {vy:.10f} 0 0 0 0"
                      for i, (vx, vy) in enumerate(rng.normal(size=(N, 2))))
    data = tmp_path / "gas.data"
    data.write_text(f"gas\n\n{N} atoms\n1 atom types\n0 40 xlo xhi\n0 40 ylo yhi\n-0.5 0.5 zlo zhi\n\n"
                    f"Atoms # sphere\n\n{rows}\n\nVelocities\n\n{vels}\n")
    script = gas_between_walls("thermal 1.0 seed 3", dt=0.005, nsteps=2000, nevery=100,
                               positions="", H=40.0, L=40.0)
    script = script.replace("region box block 0.0 40.0 0 40.0 -0.5 0.5\n", "") \
        .replace("region inner block 1.0 39.0 0 40.0 -0.5 0.5\ncreate_box 1 box\n",
                 f"read_data {data}\n")
    one = lammps(script, name="np1").table("out.dat")
    two = lammps(script, name="np2", np_ranks=2).table("out.dat")
    assert one[-1, 3] > 30  # many wall collisions
    np.testing.assert_allclose(one[:, :4], two[:, :4], rtol=1e-10)


def test_wall_clock_survives_restart(lammps):
    script = gas_between_walls("sine 0.3 1.7 position 0.0", positions=ONE, velocities="set atom 1 vx -1.0",
                               nsteps=3000, xlo=-0.5)
    res = lammps(script + "print 'BEFORE $(f_wall[3]:%.15g) $(f_wall:%.15g)'\nwrite_restart r.rst\n",
                 name="w")
    before = [ln for ln in res.log.splitlines() if ln.startswith("BEFORE")][-1].split()[1:]
    again = lammps(f"""read_restart {res.cwd / 'r.rst'}
fix wall all wall/vibrating xlo sine 0.3 1.7 position 0.0
print 'AFTER $(f_wall[3]:%.15g) $(f_wall:%.15g)'
""", name="r")
    after = [ln for ln in again.log.splitlines() if ln.startswith("AFTER")][-1].split()[1:]
    assert float(before[0]) == pytest.approx(float(after[0]), rel=1e-14)
    assert float(before[1]) == pytest.approx(float(after[1]), rel=1e-14)


WALL_BAD = [
    ("fix w all wall/vibrating ylo sawtooth 1", "face = ylo"),
    ("fix w all wall/vibrating xlo shake 1", "mode = shake"),
    ("fix w all wall/vibrating xlo sawtooth -1", "V = -1"),
    ("fix w all wall/vibrating xlo sine 0.1 0", "omega = 0"),
    ("fix w all wall/vibrating xlo sine -0.1 2", "A = -0.1"),
    ("fix w all wall/vibrating xlo thermal 0", "T0 = 0"),
    ("fix w all wall/vibrating xlo thermal 1.0", "needs keyword seed"),
    ("fix w all wall/vibrating xlo sawtooth 1 alpha_w 1.5", "alpha_w = 1.5"),
    ("fix w all wall/vibrating xlo sawtooth 1 diameter 0", "diameter = 0"),
    ("fix w all wall/vibrating xlo sawtooth 1 colour 2", "unknown keyword 'colour'"),
    ("fix w all wall/vibrating xlo thermal 1 seed 0", "seed = 0"),
]


@pytest.mark.parametrize("command, message", WALL_BAD)
def test_wall_bad_arguments(lammps, command, message):
    res = lammps("units lj\nboundary f p p\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\n" + command
                 + "\n", check=False)
    assert res.returncode != 0
    assert message in res.log + res.stdout, (res.log + res.stdout)[-600:]


def test_wall_needs_nonperiodic_face_and_room(lammps):
    res = lammps("units lj\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\ncreate_atoms 1 single 0.5 0.5 0.5\n"
                 "mass 1 1\nfix w all wall/vibrating xlo sawtooth 1\nrun 1\n", check=False)
    assert res.returncode != 0 and "must be non-periodic" in res.log + res.stdout
    res = lammps("units lj\nboundary f p p\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\n"
                 "create_atoms 1 single 0.5 0.5 0.5\nmass 1 1\n"
                 "fix w all wall/vibrating xlo sine 0.2 1 position 0.1\nrun 1\n", name="room",
                 check=False)
    assert res.returncode != 0 and "leaves the box" in res.log + res.stdout
