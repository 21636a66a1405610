"""The granfluct LAMMPS plugin in small real LAMMPS runs.

Exact identities are checked to round-off; statistical ones with a tolerance of
five standard errors computed from the run itself.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from workflow.calibration import measure_restitution

# ---------------------------------------------------------------------------
# scripts

def dsmc_script(d=2, N=200, alpha=0.5, thermo="stochastic 1.0", dt=0.5, nsteps=400, nevery=10,
                extra_fix="", seed=11, density=0.04):
    z = "-0.5 0.5" if d == 2 else "0 1"
    return f"""
units lj
dimension {d}
atom_style atomic
atom_modify map array sort 0 0.0
boundary p p p
region box block 0 1 0 1 {z}
create_box 1 box
create_atoms 1 random {N} 4321 box
mass 1 1.0
velocity all create 1.0 987 dist gaussian mom yes
neighbor 0.0 nsq
neigh_modify every 1000000000 delay 0 check no
comm_modify cutoff 0.0
timestep {dt}
fix gas all dsmc alpha {alpha} density {density} seed {seed} thermostat {thermo} {extra_fix}
compute mom all peculiar/moments frame com
fix out all ave/time {nevery} 1 {nevery} c_mom[1] f_gas f_gas[1] f_gas[2] f_gas[4] file out.dat format " %.17g"
run {nsteps}
"""


def md_free_script(thermo_fix, N=400, dt=0.01, nsteps=2000, nevery=100, pair=""):
    """Disks without interactions (no pair style) unless ``pair`` is given."""
    side = max(100, int(2 * math.sqrt(N)))
    overlap = "overlap 1.0 maxtry 1000" if pair else ""  # free disks may overlap
    return f"""
units lj
dimension 2
atom_style sphere
atom_modify map array
boundary p p p
comm_modify vel yes
region box block 0 {side} 0 {side} -0.5 0.5
create_box 1 box
create_atoms 1 random {N} 4321 box {overlap}
set group all diameter 1.0
set group all mass 1.0
velocity all create 1.0 987 dist gaussian mom yes
{pair}
timestep {dt}
fix integrate all nve/sphere disc
fix heat all {thermo_fix}
fix twod all enforce2d
compute mom all peculiar/moments frame com
compute lab all peculiar/moments frame lab
variable px equal vcm(all,x)
variable py equal vcm(all,y)
fix out all ave/time {nevery} 1 {nevery} c_mom[1] f_heat v_px v_py c_lab[1] file out.dat format " %.17g"
run {nsteps}
"""


def _brownian_sigma(E, dt_sample, xi2):
    """Standard error of the energy injected by white noise up to each sample.

    d(v^2/2) = v.dW + (d/2) xi2 dt, so the martingale part has variance
    xi2 * int 2 E(t) dt (m = 1).
    """
    return np.sqrt(xi2 * np.concatenate([[0.0], np.cumsum(2.0 * E[:-1] * dt_sample)]))


# ---------------------------------------------------------------------------
# fix dsmc

@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("thermo", ["stochastic 0.3", "gaussian 0.05", "none"])
def test_dsmc_energy_balance_exact(lammps, d, thermo):
    """E(t) - E(0) = injected - dissipated, to round-off, sample by sample."""
    out = lammps(dsmc_script(d=d, thermo=thermo, dt=2.0, nsteps=200)).table("out.dat")
    E, inj, diss, ncoll = out[:, 1], out[:, 2], out[:, 3], out[:, 4]
    assert ncoll[-1] > 1000
    np.testing.assert_allclose(E - E[0], inj - diss, rtol=0, atol=1e-9 * (abs(inj).max() + E[0]))
    if thermo == "none":
        assert np.all(np.diff(E) < 0) and np.all(inj == 0)


@pytest.mark.parametrize("d", [2, 3])
def test_dsmc_white_noise_heating_rate(lammps, d):
    """Elastic gas with white noise: <E(t) - E(0)> = (N-1) d xi2 t / 2 (CM frame).

    N = 20000 makes the relative standard error about 0.7 %, so a 4 % error in
    the rate fails the 5-sigma test.
    """
    N, xi2, dt, nevery = 20000, 0.5, 0.5, 10
    out = lammps(dsmc_script(d=d, N=N, alpha=1.0, thermo=f"stochastic {xi2}", dt=dt, nsteps=200,
                             nevery=nevery, density=1e-3)).table("out.dat")
    t = out[:, 0] * dt
    E = out[:, 1]
    expected = (N - 1) * d * xi2 * t / 2
    sigma = _brownian_sigma(E, nevery * dt, xi2)
    dev = (E - E[0] - expected)[1:] / sigma[1:]
    assert np.all(np.abs(dev) < 5), dev.max()
    np.testing.assert_allclose(E - E[0], out[:, 2], rtol=1e-10, atol=1e-9)  # injected = dE


@pytest.mark.parametrize("d", [2, 3])
def test_dsmc_gaussian_growth_exact(lammps, d):
    """Elastic gas with the anti-drag thermostat: E(t) = E(0) exp(2 gamma t) exactly."""
    gamma, dt = 0.01, 0.5
    out = lammps(dsmc_script(d=d, alpha=1.0, thermo=f"gaussian {gamma}", dt=dt, nsteps=400)
                 ).table("out.dat")
    t = out[:, 0] * dt
    np.testing.assert_allclose(out[:, 1], out[0, 1] * np.exp(2 * gamma * t), rtol=1e-10)
    assert out[-1, 4] > 1000  # it did collide


def test_dsmc_stochastic_majorant_rarely_exceeded(lammps):
    """White noise: the majorant 2 wmax_factor max|v| over the up-to-date speeds bounds the
    kicked velocities only in probability.  A candidate above the majorant it was drawn
    with is counted (fix vector 4): about 2e-6 of the candidates at the default factor 1.1
    (1 in 5.5e5 here), none with factor 1.2, many if the bound stopped following the
    speeds."""
    res = lammps(dsmc_script(N=300, thermo="stochastic 1.0", dt=5.0, nsteps=400) +
                 "print 'VIOL $(f_gas[4]) CAND $(f_gas[3])'\n")
    viol, cand = (float(x) for x in
                  [line for line in res.log.splitlines() if line.startswith("VIOL")][-1].split()[1::2])
    assert cand > 1e5 and viol / cand < 2e-5


def test_dsmc_same_seed_same_numbers(lammps):
    a = lammps(dsmc_script(), name="a").table("out.dat")
    b = lammps(dsmc_script(), name="b").table("out.dat")
    c = lammps(dsmc_script(seed=12), name="c").table("out.dat")
    assert np.array_equal(a, b)
    assert not np.array_equal(a[1:, 1], c[1:, 1])


def test_dsmc_restart_continuity(lammps):
    """A run resumed from a restart file continues the same trajectory, bit for bit."""
    full = dsmc_script(nsteps=200).replace("run 200", "run 200\nwrite_restart half.rst\nrun 200")
    ref = lammps(full, name="full").table("out.dat")
    half = lammps(dsmc_script(nsteps=200) + "write_restart half.rst\n", name="half")
    resumed = dsmc_script(nsteps=200).split("mass 1 1.0")[1]
    head = "units lj\ndimension 2\natom_style atomic\natom_modify map array sort 0 0.0\n" \
           f"read_restart {half.cwd / 'half.rst'}\n"
    resumed = head + resumed.replace("velocity all create 1.0 987 dist gaussian mom yes", "")
    res = lammps(resumed, name="resumed").table("out.dat")
    end = ref[ref[:, 0] == 400][0]
    np.testing.assert_array_equal(res[res[:, 0] == 400][0], end)


def test_dsmc_refuses_two_ranks(lammps):
    res = lammps(dsmc_script(), np_ranks=2, check=False)
    assert res.returncode != 0
    assert "runs on one MPI rank, found 2 ranks" in res.log + res.stdout


# ---------------------------------------------------------------------------
# fix dsmc substeps: K DSMC steps inside one LAMMPS step, each one sampled

SUBSTEP_VALUES = "f_gas[6] f_gas[7] f_gas[8] f_gas f_gas[1] f_gas[2] f_gas[3] f_gas[4]"


def substep_script(d, thermo, K, nsteps, dt=0.5, N=120, series="substeps gas", M=1, alpha=0.5):
    """dsmc_script's gas (N >= 64: the none/gaussian kernel uses its speed classes) in
    LAMMPS steps of K DSMC steps of ``dt`` (timestep K dt, exact for K a power of 2), for
    ``nsteps`` DSMC steps, sampled by fix sample/series (``series``: its sub-step keyword,
    "" for a row per LAMMPS step) into ser.dat.  ``M`` > 1 (gaussian): each DSMC step is
    M samples of dt/M (fix dsmc samples M), ``nsteps`` then counting samples."""
    extra = f"substeps {K}" + (f" samples {M}" if M > 1 else "")
    head = dsmc_script(d=d, N=N, thermo=thermo, dt=K * dt, extra_fix=extra, alpha=alpha)
    head = head[:head.index("compute mom")]
    return head + (f"fix s all sample/series 1 ser.dat {SUBSTEP_VALUES} {series}\n"
                   f"run {nsteps // (K * M)}\n")


@pytest.mark.parametrize("d, thermo", [(2, "none"), (2, "stochastic 0.3"), (2, "gaussian 0.05"),
                                       (3, "stochastic 0.3"), (3, "gaussian 0.05")])
def test_dsmc_substeps_same_series_as_short_steps(lammps, d, thermo):
    """K = 8 DSMC steps per LAMMPS step, sampled at each: the same series file, byte for
    byte, as 8 times as many LAMMPS steps of dt/8 (one DSMC step each); and the same rows as
    the short steps sampled at the end of each LAMMPS step (no substeps keyword)."""
    nsteps = 480
    sub = lammps(substep_script(d, thermo, 8, nsteps), name="sub")
    short = lammps(substep_script(d, thermo, 1, nsteps), name="short")
    plain = lammps(substep_script(d, thermo, 1, nsteps, series=""), name="plain")
    assert (sub.cwd / "ser.dat").read_bytes() == (short.cwd / "ser.dat").read_bytes()
    rows = sub.table("ser.dat")
    np.testing.assert_array_equal(rows[:, 0], np.arange(nsteps + 1))
    np.testing.assert_array_equal(rows, plain.table("ser.dat"))
    # it collided, and the sampled energy follows the tallies: E - E0 = injected - dissipated
    E, inj, diss, ncoll = rows[:, 1], rows[:, 4], rows[:, 5], rows[:, 6]
    assert ncoll[-1] > 500
    np.testing.assert_allclose(E - E[0], inj - diss, rtol=0, atol=1e-9 * (abs(inj).max() + E[0]))


# fix dsmc samples M: the samples inside a DSMC step of the Gaussian thermostat

@pytest.mark.parametrize("d", [2, 3])
def test_dsmc_samples_inside_a_step_same_series_whatever_the_lammps_step(lammps, d):
    """samples M = 4 inside DSMC steps of 4 dt: LAMMPS steps of K = 4 such steps and of one
    give the same series file, byte for byte (the trajectory depends on the DSMC step, not
    on the LAMMPS step); a row every dt, numbered on; every row's energy follows the
    tallies, E - E0 = injected - dissipated."""
    nsteps, dt = 480, 0.125
    sub = lammps(substep_script(d, "gaussian 0.05", 4, nsteps, dt=4 * dt, M=4), name="sub")
    one = lammps(substep_script(d, "gaussian 0.05", 1, nsteps, dt=4 * dt, M=4), name="one")
    assert (sub.cwd / "ser.dat").read_bytes() == (one.cwd / "ser.dat").read_bytes()
    rows = sub.table("ser.dat")
    np.testing.assert_array_equal(rows[:, 0], np.arange(nsteps + 1))
    E, inj, diss, ncoll = rows[:, 1], rows[:, 4], rows[:, 5], rows[:, 6]
    assert ncoll[-1] > 500 and np.all(np.diff(ncoll) >= 0) and np.any(np.diff(ncoll) == 0)
    np.testing.assert_allclose(E - E[0], inj - diss, rtol=0, atol=1e-9 * (abs(inj).max() + E[0]))
    # the same gas as DSMC steps of dt sampled at each (another trajectory): it cooled alike
    short = lammps(substep_script(d, "gaussian 0.05", 4, nsteps, dt=dt), name="short")
    assert (short.cwd / "ser.dat").read_bytes() != (sub.cwd / "ser.dat").read_bytes()


def test_dsmc_samples_inside_a_step_scale_exactly(lammps):
    """Elastic disks (alpha = 1) under the anti-drag: E(t) = E(0) exp(2 gamma t) exactly in
    law and to round-off in arithmetic, at the samples inside the steps (the velocities at
    tau_m are V + (1 + gamma tau_m)(v - V)) as at their ends; nothing dissipated."""
    gamma, dt, M = 0.05, 0.1, 8
    res = lammps(substep_script(2, f"gaussian {gamma}", 2, 160, dt=M * dt, M=M, alpha=1.0))
    rows = res.table("ser.dat")
    t = rows[:, 0] * dt
    E, inj, diss, ncoll = rows[:, 1], rows[:, 4], rows[:, 5], rows[:, 6]
    assert ncoll[-1] > 100 and np.all(diss == 0.0)
    np.testing.assert_allclose(E / E[0], np.exp(2 * gamma * t), rtol=1e-12)
    np.testing.assert_allclose(inj, E - E[0], rtol=1e-12)


def test_dsmc_samples_restart_continues_and_other_samples_is_an_error(lammps):
    """A restart of a run with samples M = 4 continues the same rows bit for bit; read with
    M = 2 it stops with one line naming both (samples is in the restart record)."""
    thermo = "gaussian 0.05"
    ref = lammps(substep_script(2, thermo, 2, 400, M=4), name="ref").table("ser.dat")
    half = lammps(substep_script(2, thermo, 2, 200, M=4) + "write_restart half.rst\n",
                  name="half")
    head = ("units lj\ndimension 2\natom_style atomic\natom_modify map array sort 0 0.0\n"
            f"read_restart {half.cwd / 'half.rst'}\n")
    tail = substep_script(2, thermo, 2, 400, M=4)
    tail = tail[tail.index("neighbor"):].replace(
        "ser.dat", f"{half.cwd / 'ser.dat'} mode append").replace("run 50", "run 50 upto")
    lammps(head + tail, name="resumed")
    np.testing.assert_array_equal(half.table("ser.dat"), ref)
    other = substep_script(2, thermo, 2, 400, M=2)
    res = lammps(head + other[other.index("neighbor"):], name="other", check=False)
    errors = [ln for ln in res.log.splitlines() if ln.startswith("ERROR")]
    assert res.returncode != 0 and len(errors) == 1, res.log[-1500:]
    assert ("Fix dsmc: samples 2 is invalid for this restart file, valid is the samples 4 it "
            "was written with") in errors[0]


@pytest.mark.parametrize("d", [2, 3])
def test_dsmc_moments_are_those_of_compute_peculiar_moments(lammps, d):
    """fix dsmc vector 6-8 (what the homogeneous DSMC's series samples) are compute
    peculiar/moments frame com sum double's E, sum|c|^2, sum|c|^4, bit for bit."""
    script = dsmc_script(d=d, N=150, thermo="gaussian 0.05")
    script = script[:script.index("fix out")] + (
        "compute dbl all peculiar/moments frame com sum double\n"
        "fix s all sample/series 5 ser.dat f_gas[6] f_gas[7] f_gas[8] c_dbl[1] c_dbl[5] c_dbl[6]\n"
        "run 100\n")
    out = lammps(script).table("ser.dat")
    assert out.shape == (21, 7) and np.all(np.diff(out[:, 3]) != 0)  # the gas changed
    np.testing.assert_array_equal(out[:, 1:4], out[:, 4:7])


def test_dsmc_moments_follow_a_velocity_command_between_runs(lammps):
    """fix dsmc's moments read between runs are those of the velocities a command set after
    the last run (no stale cache): after velocity scale 2 (compute temp, 2N - 2 degrees of
    freedom, the gas's momentum zero to round-off) E = 2 (N - 1)."""
    N = 150
    script = dsmc_script(d=2, N=N, thermo="gaussian 0.05")
    script = script[:script.index("compute mom")] + (
        "run 50\n"
        'print "before $(f_gas[6]:%.17g)"\n'
        "velocity all scale 2.0\n"
        'print "after $(f_gas[6]:%.17g)"\n')
    res = lammps(script)
    value = {ln.split()[0]: float(ln.split()[1]) for ln in res.log.splitlines()
             if ln.split()[:1] in (["before"], ["after"])}
    assert abs(value["before"] - 2.0 * (N - 1)) > 1.0
    assert value["after"] == pytest.approx(2.0 * (N - 1), rel=1e-12)


def test_dsmc_substeps_restart_continues_the_same_rows(lammps):
    """A restart file written between LAMMPS steps of K sub-steps continues the sub-stepped
    trajectory bit for bit (the restart record holds no sub-step state)."""
    thermo = "stochastic 0.3"
    ref = lammps(substep_script(2, thermo, 4, 400), name="ref").table("ser.dat")
    half = lammps(substep_script(2, thermo, 4, 200) + "write_restart half.rst\n", name="half")
    tail = substep_script(2, thermo, 4, 400)
    tail = tail[tail.index("neighbor"):].replace(
        "ser.dat", f"{half.cwd / 'ser.dat'} mode append").replace("run 100", "run 100 upto")
    lammps("units lj\ndimension 2\natom_style atomic\natom_modify map array sort 0 0.0\n"
           f"read_restart {half.cwd / 'half.rst'}\n" + tail, name="resumed")
    np.testing.assert_array_equal(half.table("ser.dat"), ref)


def test_dsmc_restart_with_other_substeps_is_an_error(lammps):
    """The sub-steps are numbered from the LAMMPS step ((s - 1) K + k): a restart written
    with K = 4 and read with K = 2 would renumber the samples, so it stops with one line
    naming both values (substeps is in the restart record)."""
    half = lammps(substep_script(2, "none", 4, 200) + "write_restart half.rst\n", name="half")
    tail = substep_script(2, "none", 2, 400)
    tail = tail[tail.index("neighbor"):]
    res = lammps("units lj\ndimension 2\natom_style atomic\natom_modify map array sort 0 0.0\n"
                 f"read_restart {half.cwd / 'half.rst'}\n" + tail, name="resumed", check=False)
    errors = [ln for ln in res.log.splitlines() if ln.startswith("ERROR")]
    assert res.returncode != 0 and len(errors) == 1, res.log[-1500:]
    assert ("Fix dsmc: substeps 2 is invalid for this restart file, valid is the substeps 4 "
            "it was written with") in errors[0]


def test_dsmc_masses_must_be_equal_exactly(lammps):
    """Masses differing in the last bit are unequal masses: one line naming both."""
    script = dsmc_script(N=100).replace("create_box 1 box", "create_box 2 box").replace(
        "mass 1 1.0", "mass 1 1.0\nmass 2 1.0000000000000002\nset atom 1 type 2")
    res = lammps(script, check=False)
    errors = [ln for ln in res.log.splitlines() if ln.startswith("ERROR")]
    assert res.returncode != 0 and len(errors) == 1, res.log[-1500:]
    assert "Fix dsmc needs equal masses in the group, found 1 to 1.0000000000000002" in errors[0]

# ---------------------------------------------------------------------------
# MD thermostat fixes

@pytest.mark.parametrize("momentum, dof_removed, every", [("yes", 1, 1), ("no", 0, 1),
                                                          ("yes", 1, 5)])
def test_stochastic_heating_rate(lammps, momentum, dof_removed, every):
    """No collisions: <dE/dt> = (N - m) d xi2/2, m = 1 with momentum conservation, else 0.

    N = 20000 makes the relative standard error about 0.7 % (a 4 % error fails).
    """
    N, xi2, dt, nevery = 20000, 0.2, 0.04, 25
    out = lammps(md_free_script(f"thermostat/stochastic {xi2} 77 momentum {momentum} every {every}",
                                N=N, dt=dt,
                                nsteps=500, nevery=nevery)).table("out.dat")
    t = out[:, 0] * dt
    E = out[:, 5] if momentum == "no" else out[:, 1]   # lab frame when momentum drifts
    expected = (N - dof_removed) * 2 * xi2 * t / 2
    sigma = _brownian_sigma(E, nevery * dt, xi2)
    dev = (E - E[0] - expected)[1:] / sigma[1:]
    assert np.all(np.abs(dev) < 5), dev
    # the scalar is the exact kinetic-energy change (lab frame)
    np.testing.assert_allclose(out[:, 5] - out[0, 5], out[:, 2], rtol=1e-9, atol=1e-9)
    if momentum == "yes":
        assert np.abs(out[:, 3:5]).max() < 1e-12


def test_stochastic_rank_independent(lammps):
    """Counter-based noise: 1 and 2 MPI ranks give the same trajectory (to round-off)."""
    script = md_free_script("thermostat/stochastic 0.2 77", nsteps=500)
    one = lammps(script, name="np1").table("out.dat")
    two = lammps(script, name="np2", np_ranks=2).table("out.dat")
    np.testing.assert_allclose(one, two, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("every", [1, 4])
def test_gaussian_growth_exact(lammps, every):
    """No collisions: the peculiar energy grows as exp(2 gamma t), momentum is unchanged."""
    gamma, dt = 0.05, 0.01
    out = lammps(md_free_script(f"thermostat/gaussian {gamma} every {every}", dt=dt)
                 ).table("out.dat")
    t = out[:, 0] * dt
    np.testing.assert_allclose(out[:, 1], out[0, 1] * np.exp(2 * gamma * t), rtol=1e-10)
    np.testing.assert_allclose(out[:, 2], out[:, 1] - out[0, 1], rtol=1e-10)
    assert np.abs(out[:, 3:5]).max() < 1e-12


@pytest.mark.parametrize("fix", ["thermostat/stochastic 0.2 77", "thermostat/gaussian 0.05"])
def test_thermostat_scalar_survives_restart(lammps, fix):
    """The injected energy (global scalar) is saved in and restored from restart files."""
    res = lammps(md_free_script(fix, nsteps=500) +
                 "print 'BEFORE $(f_heat:%.15g)'\nwrite_restart r.rst\n", name="w")
    before = float([ln for ln in res.log.splitlines() if ln.startswith("BEFORE")][-1].split()[1])
    reread = lammps(f"""read_restart {res.cwd / 'r.rst'}
fix heat all {fix}
print 'AFTER $(f_heat:%.15g)'
""", name="r")
    after = float([ln for ln in reread.log.splitlines() if ln.startswith("AFTER")][-1].split()[1])
    assert before != 0 and after == pytest.approx(before, rel=1e-14)


# ---------------------------------------------------------------------------
# argument checking

BAD = [
    ("fix t all thermostat/gaussian -1", "gamma = -1"),
    ("fix t all thermostat/gaussian 0", "gamma = 0"),
    ("fix t all thermostat/gaussian", "expected 'fix ID group thermostat/gaussian gamma [every M]'"),
    ("fix t all thermostat/stochastic -0.5 5", "xi2 = -0.5"),
    ("fix t all thermostat/stochastic 1.0 0", "seed = 0"),
    ("fix t all thermostat/stochastic 1.0 5 colour 1", "unknown keyword 'colour'"),
    ("fix t all thermostat/stochastic 1.0 5 every 0", "every = 0"),
    ("fix t all thermostat/gaussian 0.1 every -2", "every = -2"),
    ("fix t all thermostat/gaussian 0.1 colour 2", "unknown keyword 'colour'"),
    ("fix t all dsmc alpha 1.5 density 0.1 seed 3", "alpha = 1.5"),
    ("fix t all dsmc alpha 0 density 0.1 seed 3", "alpha = 0"),
    ("fix t all dsmc alpha 0.5 density -1 seed 3", "density = -1"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed -3", "seed = -3"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed 3 diameter 0", "diameter = 0"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed 3 thermostat stochastic -1", "xi2 = -1"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed 3 thermostat gaussian 0", "gamma = 0"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed 3 thermostat bogus", "thermostat 'bogus'"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed 3 colour red", "unknown keyword 'colour'"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed 3 wmax_factor 0.5", "wmax_factor = 0.5"),
    ("fix t all dsmc density 0.1 seed 3", "missing required keyword alpha"),
    ("fix t all dsmc alpha 0.5 seed 3", "needs keyword density (homogeneous gas) or cells"),
    ("fix t all dsmc alpha 0.5 cells 0 seed 3", "cells NX = 0 is invalid, valid range is NX >= 1"),
    ("fix t all dsmc alpha 0.5 cells 10 density 0.1 seed 3", "density and cells exclude each other"),
    ("fix t all dsmc alpha 0.5 cells 10 seed 3 thermostat gaussian 0.1", "thermostat acts on the homogeneous gas only"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed 3 enskog maybe", "enskog"),
    ("compute c all peculiar/moments frame foo", "frame = foo"),
    ("compute c all peculiar/moments sum float", "sum = float is invalid (valid: exact, double)"),
    ("fix t all dsmc alpha 0.5 cells 4 -2 seed 3", "cells NY = -2 is invalid, valid range is NY >= 1"),
    ("fix t all dsmc alpha 0.5 cells 4 2 0 seed 3", "cells NZ = 0 is invalid, valid range is NZ >= 1"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed 3 substeps 0",
     "substeps = 0 is invalid, valid range is 1 <= substeps <= 2147483647 (an integer)"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed 3 substeps 2.5", "substeps = 2.5 is invalid"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed 3 substeps", "keyword substeps needs 1 value"),
    ("fix t all dsmc alpha 0.5 cells 10 seed 3 substeps 4",
     "substeps 4 is invalid with cells, valid is substeps 1"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed 3 thermostat gaussian 0.1 samples 0",
     "samples = 0 is invalid, valid range is 1 <= samples <= 1048576 (an integer)"),
    ("fix t all dsmc alpha 0.5 density 0.1 seed 3 thermostat stochastic 0.1 samples 4",
     "samples 4 is invalid without thermostat gaussian, valid is samples 1"),
    ("fix t all dsmc alpha 0.5 cells 10 seed 3 samples 2", "samples 2 is invalid with cells"),
]


@pytest.mark.parametrize("command, message", BAD)
def test_bad_arguments_rejected(lammps, command, message):
    res = lammps("units lj\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\n" + command + "\n",
                 check=False)
    assert res.returncode != 0
    assert message in res.log + res.stdout, (res.log + res.stdout)[-800:]


# ---------------------------------------------------------------------------
# the MD contact model

@pytest.mark.parametrize("alpha", [0.5, 0.9, 0.99])
def test_two_disk_restitution(alpha):
    """Realised restitution of the hooke/coeff_restitution contact at t_c/dt = 35.

    The discretisation error of velocity Verlet is about 1 %: the project's MD
    contact parameters (workflow.runner.md_contact) must stay within 1.5 %.
    """
    kn = 0.5 * (4 / 0.015) ** 2
    dt = math.pi * math.sqrt(0.5 / kn) / 35
    e = measure_restitution(alpha, kn, dt, v=1.0)
    assert abs(e - alpha) / alpha < 0.015, e


# ---------------------------------------------------------------------------
# fix dsmc with cells along x (inhomogeneous gas between walls)

def dsmc_cells_script(alpha=1.0, wall="thermal 1.0 seed 4", N=2000, H=100.0, L=50.0, cells=50,
                      dt=0.2, nsteps=3000, nevery=50, extra="", T_init=1.0):
    return f"""
units lj
dimension 2
atom_style atomic
atom_modify map array sort 0 0.0
boundary f p p
region box block 0 {H} 0 {L} -0.5 0.5
create_box 1 box
create_atoms 1 random {N} 4321 box
mass 1 1.0
velocity all create {T_init} 987 dist gaussian mom yes
neighbor 0.0 nsq
neigh_modify every 1000000000 delay 0 check no
comm_modify cutoff 0.0
timestep {dt}
fix stream all nve
fix wall all wall/vibrating xlo {wall}
fix top all wall/reflect xhi EDGE
fix gas all dsmc alpha {alpha} cells {cells} seed 17 {extra}
fix twod all enforce2d
compute lab all peculiar/moments frame lab
fix out all ave/time {nevery} 1 {nevery} c_lab[1] f_wall f_gas[1] f_gas[2] c_lab[2] c_lab[3] file out.dat format " %.17g"
run {nsteps}
"""


def test_dsmc_cells_energy_balance_exact(lammps):
    """Gas between a sawtooth wall and a hard wall: E(t) - E(0) = wall injection - dissipation."""
    out = lammps(dsmc_cells_script(alpha=0.9, wall="sawtooth 1.0", nsteps=1000)).table("out.dat")
    E, inj, diss, ncoll = out[:, 1], out[:, 2], out[:, 3], out[:, 4]
    assert ncoll[-1] > 1e4 and inj[-1] > 0
    np.testing.assert_allclose(E - E[0], inj - diss, rtol=0, atol=1e-9 * (E[0] + inj[-1]))


def test_dsmc_cells_elastic_gas_equilibrates_with_thermal_wall(lammps):
    """Elastic gas and a thermal wall at T0: equipartition at T0 (per component), within 5 errors.

    The gas starts at T0; a wall emitting any other law than the flux-weighted
    Maxwellian (e.g. a half-Maxwellian) would drive it to another temperature.
    """
    from analysis.estimators import tau_int

    T0, N = 2.0, 1000
    out = lammps(dsmc_cells_script(alpha=1.0, wall=f"thermal {T0} seed 4", N=N, nsteps=40000,
                                   nevery=20, T_init=T0, dt=0.1)).table("out.dat")
    prod = out[len(out) // 10:]
    for col in (5, 6):  # E_x, E_y: N T0/2 each
        t = prod[:, col] / (N * T0 / 2)
        err = t.std() * np.sqrt(2 * tau_int(t).tau / len(t))
        assert abs(t.mean() - 1.0) < 5 * err, (t.mean(), err)


@pytest.mark.parametrize("cells", [50, 4])
def test_dsmc_cells_collision_rate_is_boltzmann(lammps, cells):
    """Elastic gas at equilibrium with a thermal wall: collisions per unit time equal the
    Boltzmann rate N(N-1) sqrt(pi T0)/V (2D, sigma = 1), whatever the cell count, within 5
    errors (blocked over samples).  50 cells hold ~20 atoms each (uniform pairs under the
    exact bound 2 max|v|), 4 cells ~250 (speed classes): both paths are checked."""
    check_collision_rate_is_boltzmann(lammps, cells)


def check_collision_rate_is_boltzmann(lammps, cells):
    """The Boltzmann rate of the elastic gas of N = 1000 in 100 x 100 with ``cells`` (also
    tests/test_dsmc_grid.py's grids)."""
    from analysis.estimators import blocked_jackknife

    T0, N, H, L, dt, nevery = 1.0, 1000, 100.0, 100.0, 0.1, 20
    out = lammps(dsmc_cells_script(alpha=1.0, wall=f"thermal {T0} seed 4", N=N, H=H, L=L,
                                   cells=cells, nsteps=20000, nevery=nevery, T_init=T0, dt=dt)
                 ).table("out.dat")
    rate = np.diff(out[:, 4]) / (nevery * dt)
    expected = N * (N - 1) * math.sqrt(math.pi * T0) / (H * L)
    res = blocked_jackknife(np.mean, rate, block_len=50)
    mean, err = res.value, res.err
    assert abs(mean - expected) < 5 * err, (mean, err, expected)
    assert err < 0.01 * expected  # the test can resolve a 5 % error
