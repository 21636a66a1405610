"""A run's plan, made once: the LAMMPS variables and the derived times and lengths.

:func:`make_plan` turns a validated run (:mod:`workflow.schema`) into a :class:`Plan`:
the ``-var`` values of its LAMMPS input (time step, numbers of steps, sampling, dump and
restart intervals, the MD spring or the DSMC cells) and the derived quantities the analysis
needs (collision frequency, expected temperature, equilibration steps, the MD contact and
its measured restitution).  It is computed before anything is written, checked
(:func:`workflow.checks.check_plan`), stored in ``run.json`` (keys ``lammps_variables`` and
``derived``) and read back from there by every later command (:meth:`Plan.from_meta`),
never recomputed for an existing run.  Only an extension changes it (``nsteps_extended``,
``production_extended``, written before LAMMPS continues).

Times are measured in mean free times through the theory's collision frequency
(:func:`analysis.theory.collision_frequency`, docs/theory.md §H1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from analysis import strips, theory
from analysis.results import Derived
from analysis.vibrated_limits import PAPER_STRIP_WIDTH

from . import rundir
from .calibration import measure_restitution
from .schema import HomogeneousParameters, VibratedParameters


@dataclass(frozen=True)
class Plan:
    """The plan of one run.

    Attributes
    ----------
    variables : dict
        ``-var`` name -> value of the run's LAMMPS input (``lammps_inputs/<template>``).
        Steps (``nsteps``, ``nsample``, ``nrestart``, ``nthermo``) count the method's own
        steps of ``dt``; the homogeneous DSMC does ``substeps`` of them (a sample each) per
        LAMMPS step (of ``step_dt``), so that its samples cost no LAMMPS step
        (:func:`dsmc_substeps`); with the Gaussian thermostat its DSMC step holds
        ``samples`` of them (:data:`GAUSSIAN_SAMPLES`; 1 otherwise).
    derived : analysis.results.Derived
        The derived quantities (typed: time step, sampling, lengths, cells, MD contact; each
        field's unit and meaning in :class:`analysis.results.Derived`): ``derived.dt`` is the
        step (for the homogeneous DSMC its sample interval), ``cell_dx``, ``cell_dy`` the
        DSMC cells' sides, the box's x extent H - xlo over NX and L over NY.
    """

    variables: dict
    derived: Derived

    @classmethod
    def from_meta(cls, meta: dict) -> "Plan":
        """The plan stored in a run's ``run.json``."""
        return cls(meta["lammps_variables"], Derived.from_dict(meta["derived"]))

    def as_meta(self) -> dict:
        """The plan's entries of ``run.json``: ``lammps_variables`` and ``derived``."""
        return {"lammps_variables": self.variables, "derived": self.derived.as_dict()}


def make_plan(run) -> Plan:
    """The plan of ``run`` (a HomogeneousParameters or a VibratedParameters); an MD plan
    measures its realised restitution with a two-disk LAMMPS run (about a second).

    Made once per run, by :func:`workflow.checks.check_runs` before anything runs, and passed
    on (the sweep orders its runs by it, the runner stores it in ``run.json``); a run that
    exists reads its own back (:meth:`Plan.from_meta`).
    """
    variables, derived = lammps_variables(run)
    return Plan(variables, Derived.from_dict(derived))


#: MD thermostat interval in mean free times (fix thermostat/* keyword every)
THERMOSTAT_INTERVAL = 0.01
#: longest LAMMPS step of an EDMD run, in mean free times: fix edmd takes a step of
#: more than 1000 collisions per atom for an inelastic collapse; a sample interval longer
#: than this is cut into equal steps
EDMD_STEP_MAX = 10.0


#: collisions per LAMMPS step of the homogeneous DSMC: its samples are taken inside the step
#: (fix dsmc substeps K); the step's own cost (a few microseconds) is then below 1 % of the
#: collisions' (~1e-7 s each)
DSMC_STEP_COLLISIONS = 1e4

#: samples per DSMC step of the homogeneous DSMC with the Gaussian thermostat (fix dsmc
#: ``samples M``): the speed classes, first pass and scale of a step are paid once per M
#: samples (docs/validation/performance.md, section 1b); a power of 2, independent of the
#: LAMMPS step, so that the trajectory is the same whatever the substeps of the plan
GAUSSIAN_SAMPLES = 16


def dsmc_substeps(N: int, sample_every: float, total_samples: int, restart_samples: int) -> int:
    """DSMC steps (one sample each) per LAMMPS step of the homogeneous DSMC (fix dsmc
    ``substeps K``): the largest power of 2 with at most :data:`DSMC_STEP_COLLISIONS`
    collisions per LAMMPS step (N/2 sample_every per DSMC step), at most the restart
    interval ``restart_samples`` (0: no restarts) and at most 1/20 of the run's
    ``total_samples`` (about 20 thermo lines), at least 1.

    A power of 2, so that the LAMMPS timestep K dt and fix dsmc's sub-step (K dt)/K are
    exact: the run is bit for bit the one of K times as many LAMMPS steps of dt.
    """
    bound = min(DSMC_STEP_COLLISIONS / (0.5 * N * sample_every), total_samples / 20.0)
    if restart_samples > 0:
        bound = min(bound, restart_samples)
    k = 1
    while 2 * k <= bound:
        k *= 2
    return k


def edmd_steps_per_sample(sample_every: float) -> int:
    """LAMMPS steps per sample of an EDMD run: one (the step is the sampling interval, every
    event inside it exact), or the fewest that keep a step <= EDMD_STEP_MAX collisions per
    particle."""
    return max(1, math.ceil(sample_every / EDMD_STEP_MAX))


# ---------------------------------------------------------------------------
# physical set-up of a homogeneous run

#: the homogeneous methods whose collision rate is Enskog's, chi(n) times the Boltzmann rate
#: of the paper's temperature formulas: the hard disks/spheres of EDMD.  The DSMC is a
#: Boltzmann gas; the soft disks of MD are left Boltzmann (N = 100, n = 0.04, alpha = 0.5,
#: white noise: T = 0.992 +- 0.010 measured, 0.967 with chi: not resolved, not assumed)
ENSKOG_METHODS = ("edmd-homogeneous",)


def collision_rate_factor(run: HomogeneousParameters) -> float:
    """The factor of the run's collision rate over the Boltzmann rate of the temperature
    formulas: Enskog's contact value chi(n) (:func:`analysis.theory.contact_value`,
    docs/theory.md §H3) for :data:`ENSKOG_METHODS`, else 1.

    Every collision-driven rate (the cooling rate zeta) carries it, so a thermostat of
    strength p acting on the Enskog gas settles where the Boltzmann gas would under p/chi:
    T_Enskog(p) = T_Boltzmann(p/chi) (docs/theory.md §H4).
    """
    if run.method in ENSKOG_METHODS:
        return float(theory.contact_value(run.density, run.d))
    return 1.0


def thermostat_parameter(run: HomogeneousParameters) -> float:
    """xi0^2 or gamma of the run; when unset, the value whose theoretical T is 1.

    Uses :func:`analysis.theory.temperature_stochastic` (T ~ xi2^(2/3)) and
    :func:`analysis.theory.temperature_gaussian` (T ~ gamma^2), at the run's collision rate
    (:func:`collision_rate_factor`: the default strength is chi times the Boltzmann gas's).
    """
    chi = collision_rate_factor(run)
    if run.thermostat == "stochastic":
        if run.xi2 is not None:
            return run.xi2
        return chi * theory.temperature_stochastic(1.0, run.alpha, run.d, run.density) ** -1.5
    if run.gamma is not None:
        return run.gamma
    return chi * theory.temperature_gaussian(1.0, run.alpha, run.d, run.density) ** -0.5


def expected_temperature(run: HomogeneousParameters) -> float:
    """Stationary temperature predicted by the paper's formulas (with the Sonine factor), at
    the run's collision rate: T(p/chi) (:func:`collision_rate_factor`)."""
    p = thermostat_parameter(run) / collision_rate_factor(run)
    if run.thermostat == "stochastic":
        return theory.temperature_stochastic(p, run.alpha, run.d, run.density)
    return theory.temperature_gaussian(p, run.alpha, run.d, run.density)


def initial_temperature(run: HomogeneousParameters) -> float:
    """The temperature the DSMC's velocities start at: the predicted stationary one
    (:func:`expected_temperature`), exactly 1 when the thermostat's parameter is unset (it is
    then defined by T = 1).  Started far from it (T = 1 for xi2 = 5e-32, whose T is 1e-20)
    the gas would take its steps of the stationary state's mean free time at speeds 1e10
    times too large: every step would hold 1e10 collisions."""
    if (run.xi2 if run.thermostat == "stochastic" else run.gamma) is None:
        return 1.0
    return expected_temperature(run)


#: the default white-noise kick interval of edmd-homogeneous injects this fraction of the
#: kinetic energy per kick (fix edmd's KICK_HEATING; granfluct study kick-interval)
KICK_HEATING = 0.01


def kick_interval(run: HomogeneousParameters) -> float:
    """The white-noise kick interval tau_k of edmd-homogeneous, in mean free times 1/nu.

    ``run.kick_interval`` if set; else the interval in which the noise injects
    :data:`KICK_HEATING` of the kinetic energy: per atom the noise injects m d xi0^2/2 per
    unit time into a kinetic energy d T/2, so tau_k = KICK_HEATING T/(m xi0^2) (m = 1),
    i.e. KICK_HEATING nu T/xi0^2 mean free times, at most one Enskog mean free time
    1/(chi nu) (the expected temperature T, :func:`expected_temperature`; nu:
    :func:`analysis.theory.collision_frequency`, the unit of the workflow's times; chi:
    :func:`analysis.theory.contact_value`, the hard disks' collision frequency being chi nu:
    fix edmd's own default, the same cap).  In the steady state xi0^2/T is the cooling rate
    zeta ~ (1 - alpha^2) nu/d, so tau_k grows as 1/(1 - alpha^2): 0.027 mean free times at
    alpha = 0.5, 0.1 at 0.9, the cap 1/chi at 0.99 (2D).
    """
    if run.kick_interval is not None:
        return run.kick_interval
    cap = 1.0 / theory.contact_value(run.density, run.d)
    return min(cap, heating_interval(run, KICK_HEATING))


def heating_interval(run: HomogeneousParameters, heating: float) -> float:
    """The interval (mean free times 1/nu at the expected temperature T) in which the white
    noise xi0^2 of ``run`` injects the fraction ``heating`` of the kinetic energy:
    heating nu T/xi0^2 (m = 1; :func:`kick_interval`)."""
    T = expected_temperature(run)
    nu = theory.collision_frequency(T, run.density, run.d)
    return heating * nu * T / thermostat_parameter(run)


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
    """All ``-var`` values of the run's LAMMPS input, with the derived times (use
    :func:`make_plan`)."""
    if isinstance(run, VibratedParameters):
        return _vibrated_variables(run)
    T = expected_temperature(run)
    nu = theory.collision_frequency(T, run.density, run.d)
    p = thermostat_parameter(run)
    total_collisions = run.equilibration + run.production
    common = {"N": run.N, "alpha": run.alpha, "seed": run.seed}
    substeps = 1  # DSMC steps per LAMMPS step (homogeneous DSMC: the samples within a step)
    if run.method == "dsmc":
        dt = run.sample_every / nu          # one DSMC step = one sample
        nsample = 1
        thermo = f"{run.thermostat} {p:.17g}"
        v = dict(common, dim=run.d, density=run.density, thermo=thermo, dt=dt,
                 T0=initial_temperature(run))
    elif run.method == "edmd-homogeneous":
        nsample = edmd_steps_per_sample(run.sample_every)
        dt = run.sample_every / (nu * nsample)  # every event inside a step is exact
        thermo = (f"gaussian {p:.17g}" if run.thermostat == "gaussian"
                  else f"noise {p:.17g} {run.seed} kick {kick_interval(run) / nu:.17g}")
        v = dict(common, dim=run.d, L=run.box_side, thermo=thermo, T0=T, dt=dt,
                 tc=run.tc / nu)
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
    steps_per_collision = 1.0 / (nu * dt)
    if run.method == "dsmc":
        restart_steps = (0 if run.restart_every_collisions == 0
                         else max(1, round(run.restart_every_collisions * steps_per_collision)))
        samples = GAUSSIAN_SAMPLES if run.thermostat == "gaussian" else 1
        # a LAMMPS step holds whole DSMC steps of `samples` samples each (powers of 2)
        substeps = max(samples, dsmc_substeps(run.N, run.sample_every,
                                              math.ceil(total_collisions * steps_per_collision),
                                              restart_steps))
        # exact: substeps is a power of 2
        v.update(substeps=substeps, samples=samples, step_dt=substeps * dt)
    # the last step, restarts and thermo lines at samples and at LAMMPS steps
    unit = nsample * substeps
    nsteps = unit * math.ceil(total_collisions * steps_per_collision / unit)
    nrestart = 0 if run.restart_every_collisions == 0 else max(
        unit, unit * round(run.restart_every_collisions * steps_per_collision / unit))
    v.update(nsteps=nsteps, nsample=nsample, nrestart=nrestart,
             nthermo=max(unit, unit * (nsteps // 20 // unit)))
    derived = {"template": run.template, "T_expected": T, "collision_frequency": nu,
               "thermostat_parameter": p, "dt": dt, "sample_dt": nsample * dt,
               "steps_per_mean_free_time": steps_per_collision,
               "equilibrate_steps": math.ceil(run.equilibration * steps_per_collision)}
    if run.method == "md-homogeneous":
        derived.update(md_contact(run, T), thermostat_every=int(v["thermo_fix"].split()[-1]))
        derived["restitution_realised"] = measure_restitution(run.alpha, v["kn"], dt, math.sqrt(T))
    return v, derived


def _vibrated_variables(run: VibratedParameters) -> tuple[dict, dict]:
    """-var values of md_vibrated.in / dsmc_vibrated.in / edmd_vibrated.in.

    dsmc_vibrated.in also takes ``cells``, ``cell_shape`` (which way the ranks cut the box),
    and ``initial_state``, the data file of the rank-independent initial state that
    :func:`workflow.runner.run_lammps` writes before a fresh start
    (:mod:`workflow.initial_state`); the rank count ``np`` is the launch's, never the
    plan's (a run may resume on another).

    Times are measured in mean free times at the mean density and the wall's
    temperature scale T_ref (collision frequency of a Maxwellian gas,
    analysis.theory.collision_frequency); the gas near the elastic wall is denser and
    colder, so these are nominal rates.
    """
    T = run.T_ref
    nu = theory.collision_frequency(T, run.density, 2)
    total_collisions = run.equilibration + run.production
    v = {"N": run.N, "H": run.H, "L": run.L, "alpha": run.alpha, "seed": run.seed, "T0": T,
         "wall": run.wall_arguments(), "xlo": -run.A if run.wall == "sine" else 0.0}
    derived = {"template": run.template, "T_ref": T, "collision_frequency": nu, "L": run.L,
               "mean_free_path": run.mean_free_path}
    if run.method == "dsmc-vibrated":
        dt = run.dsmc_step / nu
        nx, ny = run.cells  # schema: at most N cells, np divides the cut direction's count
        cells = nx if run.cell_shape == "slab" else f"{nx} {ny}"
        v.update(cells=cells, cell_shape=run.cell_shape, enskog="yes" if run.enskog else "no",
                 initial_state=rundir.INITIAL_STATE)
        derived.update(cells=cells, cell_shape=run.cell_shape, cells_x=nx, cells_y=ny,
                       cell_dx=(run.H - v["xlo"]) / nx, cell_dy=run.L / ny,
                       atoms_per_cell=run.N / (nx * ny))
    elif run.method == "edmd-vibrated":
        dt = run.sample_interval / (nu * edmd_steps_per_sample(run.sample_interval))
        v["tc"] = run.tc / nu
    else:
        contact = md_contact(run, T)
        dt = contact["dt"]
        v["kn"] = contact["kn"]
        derived.update(contact)
        derived["restitution_realised"] = measure_restitution(run.alpha, contact["kn"], dt,
                                                              math.sqrt(T))
    steps_per_collision = 1.0 / (nu * dt)
    nsample = max(1, round(run.sample_interval * steps_per_collision))
    ndump = max(nsample, nsample * round(run.dump_interval * steps_per_collision / nsample))
    nsteps = ndump * math.ceil(total_collisions * steps_per_collision / ndump)
    nrestart = 0 if run.restart_every_collisions == 0 else max(
        ndump, ndump * round(run.restart_every_collisions * steps_per_collision / ndump))
    nsnapshot = 0 if run.snapshot_interval == 0 else max(
        ndump, ndump * round(run.snapshot_interval * steps_per_collision / ndump))
    layout = strips.run_layout(run.H, run.L, run.mean_free_path)
    half = 0.5 * PAPER_STRIP_WIDTH
    v.update(dt=dt, nsteps=nsteps, nsample=nsample, ndump=ndump, nrestart=nrestart,
             nsnapshot=nsnapshot, strips=layout.compute_arguments(),
             paper_strip=f"{0.5 * run.H - half!r} {0.5 * run.H + half!r}",
             nthermo=max(nsample, nsteps // 20))
    derived.update(dt=dt, sample_dt=nsample * dt, dump_dt=ndump * dt,
                   snapshot_dt=nsnapshot * dt, frame_bins=layout.nbins,
                   frame_modes=layout.modes,
                   steps_per_mean_free_time=steps_per_collision,
                   equilibrate_steps=math.ceil(run.equilibration * steps_per_collision))
    return v, derived
