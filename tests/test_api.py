"""The Python API (granfluct.run / open_run / sweep, Run) and the typed summary."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import granfluct
from analysis import results
from workflow import plan, runner
from workflow.errors import RunError
from workflow.schema import HomogeneousParameters, ParameterError

REPO = Path(__file__).resolve().parents[1]
SMALL = dict(N=50, alpha=0.7, thermostat="gaussian", seed=3, production=400)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    return granfluct.run("dsmc", out=tmp_path_factory.mktemp("api") / "r", **SMALL)


def test_run_returns_a_typed_summary(small_run):
    s = small_run.summary
    assert isinstance(s, results.HomogeneousSummary) and s.kind == "homogeneous"
    raw = json.loads((small_run.path / "summary.json").read_text())
    assert raw["kind"] == "homogeneous" and raw["schema_version"] == results.SCHEMA_VERSION
    assert s.schema_version == results.SCHEMA_VERSION
    # every Measurement is the JSON value with its _err, and carries its unit
    assert s.sigma_E2.value == raw["sigma_E2"] and s.sigma_E2.error == raw["sigma_E2_err"]
    assert s.T_E.unit == "energy" and s.sigma_E2.unit == "1"
    assert isinstance(small_run.params, HomogeneousParameters) and small_run.params.N == SMALL["N"]
    assert small_run.status == "finished"


def test_series_has_named_columns_and_the_production_of_the_summary(small_run):
    series = small_run.series()
    assert series.names[0] == "step" and "E" in series and "collisions" in series
    assert int(series.production.sum()) == small_run.summary.raw["n_samples"]
    E = series["E"][series.production]
    assert np.mean(E) == pytest.approx(small_run.summary.mean_E.value, rel=1e-12)
    assert np.allclose(np.diff(series.time), small_run.plan.derived.sample_dt)
    with pytest.raises(KeyError, match="is not a column"):
        series["E_z"]


def test_open_run_is_the_same_run(small_run):
    again = granfluct.open_run(small_run.path)
    assert again.summary == small_run.summary and again.plan == small_run.plan
    with pytest.raises(RunError, match="homogeneous run"):
        again.profiles()


def test_open_run_refuses_a_directory_that_is_not_a_run(tmp_path):
    with pytest.raises(ParameterError, match="path=.* is invalid"):
        granfluct.open_run(tmp_path)


def test_a_summary_of_another_schema_is_refused(small_run):
    raw = dict(small_run.summary.raw, schema_version=results.SCHEMA_VERSION + 1)
    with pytest.raises(results.SchemaError, match="newer than this granfluct"):
        results.summary_from_dict(raw)
    with pytest.raises(results.SchemaError, match="not a summary kind"):
        results.summary_from_dict(dict(raw, kind="cooling"))
    # an older layout (renamed keys) is not read as this one: recomputed by the next run
    older = f"older than this granfluct's {results.SCHEMA_VERSION}: granfluct run"
    with pytest.raises(results.SchemaError, match=older):
        results.summary_from_dict(dict(raw, schema_version=results.SCHEMA_VERSION - 1))


def test_the_plan_is_made_once(small_run, monkeypatch, tmp_path):
    """An existing run's plan is read back from run.json, never recomputed: with make_plan
    broken, the run still re-analyses (summary removed) and resumes."""
    (small_run.path / "summary.json").unlink()

    def broken(run):
        raise AssertionError("make_plan called for an existing run")
    monkeypatch.setattr(runner, "make_plan", broken)
    again = granfluct.run("dsmc", out=small_run.path, **SMALL)
    assert again.summary.sigma_E2 == small_run.summary.sigma_E2
    monkeypatch.undo()
    stored = json.loads((small_run.path / "run.json").read_text())
    fresh = plan.make_plan(HomogeneousParameters(method="dsmc", **SMALL))
    stored["lammps_variables"].pop("nsteps_extended", None)  # a short run is extended
    assert stored["lammps_variables"] == json.loads(json.dumps(fresh.variables))


def test_summary_schema_document_is_current():
    """docs/summary_schema.md is generated from analysis.results."""
    assert (REPO / "docs" / "summary_schema.md").read_text() == results.schema_markdown()


def test_api_sweep(tmp_path):
    base = dict(SMALL, method="dsmc", production=600)
    base.pop("alpha")
    got = granfluct.sweep(base, {"alpha": [0.5, 0.6]}, tmp_path / "sw", jobs=2)
    assert [r.params.alpha for r in got] == [0.5, 0.6]
    assert all(r.status == "finished" for r in got)


def test_the_tour_runs_as_a_script(tmp_path):
    """examples/tour.py: a script and a notebook (# %% cells); here as a script."""
    tour = REPO / "examples" / "tour.py"
    assert tour.read_text().count("# %%") >= 6
    proc = subprocess.run([sys.executable, str(tour), str(tmp_path / "tour")], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "sigma_E^2 =" in proc.stdout and "T0 fitted" in proc.stdout
    for png in ("tour_sigma2.png", "tour_profile.png"):
        assert (tmp_path / "tour" / png).stat().st_size > 10_000
