"""granfluct reproduce: preset validation, a miniature preset end to end (real LAMMPS), the
run cache (a finished run is reused, a changed parameter reruns only what it enters)."""
from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from workflow.preset import load_preset
from workflow.reproduce import reproduce, resolve_preset
from workflow.schema import ParameterError

MINI = Path(__file__).parent / "data" / "mini.toml"
REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", ["quick", "paper"])
def test_shipped_presets_load_and_cover_every_group(name):
    p = load_preset(resolve_preset(name))
    groups = p.groups()
    assert set(groups) == {"section3", "profiles", "scan_square", "scan_L", "scan_H", "localenergy"}
    assert {r.wall for r in groups["profiles"]} == {"thermal", "sawtooth", "sine"}
    assert any(r.method == "edmd-homogeneous" for r in groups["section3"])
    if name == "paper":
        # the MD is event-driven (every wall), as the paper's: no soft-contact MD (the preset
        # crosscheck)
        assert {r.wall for r in groups["profiles"] if r.method == "edmd-vibrated"} == {
            "thermal", "sawtooth", "sine"}
        assert not any(r.method.startswith("md-") for g in groups.values() for r in g)
        assert max(r.N for r in groups["scan_square"]) == 10000


def test_crosscheck_preset_runs_the_three_methods_on_the_same_systems():
    p = load_preset(resolve_preset("crosscheck"))
    groups = p.groups()
    assert set(groups) == {"section3", "profiles"}
    for g, methods in (("section3", {"dsmc", "md-homogeneous", "edmd-homogeneous"}),
                       ("profiles", {"dsmc-vibrated", "md-vibrated", "edmd-vibrated"})):
        assert {r.method for r in groups[g]} == methods
        # the same system for every method
        keys = ("N", "alpha", "density") + (("wall", "H") if g == "profiles" else ())
        systems = {tuple(getattr(r, k) for k in keys) for r in groups[g]
                   if getattr(r, "thermostat", "stochastic") == "stochastic"}
        assert len(systems) == 1, systems


@pytest.mark.parametrize("text, message", [
    ("[homogeneous]\nalphas = [0.5, 1.2]\n", r"\[homogeneous\] alphas=\(0.5, 1.2\) is invalid: valid range is 0 < alpha < 1"),
    ("[vibrated]\nwalls = ['thermal', 'piston']\n", r"\[vibrated\] walls entry 'piston' is invalid"),
    ("[scans]\nrelax_factor = 5.0\n", r"\[scans\] relax_factor=5.0 is invalid: valid range is >= 20"),
    ("[scans]\nsquare = [5]\n", r"\[scans\] square=\(5,\) is invalid: valid range is N >= 10"),
    ("[homogeneous]\nproduction = 'lots'\n", r"\[homogeneous\] production='lots' is invalid"),
    ("[homogeneous]\nsize = [100]\n", r"\[homogeneous\] has unknown key\(s\) \['size'\]"),
    ("[md]\ncpp = 1.0\n", r"unknown key\(s\) or table\(s\) \['md'\]"),
    ("seed = 0\n", r"seed=0 is invalid"),
    ("[vibrated]\nmd_overlap = 0.2\n", r"md_overlap=0.2 is invalid: valid range is 0 < md_overlap <= 0.05"),
    ("[edmd_homogeneous]\nproduction = 100.0\nthermostats = ['andersen']\n",
     r"\[edmd_homogeneous\] thermostats entry 'andersen' is invalid: valid range is stochastic \| gaussian"),
    ("[edmd_homogeneous]\nproduction = 100.0\nalpha = 1.0\n",
     r"\[edmd_homogeneous\] alpha=1.0 is invalid: valid range is 0 < alpha < 1"),
    ("[vibrated]\nedmd_production = 100.0\nedmd_walls = ['piston']\n",
     r"\[vibrated\] edmd_walls entry 'piston' is invalid"),
])
def test_bad_preset_is_rejected_naming_the_key(tmp_path, text, message):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ParameterError, match=message):
        load_preset(f)
    with pytest.raises(ParameterError, match=message):
        reproduce(str(f), tmp_path / "out")
    assert not (tmp_path / "out").exists()  # nothing written before validation passed


@pytest.fixture(scope="module")
def mini(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "mini"
    report = reproduce(str(MINI), out, jobs=2)
    return out, report


def _logs(out: Path) -> dict:
    return {p.parent.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*/*/log.lammps")}


@pytest.mark.slow  # the miniature preset: every group's 10 runs, figures, report (~1 min)
def test_mini_preset_runs_end_to_end(mini):
    out, report = mini
    assert report == out / "report" / "index.html" and report.is_file()
    data = json.loads((out / "report" / "report.json").read_text())
    assert data["preset"] == "mini"
    # every group gave rows, each with a finite measurement and error
    quantities = [r["quantity"] for r in data["rows"]]
    for pattern in ("sigma_E\\^2, Gaussian thermostat", "sigma_E\\^2, white noise",
                    "sigma_E\\^2 EDMD - DSMC, gaussian, N=30, alpha=0.5",
                    "fitted T0 EDMD - DSMC, thermal wall", "N_f/\\(N d\\) EDMD - DSMC, thermal",
                    "T_E/T0 EDMD - DSMC, thermal", "T_x/T_y at the driving wall, edmd-vibrated",
                    "T\\(l\\): fitted T0", "N_f/\\(N d\\), dsmc-vibrated, sawtooth",
                    "square scan, N=80", "exponent beta",
                    "Var E / independent particles \\(strip covariances\\), dsmc-vibrated, square"):
        assert any(re.search(pattern, q) for q in quantities), pattern
    for r in data["rows"]:
        assert r["err"] > 0 and r["measured"] == r["measured"]
    # Brey's formula with the printed a2 is the paper column of the Gaussian rows
    g = next(r for r in data["rows"] if r["quantity"].startswith("sigma_E^2, Gaussian"))
    assert g["paper_value"] is not None and g["z_paper"] is not None
    # the corrections of docs/theory.md §C are listed (analysis.corrections), with numbers
    assert any("1.5116" in c["consequence"] and "1.5882" in c["consequence"] for c in data["corrections"])
    # figures copied beside the page, and referenced by it
    html = report.read_text()
    # every measurement as analysis.formatting prints it: two digits of the error
    from analysis.formatting import format_measurement

    for r in data["rows"]:
        assert f"<td>{format_measurement(r['measured'], r['err'], 'html')}</td>" in html
    table = html[html.index("<h2>Measured"):html.index("<h2>Corrections")]
    assert not re.search(r"&plusmn; 0\.0*<", table) and "+-" not in table
    for f in data["figures"]:
        assert (out / "report" / f["png"]).stat().st_size > 1000
        assert f'src="{f["png"]}"' in html
    assert {f["name"] for f in data["figures"]} >= {"ealphadriven", "ealphacooling",
                                                   "profiles:dsmc-vibrated:thermal",
                                                   "figenpdf:dsmc-vibrated:thermal",
                                                   "profiles:edmd-vibrated:thermal",
                                                   "figenpdf:edmd-vibrated:thermal",
                                                   "scan_square", "effectivedensity",
                                                   "covariance_scan"}
    # the EDMD runs: beside the DSMC's, with their events (collisions per second)
    edmd = [r for r in data["runs"] if r["run"].startswith("edmd-")]
    assert len(edmd) == 2 and all(r["collisions"] > 0 and r["cell_crossings"] > 0 for r in edmd)
    assert [r["wall_collisions"] is None for r in edmd] == [True, False]
    for r in edmd:
        assert f"{r['collisions']:.4g} collisions (" in html
    # provenance of every run
    assert len(data["runs"]) == 10
    for r in data["runs"]:
        assert r["seed"] == 3 and r["mpi_ranks"] == 1 and r["wall_seconds"] > 0
        assert re.fullmatch(r"[0-9a-f]{40}(-dirty)?|unknown", r["git_commit"])
    assert data["provenance"]["lammps_version"][0].startswith("22 Jul 2025")
    assert (out / "preset.toml").read_text() == MINI.read_text()


@pytest.mark.slow  # reproduce twice more over the miniature preset
def test_cache_reuses_finished_runs_and_reruns_a_changed_one(mini, tmp_path):
    out, _ = mini
    before = _logs(out)
    reproduce(str(MINI), out, jobs=2)
    assert _logs(out) == before  # nothing rerun
    # one parameter changed: only the runs it enters are new, the others are reused
    edited = tmp_path / "mini.toml"
    edited.write_text(MINI.read_text().replace("walls = [\"thermal\", \"sawtooth\"]",
                                               "walls = [\"thermal\", \"sine\"]"))
    assert edited.read_text() != MINI.read_text()
    reproduce(str(edited), out, jobs=2)
    after = _logs(out)
    new = set(after) - set(before)
    assert len(new) == 1 and next(iter(new)).startswith("dsmc-vibrated_N100_H40_a0.9_sine")
    assert all(after[k] == v for k, v in before.items())
    # the view (and so the figures and report) holds the edited preset's runs only
    view = sorted(p.name for p in (out / "view" / "profiles").iterdir())
    assert [v.split("_")[4] for v in view] == ["sine", "thermal", "thermal"]  # DSMC, DSMC, EDMD
    rows = json.loads((out / "report" / "report.json").read_text())["rows"]
    assert not any("sawtooth" in r["quantity"] for r in rows)
    assert any("sine wall" in r["quantity"] for r in rows)
    shutil.rmtree(out / "view")


@pytest.mark.slow  # needs the miniature preset's runs
def test_failed_run_still_gives_a_report_marked_incomplete(mini, monkeypatch):
    """One run fails: the report of the others is written, headed INCOMPLETE and naming the
    failure, and reproduce still raises (the command fails)."""
    import workflow.sweep
    from workflow.runner import RunError

    out, report = mini
    real = workflow.sweep.run_system

    def failing(run, d, **kw):
        if getattr(run, "wall", None) == "sawtooth":
            raise RunError("LAMMPS failed in the test: injected")
        return real(run, d, **kw)

    monkeypatch.setattr(workflow.sweep, "run_system", failing)
    with pytest.raises(RunError, match=r"1 of 10 runs failed; the report .* shows the others"):
        reproduce(str(MINI), out, jobs=2)
    data = json.loads((out / "report" / "report.json").read_text())
    assert [f["group"] for f in data["failed"]] == ["profiles"]
    assert "sawtooth" in data["failed"][0]["run"] and "injected" in data["failed"][0]["error"]
    assert "INCOMPLETE: 1 run(s) failed" in report.read_text()
    quantities = [r["quantity"] for r in data["rows"]]
    assert not any("sawtooth" in q for q in quantities)
    assert any("thermal wall" in q for q in quantities) and len(data["runs"]) == 9
    assert "profiles:dsmc-vibrated:thermal" in {f["name"] for f in data["figures"]}


@pytest.mark.slow  # reproduce under mpirun: two ranks each load the whole analysis
def test_reproduce_under_mpirun_reports_once(mini, cli_on_two_ranks):
    """mpirun -np 2 granfluct reproduce: the ranks share the (here cached) runs, rank 0 alone
    draws the figures and writes the report."""
    out, report = mini
    report.unlink()
    proc = cli_on_two_ranks("reproduce", "--preset", str(MINI), "--out", str(out), timeout=240)
    assert proc.stderr.count("report: ") == 1 and report.is_file()
    assert proc.stderr.count("reproduce, preset") == 1
    assert sorted(p.name for p in out.iterdir() if "preset" in p.name) == ["preset.toml"]


@pytest.mark.slow  # reproduce under mpirun, as above
def test_failed_run_under_mpirun_ends_with_an_incomplete_report(mini, tmp_path,
                                                                 script_on_two_ranks):
    """Under mpirun a failed run is an error on every rank, not an abort: rank 0 still writes
    the report (INCOMPLETE), and the job ends with a non-zero exit instead of hanging."""
    out, report = mini
    report.unlink()
    proc = script_on_two_ranks(
        "import sys\n"
        "import workflow.sweep\n"
        "from workflow import cli\n"
        "from workflow.runner import RunError\n"
        "real = workflow.sweep.run_system\n"
        "def failing(run, d, **kw):\n"
        "    if getattr(run, 'wall', None) == 'sawtooth':\n"
        "        raise RunError('injected failure')\n"
        "    return real(run, d, **kw)\n"
        "workflow.sweep.run_system = failing\n"
        "sys.exit(cli.main(['reproduce', '--preset', sys.argv[1], '--out', sys.argv[2]]))\n",
        tmp_path / "fail_sawtooth.py", str(MINI), str(out), timeout=240)
    assert proc.returncode == 1, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr and "injected failure" in proc.stderr
    assert "INCOMPLETE: 1 run(s) failed" in report.read_text()


@pytest.mark.slow
def test_quick_report_prints_the_numbers_it_printed_before(tmp_path):
    """The quick preset's report table, regenerated from scratch, holds the same rows as
    tests/data/quick_report_rows.json (made when the vibrated gas's profiles moved from the
    dumps to the frames of strip sums; the rows before then, of commit ffd0ea7, are within
    0.042 error bars of these: docs/validation/output.md; its two EDMD - DSMC rows redrawn
    when edmd-homogeneous took Enskog's collision rate): the same quantities, and every
    number (measured, error, theory, paper, z) equal to the last bit (the runs are
    bit-reproducible); a note differs at most in the wall time it quotes."""
    golden = json.loads((Path(__file__).parent / "data" / "quick_report_rows.json").read_text())
    report = reproduce("quick", tmp_path / "quick", jobs=2)
    rows = json.loads((report.parent / "report.json").read_text())["rows"]
    assert [r["quantity"] for r in rows] == [r["quantity"] for r in golden["rows"]]
    wall = re.compile(r"collisions in [0-9.]+ s")
    for new, old in zip(rows, golden["rows"]):
        for k, v in old.items():
            got = new[k]
            if k == "note":
                got, v = wall.sub("collisions in _ s", got), wall.sub("collisions in _ s", v)
            assert got == v, (old["quantity"], k, got, v)
