"""fix edmd (event-driven MD of inelastic hard disks/spheres) in small real LAMMPS runs.

Exact identities (two-body collisions, energy balance, restarts) are checked to
round-off; statistical ones (a2, the Enskog collision frequency, Haff's law) against
theory with a tolerance of five standard errors measured from the run itself (blocking
of the time series, or the spread of independent replicas).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from analysis import theory
from analysis.estimators import blocking

Z = 5.0  # tolerance of the statistical tests, in standard errors


def enskog_frequency_2d(n: float, T: float, sigma: float = 1.0, m: float = 1.0) -> float:
    """Enskog collision frequency per disk, 2 n sigma chi(n) sqrt(pi T/m)."""
    return theory.contact_value(n, 2, sigma) * theory.collision_frequency(T / m, n, 2, sigma)


# ---------------------------------------------------------------------------
# scripts

def lattice_system(d=2, n=0.3, nx=16, T=1.0, seed=987):
    """nx^d atoms on a square/cubic lattice of number density n, Maxwellian velocities
    at temperature T with zero total momentum (no overlaps: spacing n^(-1/d) > 1)."""
    z = "-0.5 0.5" if d == 2 else f"0 {nx}"
    return f"""
units lj
dimension {d}
atom_style atomic
atom_modify map array
boundary p p p
lattice {'sq' if d == 2 else 'sc'} {n}
region box block 0 {nx} 0 {nx} {z}
create_box 1 box
create_atoms 1 box
mass 1 1.0
velocity all create {T} {seed} dist gaussian mom yes
timestep 0.1
"""


def moments_series(every, extra=""):
    """Columns: step, the CM-frame energy, sum|c|^2, sum|c|^4, the fix's scalar (injected)
    and vector 1-3 (dissipated, collisions, crossings), the momentum (m = 1), the lab-frame
    energy, extra."""
    return f"""
compute mom all peculiar/moments
compute lab all peculiar/moments frame lab
compute p all reduce sum vx vy
fix series all sample/series {every} series.dat c_mom[1] c_mom[5] c_mom[6] f_md f_md[1] &
    f_md[2] f_md[3] c_p[1] c_p[2] c_lab[1] {extra}
"""


def values(res, tag):
    """Numbers of the last line of the log that starts with ``tag``."""
    line = [ln for ln in res.log.splitlines() if ln.startswith(tag + " ")][-1]
    return np.array([float(x) for x in line.split()[1:]])


# ---------------------------------------------------------------------------
# two-body collisions: exact post-collision velocities

def two_body_expected(x1, x2, v1, v2, alpha, sigma, T):
    """Positions and velocities at time T of two disks/spheres that collide once, and the
    contact normal: v1' = v1 - (1+alpha)/2 (v12.n) n, v2' = v2 + (1+alpha)/2 (v12.n) n,
    v12 = v1 - v2, n = (r1 - r2)/|r1 - r2| at contact."""
    r, u = x1 - x2, v1 - v2
    b, c = r @ u, r @ r - sigma**2
    tc = c / (-b + math.sqrt(b * b - (u @ u) * c))
    assert 0 < tc < T
    c1, c2 = x1 + v1 * tc, x2 + v2 * tc
    nrm = (c1 - c2) / np.linalg.norm(c1 - c2)
    g = (v1 - v2) @ nrm
    w1 = v1 - 0.5 * (1 + alpha) * g * nrm
    w2 = v2 + 0.5 * (1 + alpha) * g * nrm
    return c1 + w1 * (T - tc), c2 + w2 * (T - tc), w1, w2, nrm, g


TWO_BODY = {
    # d, impact offset of atom 2, v1, v2
    "2d-head-on": (2, [0.0, 0.0], [1.0, 0.0], [-1.0, 0.0]),
    "2d-oblique": (2, [0.6, 0.0], [1.0, 0.1], [-0.8, -0.05]),
    "3d-head-on": (3, [0.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
    "3d-oblique": (3, [0.6, 0.3], [1.0, 0.1, 0.05], [-0.8, -0.05, 0.02]),
}


@pytest.mark.parametrize("alpha", [0.5, 1.0])
@pytest.mark.parametrize("case", list(TWO_BODY))
def test_two_body_collision_exact(lammps, case, alpha):
    d, off, v1, v2 = TWO_BODY[case]
    sigma, T = 1.3, 3.0
    x1 = np.array([5.0, 10.0, 10.0][:d])
    x2 = np.array([9.0, 10.0 + off[0], 10.0 + off[1]][:d])
    v1, v2 = np.array(v1), np.array(v2)
    z = "-0.5 0.5" if d == 2 else "0 20"
    zc = lambda x: x[2] if d == 3 else 0.0  # noqa: E731
    vz = lambda v: f"vz {v[2]}" if d == 3 else ""  # noqa: E731
    fmt = " ".join(f"$({q}[{i}]:%.17g)" for i in (1, 2) for q in ("x", "y", "z", "vx", "vy", "vz"))
    res = lammps(f"""
units lj
dimension {d}
atom_style atomic
atom_modify map array
boundary p p p
region box block 0 20 0 20 {z}
create_box 1 box
create_atoms 1 single {x1[0]} {x1[1]} {zc(x1)}
create_atoms 1 single {x2[0]} {x2[1]} {zc(x2)}
mass 1 1.0
set atom 1 vx {v1[0]} vy {v1[1]} {vz(v1)}
set atom 2 vx {v2[0]} vy {v2[1]} {vz(v2)}
timestep 0.25
fix md all edmd alpha {alpha} diameter {sigma}
run 12
print "STATE {fmt}"
print "FIX $(f_md[1]:%.17g) $(f_md[2]) $(f_md:%.17g)"
""")
    s = values(res, "STATE").reshape(2, 6)
    p1, p2, w1, w2, nrm, g = two_body_expected(x1, x2, v1, v2, alpha, sigma, T)
    np.testing.assert_allclose(s[0, :d], p1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s[1, :d], p2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s[0, 3:3 + d], w1, rtol=0, atol=1e-14)
    np.testing.assert_allclose(s[1, 3:3 + d], w2, rtol=0, atol=1e-14)
    # restitution exactly alpha along the contact normal, tangential velocities unchanged
    g_after = (s[0, 3:3 + d] - s[1, 3:3 + d]) @ nrm
    assert g_after == pytest.approx(-alpha * g, rel=1e-13)
    for k in (0, 1):
        vin, vout = (v1, v2)[k], s[k, 3:3 + d]
        np.testing.assert_allclose(vout - (vout @ nrm) * nrm, vin - (vin @ nrm) * nrm, atol=1e-14)
    diss, ncoll, inj = values(res, "FIX")
    assert ncoll == 1 and inj == 0
    assert diss == pytest.approx(0.25 * (1 - alpha**2) * g * g, rel=1e-13, abs=1e-15)


# ---------------------------------------------------------------------------
# elastic gas: conservation, Maxwellian, Enskog collision frequency

def test_elastic_gas_conserves_and_collides_at_enskog_rate(lammps):
    """N = 1024 disks at n = 0.3 (eta = 0.236), alpha = 1, ~1.2e6 collisions.

    Energy and momentum are conserved to round-off.  The velocity distribution stays
    Maxwellian: a2 is that of the microcanonical ensemble, -2/((N-1)d + 2) (-0.001, the
    exact single-particle distribution of a fixed kinetic energy), within its standard
    error.  The collision frequency per disk is Enskog's 2 n sigma chi(n) sqrt(pi T) with
    Henderson's chi, T = 2 E/(d(N-1)), within five standard errors (blocking of the rate
    per sampling interval).  A 5e6-collision run of the same gas measured -0.10 +- 0.05 %
    (Henderson's chi is good to ~0.1 % at this density).
    """
    d, n, nx, dt, every = 2, 0.3, 32, 0.3, 10
    N = nx * nx
    res = lammps(lattice_system(d, n, nx) + f"timestep {dt}\nfix md all edmd alpha 1\n"
                 + moments_series(every) + "run 4800\n")
    s = res.table("series.dat")
    E, S2, S4, ncoll, px, py = s[:, 1], s[:, 2], s[:, 3], s[:, 6], s[:, 8], s[:, 9]
    assert ncoll[-1] > 1.1e6
    assert np.abs(E - E[0]).max() < 1e-11 * E[0]
    assert np.abs(px).max() < 1e-12 and np.abs(py).max() < 1e-12  # sum of velocities
    skip = len(s) // 10  # the lattice melts in a few collisions per disk
    a2 = d / (d + 2) * N * S4[skip:] / S2[skip:] ** 2 - 1
    ba = blocking(a2)
    assert ba.reliable
    a2_micro = -2.0 / ((N - 1) * d + 2)
    assert abs(ba.mean - a2_micro) < Z * ba.se, (ba.mean, ba.se)
    T = 2 * E[0] / (d * (N - 1))
    rate = 2 * np.diff(ncoll[skip:]) / N / (every * dt)
    br = blocking(rate)
    assert br.reliable
    nu = enskog_frequency_2d(n, T)
    assert abs(br.mean - nu) < Z * br.se, (br.mean, br.se, nu)
    assert br.se < 2e-3 * nu  # the test resolves a 1 % error of the collision rule


@pytest.mark.slow
def test_elastic_gas_over_1e7_collisions(lammps):
    """The gas above for 1e7 collisions (about 15 s) with the overlap check after every step
    (`check yes`): the energy to round-off over the whole run, the momentum zero, no pair
    ever closer than sigma (1 - 1e-10), and the collision frequency Enskog's within its
    error and within 0.5 %."""
    d, n, nx, dt, every = 2, 0.3, 32, 0.3, 50
    N = nx * nx
    res = lammps(lattice_system(d, n, nx) + f"timestep {dt}\nfix md all edmd alpha 1 check yes\n"
                 + moments_series(every) + "run 40000\n")
    s = res.table("series.dat")
    E, ncoll, px, py = s[:, 1], s[:, 6], s[:, 8], s[:, 9]
    assert ncoll[-1] > 1e7
    assert np.abs(E - E[0]).max() < 1e-10 * E[0]
    assert np.abs(px).max() < 1e-11 and np.abs(py).max() < 1e-11
    skip = len(s) // 20
    T = 2 * E[0] / (d * (N - 1))
    br = blocking(2 * np.diff(ncoll[skip:]) / N / (every * dt))
    nu = enskog_frequency_2d(n, T)
    assert br.reliable and abs(br.mean - nu) < Z * br.se, (br.mean, br.se, nu)
    assert abs(br.mean / nu - 1) < 0.005


# ---------------------------------------------------------------------------
# exact identities

def gaussian_gamma(alpha, d, n, T=1.0):
    """The anti-drag rate that holds the Enskog gas at temperature T: gamma = zeta/2."""
    chi = theory.contact_value(n, d)
    return 0.5 * chi * theory.cooling_rate(T, alpha, d, n)


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("thermo, alpha", [("none", 0.7), ("gaussian", 0.5), ("noise", 0.8)])
def test_energy_balance_exact(lammps, d, thermo, alpha):
    """E(t) - E(0) = injected - dissipated to round-off, sample by sample (CM frame)."""
    n = 0.3
    th = {"none": "none", "gaussian": f"gaussian {gaussian_gamma(alpha, d, n)}",
          "noise": "noise 0.3 17 kick 0.05"}[thermo]
    nx = 16 if d == 2 else 6
    res = lammps(lattice_system(d, n, nx) + f"fix md all edmd alpha {alpha} thermostat {th}\n"
                 + moments_series(5) + "run 500\n")
    s = res.table("series.dat")
    E, inj, diss, ncoll = s[:, 1], s[:, 4], s[:, 5], s[:, 6]
    assert ncoll[-1] > 2000
    np.testing.assert_allclose(E - E[0], inj - diss, rtol=0, atol=1e-11 * (E[0] + diss[-1]))
    if thermo == "none":
        assert np.all(inj == 0) and np.all(np.diff(E) <= 0)
    else:
        assert inj[-1] > 0.5 * diss[-1]


@pytest.mark.parametrize("d", [2, 3])
def test_gaussian_thermostat_exact_growth(lammps, d):
    """Elastic gas with the anti-drag thermostat: E(t) = E(0) exp(2 gamma t) exactly."""
    gamma, dt = 0.01, 0.1
    nx = 16 if d == 2 else 6
    res = lammps(lattice_system(d, 0.3, nx) + f"fix md all edmd alpha 1 thermostat gaussian "
                 f"{gamma}\n" + moments_series(10) + "run 400\n")
    s = res.table("series.dat")
    t, E = s[:, 0] * dt, s[:, 1]
    np.testing.assert_allclose(E, E[0] * np.exp(2 * gamma * t), rtol=1e-11)
    np.testing.assert_allclose(E - E[0], s[:, 4], rtol=1e-9, atol=1e-12)  # injected = dE
    assert s[-1, 6] > 1000


@pytest.mark.parametrize("d, alpha", [(2, 0.9), (3, 0.8)])
def test_no_overlaps_over_1e5_collisions(lammps, d, alpha):
    """check yes asserts after every step that every pair distance is >= sigma (1 - 1e-10)
    (the run stops with an error naming the pair otherwise); n sigma^d = 0.3, the
    stationary state of the Gaussian thermostat at T ~ 1."""
    n = 0.3
    nx, steps = (32, 700) if d == 2 else (10, 450)
    res = lammps(lattice_system(d, n, nx) + f"timestep 0.2\nfix md all edmd alpha {alpha} "
                 f"thermostat gaussian {gaussian_gamma(alpha, d, n)} check yes\nrun {steps}\n"
                 "print \"NCOLL $(f_md[2])\"\n")
    assert values(res, "NCOLL")[0] > 1e5


@pytest.mark.parametrize("d", [2, 3])
def test_white_noise_injects_its_strength(lammps, d):
    """White noise (xi2, kicks every tau_k, less their mean): every kick injects on average
    exactly (N - 1) d xi2 tau_k / 2, whatever the velocities; the measured injection rate
    over the run is (N - 1) d xi2 / 2 within five standard errors (blocking of the
    injection per sampling interval).  Momentum stays zero to round-off, and the kicks
    come every tau_k."""
    xi2, tau, dt, every = 0.4, 0.05, 0.2, 5
    nx = 16 if d == 2 else 6
    N = nx**d
    res = lammps(lattice_system(d, 0.3, nx) + f"timestep {dt}\nfix md all edmd alpha 0.9 "
                 f"thermostat noise {xi2} 3 kick {tau}\n" + moments_series(every, "f_md[11]")
                 + "run 4000\n")
    s = res.table("series.dat")
    inj, px, py, kicks = s[:, 4], s[:, 8], s[:, 9], s[:, 11]
    assert kicks[-1] == round(4000 * dt / tau)
    assert np.abs(px).max() < 1e-11 * N and np.abs(py).max() < 1e-11 * N
    rate = np.diff(inj) / (every * dt)
    b = blocking(rate)
    assert b.reliable
    expect = (N - 1) * d * xi2 / 2
    assert abs(b.mean - expect) < Z * b.se, (b.mean, b.se, expect)
    assert b.se < 0.02 * expect


@pytest.mark.parametrize("xi2", [0.4, 0.001])
def test_white_noise_default_kick_interval(lammps, xi2):
    """Without keyword kick, tau_k is the time in which the noise injects 1 % of the kinetic
    energy, 0.01 T/xi2, at most one Enskog mean free time (xi2 = 0.001: the cap), at the
    setup temperature."""
    n, nx, T = 0.3, 16, 1.0
    res = lammps(lattice_system(2, n, nx, T=T) + "timestep 1.0\nfix md all edmd alpha 0.9 "
                 f"thermostat noise {xi2} 3\nrun 20\nprint \"KICKS $(f_md[11])\"\n")
    # velocity create gives T exactly (N - 1 dof)
    tau = min(0.01 * T / xi2, 1.0 / enskog_frequency_2d(n, T))
    assert values(res, "KICKS")[0] == math.floor(20.0 / tau + 1e-9)


def test_workflow_kick_interval_is_the_fixs_default(lammps):
    """edmd-homogeneous always passes tau_k; at alpha = 0.99 it is the cap, one Enskog mean
    free time 1/chi (in the workflow's unit 1/nu), the interval fix edmd takes without
    keyword kick at the same temperature: the two count the same kicks."""
    from workflow import plan
    from workflow.schema import HomogeneousParameters

    n, nx = 0.3, 16
    run = HomogeneousParameters(method="edmd-homogeneous", N=nx * nx, alpha=0.99, density=n,
                                thermostat="stochastic", seed=1, production=100,
                                sample_every=1.0)
    chi = theory.contact_value(n, 2)
    assert plan.kick_interval(run) == 1.0 / chi  # the cap binds at alpha = 0.99
    T, xi2 = plan.expected_temperature(run), plan.thermostat_parameter(run)
    tau = plan.kick_interval(run) / theory.collision_frequency(T, n, 2)  # time units
    steps, dt = 20, 0.37 * tau
    res = lammps(lattice_system(2, n, nx, T=T) + f"timestep {dt!r}\nfix md all edmd alpha "
                 f"0.99 thermostat noise {xi2!r} 3\nrun {steps}\nprint \"KICKS $(f_md[11])\"\n")
    assert values(res, "KICKS")[0] == math.floor(steps * dt / tau + 1e-9) == 7


# ---------------------------------------------------------------------------
# free cooling: Haff's law at the Enskog rate

def test_haff_law_enskog_rate(lammps):
    """Free cooling of 1024 disks at n = 0.1, alpha = 0.98, over ~20 collisions per disk
    (homogeneous phase): sqrt(T(0)/T(t)) = 1 + zeta(T(0)) t/2 with the Enskog cooling rate
    zeta = chi(n) (1 - alpha^2) nu (1 + 3 a2/16)/d (theory.cooling_rate, a2 of the HCS).
    The slope of each of 16 replicas (independent velocities, each melted from the lattice
    for 20 collisions per disk at alpha = 1) is fitted; their mean is compared with theory
    within five standard errors of the mean.  (At alpha = 0.9 the gas cools 2 % slower
    than Enskog predicts: precollisional velocity correlations; alpha near 1 avoids them.)
    """
    d, n, nx, alpha, nrep = 2, 0.1, 32, 0.98, 16
    N = nx * nx
    chi = theory.contact_value(n, 2)
    nu0 = chi * theory.collision_frequency(1.0, n, d)
    dt = 0.2 / nu0
    melt, steps = int(20 / nu0 / dt), int(24 / nu0 / dt)
    res = lammps(lattice_system(d, n, nx) + f"""
timestep {dt}
variable rep loop {nrep}
label again
velocity all create 1.0 $(v_rep*7+3) dist gaussian mom yes
fix melt all edmd alpha 1
run {melt}
unfix melt
velocity all scale 1.0
reset_timestep 0
fix md all edmd alpha {alpha}
compute mom all peculiar/moments
fix series all sample/series 5 s${{rep}}.dat c_mom[1] f_md[2]
run {steps}
unfix series
unfix md
uncompute mom
next rep
jump SELF again
""")
    slopes = []
    for k in range(1, nrep + 1):
        s = res.table(f"s{k}.dat")
        t, T = s[:, 0] * dt, 2 * s[:, 1] / (d * (N - 1))
        y = np.sqrt(T[0] / T) - 1
        slopes.append(np.sum(t * y) / np.sum(t * t))
        assert 15 < 2 * s[-1, 2] / N < 30
    slopes = np.array(slopes)
    mean, sem = slopes.mean(), slopes.std(ddof=1) / math.sqrt(nrep)
    zeta = chi * theory.cooling_rate(1.0, alpha, d, n, a2=theory.a2_hcs(alpha, d))
    assert abs(mean - zeta / 2) < Z * sem, (mean, sem, zeta / 2)
    assert sem < 0.01 * zeta / 2  # resolves the Enskog factor (chi = 1.14) many times over


# ---------------------------------------------------------------------------
# restarts: bit for bit

RESTART_CASES = {  # d, initial temperature, fix arguments
    "none": (2, 100.0, "alpha 0.95"),
    "gaussian-tc": (3, 1.0, "alpha 0.5 thermostat gaussian 0.3 tc 0.02"),
    "noise": (2, 1.0, "alpha 0.8 thermostat noise 0.5 5"),  # the default kick interval
}
FINAL = ("write_dump all custom final.txt id x y z vx vy vz ix iy iz modify sort id "
         "format float %.17g\n"
         "print \"FIX $(f_md:%.17g) $(f_md[1]:%.17g) $(f_md[2]) $(f_md[3]) $(f_md[5]) "
         "$(f_md[6]) $(f_md[7])\"\n")


def dump_atoms(path):
    """The atom rows of a one-frame text dump, as written (strings: exact)."""
    lines = path.read_text().splitlines()
    start = next(k for k, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS")) + 1
    return [ln.split() for ln in lines[start:]]


def restart_head(d):
    return f"units lj\ndimension {d}\natom_style atomic\natom_modify map array\n"


@pytest.mark.parametrize("case", list(RESTART_CASES))
@pytest.mark.parametrize("how", ["restart-command", "write_restart"])
def test_restart_bit_for_bit(lammps, case, how):
    """2000 steps uninterrupted against 1000 steps, a restart file, 1000 steps resumed from
    it: the final positions, velocities, image flags and the fix's outputs agree exactly.
    `restart 1000` writes the file inside the run (the calendar is rebuilt at that step);
    write_restart between two runs (each run's setup rebuilds it)."""
    d, T, args = RESTART_CASES[case]
    nx = 16 if d == 2 else 6
    head = lattice_system(d, 0.3, nx, T=T) + f"fix md all edmd {args}\n"
    if how == "restart-command":
        full = head + "restart 1000 r.*\nrun 2000\n" + FINAL
        rst = "r.1000"
    else:
        full = head + "run 1000\nwrite_restart r.half\nrun 1000\n" + FINAL
        rst = "r.half"
    ref = lammps(full, name="full")
    resumed = lammps(restart_head(d) + f"read_restart {ref.cwd / rst}\nfix md all edmd {args}\n"
                     "run 1000\n" + FINAL, name="resumed")
    a, b = dump_atoms(ref.cwd / "final.txt"), dump_atoms(resumed.cwd / "final.txt")
    assert len(a) == nx**d and a == b  # %.17g: equal strings are equal doubles
    fa, fb = values(ref, "FIX"), values(resumed, "FIX")
    assert np.array_equal(fa, fb)
    assert fa[2] > 2e4  # collisions: a chaotic trajectory, any lost bit would show
    if "tc" in args:
        assert fa[6] > 0  # elastic TC collisions happened (the per-atom clocks restart too)


def test_same_input_same_run(lammps):
    script = lambda seed: (lattice_system(2, 0.3, 12, seed=seed)  # noqa: E731
                           + "fix md all edmd alpha 0.7\n" + moments_series(10) + "run 300\n")
    a = lammps(script(987), name="a").table("series.dat")
    b = lammps(script(987), name="b").table("series.dat")
    c = lammps(script(988), name="c").table("series.dat")
    assert np.array_equal(a, b)
    assert not np.array_equal(a[1:, 1], c[1:, 1])


# ---------------------------------------------------------------------------
# LAMMPS keeps the atoms: other fixes, dumps

def test_atom_sorting_does_not_change_the_trajectory(lammps):
    """LAMMPS may reorder the atoms (atom_modify sort): fix edmd follows them by tag, and
    the trajectory is the same bit for bit."""
    def run(sort, name):
        script = lattice_system(2, 0.3, 12).replace(
            "atom_modify map array", f"atom_modify map array sort {sort}")
        res = lammps(script + "fix md all edmd alpha 0.8\nrun 300\n" + FINAL, name=name)
        return dump_atoms(res.cwd / "final.txt"), values(res, "FIX")
    (a, fa), (b, fb) = run("0 0.0", "unsorted"), run("7 2.0", "sorted")
    assert a == b and np.array_equal(fa, fb) and fa[2] > 1000


@pytest.mark.parametrize("thermo", ["none", "gaussian 0.05"])
def test_velocities_changed_by_another_fix(lammps, thermo):
    """White-noise kicks of fix thermostat/stochastic at the end of every step: fix edmd
    sees the changed velocities at the start of the next step (its kick hook, or a rebuild
    with the Gaussian thermostat).  No overlap, and the energy balance holds exactly:
    E(t) - E(0) = kicks + injected - dissipated."""
    res = lammps(lattice_system(2, 0.3, 16) + f"""
fix md all edmd alpha 0.8 thermostat {thermo} check yes
fix heat all thermostat/stochastic 0.5 77
""" + moments_series(5, "f_heat") + "run 400\n")
    s = res.table("series.dat")
    E, inj, diss, heat = s[:, 1], s[:, 4], s[:, 5], s[:, 11]
    assert s[-1, 6] > 2000 and heat[-1] > 10
    np.testing.assert_allclose(E - E[0], heat + inj - diss, rtol=0, atol=1e-10 * E.max())


def test_dump_positions_in_box_and_continuous(lammps):
    """Positions are wrapped into the box and the image flags follow: the unwrapped
    displacement between consecutive steps never exceeds the largest possible speed
    (sqrt(2 E), elastic gas) times dt."""
    nx, n, dt = 8, 0.1, 0.5
    res = lammps(lattice_system(2, n, nx, T=4.0) + f"""timestep {dt}
fix md all edmd alpha 1
dump d all custom 1 d.txt id x y ix iy
dump_modify d sort id format float %.17g
run 60
print "E $(ke*atoms:%.17g) $(f_md[2]) $(f_md[3]) $(xhi:%.17g)"
""")
    E, ncoll, ncross, L = values(res, "E")
    assert ncoll > 100 and ncross > 100
    frames = []
    with open(res.cwd / "d.txt") as f:
        lines = f.read().split("ITEM: TIMESTEP\n")[1:]
    for block in lines:
        rows = block.split("ITEM: ATOMS id x y ix iy\n")[1].split("\n")
        frames.append(np.array([[float(v) for v in r.split()] for r in rows if r.strip()]))
    fr = np.array(frames)
    x, img = fr[:, :, 1:3], fr[:, :, 3:5]
    assert x.min() >= 0.0 and x.max() < L
    xu = x + img * L
    step = np.linalg.norm(np.diff(xu, axis=0), axis=2)
    assert step.max() <= math.sqrt(2 * E) * dt * (1 + 1e-12)
    assert np.abs(np.diff(img, axis=0)).max() == 1  # atoms did cross the box


# ---------------------------------------------------------------------------
# inelastic collapse and the TC model

def test_inelastic_collapse_names_tc_and_tc_resolves_it(lammps):
    """A dense gas (n = 0.6) at alpha = 0.1 collapses (infinitely many collisions in a
    finite time): the run stops with an error naming the keyword tc instead of hanging.
    With the TC model (t_c = 1e-4) it runs, and some collisions are elastic."""
    script = lattice_system(2, 0.6, 10) + "timestep 1.0\nfix md all edmd alpha 0.1 {}\n" \
        "run 50\nprint \"TC $(f_md[2]) $(f_md[7])\"\n"
    res = lammps(script.format(""), name="collapse", check=False)
    assert res.returncode != 0
    assert "collisions per atom in step" in res.log and "keyword tc t_c" in res.log
    ok = lammps(script.format("tc 1e-4 check yes"), name="tc")
    ncoll, nelastic = values(ok, "TC")
    assert ncoll > 1000 and nelastic > 0


# ---------------------------------------------------------------------------
# input checks

SMALL = lattice_system(2, 0.3, 4)  # 16 disks in a box of 7.3 diameters


@pytest.mark.parametrize("args, message", [
    ("alpha 0", "Fix edmd: alpha = 0 is invalid, valid range is 0 < alpha <= 1"),
    ("alpha 1.5", "Fix edmd: alpha = 1.5 is invalid, valid range is 0 < alpha <= 1"),
    ("diameter 1", "Fix edmd: missing required keyword alpha"),
    ("alpha", "Fix edmd: keyword alpha needs a value"),
    ("alpha 0.5 diameter -1", "Fix edmd: diameter = -1 is invalid, valid range is diameter > 0"),
    ("alpha 0.5 thermostat gaussian 0",
     "Fix edmd: thermostat gaussian gamma = 0 is invalid, valid range is gamma > 0"),
    ("alpha 0.5 thermostat stochastic 1",
     "Fix edmd: thermostat 'stochastic' is unknown (valid: none, gaussian, noise)"),
    ("alpha 0.5 thermostat noise 0 3", "Fix edmd: thermostat noise xi2 = 0 is invalid, valid "
                                       "range is thermostat noise xi2 > 0"),
    ("alpha 0.5 thermostat noise 1", "Fix edmd: thermostat noise needs a seed S"),
    ("alpha 0.5 thermostat noise 1 -4", "Fix edmd: thermostat noise seed = -4 is invalid"),
    ("alpha 0.5 thermostat noise 1 4 kick 0", "Fix edmd: kick = 0 is invalid, valid range is "
                                              "kick > 0"),
    ("alpha 0.5 kick 0.1", "Fix edmd: keyword kick belongs to thermostat noise"),
    ("alpha 0.5 tc -1", "Fix edmd: tc = -1 is invalid, valid range is tc > 0"),
    ("alpha 0.5 check maybe", "Fix edmd: check = maybe is invalid (valid: yes, no)"),
    ("alpha 0.5 cell 0.5", "Fix edmd: cell = 0.5 is invalid, valid range is cell >= diameter = 1"),
    ("alpha 0.5 rebuild sometimes", "Fix edmd: rebuild = sometimes is invalid (valid: restart, every)"),
    ("alpha 0.5 seed 3", "Fix edmd: keywords position, seed and alpha_w belong to the wall xlo"),
    ("alpha 0.5 walls 3", "Fix edmd: unknown keyword 'walls'"),
    ("alpha 0.5 diameter 3", "holds fewer than 3 cells of side diameter = 3: make the box at "
                             "least 3 diameters wide"),
    ("alpha 0.5 diameter 1.9", "overlap at setup: distance 1.82"),
])
def test_bad_arguments_rejected(lammps, args, message):
    res = lammps(SMALL + f"fix md all edmd {args}\nrun 1\n", check=False)
    assert res.returncode != 0, "LAMMPS accepted it"
    assert "ERROR" in res.log and message in res.log, res.log[-600:]


@pytest.mark.parametrize("change, message", [
    ("fix nve all nve", "Fix edmd moves the atoms of group all itself, but fix nve (style nve) "
                        "also integrates some of them"),
    ("change_box all boundary f p p", "Fix edmd needs a box periodic along x (boundary p p p), "
                                      "or the walls xlo and xhi along x"),
    ("fix grow all deform 1 x scale 1.01", "Fix edmd: the box changed during a run; fix edmd "
                                           "needs a fixed box"),
])
def test_bad_systems_rejected(lammps, change, message):
    res = lammps(SMALL + f"{change}\nfix md all edmd alpha 0.5\nrun 2\n", check=False)
    assert res.returncode != 0, "LAMMPS accepted it"
    assert message in res.log, res.log[-600:]


def test_units_other_than_lj_rejected(lammps):
    res = lammps(SMALL.replace("units lj", "units real") + "fix md all edmd alpha 0.5\nrun 1\n",
                 check=False)
    assert res.returncode != 0
    assert ("Fix edmd: units real is not supported: this style assumes units lj "
            "(m = sigma = k_B = 1)") in res.log, res.log[-600:]


def test_unequal_masses_rejected(lammps):
    res = lammps(SMALL.replace("create_box 1 box", "create_box 2 box").replace(
        "mass 1 1.0", "mass 1 1.0\nmass 2 2.0\nset atom 5 type 2") +
        "fix md all edmd alpha 0.5\nrun 1\n", check=False)
    assert res.returncode != 0
    assert "Fix edmd needs equal masses in the group, found 1 to 2" in res.log, res.log[-600:]


def test_refuses_two_ranks(lammps):
    res = lammps(SMALL + "fix md all edmd alpha 0.5\nrun 1\n", np_ranks=2, check=False)
    assert res.returncode != 0
    assert ("Fix edmd runs on one MPI rank, found 2 ranks; run independent systems in parallel "
            "with granfluct sweep") in res.log + res.stdout


# ---------------------------------------------------------------------------
# the engine's trajectory, bit for bit, against the one recorded

TRAJECTORY_FILE = Path(__file__).parent / "data" / "edmd_trajectories.json"
TRAJECTORY_CASES = {  # what the engine's templates and drives do: d, system, fix arguments
    "2d-none": (2, "lattice", "alpha 0.8"),
    "3d-none": (3, "lattice", "alpha 0.9"),
    "2d-gaussian": (2, "lattice", "alpha 0.7 thermostat gaussian 0.2"),
    "3d-gaussian-tc": (3, "lattice", "alpha 0.5 thermostat gaussian 0.3 tc 0.02"),
    "2d-noise": (2, "lattice", "alpha 0.8 thermostat noise 0.5 5"),
    "2d-sine": (2, "walls", "sine 0.3 20.0 alpha_w 0.95 position 0.0"),
    "2d-sawtooth": (2, "walls", "sawtooth 1.0"),
    "2d-thermal": (2, "walls", "thermal 1.5 seed 7"),
    "3d-thermal": (3, "walls", "thermal 1.5 seed 7"),
}


def trajectory_digest(lammps, case: str) -> str:
    """SHA-256 of the final atoms (%.17g) and of the fix's outputs after a short run."""
    import hashlib

    from test_edmd_walls import walled_gas

    d, system, args = TRAJECTORY_CASES[case]
    if system == "lattice":
        script = lattice_system(d, 0.3, 12 if d == 2 else 5) + f"fix md all edmd {args}\n"
        steps = 200
    else:
        script = walled_gas(d, args, N=200)
        steps = 500
    res = lammps(script + f"run {steps}\n" + FINAL + "print \"WALLS $(f_md[8]) "
                 "$(f_md[10]:%.17g) $(f_md[11]) $(f_md[12])\"\n", name=case)
    assert values(res, "FIX")[2] > 1000  # chaotic: a changed bit anywhere shows
    text = "\n".join(" ".join(row) for row in dump_atoms(res.cwd / "final.txt"))
    text += "\n" + [ln for ln in res.log.splitlines() if ln.startswith("FIX ")][-1]
    text += "\n" + [ln for ln in res.log.splitlines() if ln.startswith("WALLS ")][-1]
    return hashlib.sha256(text.encode()).hexdigest()


@pytest.mark.parametrize("case", list(TRAJECTORY_CASES))
def test_trajectory_is_the_recorded_one(lammps, case):
    """A refactoring of the engine leaves every trajectory as it was, bit for bit.  A change
    of the algorithm (event order, arithmetic) changes them: the file is then regenerated
    on purpose, with `GRANFLUCT_RECORD_TRAJECTORIES=1 pytest tests/test_edmd.py -k recorded`,
    and the commit says why."""
    import json
    import os

    digest = trajectory_digest(lammps, case)
    if os.environ.get("GRANFLUCT_RECORD_TRAJECTORIES") == "1":
        record = json.loads(TRAJECTORY_FILE.read_text()) if TRAJECTORY_FILE.exists() else {}
        record[case] = digest
        TRAJECTORY_FILE.write_text(json.dumps(dict(sorted(record.items())), indent=1) + "\n")
    recorded = json.loads(TRAJECTORY_FILE.read_text())[case]
    assert digest == recorded, f"{case}: the trajectory changed"
