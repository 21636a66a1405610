"""fix edmd between walls (the vibrated gas by event-driven MD) in small real LAMMPS runs.

A driving wall at xlo (sine, sawtooth, thermal: the laws of fix wall/vibrating, shared
through granfluct_wall_laws.h) and an elastic wall at xhi acting on the centres; y (z)
periodic.  Single disks are compared with trajectories computed here independently (the
sine wall's impact times by dense sampling and Brent's method); gases with the exact
energy balance, the no-overlap check and restarts; the thermal wall statistically.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from analysis.estimators import blocking

from test_edmd import FINAL, dump_atoms, values

Z = 5.0  # tolerance of the statistical tests, in standard errors


def walled_box(d=2, xlo=0.0, H=20.0, L=20.0):
    z = "-0.5 0.5" if d == 2 else f"0 {L}"
    return f"""
units lj
dimension {d}
atom_style atomic
atom_modify map array
boundary f p p
region box block {xlo} {H} 0 {L} {z}
create_box 1 box
mass 1 1.0
"""


def one_disk(d, x, v, dt, steps, fix, H=20.0, xlo=0.0):
    """A single disk at (x, L/2[, L/2]) with velocity v, `steps` steps of dt, fix edmd
    arguments `fix`; prints the final state and the fix's outputs."""
    vz = f"vz {v[2]}" if d == 3 else ""
    zc = "10" if d == 3 else "0"
    return walled_box(d, xlo, H) + f"""
create_atoms 1 single {x} 10 {zc}
set atom 1 vx {v[0]} vy {v[1]} {vz}
timestep {dt}
fix md all edmd alpha 1 {fix}
run {steps}
print "STATE $(x[1]:%.17g) $(y[1]:%.17g) $(vx[1]:%.17g) $(vy[1]:%.17g)"
print "WALL $(f_md:%.17g) $(f_md[8]) $(f_md[9]:%.17g) $(f_md[10]:%.17g) $(f_md[12])"
"""


# ---------------------------------------------------------------------------
# one disk against each wall: the exact law and the energy tally

@pytest.mark.parametrize("d", [2, 3])
def test_sawtooth_law_and_tally(lammps, d):
    """v' = (1 + alpha_w) V - alpha_w v at contact x = sigma/2, then free flight."""
    V, aw, x, vx, vy, dt, steps = 0.7, 0.8, 5.0, -2.0, 0.3, 0.5, 6
    res = lammps(one_disk(d, x, [vx, vy, 0.1], dt, steps, f"xlo sawtooth {V} alpha_w {aw} "
                          "xhi elastic"))
    T = dt * steps
    tc = (x - 0.5) / -vx
    w = (1 + aw) * V - aw * vx
    xs, ys, wx, wy = values(res, "STATE")
    assert wx == pytest.approx(w, rel=1e-15) and wy == vy
    assert xs == pytest.approx(0.5 + w * (T - tc), rel=1e-14)
    assert ys == pytest.approx(10 + vy * T, rel=1e-15)
    injected, impacts, power, xwall, top = values(res, "WALL")
    assert impacts == 1 and top == 0 and xwall == 0.0
    assert injected == pytest.approx(0.5 * (w * w - vx * vx), rel=1e-14)
    assert power == 0.0  # the last step had no impact


def sine_reference(x, vx, A, omega, aw, T, H, r=0.5):
    """Free flight between the sine wall x_w = A sin(omega t) (contact at x_w + r) and the
    elastic wall at H (centres), computed independently: every root of the gap on a grid
    of 1e-4, refined by Brent's method; returns x(T), v(T), the impacts."""
    t, impacts = 0.0, 0
    grid = 1e-4
    while True:
        gap = lambda s: x + vx * (s - t) - r - A * math.sin(omega * s)  # noqa: E731
        top = (H - x) / vx + t if vx > 0 else math.inf
        ts = np.arange(t + 1e-9, min(T, top), grid)
        g = np.array([gap(s) for s in ts])
        hit = np.nonzero((g[:-1] > 0) & (g[1:] <= 0))[0]
        if len(hit):
            ti = brentq(gap, ts[hit[0]], ts[hit[0] + 1], xtol=1e-15, rtol=1e-15)
            x += vx * (ti - t)
            u = A * omega * math.cos(omega * ti)
            vx = (1 + aw) * u - aw * vx
            t, impacts = ti, impacts + 1
        elif top < T:
            x, vx, t = H, -vx, top
        else:
            return x + vx * (T - t), vx, impacts


SINE_CASES = {  # x, vx: a disk coming down; one caught by the rising wall; a fast wall
    "approach": (3.0, -1.5, 0.5, 3.0),
    "caught": (0.9, 0.1, 0.5, 3.0),
    "fast-wall": (1.2, -0.3, 0.4, 8.0),
}


@pytest.mark.parametrize("case", list(SINE_CASES))
def test_sine_impact_exact(lammps, case):
    """The impact time is the first root of the gap (bracketed), the law uses the wall's
    velocity then; final state and tally to round-off against an independent search."""
    x, vx, A, omega = SINE_CASES[case]
    aw, vy, dt, steps, H = 0.9, 0.2, 0.25, 12, 20.0
    res = lammps(one_disk(2, x, [vx, vy], dt, steps, f"xlo sine {A} {omega} alpha_w {aw} "
                          "position 0.0 xhi elastic", H=H, xlo=-A))
    xr, vr, nimp = sine_reference(x, vx, A, omega, aw, dt * steps, H)
    assert nimp >= 1
    xs, ys, wx, wy = values(res, "STATE")
    injected, impacts, _, xwall, _ = values(res, "WALL")
    assert impacts == nimp
    assert wx == pytest.approx(vr, abs=1e-9) and wy == vy
    assert xs == pytest.approx(xr, abs=1e-9)
    assert injected == pytest.approx(0.5 * (wx * wx - vx * vx), rel=1e-13)
    assert xwall == pytest.approx(A * math.sin(omega * dt * steps), abs=1e-14)


def test_elastic_top_wall_on_centres(lammps):
    """The xhi wall reflects the centre at the box face (less 1e-10 (1 + H)): v_x -> -v_x,
    no energy."""
    x, vx, dt, steps, H = 15.0, 2.0, 0.5, 8, 20.0
    res = lammps(one_disk(2, x, [vx, 0.0], dt, steps, "xlo sawtooth 1.0 xhi elastic", H=H))
    xs, _, wx, _ = values(res, "STATE")
    Hw = H - 1e-10 * (1 + H)  # just inside the face, where LAMMPS would lose the atom
    assert wx == -vx and xs == pytest.approx(Hw - vx * (dt * steps - (Hw - x) / vx), rel=1e-15)
    injected, impacts, _, _, top = values(res, "WALL")
    assert top == 1 and impacts == 0 and injected == 0.0


def test_thermal_wall_draws_flux_weighted_maxwellian(lammps):
    """One disk between the thermal wall (T0) and the elastic wall 1 sigma above its
    contact: steps of 0.05 are shorter than any flight (at most one impact per step), so
    the velocity after a step with an impact is that impact's draw.  The draws are
    independent: <v_x> = sqrt(pi T0/2), <v_x^2> = 2 T0, <v_y^2> = T0 (the flux-weighted
    Maxwellian), each within five standard errors of the mean of ~8500 draws.  The tally
    is the kinetic-energy change exactly."""
    T0, H, dt, steps = 2.0, 1.5, 0.05, 300000
    script = one_disk(2, 1.0, [-1.0, 0.0], dt, 1, f"xlo thermal {T0} seed 11 xhi elastic",
                      H=H).replace("run 1\n", f"""
variable vx equal vx[1]
variable vy equal vy[1]
fix s all ave/time 1 1 1 v_vx v_vy f_md[8] file v.dat format " %.17g"
run {steps}
""")
    res = lammps(script)
    s = np.loadtxt(res.cwd / "v.dat")
    new = np.diff(s[:, 3]) == 1  # steps with one impact: the draw is the velocity after it
    vx, vy = s[1:, 1][new], s[1:, 2][new]
    assert len(vx) > 8000 and np.all(np.diff(s[:, 3]) <= 1)
    for sample, expect in ((np.abs(vx), math.sqrt(math.pi * T0 / 2)), (vx**2, 2 * T0),
                           (vy**2, T0)):
        se = sample.std(ddof=1) / math.sqrt(len(sample))
        assert abs(sample.mean() - expect) < Z * se, (sample.mean(), se, expect)
        assert se < 0.02 * expect  # resolves a 10 % error of the law
    injected, impacts, *_ = values(res, "WALL")
    assert impacts == s[-1, 3]
    _, _, wx, wy = values(res, "STATE")
    assert injected == pytest.approx(0.5 * (wx * wx + wy * wy - 1.0), rel=1e-10)


# ---------------------------------------------------------------------------
# gases between walls: exact balance, no overlap, restarts

def walled_gas(d, wall, N=100, H=30.0, L=20.0, seed=5, alpha=0.9, extra=""):
    xlo = -0.3 if wall.startswith("sine") else 0.0
    z = "-0.5 0.5" if d == 2 else f"0.6 {L - 0.6}"
    return walled_box(d, xlo, H, L) + f"""
region inner block 0.9 {H - 0.6} 0.6 {L - 0.6} {z}
create_atoms 1 random {N} {seed} inner overlap 1.05 maxtry 1000
velocity all create 1.0 {seed} dist gaussian
timestep 0.2
fix md all edmd alpha {alpha} xlo {wall} xhi elastic {extra}
"""


WALLS = {
    "sine": "sine 0.3 20.0 alpha_w 0.95 position 0.0",  # wall speed 6: faster than the gas
    "sawtooth": "sawtooth 1.0",
    "thermal": "thermal 1.5 seed 7",
}


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("wall", list(WALLS))
def test_energy_balance_and_no_overlap(lammps, d, wall):
    """Injected by the wall minus dissipated = the lab-frame kinetic-energy change, at every
    sample, to round-off; `check yes` finds no pair closer than sigma (1 - 1e-10) and no
    atom behind a wall after any step."""
    res = lammps(walled_gas(d, WALLS[wall], extra="check yes") + """
compute lab all peculiar/moments frame lab
fix series all sample/series 10 series.dat c_lab[1] f_md f_md[1] f_md[2] f_md[8]
run 4000
""")
    s = res.table("series.dat")
    E, inj, diss, ncoll, nwall = s[:, 1], s[:, 2], s[:, 3], s[:, 4], s[:, 5]
    assert ncoll[-1] > 2000 and nwall[-1] > 200
    scale = np.abs(inj).max() + np.abs(diss).max() + E.max()
    assert np.abs((E - E[0]) - (inj - diss)).max() < 1e-11 * scale


@pytest.mark.parametrize("wall", ["sine", "thermal"])
def test_restart_bit_for_bit_with_walls(lammps, wall):
    """1000 steps uninterrupted against 500, a restart file, 500 resumed: the same atoms and
    tallies exactly (the sine wall's clock and the thermal wall's draw counter restart)."""
    head = walled_gas(2, WALLS[wall])
    ref = lammps(head + "restart 500 r.*\nrun 1000\n" + FINAL + WALL_LINE, name="full")
    resumed = lammps("units lj\ndimension 2\natom_style atomic\natom_modify map array\n"
                     f"read_restart {ref.cwd / 'r.500'}\nfix md all edmd alpha 0.9 xlo "
                     f"{WALLS[wall]} xhi elastic\nrun 500\n" + FINAL + WALL_LINE, name="resumed")
    a, b = dump_atoms(ref.cwd / "final.txt"), dump_atoms(resumed.cwd / "final.txt")
    assert len(a) == 100 and a == b
    assert np.array_equal(values(ref, "FIX"), values(resumed, "FIX"))
    fa, fb = values(ref, "WALLS"), values(resumed, "WALLS")
    assert np.array_equal(fa, fb) and fa[0] > 100


WALL_LINE = "print \"WALLS $(f_md[8]) $(f_md[10]:%.17g) $(f_md[12])\"\n"


# ---------------------------------------------------------------------------
# input checks

@pytest.mark.parametrize("args, message", [
    ("xlo sine 0.1", "Fix edmd: xlo sine omega needs a value"),
    ("xlo sine -1 2 xhi elastic", "Fix edmd: xlo sine A = -1 is invalid, valid range is A >= 0"),
    ("xlo sine 0.1 0 xhi elastic", "Fix edmd: xlo sine omega = 0 is invalid, valid range is "
                                   "xlo sine omega > 0"),
    ("xlo sawtooth -1 xhi elastic", "Fix edmd: xlo sawtooth V = -1 is invalid"),
    ("xlo thermal 1 xhi elastic", "Fix edmd: xlo thermal needs keyword seed S (S > 0)"),
    ("xlo bumpy 1 xhi elastic", "Fix edmd: xlo mode = bumpy is invalid (valid: sine, sawtooth, "
                                "thermal)"),
    ("xlo sawtooth 1", "Fix edmd: the wall xlo needs the wall xhi elastic opposite it"),
    ("xhi elastic", "Fix edmd: the wall xhi elastic needs a driving wall xlo"),
    ("xlo sawtooth 1 xhi sticky", "Fix edmd: xhi = sticky is invalid (valid: elastic)"),
    ("xlo sawtooth 1 xhi elastic alpha_w 0", "Fix edmd: alpha_w = 0 is invalid, valid range is "
                                             "0 < alpha_w <= 1"),
    ("xlo sawtooth 1 xhi elastic seed -2", "Fix edmd: seed = -2 is invalid"),
    ("xlo sawtooth 1 xhi elastic thermostat gaussian 1",
     "Fix edmd: thermostat gaussian and the wall xlo exclude each other"),
    ("xlo sine 1 1 position 0.5 xhi elastic", "Fix edmd: the wall xlo (position 0.5 amplitude 1) "
                                              "leaves the box face at 0"),
])
def test_bad_wall_arguments_rejected(lammps, args, message):
    res = lammps(one_disk(2, 5.0, [1.0, 0.0], 0.1, 1, args), check=False)
    assert res.returncode != 0, "LAMMPS accepted it"
    assert "ERROR" in res.log and message in res.log, res.log[-600:]


def test_walls_need_non_periodic_x_and_atoms_in_front(lammps):
    periodic = one_disk(2, 5.0, [1.0, 0.0], 0.1, 1, "xlo sawtooth 1 xhi elastic").replace(
        "boundary f p p", "boundary p p p")
    res = lammps(periodic, name="periodic", check=False)
    assert "Fix edmd: the walls xlo/xhi need a non-periodic x (boundary f p p)" in res.log
    behind = one_disk(2, 0.3, [1.0, 0.0], 0.1, 1, "xlo sawtooth 1 xhi elastic")
    res = lammps(behind, name="behind", check=False)
    assert res.returncode != 0
    assert ("Fix edmd: atom 1 at x = 0.29999999999999999 is not between the walls (contact "
            "with the wall xlo at x = 0 + 0.5") in res.log, res.log[-600:]
