"""The validation studies (workflow/studies_validation.py, ``granfluct study NAME``) on tiny
systems: each runs, prints its table and writes its JSON; bad inputs are one line, exit 2,
before anything is written."""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from analysis.results import summary_from_dict
from workflow import studies_validation as sv
from workflow.cli import main
from workflow.errors import ParameterError
from workflow.plan import Plan

#: a vibrated system of a few seconds (tests/test_dsmc_vibrated_workflow.py's)
BASE = """\
[base]
method = "dsmc-vibrated"
N = 200
H = 15.0
alpha = 0.9
wall = "thermal"
seed = 2
production = 500.0
"""


def _toml(tmp_path: Path, text: str, name: str = "runs.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("granfluct: error: "), err
    return err[0]


def test_z_score():
    assert sv.z_score([1.0, 0.3], [0.5, 0.4]) == pytest.approx(1.0)
    assert math.isnan(sv.z_score([1.0, 0.0], [1.0, 0.0]))


def test_pair_and_rate_of_typed_summaries():
    """[value, error] of a Measurement; collisions per wall second, NaN without collisions."""
    s = summary_from_dict({"kind": "homogeneous", "sigma_E2": 1.2, "sigma_E2_err": 0.1,
                           "collisions": 300, "wall_seconds": 2.0})
    assert sv._pair(s.sigma_E2) == [1.2, 0.1]
    assert sv._rate(s) == 150.0
    assert math.isnan(sv._rate(summary_from_dict({"kind": "vibrated", "wall_seconds": 2.0})))


def test_tables_from_results():
    """The markdown of each table from a result as the studies make it."""
    kick = {"rows": [{"alpha": 0.5, "heating_per_kick": 0.01, "tau_k_mean_free_times": 0.027,
                      "collisions_per_second": 5700.0, "sigma_E2": [1.173, 0.022],
                      "a2": [0.0432, 0.0014], "z_sigma_E2_vs_smallest_tau": -1.4,
                      "z_sigma_E2_vs_dsmc": 1.27, "z_a2_vs_dsmc": 4.6,
                      "dsmc_sigma_E2": [1.134, 0.021], "dsmc_a2": [0.0342, 0.0014]}]}
    text = sv.kick_interval_table(kick)
    assert "| 0.5 | DSMC | | 1.134 +- 0.021 | | | 0.0342 +- 0.0014 | | |" in text
    assert ("| 0.5 | 0.01 | 0.027 | 1.173 +- 0.022 | -1.40 | 1.27 | 0.0432 +- 0.0014 | 4.60 "
            "| 5.7e3 |") in text
    hom = {"rows": [{"thermostat": "gaussian", "N": 1000, "alpha": 0.3,
                     "failed": "edmd-homogeneous", "message": "inelastic collapse",
                     "dsmc_sigma_E2": [1.951, 0.086]}]}
    assert "| gaussian | 1000 | 0.3 | 1.951 +- 0.086 | edmd-homogeneous failed: inelastic " \
           "collapse |" in sv.homogeneous_methods_table(hom)
    rep = {"systems": [{"params": {"method": "dsmc", "thermostat": "stochastic", "N": 100,
                                   "alpha": 0.5}, "seeds": list(range(101, 197)),
                        "sigma_E2": {"mean": 1.1759, "err": 0.0115},
                        "a2": {"mean": 0.0335, "err": 0.0003}, "T_g": {"mean": 1.0, "err": 0.001},
                        "scatter_over_quoted_error": 1.02, "ratio_rel_err": 0.073}], "failed": {}}
    assert "| 96 | 1.176 +- 0.012 |" in sv.replicas_table(rep)
    assert "| 1.02 (+- 7 %) |" in sv.replicas_table(rep)


def test_replicas_mean_over_seeds(tmp_path, capsys):
    """A sweep over seeds: the mean over seeds, its error from the seed-to-seed scatter, and
    that scatter over the quoted error bars, per system."""
    cfg = _toml(tmp_path, """\
[base]
method = "dsmc"
N = 10
alpha = 0.5
production = 1500.0
[grid]
thermostat = ["stochastic", "gaussian"]
seed = [1, 2, 3]
""")
    assert main(["-q", "study", "replicas", "--config", str(cfg), "--out",
                 str(tmp_path / "rep"), "--jobs", "2"]) == 0
    out = capsys.readouterr().out
    assert out.count("| dsmc |") == 2 and "scatter / quoted error" in out
    data = json.loads((tmp_path / "rep" / "replicas.json").read_text())
    assert [s["params"]["thermostat"] for s in data["systems"]] == ["stochastic", "gaussian"]
    for s in data["systems"]:
        assert s["seeds"] == [1, 2, 3]
        summaries = [summary_from_dict(json.loads(p.read_text()))
                     for p in sorted((tmp_path / "rep").glob("*/summary.json"))]
        values = [x.sigma_E2.value for x in summaries
                  if x.params["thermostat"] == s["params"]["thermostat"]]
        assert s["sigma_E2"]["mean"] == pytest.approx(sum(values) / 3)
        assert s["ratio_rel_err"] == pytest.approx(0.5)


@pytest.mark.slow
def test_kick_interval(tmp_path, capsys):
    """20 runs of N = 10 (about 20 s on 2 cores): a DSMC row and four kick intervals per
    alpha; the smallest h is the reference of its alpha."""
    assert main(["-q", "study", "kick-interval", "--sizes", "10", "--production",
                 "1500", "--out", str(tmp_path / "k"), "--jobs", "2"]) == 0
    out = capsys.readouterr().out
    assert out.count("| DSMC |") == 4
    rows = json.loads((tmp_path / "k" / "kick_interval.json").read_text())["rows"]
    assert len(rows) == 16
    for alpha in (0.3, 0.5, 0.9, 0.99):
        group = [r for r in rows if r["alpha"] == alpha]
        assert [round(r["heating_per_kick"], 6) for r in group] == [0.003, 0.01, 0.03, 0.1]
        assert group[0]["z_sigma_E2_vs_smallest_tau"] == 0.0


@pytest.mark.slow
def test_homogeneous_methods(tmp_path, capsys):
    """20 runs of N = 10 (about 15 s on 2 cores): every alpha and thermostat by both methods."""
    assert main(["-q", "study", "homogeneous-methods", "--sizes", "10",
                 "--production", "1500", "--out", str(tmp_path / "h"),
                 "--jobs", "2"]) == 0
    data = json.loads((tmp_path / "h" / "homogeneous_methods.json").read_text())
    assert len(data["rows"]) == 10 and data["failed"] == 0
    for r in data["rows"]:
        assert r["z_sigma_E2"] == pytest.approx(sv.z_score(r["edmd_sigma_E2"],
                                                           r["dsmc_sigma_E2"]))
    assert capsys.readouterr().out.count("| stochastic | 10 |") == 5


@pytest.mark.slow
def test_vibrated_runs_cells_compare_and_exponent(tmp_path, capsys):
    """Four vibrated runs (about 40 s on 2 cores): the plan of the entry with ``cells`` is
    its parameters' plan with fix dsmc's cells replaced (and stays so on a second call);
    z against the compared entry; the exponent of the slabs over two sizes."""
    cfg = _toml(tmp_path, "exponent_min_N = 100\n" + BASE + """
[[run]]
name = "slab"

[[run]]
name = "grid10x2"
cells = "10 2"
compare = ["slab"]

[[run]]
name = "edmd"
method = "edmd-vibrated"

[[run]]
name = "slab400"
N = 400
H = 30.0
""")
    out = tmp_path / "vib"
    argv = ["-q", "study", "vibrated-runs", "--config", str(cfg), "--out", str(out),
            "--jobs", "2"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    plan = Plan.from_meta(json.loads((out / "grid10x2" / "run.json").read_text()))
    assert plan.variables["cells"] == "10 2"
    assert plan.derived.cells_override["cells"] == "10 2"
    data = json.loads((out / "vibrated_runs.json").read_text())
    rows = {r["name"]: r for r in data["rows"]}
    assert rows["grid10x2"]["cells"] == "10 x 2" and rows["grid10x2"]["atoms_per_cell"] == 10
    assert rows["slab"]["cells"] == "22 x 1" and rows["edmd"]["cells"] is None
    z = rows["grid10x2"]["compare"]["slab"]["T_g"]
    assert z == pytest.approx(sv.z_score(rows["grid10x2"]["T_g"], rows["slab"]["T_g"]))
    assert data["exponents"]["DSMC slab"]["N"] == [200, 400]
    assert "problem" in data["exponents"]["EDMD"]
    assert "| grid10x2 | slab |" in text and "DSMC slab: N_f ~ N^beta over N = 200, 400" in text
    summary = (out / "grid10x2" / "summary.json").read_bytes()
    assert main(argv) == 0  # cached: the same runs, nothing simulated again
    assert (out / "grid10x2" / "summary.json").read_bytes() == summary
    capsys.readouterr()
    # the directory holds the run with cells 10 2: other cells under that name are refused
    _toml(tmp_path, cfg.read_text().replace('cells = "10 2"', 'cells = "5 4"'), "runs.toml")
    assert main(argv) == 2
    assert "cells" in _error(capsys)


@pytest.mark.parametrize("text, name", [
    (BASE + "[[run]]\nname = 'a'\n[[run]]\nname = 'a'\n", "[[run]] name"),
    (BASE + "[[run]]\nname = 'a b'\n", "[[run]] name"),
    (BASE + "[[run]]\nname = 'a'\ncompare = ['b']\n", "[[run]] a compare"),
    (BASE + "[[run]]\nname = 'a'\ncells = '300'\n", "cells"),
    (BASE + "[[run]]\nname = 'a'\ncells = '10 x 2'\n", "cells"),
    (BASE + "[[run]]\nname = 'a'\nmethod = 'edmd-vibrated'\ncells = '10'\n", "[[run]] a cells"),
    (BASE + "[[run]]\nname = 'a'\nmethod = 'dsmc'\n", "method"),
    (BASE + "[[run]]\nname = 'a'\nalpha = 1.5\n", "alpha"),
    (BASE + "[[run]]\nname = 'a'\n[extra]\nx = 1\n", "extra"),
    (BASE, "run"),
    # what a user can type that used to pass: a digit int() does not read, names of the
    # files granfluct writes below --out, a name longer than a directory may be, nesting
    (BASE + "[[run]]\nname = 'a'\ncells = '\u00b2'\n", "cells"),
    (BASE + "[[run]]\nname = 'sweep.json'\n", "[[run]] name"),
    (BASE + "[[run]]\nname = 'vibrated_runs.json'\n", "[[run]] name"),
    (BASE + f"[[run]]\nname = '{'a' * 65}'\n", "[[run]] name"),
    ("a = " + "[" * 3000 + "]" * 3000 + "\n", "config"),
])
def test_bad_vibrated_runs_files(tmp_path, capsys, text, name):
    cfg = _toml(tmp_path, text)
    assert main(["study", "vibrated-runs", "--config", str(cfg), "--out",
                 str(tmp_path / "out")]) == 2
    assert name in _error(capsys)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("argv, name", [
    (["kick-interval", "--config", "x.toml"], "config"),
    (["kick-interval", "--sizes", "100,1000"], "sizes"),
    (["kick-interval", "--production", "0"], "production"),
    (["homogeneous-methods", "--statistics", "full"], "statistics"),
    (["vibrated-runs"], "config"),
    (["vibrated-runs", "--config", "x.toml", "--sizes", "100"], "sizes"),
    (["replicas", "--config", "x.toml", "--seed", "3"], "seed"),
    (["replicas", "--config", "missing.toml"], "config"),
    (["section3", "--config", "x.toml"], "config"),
    (["section2-scan", "--production", "10"], "production"),
    # in the option's own range, but a run it scales falls below 1: named as the user typed
    (["kick-interval", "--sizes", "10", "--production", "1"],
     "production=1 is invalid"),
])
def test_bad_options(tmp_path, capsys, argv, name):
    argv = ["study", *argv, "--out", str(tmp_path / "out")]
    assert main(argv) == 2
    assert f"error: {name}" in _error(capsys)
    assert not (tmp_path / "out").exists()


def test_replicas_grid_must_be_a_table(tmp_path, capsys):
    cfg = _toml(tmp_path, "grid = [1, 2]\n[base]\nmethod = 'dsmc'\nN = 10\nalpha = 0.5\n"
                          "thermostat = 'gaussian'\nproduction = 100.0\n")
    assert main(["study", "replicas", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert "error: grid=[1, 2] is invalid: valid range is a table [grid]" in _error(capsys)


def test_replicas_need_seeds(tmp_path):
    cfg = _toml(tmp_path, "[base]\nmethod = 'dsmc'\nN = 10\nalpha = 0.5\nthermostat = "
                          "'gaussian'\nproduction = 100.0\n[grid]\nseed = [1]\n")
    with pytest.raises(ParameterError, match="seed"):
        sv.replicas(cfg, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_replicas_of_a_vibrated_method_name_the_method(tmp_path, capsys):
    """A sweep file (and so a replicas file) takes the homogeneous gas: a vibrated method is
    refused by its name, not by the first vibrated key it brings (H)."""
    cfg = _toml(tmp_path, "[base]\nmethod = 'dsmc-vibrated'\nN = 100\nH = 50\nalpha = 0.9\n"
                          "wall = 'thermal'\nproduction = 100.0\n[grid]\nseed = [1, 2]\n")
    assert main(["study", "replicas", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert ("error: method='dsmc-vibrated' is invalid: valid range is dsmc | md-homogeneous | "
            "edmd-homogeneous") in _error(capsys)
    assert not (tmp_path / "o").exists()
