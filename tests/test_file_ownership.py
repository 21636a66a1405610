"""granfluct writes only into directories it made or that are empty, never through a symbolic
link it did not make, and a write that fails (a full disk) leaves no partial file under the
final name, is one line naming the file, and the same command then resumes."""
from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from analysis import io as gio
from workflow import paths
from workflow.cli import main
from workflow.runner import run_system
from workflow.schema import HomogeneousParameters, VibratedParameters

CLI_SMALL = ["run", "dsmc", "--N", "50", "--alpha", "0.5", "--thermostat", "gaussian",
             "--seed", "3", "--production", "400"]
MINI = Path(__file__).parent / "data" / "mini.toml"


def small(**kw):
    base = dict(method="dsmc", N=50, alpha=0.5, thermostat="gaussian", seed=3,
                production=400)
    return HomogeneousParameters(**dict(base, **kw))


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished small run (the runs of ``granfluct figures``)."""
    out = tmp_path_factory.mktemp("finished") / "run"
    run_system(small(), out)
    return out


@pytest.fixture
def secret(tmp_path) -> Path:
    """A file of the user's that granfluct must never write."""
    p = tmp_path / "secret.txt"
    p.write_text("the user's own\n")
    return p


def one_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err, err
    return err


# ---------------------------------------------------------------------------
# links

@pytest.mark.parametrize("name", [".lock", "log.lammps", "series.dat", "restart.1"])
def test_a_link_in_a_run_directory_is_refused(tmp_path, secret, capsys, name):
    """A link planted in an (empty, or finished) run directory: refused before anything is
    written, naming it; its target is untouched."""
    out = tmp_path / "run"
    out.mkdir()
    (out / name).symlink_to(secret)
    assert main(CLI_SMALL + ["--out", str(out)]) == 2
    err = one_error(capsys)
    assert f"{out / name} is a symbolic link (to {secret}) that granfluct did not make" in err
    assert secret.read_text() == "the user's own\n"
    assert sorted(p.name for p in out.iterdir()) == [name]


def test_a_link_planted_while_a_run_is_made_is_refused(tmp_path, secret):
    """The lock is opened without following a link (O_NOFOLLOW), whatever the checks before."""
    from workflow.rundir import RunLock

    out = tmp_path / "run"
    out.mkdir()
    (out / ".lock").symlink_to(secret)
    with pytest.raises(gio.UnsafePathError, match=r"\.lock is a symbolic link"):
        with RunLock(out):
            pass
    assert secret.read_text() == "the user's own\n"


@pytest.mark.parametrize("command", ["run", "sweep", "reproduce", "figures", "study", "demo"])
@pytest.mark.parametrize("dangling", [True, False])
def test_an_output_that_is_a_link_is_refused(tmp_path, capsys, finished, command, dangling):
    target = tmp_path / "elsewhere"
    if not dangling:
        target.mkdir()
    out = tmp_path / "out"
    out.symlink_to(target)
    sweep = tmp_path / "s.toml"
    sweep.write_text('[base]\nmethod = "dsmc"\nN = 50\nthermostat = "gaussian"\nseed = 1\n'
                     'production = 400.0\n[grid]\nalpha = [0.5]\n')
    argv = {"run": CLI_SMALL, "sweep": ["sweep", "--config", str(sweep)],
            "reproduce": ["reproduce", "--preset", str(MINI)],
            "figures": ["figures", "--runs", str(finished)],
            "study": ["study", "section3"], "demo": ["demo"]}[command]
    assert main(argv + ["--out", str(out)]) == 2
    err = one_error(capsys)
    assert f"out='{out}' is invalid: valid range is a directory path that is not a symbolic " \
           f"link ({out} is a link to {target}" in err
    assert ("which does not exist" in err) == dangling
    assert not os.path.exists(target) or not os.listdir(target)


def test_write_atomic_never_writes_through_a_link(tmp_path, secret):
    link = tmp_path / "summary.json"
    link.symlink_to(secret)
    with pytest.raises(gio.UnsafePathError, match="summary.json is a symbolic link"):
        gio.atomic_write_json(link, {"a": 1})
    d = tmp_path / "report"
    d.symlink_to(tmp_path / "target_dir")
    (tmp_path / "target_dir").mkdir()
    with pytest.raises(gio.UnsafePathError, match="report is a symbolic link"):
        gio.atomic_write_text(d / "index.html", "x")
    with pytest.raises(gio.UnsafePathError, match="report is a symbolic link"):
        gio.make_directory(d)
    assert secret.read_text() == "the user's own\n" and not os.listdir(tmp_path / "target_dir")


# ---------------------------------------------------------------------------
# directories of the user's

def test_reproduce_into_a_directory_of_the_users_is_refused(tmp_path, capsys):
    """``reproduce --out mydir`` never replaces the user's own mydir/preset.toml."""
    out = tmp_path / "mydir"
    out.mkdir()
    (out / "preset.toml").write_text("mine\n")
    assert main(["reproduce", "--preset", str(MINI), "--out", str(out)]) == 2
    err = one_error(capsys)
    assert f"{out} holds files that are not granfluct's (preset.toml)" in err
    assert (out / "preset.toml").read_text() == "mine\n" and len(os.listdir(out)) == 1


@pytest.mark.parametrize("sub", ["report", "figures", "runs", "view"])
def test_a_linked_subdirectory_of_a_reproduce_output_is_refused(tmp_path, capsys, sub):
    """A reproduce output of granfluct's (its mark) whose report/ (figures/, runs/, view/) is
    a link to the user's directory: refused before any run, the target untouched."""
    out = tmp_path / "out"
    out.mkdir()
    (out / gio.MARK).write_text("")
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "index.html").write_text("their page\n")
    (out / sub).symlink_to(theirs)
    assert main(["reproduce", "--preset", str(MINI), "--out", str(out)]) == 2
    err = one_error(capsys)
    assert f"{out / sub} is a symbolic link (to {theirs}) that granfluct did not make" in err
    assert sorted(os.listdir(theirs)) == ["index.html"]
    assert (theirs / "index.html").read_text() == "their page\n"


@pytest.mark.parametrize("command", ["sweep", "figures", "study", "demo"])
def test_other_outputs_into_a_directory_of_the_users_are_refused(tmp_path, capsys, finished,
                                                                command):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    sweep = tmp_path / "s.toml"
    sweep.write_text('[base]\nmethod = "dsmc"\nN = 50\nthermostat = "gaussian"\nseed = 1\n'
                     'production = 400.0\n[grid]\nalpha = [0.5]\n')
    argv = {"sweep": ["sweep", "--config", str(sweep)],
            "figures": ["figures", "--runs", str(finished)],
            "study": ["study", "section3"], "demo": ["demo"]}[command]
    assert main(argv + ["--out", str(out)]) == 2
    assert f"{out} holds files that are not granfluct's (notes.txt)" in one_error(capsys)
    assert os.listdir(out) == ["notes.txt"]


def test_directories_granfluct_made_are_marked_and_reused(tmp_path):
    """A sweep's root and the directories between it and its runs carry the mark; the same
    command into the same root is accepted again."""
    from workflow.api import sweep

    root = tmp_path / "s"
    sweep({"method": "dsmc", "N": 50, "thermostat": "gaussian", "seed": 1,
           "production": 400.0}, {"alpha": [0.5]}, root)
    assert (root / gio.MARK).is_file()
    assert gio.directory_problem(root) is None
    sweep({"method": "dsmc", "N": 50, "thermostat": "gaussian", "seed": 1,
           "production": 400.0}, {"alpha": [0.5]}, root)


# ---------------------------------------------------------------------------
# writes that fail

def _limited(limit: int):
    """A preexec_fn: files may not grow beyond ``limit`` bytes (writes fail with EFBIG, as
    they fail with ENOSPC on a full disk)."""
    def apply():
        import signal

        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def test_a_failed_atomic_write_leaves_the_old_file(tmp_path):
    target = tmp_path / "big.txt"
    target.write_text("old\n")
    code = ("import sys; from analysis.io import atomic_write_text as w; "
            f"w({str(target)!r}, 'x' * 300000)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          preexec_fn=_limited(100000))
    assert proc.returncode == 1 and f"OSError: [Errno 27] File too large: '{target}'" in \
        proc.stderr
    assert target.read_text() == "old\n" and os.listdir(tmp_path) == ["big.txt"]


def _vibrated():
    return VibratedParameters(method="dsmc-vibrated", N=200, H=30.0, alpha=0.9, wall="thermal", seed=2,
                              production=2000.0, equilibrate=400.0, sample_every=0.5,
                              dump_every=10.0)


CLI_VIBRATED = ["run", "dsmc-vibrated", "--N", "200", "--H", "30", "--alpha", "0.9", "--wall",
                "thermal", "--seed", "2", "--production", "2000", "--equilibrate",
                "400", "--sample-every", "0.5", "--dump-every", "10"]


def test_a_failed_h5md_copy_is_one_line_and_the_rerun_finishes(tmp_path):
    """The H5MD copy cannot be written whole (here: larger than the process may write, as on
    a full disk): one line naming traj.h5md, exit 1, no crash, no partial file under the
    final name; the same command, with room, finishes with the numbers of an undisturbed run."""
    out = tmp_path / "run"
    first = run_system(_vibrated(), out)
    size = (out / "traj.h5md").stat().st_size
    for f in ("summary.json", "traj.h5md"):
        (out / f).unlink()
    env = paths.lammps_environment()
    # the limit is set once LAMMPS's version is known (MPI's shared memory would exceed it);
    # the analysis alone runs (lammps.done.json: nothing to simulate)
    code = ("import resource, signal, sys; from workflow import provenance, cli; "
            "provenance.lammps_version(); signal.signal(signal.SIGXFSZ, signal.SIG_IGN); "
            f"resource.setrlimit(resource.RLIMIT_FSIZE, ({size // 2}, {size // 2})); "
            f"sys.exit(cli.main({[*CLI_VIBRATED, '--out', str(out)]!r}))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert proc.returncode == 1, proc.stderr
    err = proc.stderr.strip().splitlines()
    assert err == [f"granfluct: error: File too large: {out / 'traj.h5md'}"], proc.stderr
    assert not (out / "traj.h5md").exists() and not list(out.glob(".*.tmp"))
    proc = subprocess.run([sys.executable, "-m", "granfluct", *CLI_VIBRATED, "--out", str(out)],
                          capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr
    again = json.loads((out / "summary.json").read_text())
    assert again["fit"] == first["fit"] and again["sigma_E2"] == first["sigma_E2"]




@pytest.fixture
def small_disk(tmp_path):
    """A file system of 40 KiB (tmpfs; mounting needs the privilege CI and these machines
    have: skipped where it is refused), resizable by calling it with a size."""
    fs = tmp_path / "fs"
    fs.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=40k", "tmpfs", str(fs)],
                      capture_output=True).returncode != 0:
        pytest.skip("mounting a tmpfs is not permitted here")

    def resize(size: str) -> None:
        subprocess.run(["mount", "-o", f"remount,size={size}", str(fs)], check=True)
    try:
        yield fs, resize
    finally:
        subprocess.run(["umount", "-l", str(fs)], capture_output=True)


def test_a_full_disk_stops_lammps_in_one_line_and_the_run_resumes(tmp_path, small_disk):
    """LAMMPS meets a full disk (its series, restart or log cannot be written, and the log
    that would say so is cut): one line naming the disk and the run, exit 1; once there is
    room the same command resumes it to the numbers of an undisturbed run."""
    fs, resize = small_disk
    ref = run_system(small(), tmp_path / "ref")
    out = fs / "run"
    env = paths.lammps_environment()
    cmd = [sys.executable, "-m", "granfluct", *CLI_SMALL, "--out", str(out), "--quiet"]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    assert proc.returncode == 1, proc.stderr
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("granfluct: error: No space left on device "
                                               "(LAMMPS stopped; once there is room the same "
                                               f"command resumes the run): {out}"), err
    resize("10m")
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((out / "summary.json").read_text())["sigma_E2"] == ref["sigma_E2"]


def test_a_link_made_while_lammps_runs_is_named_and_not_sealed(tmp_path, secret):
    """LAMMPS opens its own files by name (it follows a link; granfluct cannot stop that while
    it runs): a link made in the run directory during a launch is named after it, and the
    launch is not sealed; without the link the same command resumes."""
    import time

    out = tmp_path / "run"
    argv = [sys.executable, "-m", "granfluct", "run", "dsmc", "--N", "2000", "--alpha", "0.5",
            "--thermostat", "gaussian", "--seed", "3", "--production", "20000",
            "--out", str(out), "--quiet"]
    env = paths.lammps_environment()
    proc = subprocess.Popen(argv, stderr=subprocess.PIPE, text=True, env=env)
    while not (out / "series.dat").exists() and proc.poll() is None:
        time.sleep(0.05)
    (out / "restart.final").symlink_to(secret)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 1, err
    assert f"{out / 'restart.final'} is a symbolic link (to {secret}) made while LAMMPS ran" in \
        err and err.count("\n") == 1
    assert not (out / "lammps.done.json").exists() and not (out / "summary.json").exists()
    (out / "restart.final").unlink()
    proc = subprocess.run(argv, capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr


def test_an_output_under_a_dangling_link_is_a_bad_input(tmp_path, capsys):
    (tmp_path / "L").symlink_to(tmp_path / "nowhere")
    assert main(CLI_SMALL + ["--out", str(tmp_path / "L" / "sub")]) == 2
    assert f"lies under {tmp_path / 'L'}, a symbolic link to {tmp_path / 'nowhere'}, which " \
           "does not exist" in one_error(capsys)
