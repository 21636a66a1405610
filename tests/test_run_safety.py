"""A run is complete or says why not; what the user owns is never overwritten; damaged files
are named in one line; provenance tells the truth."""
from __future__ import annotations

import gzip
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import keep_series_rows
from analysis import dumps, seriesfile
from analysis.io import DamagedFileError, atomic_write_json
from analysis.homogeneous import load_series
from analysis.vibrated import ingest_h5md
from workflow import paths, rundir
from workflow.cli import main
from workflow.runner import RunError, run_system
from workflow.schema import HomogeneousParameters, ParameterError, VibratedParameters
from workflow.status import run_states


def small(**kw):
    base = dict(method="dsmc", N=50, alpha=0.5, thermostat="stochastic", seed=3,
                production=400, sample_every=0.5, restart_every=50)
    base.update(kw)
    return HomogeneousParameters(**base)


def small_vibrated(**kw):
    base = dict(method="dsmc-vibrated", N=200, H=30.0, alpha=0.9, wall="thermal", seed=2,
                production=2000.0, equilibrate=400.0, sample_every=0.5,
                dump_every=10.0, restart_every=200.0)
    base.update(kw)
    return VibratedParameters(**base)


CLI_SMALL = ["run", "dsmc", "--N", "50", "--alpha", "0.5", "--thermostat", "stochastic",
             "--seed", "3", "--production", "400", "--restart-every", "50"]


def fingerprint(d: Path) -> dict:
    """Every file of ``d`` with its bytes' hash and its mtime."""
    return {p.name: (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
            for p in sorted(Path(d).iterdir()) if p.is_file()}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished small run: its directory (copy it before damaging it) and its summary."""
    out = tmp_path_factory.mktemp("finished") / "run"
    return out, run_system(small(), out)


def copy_of(finished, tmp_path) -> Path:
    out = tmp_path / "run"
    shutil.copytree(finished[0], out)
    return out


# ---------------------------------------------------------------------------
# 3. complete, or it says why not

def test_series_that_lost_its_last_rows_is_named_and_not_finished(finished, tmp_path, capsys):
    out = copy_of(finished, tmp_path)
    series = out / "series.dat"
    rows = seriesfile.read_rows(series)
    last = int(rows[-11, 0])
    keep_series_rows(series, len(rows) - 10)
    [state] = run_states(out)
    assert state["state"] == "incomplete"
    assert f"series.dat ends at step {last}" in state["detail"]
    assert main(["status", str(out)]) == 1
    with pytest.raises(RunError, match=rf"series.dat ends at step {last}, the run's last step is "
                                       rf"\d+: the rows of steps {last + 1}-\d+ are missing"):
        run_system(small(), out)
    assert run_system(small(), out, force=True)["sigma_E2"] == finished[1]["sigma_E2"]


def test_series_that_lost_its_first_rows_is_named(finished, tmp_path, capsys):
    """A series whose beginning is gone (replaced by a resume's rows) would shift the
    production window, which counts from the first row: named, not analysed."""
    out = copy_of(finished, tmp_path)
    series = out / "series.dat"
    start, _, ncol = seriesfile.binary_layout(series)
    raw = series.read_bytes()
    series.write_bytes(raw[:start] + raw[start + 100 * 8 * ncol:])
    (out / "summary.json").unlink()
    with pytest.raises(RunError, match=r"series.dat was changed after it was sealed \(\d+ bytes "
                                       r"then, \d+ now\)"):
        run_system(small(), out)
    (out / "lammps.done.json").unlink()  # unsealed: the seal of the restart files is checked
    with pytest.raises(DamagedFileError, match=r"series.dat was changed after the restart files "
                                               r"were written \(its first bytes are not those "
                                               r"LAMMPS wrote\)"):
        run_system(small(), out)
    assert main(CLI_SMALL + ["--out", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "series.dat was changed after the restart files" in err
    for f in rundir.restart_candidates(out):  # no restart file: the reader sees it
        f.unlink()
    with pytest.raises(DamagedFileError, match=r"series.dat starts at step 100, not 0: its "
                                               r"first rows are missing"):
        load_series(out / "series.dat")


@pytest.fixture(scope="module")
def resumed_vibrated(tmp_path_factory):
    """A vibrated run interrupted (by hand) after a restart file and resumed: two dump parts."""
    out = tmp_path_factory.mktemp("vib") / "run"
    run = small_vibrated()
    run_system(run, out)
    for f in ("summary.json", "restart.final", "lammps.done.json", "traj.h5md"):
        (out / f).unlink()
    summary = run_system(run, out)
    assert len(rundir.dump_parts(out)) == 2
    return out, run, summary


def test_missing_dump_part_is_named(resumed_vibrated, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(resumed_vibrated[0], out)
    part = rundir.dump_parts(out)[1]
    part.unlink()
    (out / "summary.json").unlink()
    [state] = run_states(out)
    assert state["state"] == "incomplete" and f"{part.name} is missing" in state["detail"]
    with pytest.raises(RunError, match=f"{part.name} is missing: it held the snapshots of the LAMMPS "
                                       "launch of .* \\(resumed from restart.[12]\\)"):
        run_system(resumed_vibrated[1], out)


def test_dump_parts_with_a_gap_name_the_missing_steps(resumed_vibrated, tmp_path):
    out, run, _ = resumed_vibrated
    meta = rundir.read_meta(out)
    every, last = int(meta["lammps_variables"]["ndump"]), rundir.target_step(meta)
    with pytest.raises(DamagedFileError, match=r"holds dump parts \(dump.resume.\d+.lammpstrj.gz: "
                                               r"steps \d+-\d+\) that miss steps 0-\d+ \(\d+ "
                                               r"frame\(s\) every"):
        ingest_h5md(rundir.dump_parts(out)[1:], tmp_path / "t.h5md", {}, every=every,
                    last_step=last)
    assert not (tmp_path / "t.h5md").exists()


# ---------------------------------------------------------------------------
# a dump cut at any byte keeps exactly its complete frames

def test_a_dump_cut_anywhere_is_sealed_at_its_last_complete_frame(resumed_vibrated, tmp_path):
    part = rundir.dump_parts(resumed_vibrated[0])[0]
    whole = gzip.decompress(part.read_bytes())
    starts = [i for i in range(len(whole)) if whole.startswith(dumps.FRAME_HEAD, i)]
    ends = starts[1:] + [len(whole)]
    # the stream as dump custom/gz writes it: one sync flush per frame
    comp = __import__("zlib").compressobj(6, wbits=31)
    raw, flushed = b"", []
    for a, b in zip(starts, ends):
        raw += comp.compress(whole[a:b]) + comp.flush(__import__("zlib").Z_SYNC_FLUSH)
        flushed.append(len(raw))
    rng = np.random.default_rng(1)
    for cut in sorted(set(rng.integers(1, len(raw), 25)) | {flushed[0], flushed[3] + 1}):
        f = tmp_path / "cut.lammpstrj.gz"
        f.write_bytes(raw[:cut])
        complete = sum(1 for n in flushed if n <= cut)  # frames flushed before the cut
        rec = dumps.seal_dump(f)
        assert rec is not None and rec["frames_kept"] >= complete
        k = rec["frames_kept"]  # a frame decoded whole before its flush point is kept too
        scan = dumps.scan_dump(f)
        assert scan.sealed and len(scan.steps) == k and dumps.seal_dump(f) is None
        assert gzip.decompress(f.read_bytes()) == whole[:ends[k - 1] if k else 0]
    garbage = tmp_path / "garbage.lammpstrj.gz"
    garbage.write_bytes(os.urandom(5000))
    with pytest.raises(DamagedFileError, match="garbage.lammpstrj.gz holds no complete frame"):
        dumps.scan_dump(garbage)


# ---------------------------------------------------------------------------
# 5. never overwrite what the user owns

def test_a_directory_of_the_users_own_files_is_refused_untouched(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "series.dat").write_text("my data\n")
    (mine / "summary.json").write_text('{"mine": 1}\n')
    before = fingerprint(mine)
    assert main(CLI_SMALL + ["--out", str(mine)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "holds files that are not a granfluct run's" in err
    assert fingerprint(mine) == before and not (mine / ".lock").exists()


def test_another_runs_directory_is_refused_untouched(finished, tmp_path, capsys):
    out = copy_of(finished, tmp_path)
    before = fingerprint(out)
    assert main([a if a != "3" else "4" for a in CLI_SMALL] + ["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "holds a different run" in err and "seed = 3 there, 4 here" in err
    assert fingerprint(out) == before
    for force in (["--force"],):  # not even with --force
        assert main([a if a != "3" else "4" for a in CLI_SMALL] + ["--out", str(out)] + force) == 2
    assert fingerprint(out) == before


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o027, 0o640)])
def test_files_follow_the_users_umask(tmp_path, umask, mode):
    out = tmp_path / "run"
    code = ("import os, sys; os.umask(%d); from workflow.cli import main; sys.exit(main(sys.argv[1:]))"
            % umask)
    subprocess.run([sys.executable, "-c", code, *CLI_SMALL, "--out", str(out)], check=True,
                   env=paths.lammps_environment(), capture_output=True)
    modes = {p.name: p.stat().st_mode & 0o777 for p in out.iterdir()}
    assert modes["summary.json"] == mode and modes["run.json"] == mode
    assert modes["series.dat"] == mode and modes["restart.final"] == mode


# ---------------------------------------------------------------------------
# 6. damaged files are named

def test_damaged_summary_is_recomputed_with_a_note(finished, tmp_path, capsys):
    out = copy_of(finished, tmp_path)
    (out / "summary.json").write_text("{ not json")
    assert run_system(small(), out)["sigma_E2"] == finished[1]["sigma_E2"]
    err = capsys.readouterr().err
    assert "summary.json is not valid JSON" in err and "recomputed from the stored data" in err


@pytest.mark.parametrize("damage, expect", [
    ("garbage", "run.json is not valid JSON"),
    ("list", "run.json holds a JSON list, not an object"),
    ("no key", "run.json was changed after granfluct wrote it (its seal does not match"),
])
def test_damaged_run_json_is_one_line_naming_it(finished, tmp_path, capsys, damage, expect):
    out = copy_of(finished, tmp_path)
    (out / "summary.json").unlink()
    meta = json.loads((out / "run.json").read_text())
    text = {"garbage": "\x00\x01 garbage", "list": "[1, 2]",
            "no key": json.dumps({k: v for k, v in meta.items() if k != "key"})}[damage]
    (out / "run.json").write_text(text)
    assert main(CLI_SMALL + ["--out", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and expect in err and str(out / "run.json") in err
    [state] = run_states(out)
    assert state["state"] == "damaged" and expect in state["detail"]


def test_bytes_added_to_a_binary_series_are_named(finished, tmp_path, capsys):
    out = copy_of(finished, tmp_path)
    (out / "summary.json").unlink()
    with open(out / "series.dat", "ab") as fh:  # 4 rows of 1.4e306 and a part of one
        fh.write(b"\x7f" * 300)
    assert main(CLI_SMALL + ["--out", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"{out / 'series.dat'} holds a damaged row (row " in err
    assert "is not a whole number from 0 to 2^53; bytes were lost or added" in err


def test_damaged_h5md_is_rebuilt_and_a_damaged_dump_named(resumed_vibrated, tmp_path, capsys):
    out = tmp_path / "run"
    shutil.copytree(resumed_vibrated[0], out)
    (out / "summary.json").unlink()
    (out / "traj.h5md").write_bytes(b"garbage" * 100)
    assert run_system(resumed_vibrated[1], out)["fit"] == resumed_vibrated[2]["fit"]
    assert "traj.h5md is not the copy a summary sealed: rebuilt" in capsys.readouterr().err
    (out / "summary.json").unlink()
    (out / "traj.h5md").unlink()
    (out / "dump.lammpstrj.gz").write_bytes(os.urandom(2000))
    with pytest.raises(RunError, match="dump.lammpstrj.gz was changed after it was sealed"):
        run_system(resumed_vibrated[1], out)
    (out / "lammps.done.json").unlink()  # unsealed, as a killed run leaves it: the reader sees
    with pytest.raises(DamagedFileError, match="dump.lammpstrj.gz holds no complete frame: not a "
                                               "readable gzip stream"):
        run_system(resumed_vibrated[1], out)


def test_one_damaged_directory_does_not_stop_status(finished, tmp_path, capsys):
    root = tmp_path / "runs"
    for name in ("a", "b", "c"):
        shutil.copytree(finished[0], root / name)
    (root / "b" / "run.json").write_text("garbage")
    states = {Path(s["dir"]).name: s["state"] for s in run_states(root)}
    assert states == {"a": "finished", "b": "damaged", "c": "finished"}
    assert main(["status", str(root)]) == 1
    assert "3 run(s) under" in capsys.readouterr().out


# ---------------------------------------------------------------------------
# 7. a restart file of another system is refused

def test_restart_files_of_another_system_are_refused(tmp_path):
    other = tmp_path / "n50"
    run_system(small(), other)
    out = tmp_path / "n80"
    run_system(small(N=80), out)
    for f in ("summary.json", "lammps.done.json", "restart.final"):
        (out / f).unlink()
    for f in rundir.ROLLING_RESTARTS:
        shutil.copyfile(other / f, out / f)
    with pytest.raises(RunError, match="holds 50 atoms, this run has N = 80: it belongs to "
                                       "another run"):
        run_system(small(N=80), out)


# ---------------------------------------------------------------------------
# 8. provenance tells the truth

def test_another_plugin_binary_is_another_run(finished, tmp_path, monkeypatch):
    out = copy_of(finished, tmp_path)
    other = tmp_path / "granfluctplugin.so"
    other.write_bytes(paths.plugin_path().read_bytes() + b"\0")  # another build, same sources
    monkeypatch.setenv("GRANFLUCT_PLUGIN", str(other))
    with pytest.raises(ParameterError, match=r"holds a different run .*other code: plugin_sha256 "
                                       r"[0-9a-f]{16} there, [0-9a-f]{16} here"):
        run_system(small(), out)


def test_a_resume_appends_its_launch_to_run_json(finished, tmp_path):
    out = copy_of(finished, tmp_path)
    first = json.loads((out / "run.json").read_text())
    for f in ("summary.json", "lammps.done.json", "restart.final"):
        (out / f).unlink()
    assert run_system(small(), out)["sigma_E2"] == finished[1]["sigma_E2"]
    meta = json.loads((out / "run.json").read_text())
    assert meta["created"] == first["created"] and meta["provenance"] == first["provenance"]
    assert meta["launches"][0] == first["launches"][0] and len(meta["launches"]) == 2
    resume = meta["launches"][1]
    assert resume["restart_in"] in rundir.ROLLING_RESTARTS and resume["exit"] == 0
    assert {"host", "plugin_sha256", "started", "log"} <= set(resume)


def test_reproduce_never_replaces_a_view_it_did_not_make(tmp_path, capsys):
    """OUT/view of the user's own (here a file in it) stops reproduce before any run, in an
    OUT of the user's or in one granfluct made."""
    out = tmp_path / "out"
    (out / "view").mkdir(parents=True)
    (out / "view" / "notes.txt").write_text("mine\n")
    mini = Path(__file__).parent / "data" / "mini.toml"
    assert main(["reproduce", "--preset", str(mini), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"{out} holds files that are not granfluct's (view)" in err
    (out / ".granfluct").write_text("")  # as if granfluct had made OUT
    assert main(["reproduce", "--preset", str(mini), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"{out / 'view'} holds files that are not granfluct's" in err
    assert sorted(p.name for p in out.rglob("*")) == [".granfluct", "notes.txt", "view"]


def test_one_damaged_run_does_not_stop_the_figures(finished, tmp_path, capsys):
    root = tmp_path / "runs"
    for name in ("a", "b"):
        shutil.copytree(finished[0], root / name)
    (root / "b" / "summary.json").write_text("{ garbage")
    assert main(["figures", "--runs", str(root), "--out", str(tmp_path / "fig")]) == 1
    err = capsys.readouterr().err
    assert f"{root / 'b' / 'summary.json'} is not valid JSON" in err and "Traceback" not in err


# ---------------------------------------------------------------------------
# a summary is finished only while it is the summary of the stored data

def test_data_cut_in_the_middle_is_not_finished(finished, tmp_path, capsys):
    out = copy_of(finished, tmp_path)
    text = (out / "series.dat").read_bytes()
    mid = len(text) // 2
    (out / "series.dat").write_bytes(text[:mid] + text[mid + 50:])
    [state] = run_states(out)
    # a binary series: the rows after the cut are shifted, its last row's step is not a step
    assert state["state"] == "damaged" and "series.dat holds a damaged row" in state["detail"]
    assert main(["status", str(out)]) == 1
    assert main(CLI_SMALL + ["--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert f"{out / 'series.dat'} holds a damaged row" in err, err


@pytest.mark.parametrize("where", ["series", "done record"])
def test_values_edited_in_the_middle_of_a_series_are_named(finished, tmp_path, capsys, where):
    """The whole of every file is sealed: NaNs written into the middle of a finished series
    (its size, its ends and its steps unchanged) make the run damaged for status, open_run
    and a rerun, and are never analysed; so is an edited lammps.done.json."""
    import granfluct

    out = copy_of(finished, tmp_path)
    if where == "series":
        start, _, ncol = seriesfile.binary_layout(out / "series.dat")
        with open(out / "series.dat", "r+b") as fh:  # the energy column of rows 300-319
            for row in range(300, 320):
                fh.seek(start + (row * ncol + 1) * 8)
                fh.write(np.array([np.nan]).tobytes())
        name, why = "series.dat", r"was changed after it was sealed \(same size, other bytes\)"
    else:
        done = json.loads((out / "lammps.done.json").read_text())
        done["last_step"] -= 1
        (out / "lammps.done.json").write_text(json.dumps(done))
        name, why = "lammps.done.json", "was changed after granfluct wrote it"
    [state] = run_states(out)
    assert state["state"] == "damaged" and re.search(name + " " + why, state["detail"])
    assert main(["status", str(out)]) == 1
    r = granfluct.open_run(out)
    assert r.status == "damaged"
    with pytest.raises(RunError, match="has no current summary"):
        r.summary
    if where == "series":
        with pytest.raises(DamagedFileError, match=why):
            r.series()
    capsys.readouterr()
    assert main(CLI_SMALL + ["--out", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and re.search(str(out / name) + " " + why, err), err
    assert json.loads((out / "summary.json").read_text()) == finished[1]  # not re-analysed


def test_an_edited_parameter_in_run_json_is_named(finished, tmp_path, capsys):
    """run.json edited after the run (alpha 0.6 for a run made at 0.5): damaged, and the API
    refuses to report the edited parameter."""
    import granfluct

    out = copy_of(finished, tmp_path)
    meta = json.loads((out / "run.json").read_text())
    meta["params"]["alpha"] = 0.6
    (out / "run.json").write_text(json.dumps(meta))
    [state] = run_states(out)
    assert state["state"] == "damaged" and "run.json was changed after granfluct wrote it" in \
        state["detail"]
    with pytest.raises(DamagedFileError, match="run.json was changed after granfluct wrote it"):
        granfluct.open_run(out)


def test_a_nan_written_by_the_simulation_is_named(finished, tmp_path):
    """A non-finite value in a series before it was sealed (as a broken engine would write
    it) is named with its row, not passed to the estimators."""
    from analysis.homogeneous import load_series

    out = copy_of(finished, tmp_path)
    start, _, ncol = seriesfile.binary_layout(out / "series.dat")
    with open(out / "series.dat", "r+b") as fh:
        fh.seek(start + (400 * ncol + 2) * 8)
        fh.write(np.array([np.inf]).tobytes())
    step = int(seriesfile.read_rows(out / "series.dat")[400, 0])
    with pytest.raises(DamagedFileError, match=rf"series.dat holds 1 value\(s\) that are not "
                                               rf"finite \(NaN or inf\), the first in the row of "
                                               rf"step {step}, column 3"):
        load_series(out / "series.dat")


def test_an_edited_summary_or_a_removed_record_is_recomputed(finished, tmp_path, capsys):
    out = copy_of(finished, tmp_path)
    s = json.loads((out / "summary.json").read_text())
    s["n_samples"] = 5
    (out / "summary.json").write_text(json.dumps(s))
    [state] = run_states(out)
    assert state["state"] == "modified" and "summary.json was edited" in state["detail"]
    again = run_system(small(), out)
    assert again["n_samples"] == finished[1]["n_samples"]
    assert "summary.json was edited after it was written: recomputed" in capsys.readouterr().err
    (out / "lammps.done.json").unlink()
    assert run_states(out)[0]["state"] == "modified"
    assert run_system(small(), out)["sigma_E2"] == finished[1]["sigma_E2"]
    assert run_states(out)[0]["state"] == "finished"


def test_a_removed_h5md_copy_is_rebuilt(resumed_vibrated, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(resumed_vibrated[0], out)
    (out / "traj.h5md").unlink()
    assert run_states(out)[0]["state"] == "modified"
    assert run_system(resumed_vibrated[1], out)["profile"] == resumed_vibrated[2]["profile"]
    assert (out / "traj.h5md").exists() and run_states(out)[0]["state"] == "finished"


def test_status_counts_the_runs_a_sweep_has_not_started(finished, tmp_path, capsys):
    from workflow.sweep import SWEEP_PLAN

    root = tmp_path / "sweep"
    shutil.copytree(finished[0], root / "a")
    atomic_write_json(root / SWEEP_PLAN, {"runs": [
        {"dir": "a", "params": small().as_dict()}, {"dir": "b", "params": small(seed=9).as_dict()}]},
        seal=True)
    states = sorted((Path(s["dir"]).name, s["state"]) for s in run_states(root))
    assert states == [("a", "finished"), ("b", "not started")]
    assert main(["status", str(root)]) == 0
    assert "1 finished, 1 not started" in capsys.readouterr().out
    plan = json.loads((root / SWEEP_PLAN).read_text())
    plan["runs"][1]["dir"] = "c"
    (root / SWEEP_PLAN).write_text(json.dumps(plan))  # edited: named, not trusted
    states = sorted((Path(s["dir"]).name, s["state"], s["detail"]) for s in run_states(root))
    assert states[1][:2] == ("sweep", "damaged") and "sweep.json was changed after" in states[1][2]


def test_repeated_grid_values_and_too_many_ranks_are_refused(tmp_path, capsys):
    cfg = tmp_path / "s.toml"
    cfg.write_text('[base]\nmethod = "dsmc"\nN = 50\nthermostat = "gaussian"\nseed = 1\n'
                   'production = 400.0\n[grid]\nalpha = [0.5, 0.5]\n')
    assert main(["sweep", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert "a list of distinct alpha values" in capsys.readouterr().err
    from workflow.checks import usable_cores

    n = usable_cores() + 1
    assert main(["run", "md-homogeneous", "--N", "100", "--alpha", "0.5", "--thermostat",
                 "gaussian", "--seed", "1", "--production", "100", "--np", str(n),
                 "--out", str(tmp_path / "md")]) == 2
    err = capsys.readouterr().err
    assert f"np={n} is invalid: valid range is 1 <= np <= {n - 1}" in err
    assert not (tmp_path / "o").exists() and not (tmp_path / "md").exists()


# ---------------------------------------------------------------------------
# records and restart files that do not belong together

def _unrecorded(finished, tmp_path) -> Path:
    """A copy of the finished run as if killed after LAMMPS reached its end, before the
    records were written: no summary, no lammps.done.json."""
    out = copy_of(finished, tmp_path)
    for f in ("summary.json", "lammps.done.json"):
        (out / f).unlink()
    return out


def test_a_series_edited_before_its_records_were_written_is_named(finished, tmp_path):
    """The series is sealed as it is written (fix sample/series streams its hash into every
    restart file): a resume refuses a series whose start is not what the restart files saw,
    so an edit made while the records were missing is never sealed as genuine."""
    out = _unrecorded(finished, tmp_path)
    start, _, ncol = seriesfile.binary_layout(out / "series.dat")
    with open(out / "series.dat", "r+b") as fh:
        fh.seek(start + (10 * ncol + 1) * 8)
        fh.write(np.array([123.0]).tobytes())
    with pytest.raises(DamagedFileError, match="series.dat was changed after the restart files "
                                               "were written"):
        run_system(small(), out)
    assert not (out / "lammps.done.json").exists() and not (out / "summary.json").exists()


def test_every_restart_file_cut_starts_the_run_again(finished, tmp_path, capsys):
    """Restart files cut by a full disk or a kill while they were written: nothing to
    resume from; the run starts again (the same trajectory), with a note."""
    out = _unrecorded(finished, tmp_path)
    (out / "restart.final").unlink()
    for f, size in (("restart.1", 0), ("restart.2", 4096)):
        with open(out / f, "r+b") as fh:
            fh.truncate(size)
    assert run_system(small(), out)["sigma_E2"] == finished[1]["sigma_E2"]
    assert "no restart file can be read" in capsys.readouterr().err


def test_records_of_another_run_are_named_or_ignored(finished, tmp_path, capsys):
    """run.json of another run beside this one's data: damaged, named; a summary.json of
    another run: not this run's, analysed again; a missing run.json: damaged in status."""
    other = tmp_path / "other"
    run_system(small(seed=4), other)
    out = copy_of(finished, tmp_path)
    shutil.copyfile(other / "run.json", out / "run.json")
    [state] = run_states(out)
    assert state["state"] == "damaged" and "lammps.done.json belongs to another run" in \
        state["detail"]
    with pytest.raises(RunError, match="lammps.done.json belongs to another run"):
        run_system(small(seed=4), out)
    shutil.copyfile(finished[0] / "run.json", out / "run.json")
    shutil.copyfile(other / "summary.json", out / "summary.json")
    assert run_system(small(), out)["sigma_E2"] == finished[1]["sigma_E2"]
    assert "summary.json belongs to another run: recomputed" in capsys.readouterr().err
    (out / "run.json").unlink()
    [state] = run_states(out)
    assert state["state"] == "damaged" and "run.json is missing" in state["detail"]


def test_a_fifo_in_place_of_a_record_does_not_hang(finished, tmp_path):
    out = copy_of(finished, tmp_path)
    (out / "lammps.done.json").unlink()
    os.mkfifo(out / "lammps.done.json")
    [state] = run_states(out)  # would block reading a FIFO
    assert state["state"] == "damaged" and "lammps.done.json is not a regular file" in \
        state["detail"]
