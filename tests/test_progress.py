"""Progress lines (workflow.progress): formatting, the series tail, rate limits, quiet mode,
the tick of launch.wait, and one real DSMC run that shows plain lines on stderr."""
from __future__ import annotations

import io
import subprocess
import sys

import pytest

from workflow import launch, progress
from workflow.runner import run_system
from workflow.schema import HomogeneousParameters

HEADER = "# Time series of fix series (sample/series every 1 steps)\n# TimeStep c_mom[1] f\n"


class Clock:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


class Stream(io.StringIO):
    def __init__(self, tty: bool):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty

    def fileno(self):
        raise OSError("no terminal")


@pytest.fixture
def clock(monkeypatch):
    """A fresh module state and a clock the test moves by hand."""
    c = Clock()
    monkeypatch.setattr(progress, "_clock", c)
    monkeypatch.setattr(progress, "_active", [])
    monkeypatch.setattr(progress, "_sweep", None)
    monkeypatch.setattr(progress, "_shown", {"at": -1e300, "len": 0})
    monkeypatch.setattr(progress, "_quiet", False)
    monkeypatch.setattr(progress, "_root", True)
    monkeypatch.setattr(progress, "_local", progress.threading.local())
    return c


def meta(eq=100, template="dsmc_homogeneous.in"):
    return {"derived": {"equilibrate_steps": eq, "template": template,
                        "steps_per_mean_free_time": 2.0},
            "params": {"method": "dsmc", "N": 10, "alpha": 0.5, "thermostat": "gaussian",
                       "seed": 1, "production": 500.0}}


def rows(a, b, colls_per_step=5):
    """Rows of a DSMC series: step E sum|c|^2 sum|c|^4 injected dissipated collisions ..."""
    return "".join(f"{s} 1.5 3 9 0.1 0.1 {s * colls_per_step} 9 0\n" for s in range(a, b + 1))


def test_line_formatting():
    line = progress.run_line("dsmc N=10", 0.434, 1.23e6, 190)
    assert line == "granfluct: dsmc N=10: 43 % of production, 1.2e6 collisions/s, ETA 3 min 10 s"
    assert progress.run_line("x", None, 5.0, 42).startswith("granfluct: x: equilibrating, 5.0e0 ")
    assert progress.duration(7322) == "2 h 02 min"
    assert (progress.sweep_line("sweep", 7, 20, 720) == "granfluct: sweep: 7/20 runs done, ETA 12 min 0 s")
    assert progress.sweep_line("reproduce", 0, 3, None, 0.25).endswith(
        "ETA unknown; slowest run at 25 %")


def test_tail_reader_on_a_growing_series(tmp_path):
    f = tmp_path / "series.dat"
    assert progress.read_tail(f) is None  # no file
    f.write_text(HEADER)
    assert progress.read_tail(f) is None  # no row yet
    f.write_text(HEADER + rows(0, 2000) + "2001 1.5")  # a row being written
    assert progress.read_tail(f, nbytes=256) == [2000.0, 1.5, 3, 9, 0.1, 0.1, 10000.0, 9, 0]
    with open(f, "a") as fh:  # a resume: the rows of the last header are this launch's
        fh.write(" 7\n" + HEADER)
    assert progress.read_tail(f) is None
    with open(f, "a") as fh:
        fh.write(rows(1500, 1510))
    assert progress.read_tail(f)[0] == 1510
    f.write_bytes(b"\x00\xff garbage\n")
    assert progress.read_tail(f) is None


def test_meter_percent_rate_eta_and_resume(tmp_path, clock):
    f = tmp_path / "series.dat"
    f.write_text(HEADER + rows(0, 900))  # a stale end, beyond the restart step (superseded)
    m = progress.RunMeter(f, {"nsteps": 1100, "N": 10}, meta(eq=100))
    assert m.label.startswith("dsmc d=2 N=10")
    for dt, text in [(1, HEADER), (1, rows(501, 600)), (2, rows(601, 800))]:
        clock.t += dt
        with open(f, "a") as fh:  # the resume from step 500 writes its header, then rows
            fh.write(text)
        m.tick()
    fraction, rate, eta = m.status(clock.t)
    assert fraction == pytest.approx(0.7)  # (800 - 100) / (1100 - 100)
    assert rate == pytest.approx(200 * 5 / 2)  # collisions of this launch only
    assert eta == pytest.approx(300 / 100)
    clock.t += 1  # no new row: the ETA counts down
    assert m.status(clock.t)[2] == pytest.approx(2.0)
    eq = progress.RunMeter(f, {"nsteps": 10_000, "N": 10}, meta(eq=5000, template="md_homogeneous.in"))
    for k in range(2):
        clock.t += 1
        with open(f, "a") as fh:
            fh.write(rows(900 + 100 * k, 900 + 100 * k))
        eq.tick()
    fraction, rate, _ = eq.status(clock.t)
    assert fraction is None and rate == pytest.approx(100 * 10 / 2 / 2.0)  # N/2 per spc steps


def _feed(f, m, clock, seconds, stream, monkeypatch, step=10):
    """Tick ``m`` every second for ``seconds`` while the series grows; the lines written."""
    monkeypatch.setattr(sys, "stderr", stream)
    last = int(progress.read_tail(f)[0]) if progress.read_tail(f) else -1
    for _ in range(seconds):
        clock.t += 1
        with open(f, "a") as fh:
            fh.write(rows(last + 1, last + step))
        last += step
        m.tick()
    return stream.getvalue()


def test_off_terminal_lines_are_plain_and_rate_limited(tmp_path, clock, monkeypatch):
    f = tmp_path / "series.dat"
    f.write_text(HEADER)
    monkeypatch.setattr(progress, "INTERVAL", 60.0)
    m = progress.RunMeter(f, {"nsteps": 100_000, "N": 10}, meta(eq=0))
    out = _feed(f, m, clock, 59, Stream(False), monkeypatch)
    assert out == ""  # nothing before a minute
    out = _feed(f, m, clock, 150, Stream(False), monkeypatch)  # up to 209 s: 60, 120, 180
    lines = out.splitlines()
    assert len(lines) == 3 and "\r" not in out and all("ETA" in ln and "%" in ln for ln in lines)


def test_terminal_line_in_place_and_not_for_short_runs(tmp_path, clock, monkeypatch):
    f = tmp_path / "series.dat"
    f.write_text(HEADER)
    m = progress.RunMeter(f, {"nsteps": 100_000, "N": 10}, meta(eq=0))
    assert _feed(f, m, clock, 2, Stream(True), monkeypatch) == ""  # a run of 2 s: nothing
    out = _feed(f, m, clock, 5, Stream(True), monkeypatch)
    assert out.count("\r") == 5 and "\n" not in out and "collisions/s, ETA" in out  # 3..7 s
    stream = sys.stderr
    m.close()
    assert stream.getvalue().endswith(" " * len(out.split("\r")[-1]) + "\r")  # erased


def test_quiet_silences_everything(tmp_path, clock, monkeypatch):
    f = tmp_path / "series.dat"
    f.write_text(HEADER)
    monkeypatch.setattr(progress, "INTERVAL", 1.0)
    progress.configure(quiet=True)
    m = progress.RunMeter(f, {"nsteps": 100_000, "N": 10}, meta(eq=0))
    assert _feed(f, m, clock, 10, Stream(True), monkeypatch) == ""
    with progress.Sweep("sweep", 2, 1):
        assert _feed(f, m, clock, 10, Stream(False), monkeypatch) == ""
        progress.println("[1/2] a run's result")  # a sweep's lines too
        assert sys.stderr.getvalue() == ""
    progress.configure(quiet=False)
    assert "ETA" in _feed(f, m, clock, 10, Stream(True), monkeypatch)


def test_sweep_counts_runs_and_shows_one_line(tmp_path, clock, monkeypatch):
    f = tmp_path / "series.dat"
    f.write_text(HEADER)
    monkeypatch.setattr(progress, "INTERVAL", 5.0)
    with progress.Sweep("sweep", 4, jobs=1, found=[0]) as sw:
        assert sw.done == 1  # found finished: done from the start, not timed
        sw.start(0)
        sw.finish(0)
        sw.start(1)
        progress.RunMeter(f, {"nsteps": 10, "N": 10}, meta(eq=0))  # simulated: 100 s
        clock.t += 100
        sw.finish(1)
        sw.start(2)
        m = progress.RunMeter(f, {"nsteps": 2000, "N": 10}, meta(eq=0))
        out = _feed(f, m, clock, 6, Stream(False), monkeypatch)  # lines at 101 s and 106 s
    # at 101 s, run 2's rate unknown: run 3 at the mean wall time 100 s, run 2 at 100 - 1 s;
    # at 106 s: run 2 at 59 of 2000 steps, 10 steps/s: 194 s, plus 100 s for run 3
    assert out.splitlines() == ["granfluct: sweep: 2/4 runs done, ETA 3 min 19 s",
                                "granfluct: sweep: 2/4 runs done, ETA 4 min 54 s; slowest run at 3 %"]


def test_wait_calls_tick_and_ignores_its_failures(monkeypatch):
    monkeypatch.setattr(launch, "TICK_SECONDS", 0.1)
    calls = []

    def tick():
        calls.append(1)
        raise OSError("display only")

    proc = launch.start([sys.executable, "-c", "import time; time.sleep(0.6); print('ok')"],
                        ".", None, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert launch.wait(proc, tick=tick) == (0, "ok\n", "")
    assert len(calls) >= 3


def test_real_run_shows_plain_progress_lines(tmp_path, capfd, monkeypatch):
    """A real DSMC run of about a second (1e7 collisions), the interval and delay
    shortened: plain lines."""
    for name, value in [("INTERVAL", 0.1), ("DELAY", 0.1), ("TTY_INTERVAL", 0.05)]:
        monkeypatch.setattr(progress, name, value)
    monkeypatch.setattr(launch, "TICK_SECONDS", 0.05)
    run = HomogeneousParameters(method="dsmc", N=100, alpha=0.5, thermostat="gaussian", seed=1,
                                production=200000)
    run_system(run, tmp_path / "run")
    err = capfd.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("granfluct: dsmc")]
    assert lines and "\r" not in err, err
    assert all("% of production" in ln and "collisions/s, ETA" in ln for ln in lines), err
