"""The methods edmd-homogeneous and edmd-vibrated (fix edmd) as granfluct runs them: end to
end in real LAMMPS on small systems, the summary's keys, the cache, the TC model, the
studies and sweeps they enter.  (Bad inputs: tests/test_validation.py; kills at any moment:
tests/test_interruptions.py; the report and the presets: tests/test_reproduce.py.)

Statistical comparisons use a tolerance of Z combined standard errors (blocked jackknife).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import granfluct
from analysis import results, seriesfile
from workflow import plan, rundir
from workflow.schema import EDMD_THERMOSTATS, run_from_mapping
from workflow.studies import section3_runs

Z = 3.0  # tolerance of the statistical comparisons, in combined standard errors
HOMOGENEOUS = dict(N=60, alpha=0.5, thermostat="gaussian", seed=3, production=600)


def fix_definitions(log: str) -> list:
    """The words of every fix command of a LAMMPS log, its variables expanded."""
    return [ln.split() for ln in log.splitlines()
            if ln.split()[:1] == ["fix"] and "$" not in ln and len(ln.split()) > 3]


def fix_styles(log: str) -> set:
    return {words[3] for words in fix_definitions(log)}


def fix_line(log: str, fix_id: str) -> list:
    """The last definition of fix ``fix_id`` (words)."""
    return [words for words in fix_definitions(log) if words[1] == fix_id][-1]


@pytest.fixture(scope="module")
def edmd_run(tmp_path_factory):
    return granfluct.run("edmd-homogeneous", out=tmp_path_factory.mktemp("edmd") / "r",
                         **HOMOGENEOUS)


def test_edmd_homogeneous_end_to_end(edmd_run):
    """The run's summary is typed, carries the counters of fix edmd (those of the last
    series row) and the LAMMPS wall time; the series obeys the exact energy balance
    E(t) - E(0) = injected - dissipated; one LAMMPS step is one sample."""
    s, raw = edmd_run.summary, edmd_run.summary.raw
    assert isinstance(s, results.HomogeneousSummary) and edmd_run.status == "finished"
    series = edmd_run.series()
    assert series.names == seriesfile.columns("edmd_homogeneous.in")
    for key in ("collisions", "cell_crossings", "tc_elastic_collisions", "energy_injected",
                "energy_dissipated"):
        assert raw[key] == series[key][-1], key
        assert getattr(s, key) == raw[key]
    assert isinstance(raw["collisions"], int) and raw["tc_elastic_collisions"] == 0
    assert raw["cell_crossings"] > raw["collisions"] > 0
    assert 0 < raw["wall_seconds"] == s.wall_seconds and raw["launches"] >= 1
    E, inj, diss = series["E"], series["energy_injected"], series["energy_dissipated"]
    np.testing.assert_allclose(E - E[0], inj - diss, rtol=0, atol=1e-9 * (E[0] + diss[-1]))
    # planned: mean free times at the expected temperature; fix edmd's disks collide
    # at the Enskog rate chi(n) sqrt(T/T_expected) times that (chi(0.04) = 1.03, T below
    # T_expected by the same factor squared under the Gaussian thermostat): within 10 %
    extended = edmd_run.plan.derived.production_extended
    planned = edmd_run.params.equilibration + (
        edmd_run.params.production if extended is None else extended)
    assert 2 * raw["collisions"] / edmd_run.params.N == pytest.approx(planned, rel=0.1)
    # the production's own count, beside the duration asked
    c = series["collisions"][series.production]
    assert s.production_collisions_per_particle == 2 * (c[-1] - c[0]) / edmd_run.params.N
    assert s.production_collisions_per_particle == pytest.approx(
        planned - edmd_run.params.equilibration, rel=0.1)
    d = edmd_run.plan.derived
    assert d.template == "edmd_homogeneous.in" and d.dt == d.sample_dt
    assert edmd_run.plan.variables["thermo"].startswith("gaussian ")
    # fix edmd moves the atoms alone: no integrator, no pair style
    log = (edmd_run.path / rundir.LOG).read_text()
    assert fix_styles(log) == {"edmd", "sample/series"}
    assert not any(ln.startswith("pair_style") for ln in log.splitlines())
    meta = json.loads((edmd_run.path / rundir.RUN_JSON).read_text())
    assert meta["provenance"]["simulation_code_hash"] and meta["provenance"]["plugin_sha256"]


def test_a_finished_edmd_run_is_reused(edmd_run):
    series = edmd_run.path / rundir.SERIES
    mtime = series.stat().st_mtime_ns
    again = granfluct.run("edmd-homogeneous", out=edmd_run.path, **HOMOGENEOUS)
    assert again.summary == edmd_run.summary and series.stat().st_mtime_ns == mtime


def test_edmd_sigma2_agrees_with_dsmc(tmp_path):
    """N = 100, alpha = 0.5, Gaussian thermostat: sigma_E^2 by EDMD and by DSMC agree within
    Z combined standard errors (each about 3 %; theory: Brey et al., 1.53 at N = 100)."""
    params = dict(N=100, alpha=0.5, thermostat="gaussian", seed=5, production=20000)
    e = granfluct.run("edmd-homogeneous", out=tmp_path / "edmd", **params).summary.sigma_E2
    d = granfluct.run("dsmc", out=tmp_path / "dsmc", **params).summary.sigma_E2
    err = math.hypot(e.error, d.error)
    assert err < 0.05 * d.value  # resolves a difference of 15 %
    assert abs(e.value - d.value) < Z * err, (e, d)


def test_tc_model_reaches_fix_edmd(tmp_path):
    """tc (mean free times) becomes fix edmd's tc (time units): some collisions of a gas
    at alpha = 0.5 are then elastic (about tc times the collision rate of them)."""
    r = granfluct.run("edmd-homogeneous", out=tmp_path / "tc", **dict(HOMOGENEOUS, tc=0.01))
    nu = r.plan.derived.collision_frequency
    assert r.plan.variables["tc"] == pytest.approx(0.01 / nu, rel=1e-15)
    words = fix_line((r.path / rundir.LOG).read_text(), "md")
    assert float(words[words.index("tc") + 1]) == pytest.approx(r.plan.variables["tc"], rel=1e-12)
    raw = r.summary.raw
    assert 0 < raw["tc_elastic_collisions"] < 0.05 * raw["collisions"]


def test_kick_interval_reaches_fix_edmd(tmp_path):
    """kick_interval (mean free times) becomes fix edmd's kick (time units): the run's
    kicks are its simulated time over tau_k."""
    params = dict(HOMOGENEOUS, thermostat="stochastic", kick_interval=0.2)
    r = granfluct.run("edmd-homogeneous", out=tmp_path / "kick", **params)
    tau = 0.2 / r.plan.derived.collision_frequency
    words = fix_line((r.path / rundir.LOG).read_text(), "md")
    assert words[words.index("noise") + 3] == "kick"
    assert float(words[words.index("kick") + 1]) == pytest.approx(tau, rel=1e-12)
    steps = r.plan.variables["nsteps"]
    assert r.summary.raw["kicks"] == math.floor(steps * r.plan.derived.dt / tau + 1e-9)


def test_inelastic_collapse_names_the_tc_parameter(tmp_path):
    """A dense, very inelastic gas (n = 0.3, alpha = 0.05) collapses within a few collisions per
    disk: the run fails with fix edmd's error and the name of granfluct's parameter tc; with
    the TC model LAMMPS runs to the end (the statistics of so short a run are another matter)."""
    from workflow.errors import RunError

    params = dict(N=100, density=0.3, alpha=0.05, thermostat="gaussian", seed=1,
                  production=200)
    with pytest.raises(RunError, match=r"(?s)inelastic collapse.*the run parameter tc, in mean "
                                       r"free times"):
        granfluct.run("edmd-homogeneous", out=tmp_path / "collapse", **params)
    try:
        granfluct.run("edmd-homogeneous", out=tmp_path / "tc", tc=1e-3, **params)
    except RunError as exc:  # a clustered gas: its error bars may need a longer run
        assert "keyword tc" not in str(exc) and "blocked jackknife" in str(exc)
    assert (tmp_path / "tc" / rundir.DONE).is_file()


def test_edmd_homogeneous_in_a_sweep(tmp_path):
    """A sweep over the method: DSMC and EDMD side by side, each in its own directory."""
    base = dict(HOMOGENEOUS, production=400)
    got = granfluct.sweep(base, {"method": ["dsmc", "edmd-homogeneous"]}, tmp_path / "sw", jobs=2)
    assert [r.params.method for r in got] == ["dsmc", "edmd-homogeneous"]
    assert all(r.status == "finished" for r in got) and got[0].path != got[1].path
    assert got[1].summary.cell_crossings > 0 and got[0].summary.cell_crossings is None


def test_study_section3_by_edmd_keeps_the_runs_of_its_thermostats():
    """study section3 --method edmd-homogeneous: the DSMC study's runs of the thermostats
    fix edmd has, with the same parameters."""
    dsmc = section3_runs("demo")
    edmd = section3_runs("demo", method="edmd-homogeneous")
    assert edmd and {r.method for r in edmd} == {"edmd-homogeneous"}
    same = [r for r in dsmc if r.thermostat in EDMD_THERMOSTATS]
    assert [dict(r.as_dict(), method="x") for r in edmd] == [dict(r.as_dict(), method="x")
                                                             for r in same]


def test_edmd_plan_cuts_long_sample_intervals_into_steps():
    """A sample interval longer than EDMD_STEP_MAX mean free times is cut into equal
    LAMMPS steps (fix edmd stops a step of more than 1000 collisions per atom); the samples,
    restarts and the last step stay multiples of the sampling interval."""
    from workflow.schema import HomogeneousParameters

    run = HomogeneousParameters(method="edmd-homogeneous", N=100, alpha=0.9, thermostat="gaussian",
                                seed=1, production=20000.0, sample_every=25.0)
    v, d = plan.lammps_variables(run)
    assert v["nsample"] == 3 and d["sample_dt"] == pytest.approx(3 * d["dt"], rel=1e-15)
    assert d["steps_per_mean_free_time"] * plan.EDMD_STEP_MAX >= 1
    assert v["nsteps"] % v["nsample"] == 0 and v["nrestart"] % v["nsample"] == 0


def test_a_thermostat_fix_edmd_lacks_is_refused(monkeypatch):
    """edmd-homogeneous takes the thermostats of schema.EDMD_THERMOSTATS (both, since fix edmd
    has white noise): one left out is refused in one line naming it, not run as another."""
    from workflow import schema

    params = dict(HOMOGENEOUS, method="edmd-homogeneous", thermostat="stochastic")
    assert schema.run_from_mapping(params).thermostat == "stochastic"
    monkeypatch.setattr(schema, "EDMD_THERMOSTATS", ("gaussian",))
    with pytest.raises(schema.ParameterError, match=r"^thermostat='stochastic' is invalid: valid "
                       r"range is gaussian for edmd-homogeneous \(fix edmd has no such "
                       r"thermostat\)$"):
        schema.run_from_mapping(params)


# ---------------------------------------------------------------------------
# the vibrated gas

WALL_ARGS = {"thermal": {}, "sawtooth": {"V": 1.0}, "sine": {"A": 0.5, "omega": 2.0}}


@pytest.mark.parametrize("wall", list(WALL_ARGS))
def test_edmd_vibrated_end_to_end(tmp_path, wall):
    """Every wall mode through fix edmd's own walls: the summary carries the wall events and
    the counters of the last series row; the lab-frame energy balance is exact; one LAMMPS
    step is one sample, so the sampled power (of the last step) adds up to the injected
    energy exactly; the profiles and the T0 fit are there."""
    r = granfluct.run("edmd-vibrated", out=tmp_path / wall, N=100, H=20.0, alpha=0.9,
                      wall=wall, seed=2, production=1000, equilibrate=200,
                      sample_every=0.5, dump_every=2.0, **WALL_ARGS[wall])
    s, raw = r.summary, r.summary.raw
    assert isinstance(s, results.VibratedSummary) and r.status == "finished"
    series = r.series()
    assert series.names == seriesfile.columns("edmd_vibrated.in")
    for key in ("wall_collisions", "collisions", "cell_crossings", "energy_injected",
                "energy_dissipated", "tc_elastic_collisions"):
        assert raw[key] == series[key][-1] == getattr(s, key), key
    assert raw["cell_crossings"] > raw["collisions"] > raw["wall_collisions"] > 0
    c = series["collisions"][series.production]
    assert s.production_collisions_per_particle == 2 * (c[-1] - c[0]) / r.params.N > 0
    assert raw["wall_seconds"] > 0
    E, inj, diss = series["E"], series["energy_injected"], series["energy_dissipated"]
    np.testing.assert_allclose(E - E[0], inj - diss, rtol=0, atol=1e-9 * (E[0] + diss[-1]))
    d = r.plan.derived
    assert d.dt == d.sample_dt and r.plan.variables["nsample"] == 1
    assert np.sum(series["power"][1:]) * d.dt == pytest.approx(inj[-1] - inj[0], rel=1e-9)
    log = (r.path / rundir.LOG).read_text()
    assert fix_styles(log) == {"edmd", "sample/series"}  # no integrator, no wall fixes
    words = fix_line(log, "md")
    assert words[words.index("xlo") + 1] == wall and words[-2:] == ["xhi", "elastic"]
    assert s.fit.T0.value > 0 and s.profile.n_frames > 100
    assert s.measured_over_theory.N_f_over_Nd.error > 0


@pytest.mark.parametrize("thermostat", ["gaussian", "stochastic"])
def test_default_strength_gives_the_expected_temperature(tmp_path, thermostat):
    """edmd-homogeneous plans with Enskog's collision rate (plan.collision_rate_factor): its
    default strength is chi(n) times the Boltzmann gas's, and the gas settles at the
    temperature its summary expects, within 5 standard errors; the Boltzmann expectation
    (1/chi^2 below it under the Gaussian thermostat, chi^(-2/3) under white noise) is
    excluded by the same measurement."""
    from analysis import theory

    params = dict(N=100, alpha=0.9, thermostat=thermostat, seed=1, production=3000)
    r = granfluct.run("edmd-homogeneous", out=tmp_path / "r", **params)
    s = r.summary
    chi = theory.contact_value(0.04, 2)
    assert plan.collision_rate_factor(r.params) == chi
    dsmc = plan.make_plan(run_from_mapping(dict(params, method="dsmc"))).derived
    assert r.plan.derived.thermostat_parameter == pytest.approx(
        chi * dsmc.thermostat_parameter, rel=1e-14)
    assert s.T_expected == pytest.approx(1.0, rel=1e-12)
    T, err = s.T_g.value, s.T_g.error
    assert abs(T - s.T_expected) < 5 * err, (T, err)
    boltzmann = chi ** (-2.0 if thermostat == "gaussian" else -2.0 / 3.0)
    assert abs(T - boltzmann) > 5 * err, (T, err, boltzmann)
