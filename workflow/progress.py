"""Progress of runs, sweeps and ``reproduce`` on stderr: display only, never in a run's way.

Each LAMMPS launch has a :class:`RunMeter` (made by :func:`workflow.runner.run_lammps`,
ticked about once a second by :func:`workflow.launch.wait`).  At most once a second it
reads the last :data:`TAIL_BYTES` of ``series.dat`` (a seek, never the whole file): the
step (first column) and, for homogeneous DSMC and EDMD, the cumulative collision count
(fix dsmc ``f_gas[2]``, fix edmd ``f_md[2]``, :data:`COLLISION_COLUMN`); other methods
count ``N/2`` collisions per
``steps_per_mean_free_time`` steps.  Only rows of this launch count (the file has
changed since the launch; rows after the last header line), so the rate of a resumed run
is measured from the step it resumed at.  A :class:`Sweep` counts its runs done (those
with a summary from the start) and takes its ETA from the wall times of the runs it
simulated and the ETAs of the runs in flight, shared over its parallel jobs.

One line at a time: a run alone shows its own line,
``granfluct: <label>: 43 % of production, 1.2e6 collisions/s, ETA 3 min 10 s``
("equilibrating" before the production); during a sweep (one run or several in flight,
in threads) only the sweep's line, ``granfluct: sweep: 7/20 runs done, ETA 12 min;
slowest run at 43 %``, so parallel runs cannot garble it.  On a terminal the line is
redrawn in place (carriage return) at most once a second, first :data:`DELAY` s after the
launch (or the sweep) began, and erased when a launch or the sweep ends and before each
:func:`println`.  Off a terminal (CI, log files, SLURM) it is a plain line at most once
every :data:`INTERVAL` s (``GRANFLUCT_PROGRESS_INTERVAL``, default 60), the first after
that long.  Under mpirun only rank 0 prints (its own share of a sweep).

``configure(quiet=True)`` silences the module.  It writes nothing in a run directory,
holds no run lock (its own lock only around a write; a tick that finds it taken skips)
and no exception leaves a tick: a failure (an unreadable tail, ...) shows nothing.
"""
from __future__ import annotations

import os
import sys
import threading
import time
from pathlib import Path


def _interval_from_env(default: float = 60.0) -> float:
    try:
        return max(0.0, float(os.environ.get("GRANFLUCT_PROGRESS_INTERVAL", default)))
    except ValueError:
        return default


#: seconds between two plain lines off a terminal
INTERVAL = _interval_from_env()
#: seconds between two redraws on a terminal, and between two reads of a series tail
TTY_INTERVAL = 1.0
#: seconds of a launch (or a sweep) before its first line: shorter runs show nothing
DELAY = 3.0
#: bytes read from the end of series.dat
TAIL_BYTES = 4096
#: column of the cumulative collision count in series.dat, by LAMMPS input template
COLLISION_COLUMN = {"dsmc_homogeneous.in": 6, "edmd_homogeneous.in": 6, "edmd_vibrated.in": 7}

_clock = time.monotonic
_quiet = False
_root = os.environ.get("OMPI_COMM_WORLD_RANK", os.environ.get("PMI_RANK", "0")) == "0"
_lock = threading.Lock()
_active: list = []           # the RunMeters of the launches in flight
_sweep = None                # the Sweep under way
_local = threading.local()   # this thread's sweep slot and its count of launches
_shown = {"at": -1e300, "len": 0}  # the time of the last line, the length of the drawn one


def configure(quiet: bool = False) -> None:
    """Set the module's options.

    Parameters
    ----------
    quiet : bool
        True: no line at all (the command's ``--quiet``).
    """
    global _quiet
    _quiet = bool(quiet)


def duration(seconds: float) -> str:
    """``42 s``, ``3 min 10 s``, ``2 h 05 min``."""
    s = max(0, round(seconds))
    if s < 60:
        return f"{s} s"
    return f"{s // 60} min {s % 60} s" if s < 3600 else f"{s // 3600} h {s % 3600 // 60:02d} min"


def run_line(label: str, fraction: float | None, rate: float, eta: float) -> str:
    """The line of one run.

    Parameters
    ----------
    label : str
        The run's label.
    fraction : float or None
        Fraction of the production done; None while equilibrating.
    rate : float
        Collisions per second.
    eta : float
        Seconds left.
    """
    done = "equilibrating" if fraction is None else f"{100 * fraction:.0f} % of production"
    mantissa, exponent = f"{rate:.1e}".split("e")
    return f"granfluct: {label}: {done}, {mantissa}e{int(exponent)} collisions/s, ETA {duration(eta)}"


def sweep_line(name: str, done: int, total: int, eta: float | None,
               slowest: float | None = None) -> str:
    """The line of a sweep: ``done`` of ``total`` runs, ``eta`` (s, None: not known yet) and
    ``slowest``, the production fraction of the least advanced run in flight (None: none)."""
    text = (f"granfluct: {name}: {done}/{total} runs done, ETA "
            + ("unknown" if eta is None else duration(eta)))
    return text if slowest is None else f"{text}; slowest run at {100 * slowest:.0f} %"


def read_tail(path: Path, nbytes: int = TAIL_BYTES) -> list[float] | None:
    """The last complete row of a series file (either format), from its last ``nbytes``
    only (text).

    Returns
    -------
    list of float or None
        The row's values; None if the file is unreadable or has no complete row after the
        last header line (``#``) of a text series' tail.
    """
    from analysis.seriesfile import last_row

    try:
        return last_row(Path(path), stop_at_header=True, tail_bytes=nbytes)
    except (OSError, ValueError):
        return None


def _stat(path: Path):
    try:
        st = os.stat(path)
        return st.st_size, st.st_mtime_ns
    except OSError:
        return None


class RunMeter:
    """The progress of one LAMMPS launch; make it before the launch starts.

    Parameters
    ----------
    series : Path
        The run's series.dat.
    variables : dict
        The launch's LAMMPS variables (``nsteps``: its last step, ``N``).
    meta : dict or None
        The run's run.json (its ``derived`` dict, ``params``); None: the meter shows nothing.
    """

    def __init__(self, series: Path, variables: dict, meta: dict | None):
        self.series, self.label, self.target = Path(series), "run", None
        self.stamp, self.t0 = _stat(self.series), _clock()
        self.read_at, self.base, self.last = self.t0, None, None  # readings: (t, step, colls)
        self.slot = getattr(_local, "slot", None)
        _local.launches = getattr(_local, "launches", 0) + 1
        try:
            from analysis.results import Derived

            der = Derived.from_dict(meta["derived"])
            self.eq = der.equilibrate_steps or 0
            self.column = COLLISION_COLUMN.get(der.template)
            self.per_step = int(variables["N"]) / 2 / der.steps_per_mean_free_time
            self.target = int(variables["nsteps"])
            from .schema import run_from_mapping
            self.label = run_from_mapping(meta["params"]).label()
        except Exception:
            pass

    def tick(self) -> None:
        """Read the series tail (at most once a second), show what is due; never raises."""
        if _quiet or not _root or self.target is None:
            return
        try:
            now = _clock()
            if self not in _active:
                _active.append(self)
            if now - self.read_at >= TTY_INTERVAL:
                self.read_at = now
                self._read(now)
            _render(now)
        except Exception:
            pass

    def _read(self, now: float) -> None:
        if self.stamp is not False:  # until the file changes, its rows are an earlier launch's
            if _stat(self.series) == self.stamp:
                return
            self.stamp = False
        row = read_tail(self.series)
        if row is None or (self.last and row[0] == self.last[1]):
            return
        self.last = (now, row[0], row[self.column] if self.column else row[0] * self.per_step)
        if self.base is None or row[0] < self.base[1]:
            self.base = self.last

    def status(self, now: float):
        """(production fraction or None while equilibrating, collisions/s, ETA in s), or
        None before two distinct readings of this launch."""
        if self.base is None or self.last[1] <= self.base[1]:
            return None
        (t0, s0, c0), (t1, s1, c1) = self.base, self.last
        eta = max(0.0, (self.target - s1) * (t1 - t0) / (s1 - s0) - (now - t1))
        fraction = None if s1 < self.eq else min(1.0, (s1 - self.eq) / max(1, self.target - self.eq))
        return fraction, (c1 - c0) / (t1 - t0), eta

    def close(self) -> None:
        """The launch ended: forget it, erase the terminal line."""
        if self in _active:
            _active.remove(self)
            _erase()


class Sweep:
    """The runs done of a sweep, as a context manager around its pool; :meth:`start` and
    :meth:`finish` are called in the thread that runs run ``i``.

    Parameters
    ----------
    name : str
        Its name in the line (``sweep``, ``reproduce``).
    total : int
        Runs of this process.
    jobs : int
        Runs at once.
    found : iterable of int
        The runs found finished (a summary): done from the start.
    """

    def __init__(self, name: str, total: int, jobs: int, found=()):
        self.name, self.total, self.jobs, self.found = name, total, max(1, jobs), set(found)
        self.t0, self.done, self.walls, self.started = _clock(), len(self.found), [], {}
        self._count = threading.Lock()

    def __enter__(self):
        global _sweep
        _sweep = self
        return self

    def __exit__(self, *exc):
        global _sweep
        _sweep = None
        _erase()

    def start(self, i: int) -> None:
        _local.slot, _local.launches = (self, i), 0
        self.started[i] = _clock()

    def finish(self, i: int) -> None:
        with self._count:
            self.done += i not in self.found
            t = self.started.pop(i, None)
            if getattr(_local, "launches", 0) and t is not None:  # simulated, not found done
                self.walls.append(_clock() - t)
        _local.slot = None

    def line(self, now: float) -> str:
        """Its line: runs not started take the mean wall time, runs in flight their own ETA
        (else the mean less their time so far), over ``jobs`` at once."""
        own = {m.slot[1]: m.status(now) for m in list(_active) if m.slot and m.slot[0] is self}
        flight = [(now - t, own.get(i)) for i, t in list(self.started.items())
                  if i not in self.found]
        guesses = [el + st[2] for el, st in flight if st]
        mean = (sum(self.walls) / len(self.walls) if self.walls
                else sum(guesses) / len(guesses) if guesses else None)
        eta = None
        if mean is not None:
            queued = max(0, self.total - self.done - len(flight))
            work = queued * mean + sum(st[2] if st else max(0.0, mean - el) for el, st in flight)
            eta = work / max(1, min(self.jobs, queued + len(flight)))
        fractions = [st[0] or 0.0 for _, st in flight if st]
        return sweep_line(self.name, self.done, self.total, eta, min(fractions, default=None))


def _line(now: float, width: int | None):
    """(start of what it shows, the line or None); a run's label is cut to ``width``."""
    if _sweep is not None:
        return _sweep.t0, _sweep.line(now)
    states = [(m.status(now), m) for m in list(_active)]
    states = [(st, m) for st, m in states if st]
    if not states:
        return now, None
    st, m = min(states, key=lambda p: -1.0 if p[0][0] is None else p[0][0])  # the slowest
    room = (width or 1 << 30) - len(run_line("", *st))
    return m.t0, run_line(m.label if len(m.label) <= room else m.label[:max(0, room - 3)] + "...", *st)


def _render(now: float) -> None:
    """Show the line if it is due (see the module docstring)."""
    if not _lock.acquire(blocking=False):
        return
    try:
        stream = sys.stderr
        tty = stream.isatty()
        wait, width = (TTY_INTERVAL if tty else INTERVAL), None
        if now - _shown["at"] < wait:
            return
        if tty:
            try:  # a wrapped line could not be redrawn in place
                width = os.get_terminal_size(stream.fileno()).columns - 1
            except OSError:
                pass
            width = width if width and width >= 20 else 79
        began, text = _line(now, width)
        if not text or now - began < max(DELAY, 0 if tty else wait):
            return
        if tty:
            text = text[:width]
            stream.write("\r" + text.ljust(_shown["len"]))
        else:
            stream.write(text + "\n")
        stream.flush()
        _shown.update(at=now, len=len(text) if tty else 0)
    finally:
        _lock.release()


def _erase() -> None:
    """Erase the terminal line, if one is drawn."""
    if _shown["len"] and _lock.acquire(timeout=1.0):
        try:
            sys.stderr.write("\r" + " " * _shown["len"] + "\r")
            sys.stderr.flush()
        except Exception:
            pass
        finally:
            _shown["len"] = 0
            _lock.release()


def println(text: str, stream=None) -> None:
    """Print a whole progress line (a sweep's result of a run) on ``stream`` (default
    stderr), unless quiet; the terminal line is erased first (the next tick redraws it)."""
    if _quiet:
        return
    stream = stream or sys.stderr
    if stream is sys.stderr:
        _erase()
    with _lock:
        print(text, file=stream, flush=True)
