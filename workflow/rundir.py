"""The run directory: its files, its lock, whether it is ours, and whether its data are whole.

Layout of a run directory ``DIR`` (every name is spelled here)::

    run.json          parameters, derived LAMMPS variables, the provenance of the first
                      part and one record per LAMMPS launch (``launches``: host, plugin
                      hash, time, the restart it resumed from, its dump part and log, its
                      exit status); written first, appended at every resume
    in.lammps         the exact LAMMPS input;  command.txt  the last command line
    log.lammps        the first LAMMPS log;  log.resume.<ns>.lammps  those of resumes
    initial.data      dsmc-vibrated: the rank-independent initial state (LAMMPS data file,
                      workflow/initial_state.py), written before each fresh start
    series.dat        the time series (fix sample/series; text, or binary for the homogeneous
                      DSMC and the vibrated gas: analysis.seriesfile reads both), appended
                      by resumes
    strips.dat        vibrated gas: the frames, binary rows of compute strip/sums (the strips'
                      sums, analysis.strips), appended by resumes like the series
    restart.1/.2      rolling restart files;  restart.final  at the last step
    dump.lammpstrj.gz, dump.resume.<ns>.lammpstrj.gz   vibrated gas: the dump parts (its
                      snapshots of every disk, ``snapshot_every``)
    traj.h5md         vibrated gas: the H5MD copy of the snapshots (a cache, rebuilt at will)
    covariance.json   vibrated gas: the strip covariances of its frames (a cache of the
                      report's analysis, keyed by the summary and the analysis code)
    lammps.done.json  LAMMPS reached the run's last step (``last_step``, wall time) and the
                      seals of what it wrote (``files``: series, dump parts, restart.final)
    summary.json      results with error bars (written last, atomically), sealed with the
                      seals of run.json, lammps.done.json and the H5MD copy
    .lock             held (flock) by whatever writes into the directory, and by its LAMMPS

A directory is ours when it holds a ``run.json``; an empty directory (or one holding only
``.lock``) may become one.  Anything else is the user's and is never written into, and a
symbolic link in a run directory (granfluct makes none there) is refused, never followed.

Every record granfluct relies on is sealed (:mod:`analysis.io`): ``run.json``,
``lammps.done.json``, ``summary.json`` and ``covariance.json`` carry their own digest, and
every data file the results come from is sealed whole (size and SHA-256 of every byte) in
``lammps.done.json`` as soon as LAMMPS has finished, and the H5MD copy in ``summary.json``.
:func:`data_problem` checks them (``status``, ``open_run``, before any analysis).
"""
from __future__ import annotations

import fcntl
import hashlib
import json
import os
import socket
import time
from pathlib import Path

from .errors import RunError
from .io import (DamagedFileError, UnsafePathError, atomic_write_json, file_seal,
                 make_directory, open_no_follow, read_json, seal_problem)
from .schema import ParameterError

RUN_JSON = "run.json"
SUMMARY = "summary.json"
DONE = "lammps.done.json"
SERIES = "series.dat"
FRAMES = "strips.dat"
INPUT = "in.lammps"
COMMAND = "command.txt"
LOG = "log.lammps"
INITIAL_STATE = "initial.data"
H5MD = "traj.h5md"
DUMP = "dump.lammpstrj.gz"
LOCK = ".lock"
RESTART_STEM = "restart"
RESTART_FINAL = "restart.final"
#: files that only a run directory holds (a directory with one but no run.json is damaged)
SIMULATION_RECORDS = frozenset({SUMMARY, DONE, SERIES, FRAMES})
#: the analyses of a finished run kept by RunRecord.memo (name -> file)
MEMOS = {"covariance": "covariance.json"}
ROLLING_RESTARTS = ("restart.1", "restart.2")


def resume_dump_name(stamp: int) -> str:
    return f"dump.resume.{stamp}.lammpstrj.gz"


def resumed_dump_parts(out: Path) -> list[Path]:
    """The dump parts written by resumes (``dump.resume.<ns>.lammpstrj.gz``), oldest first."""
    return sorted(Path(out).glob(resume_dump_name("*")), key=lambda p: int(p.name.split(".")[2]))


def dump_parts(out: Path) -> list[Path]:
    """The dump parts of run directory ``out`` in the order they were written:
    ``dump.lammpstrj.gz``, then the ``dump.resume.<ns>.lammpstrj.gz`` of each resume
    (their frames are checked and sealed by :mod:`analysis.dumps`)."""
    return [Path(out) / DUMP] + resumed_dump_parts(out)


def resume_log_name(stamp: int) -> str:
    return f"log.resume.{stamp}.lammps"


def simulation_files(out: Path) -> list[Path]:
    """Every file a simulation of ``out`` wrote (what ``--force`` deletes before it reruns)."""
    out = Path(out)
    fixed = [out / n for n in (SERIES, FRAMES, SUMMARY, DONE, H5MD, DUMP, RESTART_FINAL, COMMAND,
                               INITIAL_STATE, *MEMOS.values())]
    globbed = [p for pat in ("restart.[12]", resume_dump_name("*"), resume_log_name("*"))
               for p in out.glob(pat)]
    return [p for p in fixed + globbed if p.exists()]


def remove_temporaries(out: Path) -> None:
    """Delete the temporary files (``.NAME.XXXX.tmp``) a killed writer left (under the lock)."""
    for p in Path(out).glob(".*.tmp"):
        p.unlink(missing_ok=True)


def restart_candidates(out: Path) -> list[Path]:
    """Restart files to resume from, newest first (a cut newest file falls back to the next)."""
    files = [f for f in (Path(out) / n for n in ROLLING_RESTARTS + (RESTART_FINAL,)) if f.exists()]
    return sorted(files, key=lambda f: f.stat().st_mtime_ns, reverse=True)


# ---------------------------------------------------------------------------
# is it ours, is it this run's

def read_meta(out: Path) -> dict:
    """``run.json`` of ``out``; DamagedFileError naming it when it cannot be used (also when
    it was edited: its seal)."""
    return read_json(Path(out) / RUN_JSON, required=("key", "params", "lammps_variables",
                                                    "derived", "provenance"), sealed=True)


def write_meta(out: Path, meta: dict) -> None:
    """Write ``run.json`` (atomically, sealed)."""
    atomic_write_json(Path(out) / RUN_JSON, meta, seal=True)


def foreign_links(out: Path) -> list[Path]:
    """The symbolic links in run directory ``out`` (granfluct makes none there: each would
    make LAMMPS or granfluct write through it)."""
    try:
        return sorted(p for p in Path(out).iterdir() if p.is_symlink())
    except OSError:
        return []


def check_no_links(out: Path) -> None:
    """UnsafePathError naming the first symbolic link in run directory ``out``, if any."""
    links = foreign_links(out)
    if links:
        raise UnsafePathError(links[0], f"is a symbolic link (to {os.readlink(links[0])}) that "
                              "granfluct did not make, in a run directory")


def check_directory(out: Path, key: str, params: dict, force: bool = False) -> dict | None:
    """Refuse, before anything is written, a ``--out`` that is not this run's directory.

    Returns the directory's ``run.json`` (None for a new or empty directory).  Raises
    ParameterError for a file, or a directory holding files that are not a run's;
    :class:`ForeignRun` for another run's directory; DamagedFileError for a damaged
    ``run.json`` (with ``force``: treated as no record, and the run starts again).
    Nothing in ``out`` is touched.
    """
    out = Path(out)
    valid = "valid is a new, empty or granfluct run directory"
    if out.is_symlink():
        raise ParameterError(f"out={str(out)!r} is invalid: it is a symbolic link (to "
                             f"{os.readlink(out)}); {valid}, not a link (give the target's path)")
    if out.exists() and not out.is_dir():
        raise ParameterError(f"out={str(out)!r} is invalid: it is a file; {valid}")
    if not out.exists():
        return None
    names = sorted(p.name for p in out.iterdir())
    links = foreign_links(out)
    if RUN_JSON not in names and [n for n in names if n != LOCK and out / n not in links]:
        shown = ", ".join(names[:5]) + (", ..." if len(names) > 5 else "")
        raise ParameterError(f"out={str(out)!r} is invalid: it holds files that are not a "
                             f"granfluct run's ({shown}); {valid}")
    if links:
        raise ParameterError(f"out={str(out)!r} is invalid: {links[0]} is a symbolic link (to "
                             f"{os.readlink(links[0])}) that granfluct did not make; {valid} "
                             "without links")
    if RUN_JSON not in names:
        return None
    try:
        meta = read_meta(out)
    except DamagedFileError:
        if force:
            return None
        raise
    if meta["key"] != key:
        raise ForeignRun(out, meta, key, params)
    return meta


class ForeignRun(ParameterError):
    """``out`` holds another run (other parameters, other code or another plugin binary): a
    bad ``--out``, like the other refusals of :func:`check_directory` (exit 2)."""

    def __init__(self, out: Path, meta: dict, key: str, params: dict):
        theirs = meta.get("params", {})
        diff = [k for k in sorted(set(theirs) | set(params)) if theirs.get(k) != params.get(k)]
        if diff:
            why = "other parameters: " + ", ".join(
                f"{k} = {theirs.get(k)!r} there, {params.get(k)!r} here" for k in diff[:4])
        else:
            prov = meta.get("provenance", {})
            from . import provenance

            now = {"plugin_sha256": provenance.plugin_binary_hash(),
                   "simulation_code_hash": provenance.simulation_code_hash(
                       meta.get("derived", {}).get("template", "")) if meta.get("derived") else "",
                   "lammps_version": provenance.lammps_version()}
            changed = [f"{k} {prov.get(k)} there, {v} here" for k, v in now.items()
                       if prov.get(k) not in (None, v)]
            why = ("other code: " + "; ".join(changed)) if changed else "another code version"
        super().__init__(f"{out} holds a different run (key {meta['key']}, this one {key}; {why}): "
                         "choose another --out, or delete that directory to rerun it")


# ---------------------------------------------------------------------------
# the lock

LOCK_ATTEMPTS = 10  # tries 50 ms apart before a held run lock is an error


class DirectoryInUse(RunError):
    """Another process (a granfluct command or its LAMMPS) holds the directory's lock."""


class RunLock:
    """The exclusive lock of a run directory (``flock`` on ``DIR/.lock``).

    Used as a context manager.  :meth:`set_child` records the pid of the LAMMPS launched
    under the lock, and :meth:`child_fds` gives the descriptor a LAMMPS child inherits, so
    that the lock is held for as long as any process of the run lives, even if the
    granfluct process is killed: a second command refuses the directory and names it.
    """

    def __init__(self, out: Path):
        self.out = Path(out)
        self.fh = None
        self.owner = ""

    def __enter__(self):
        make_directory(self.out, owned_by=(RUN_JSON, LOCK), mark=False)
        fh = os.fdopen(open_no_follow(self.out / LOCK, os.O_RDWR | os.O_CREAT), "r+")
        for attempt in range(LOCK_ATTEMPTS):  # a lock_holder() probe holds it for microseconds
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if attempt + 1 < LOCK_ATTEMPTS:
                    time.sleep(0.05)
        else:
            fh.seek(0)
            holder = fh.read().strip() or "unknown holder"
            fh.close()
            raise DirectoryInUse(f"{self.out} is in use by another granfluct process ({holder}): "
                                 "wait for it to finish, or choose another --out")
        self.fh = fh
        self.owner = (f"pid {os.getpid()} on {socket.gethostname()} since "
                      f"{time.strftime('%Y-%m-%dT%H:%M:%S')}")
        self._write(self.owner)
        return self

    def _write(self, text: str) -> None:
        """The holder's name in the lock file (a label for messages: the flock is the lock;
        on a full disk the label may stay empty or old, which only a message shows)."""
        try:
            self.fh.seek(0)
            self.fh.truncate()
            self.fh.write(text + "\n")
            self.fh.flush()
        except OSError:
            pass

    def set_child(self, pid: int | None) -> None:
        """Name the LAMMPS process now running under this lock (None: none any more)."""
        self._write(self.owner + ("" if pid is None else f", LAMMPS pid {pid}"))

    def child_fds(self) -> tuple[int, ...]:
        return (self.fh.fileno(),)

    def __exit__(self, *exc):
        self.fh.close()
        self.fh = None
        return False


def lock_holder(out: Path) -> str | None:
    """Who holds the lock of run directory ``out`` (pid, host, start time), or None."""
    lock = Path(out) / LOCK
    if lock.is_symlink():
        raise DamagedFileError(lock, f"is a symbolic link (to {os.readlink(lock)}) that "
                               "granfluct did not make")
    if not lock.exists():
        return None
    with os.fdopen(open_no_follow(lock, os.O_RDONLY)) as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return fh.read().strip() or "unknown holder"
        fcntl.flock(fh, fcntl.LOCK_UN)
    return None


# ---------------------------------------------------------------------------
# are the data whole

def target_step(meta: dict) -> int:
    """The last step of the run as planned (after any automatic extension)."""
    v = meta["lammps_variables"]
    return int(v.get("nsteps_extended", v["nsteps"]))


def series_last_step(series: Path) -> int | None:
    """The step of the last complete row of a time-series file, text or binary (None: no
    row yet); :func:`analysis.seriesfile.last_row`.

    DamagedFileError when its end is not rows of numbers.
    """
    from analysis.seriesfile import last_row

    row = last_row(Path(series))
    return None if row is None else int(row[0])


def simulated_step(out: Path) -> int | None:
    """The step ``lammps.done.json`` says LAMMPS reached (None: not finished)."""
    done = Path(out) / DONE
    if not done.exists():
        return None
    return int(read_done(out)["last_step"])


def read_done(out: Path) -> dict:
    """``lammps.done.json`` (sealed); DamagedFileError naming it when it cannot be used."""
    return read_json(Path(out) / DONE, required=("key", "last_step", "files"), sealed=True)


def simulation_outputs(out: Path) -> list[Path]:
    """The files LAMMPS wrote that the results (or an extension) read: the series, the
    frames, the dump parts, ``restart.final``."""
    out = Path(out)
    return [p for p in [out / SERIES, out / FRAMES, out / RESTART_FINAL] + dump_parts(out)
            if p.exists()]


def write_done(out: Path, key: str, last_step: int, wall_seconds: float) -> None:
    """Record that LAMMPS reached ``last_step`` in the run ``key``, with the seal of every
    file of :func:`simulation_outputs` (their bytes as LAMMPS left them; cut dump parts of
    killed launches are sealed at their last whole frame first, :func:`seal_cut_dumps`)."""
    files = {p.name: file_seal(p) for p in simulation_outputs(out)}
    atomic_write_json(Path(out) / DONE, {"key": key, "last_step": int(last_step),
                                         "wall_seconds": wall_seconds, "files": files}, seal=True)


def seal_cut_dumps(out: Path, meta: dict) -> list[dict]:
    """Make whole the dump parts that a launch may have left cut (killed, or stopped by a
    full disk, in the middle of a frame): :func:`analysis.dumps.seal_dump`; the records of
    what was dropped.  Only the parts of launches recorded as ended normally (exit 0) are
    known whole and are not read."""
    from analysis import dumps

    whole = {launch["dump"] for launch in meta.get("launches", [])
             if launch.get("exit") == 0 and launch.get("dump")}
    repairs = []
    for part in dump_parts(out):
        if part.exists() and part.name not in whole:
            record = dumps.seal_dump(part)
            if record is not None:
                repairs.append(record)
    return repairs


def data_damage(out: Path) -> DamagedFileError | None:
    """What is wrong with the data LAMMPS wrote into ``out`` against their seals in
    ``lammps.done.json``, as the error naming the file (None: every byte is as sealed; also
    None before LAMMPS finished, when there is nothing sealed yet).  Reads every sealed byte.

    Named: a sealed file missing, cut, grown or edited; a dump part that is not one of the
    sealed ones; a damaged ``lammps.done.json``.
    """
    out = Path(out)
    if not os.path.lexists(out / DONE):
        return None
    try:
        done = read_done(out)
        key = read_meta(out)["key"]
    except DamagedFileError as exc:
        return exc
    if done["key"] != key:
        return DamagedFileError(out / DONE, f"belongs to another run (key {done['key']}; "
                                f"{RUN_JSON} is the run {key})")
    sealed = done["files"]
    if not isinstance(sealed, dict):
        return DamagedFileError(out / DONE, "holds no seals of the data")
    for name, seal in sorted(sealed.items()):
        problem = seal_problem(out / name, seal)
        if problem is not None:
            return DamagedFileError(out / name, problem)
    extra = [p for p in dump_parts(out) if p.exists() and p.name not in sealed]
    if extra:
        return DamagedFileError(extra[0], "is not one of the dump parts LAMMPS wrote (it was "
                                "added later)")
    return None


def data_problem(out: Path) -> str | None:
    """:func:`data_damage` as a phrase naming the file (None: the data are as sealed)."""
    exc = data_damage(out)
    return None if exc is None else str(exc)


def check_data(out: Path) -> None:
    """Raise the :func:`sealed_damage` of ``out``, if any, with the way out."""
    exc = sealed_damage(out)
    if exc is not None:
        raise DamagedFileError(exc.path, exc.problem + ": the stored simulation is not what "
                               "LAMMPS wrote; `--force` simulates the run again")


def missing_data(out: Path, meta: dict) -> str | None:
    """Why the stored simulation of ``out`` does not cover its plan (None when it does).

    Checks that ``series.dat`` (and, for the vibrated gas, ``strips.dat``) reaches the
    run's last step and that every dump part a launch wrote (``run.json`` ``launches``) is
    there.  The cheap checks only: the frames are checked when they are read
    (:func:`analysis.strips.read_frames`), the snapshots inside the dump parts too
    (:mod:`analysis.dumps`).
    """
    out = Path(out)
    v = meta["lammps_variables"]
    rows = [(out / SERIES, int(v["nsample"]), "rows")]
    if "ndump" in v:  # the vibrated gas: its frames too
        rows.append((out / FRAMES, int(v["ndump"]), "frames"))
    for path, every, what in rows:
        target = target_step(meta) // every * every  # the last step written
        last = series_last_step(path)
        if last is None:
            return f"{path} is missing or empty (the {what} of steps 0-{target} are missing)"
        if last < target:
            return (f"{path} ends at step {last}, the run's last step is {target}: the {what} "
                    f"of steps {last + every}-{target} are missing")
    for launch in meta.get("launches", []):
        part = None if launch.get("superseded") else launch.get("dump")
        if part and not (out / part).exists():
            return (f"{out / part} is missing: it held the snapshots of the LAMMPS launch of "
                    f"{launch.get('started', '?')} (resumed from "
                    f"{launch.get('restart_in') or 'the start'})")
    return None


# ---------------------------------------------------------------------------
# is the summary still the summary of these data

def _digest(summary: dict) -> str:
    from .io import json_digest

    return json_digest({k: v for k, v in summary.items() if k != "integrity"})


def sealed_files(out: Path) -> list[Path]:
    """What a summary seals: ``run.json``, ``lammps.done.json``, the H5MD copy and every file
    of :func:`simulation_outputs` (those present)."""
    out = Path(out)
    return [p for p in [out / RUN_JSON, out / DONE, out / H5MD] if p.exists()] + \
        simulation_outputs(out)


def seal_summary(out: Path, summary: dict) -> dict:
    """``summary`` (JSON-clean) with its ``integrity``: its own digest and the seals of
    :func:`sealed_files`, so that :func:`summary_problem` notices later changes to either."""
    files = {p.name: file_seal(p) for p in sealed_files(out)}
    return dict(summary, integrity={"digest": _digest(summary), "data": files})


def _summary_seals(out: Path, summary: dict) -> dict | None:
    """The file seals of ``summary`` if the summary is as written (else None)."""
    integrity = summary.get("integrity")
    if not isinstance(integrity, dict) or _digest(summary) != integrity.get("digest"):
        return None
    files = integrity.get("data")
    return files if isinstance(files, dict) else None


def summary_problem(out: Path, summary: dict) -> str | None:
    """What changed since ``summary`` was written (None: nothing): the summary itself
    edited, the data LAMMPS wrote (:func:`data_problem`), or a file the summary sealed
    (:func:`sealed_files`) cut, edited, replaced, removed, or one made since.  Reads every
    byte."""
    out = Path(out)
    then = _summary_seals(out, summary)
    if then is None:
        return f"{out / SUMMARY} was edited after it was written"
    problem = data_problem(out)
    if problem is not None:
        return problem
    for name, seal in sorted(then.items()):
        problem = seal_problem(out / name, seal)
        if problem is not None:
            return f"{out / name} {problem}"
    new = [p for p in sealed_files(out) if p.name not in then]
    if new:
        return f"{new[0]} was made after the summary was written"
    return None


def sealed_damage(out: Path) -> DamagedFileError | None:
    """Damage to what a run relies on, as the error naming the file (None: none):
    :func:`data_damage`, and any data file sealed by this run's summary as written that is
    present but other than it was (the H5MD copy, a cache, and the records ``run.json`` and
    ``lammps.done.json``, which a resume rewrites and which carry their own seals, aside;
    a summary of another run, or edited, seals nothing).  Reads every sealed byte."""
    out = Path(out)
    exc = data_damage(out)
    if exc is not None:
        return exc
    try:
        summary = read_json(out / SUMMARY) if (out / SUMMARY).is_file() else {}
        key = read_meta(out)["key"]
    except DamagedFileError:
        return None  # named by whoever reads them
    then = _summary_seals(out, summary) if summary.get("key") == key else None
    for name, seal in sorted((then or {}).items()):
        if name not in (H5MD, RUN_JSON, DONE) and os.path.lexists(out / name):
            problem = seal_problem(out / name, seal)
            if problem is not None:
                return DamagedFileError(out / name, problem)
    return None


def stored_damage(out: Path) -> str | None:
    """:func:`sealed_damage` as a phrase naming the file (None: none)."""
    exc = sealed_damage(out)
    return None if exc is None else str(exc)


def trusted_trajectory(out: Path) -> bool:
    """Whether the H5MD copy of ``out`` is the one a summary as written sealed (a copy that
    is not is rebuilt from the dump parts by the next analysis)."""
    out = Path(out)
    try:
        then = _summary_seals(out, read_json(out / SUMMARY)) if (out / SUMMARY).exists() else None
    except DamagedFileError:
        return False
    return bool(then) and H5MD in then and seal_problem(out / H5MD, then[H5MD]) is None


# ---------------------------------------------------------------------------
# the run directory as one object

#: the states of a run directory (:meth:`RunDirectory.state`); see workflow/status.py
STATES = ("finished", "running", "simulated", "incomplete", "damaged", "modified",
          "interrupted", "not started")


class RunDirectory:
    """One run directory: its files, whose it is, its lock, its plan, its data and its state.

    Every other module reaches a run's files through this type (or the module functions it
    is made of), never by spelling a file name.

    Parameters
    ----------
    path : path-like
        The directory (it need not exist yet).
    """

    def __init__(self, path):
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunDirectory({str(self.path)!r})"

    def __fspath__(self) -> str:
        return str(self.path)

    # -- files ---------------------------------------------------------------
    @property
    def meta_file(self) -> Path:
        """``run.json``: parameters, plan, provenance, launches."""
        return self.path / RUN_JSON

    @property
    def summary_file(self) -> Path:
        """``summary.json``: the results (schema: analysis.results)."""
        return self.path / SUMMARY

    @property
    def series_file(self) -> Path:
        """``series.dat``: the time series (rows: step, then the template's columns)."""
        return self.path / SERIES

    @property
    def h5md_file(self) -> Path:
        """``traj.h5md``: the H5MD copy of the dump parts (vibrated gas; a cache)."""
        return self.path / H5MD

    @property
    def input_file(self) -> Path:
        """``in.lammps``: the exact LAMMPS input."""
        return self.path / INPUT

    def dump_parts(self) -> list[Path]:
        """The dump parts, in the order they were written (vibrated gas)."""
        return dump_parts(self.path)

    def exists(self) -> bool:
        """Whether the directory holds a run (a ``run.json``)."""
        return self.meta_file.exists()

    # -- records ---------------------------------------------------------------
    def meta(self) -> dict:
        """``run.json``; DamagedFileError naming it when it cannot be used."""
        return read_meta(self.path)

    def summary_dict(self) -> dict:
        """``summary.json`` as stored; DamagedFileError naming it when it cannot be used."""
        return read_json(self.summary_file)

    def check(self, key: str, params: dict, force: bool = False) -> dict | None:
        """:func:`check_directory`: refuse a directory that is not this run's."""
        return check_directory(self.path, key, params, force)

    def lock(self) -> "RunLock":
        """The directory's exclusive lock (a context manager)."""
        return RunLock(self.path)

    def holder(self) -> str | None:
        """Who holds the lock now (None: nobody)."""
        return lock_holder(self.path)

    # -- the cache-key test ----------------------------------------------------
    def current_summary(self, key: str) -> dict | None:
        """The summary if it belongs to ``key`` and to the current analysis code and the
        stored data still cover the run and are those it was computed from (else None: the
        next run recomputes or reruns it).  A missing or damaged file gives None."""
        from . import provenance

        try:
            summary = self.summary_dict()
            if (summary.get("key") != key
                    or summary.get("analysis_code_hash") != provenance.analysis_code_hash()):
                return None
            if missing_data(self.path, self.meta()) is not None:
                return None
            if summary_problem(self.path, summary) is not None:
                return None
        except DamagedFileError:
            return None
        return summary

    # -- resume ------------------------------------------------------------------
    def restart_files(self) -> list[Path]:
        """Restart files to resume from, newest first."""
        return restart_candidates(self.path)

    def simulated(self, meta: dict) -> bool:
        """Whether LAMMPS reached the run's last step (``lammps.done.json``)."""
        try:
            return simulated_step(self.path) == target_step(meta)
        except DamagedFileError:
            return False  # the next command resumes from restart.final

    def progress(self, meta: dict) -> float | None:
        """The last step of the series over the run's last step (None: no row yet)."""
        last, target = series_last_step(self.series_file), target_step(meta)
        return min(1.0, last / target) if last is not None and target else None

    # -- status ------------------------------------------------------------------
    def state(self, label=None) -> dict:
        """What the run is doing: ``{"dir", "label", "state", "progress", "detail"}``.

        ``state`` is one of :data:`STATES` (see workflow/status.py); ``label(params)``, if
        given, names the run (a ParameterError from it: ``run.json`` is damaged).  Nothing is
        written; the lock is tested for an instant.
        """
        entry = {"dir": str(self.path), "label": "?", "state": "interrupted", "progress": None,
                 "detail": ""}
        try:
            meta = self.meta()
            if label is not None:
                try:
                    entry["label"] = label(meta["params"])
                except ParameterError as exc:
                    raise DamagedFileError(self.meta_file, "holds parameters this version "
                                           f"cannot read ({exc})") from None
            holder = self.holder()
            entry["progress"] = self.progress(meta)
            summary = self.current_summary(meta["key"])
            if summary is not None:
                entry.update(state="finished", progress=1.0, detail=_headline(summary))
            elif holder is not None:
                entry.update(state="running", detail=holder)
            elif self.simulated(meta) and (missing := missing_data(self.path, meta)):
                entry.update(state="incomplete", detail=missing)
            elif (damage := stored_damage(self.path)) is not None:
                entry.update(state="damaged", detail=damage + ": the stored simulation is not "
                             "what LAMMPS wrote; --force simulates the run again")
            elif (problem := self._modified(meta)) is not None:
                entry.update(state="modified", detail=problem + ": the data are as sealed; the "
                             "next command analyses them again")
            elif self.simulated(meta):
                entry.update(state="simulated", progress=1.0, detail="analysis pending")
            else:
                restarts = self.restart_files()
                entry["detail"] = (f"resumes from {restarts[0].name}" if restarts
                                   else "no restart file: starts again")
        except DamagedFileError as exc:
            entry.update(state="damaged", detail=str(exc))
        return entry

    def _modified(self, meta: dict) -> str | None:
        """What changed in a run whose summary is otherwise current (None: no summary)."""
        from . import provenance

        try:
            summary = self.summary_dict()
        except DamagedFileError:
            return None
        if summary.get("key") != meta["key"] or summary.get("analysis_code_hash") != \
                provenance.analysis_code_hash():
            return None
        return summary_problem(self.path, summary)


def _headline(summary: dict) -> str:
    """The numbers ``granfluct status`` shows for a finished run."""
    from analysis.results import Measurement

    def m(key):
        return str(Measurement(summary[key], summary.get(key + "_err", float("nan")), "1"))
    return f"sigma_E2 = {m('sigma_E2')}, N_f = {m('N_f')}"


# --- runs below a root (figures, report)

def _frames(out: Path, summary):
    """A vibrated run's production frames (``RunRecord.frames``), from its sealed
    ``strips.dat`` (DamagedFileError when it is not the file LAMMPS wrote)."""
    from analysis.strips import summary_frames

    if (out / RUN_JSON).exists():
        check_data(out)
    return summary_frames(out / FRAMES, summary)


def _trajectory(out: Path, summary: dict) -> tuple[Path, list[Path]]:
    """A run's H5MD copy of its snapshots and the dump parts (``RunRecord.trajectory``),
    after the copy's seal in ``summary`` (DamagedFileError naming it when it changed);
    LookupError for a run without snapshots (snapshot_every 0)."""
    if not dump_parts(out):
        raise LookupError(f"{out} holds no snapshots of its disks (snapshot_every = 0, or a "
                          "run made before snapshots): its frames are in "
                          f"{Path(out) / FRAMES}")
    problem = seal_problem(Path(out) / H5MD, summary["integrity"]["data"][H5MD]) if (
        isinstance(summary.get("integrity"), dict)
        and H5MD in summary["integrity"].get("data", {})) else None
    if problem is not None:
        raise DamagedFileError(Path(out) / H5MD, problem + "; the next `granfluct run` (or "
                               "reproduce) of this run rebuilds it from the dump parts")
    return Path(out) / H5MD, dump_parts(out)


def _memo(out: Path, summary: dict, name: str, params, compute) -> dict:
    """``RunRecord.memo`` of the run in ``out``: the value stored in ``MEMOS[name]`` when its
    key (the summary, ``params`` and the analysis code's hash) is this one, else ``compute()``,
    stored atomically and sealed under the run's lock (as JSON reads it back: NaN as None), in
    a directory of ours only (one with run.json, reached through the links of a view: the
    directory itself is written).  A stored file that cannot be read, or was edited, is named
    on stderr and replaced; a directory that cannot be written, or whose run is in use, keeps
    nothing (named on stderr)."""
    import sys

    from .io import json_clean
    from .provenance import analysis_code_hash

    out = Path(os.path.realpath(out))
    path = out / MEMOS[name]
    key = hashlib.sha256(json.dumps([summary, dict(params), analysis_code_hash()],
                                    sort_keys=True, default=str).encode()).hexdigest()
    if path.exists():
        try:
            stored = read_json(path, required=("key", "value"), sealed=True)
            if stored["key"] == key:
                return stored["value"]
        except DamagedFileError as exc:
            print(f"granfluct: note: {exc.path} {exc.problem}: computed again", file=sys.stderr)
    # as it would be read back (NaN -> None), so that a fresh and a stored value are alike
    value = json_clean(compute())
    if not (out / RUN_JSON).is_file() or (out / RUN_JSON).is_symlink():
        return value  # not a run directory of ours (a summary alone): nothing is written there
    try:
        with RunLock(out):
            check_no_links(out)
            atomic_write_json(path, {"key": key, "value": value}, seal=True)
    except (OSError, DirectoryInUse) as exc:
        why = exc.strerror if isinstance(exc, OSError) else "the run is in use"
        print(f"granfluct: note: {path} cannot be written ({why}): the {name} of this run is "
              "computed again next time", file=sys.stderr)
    return value


def runs_below(root) -> tuple[list, list[tuple[Path, str]]]:
    """The finished runs below ``root``, as the records the figures and the report take.

    Every directory at or below ``root`` that holds a ``summary.json`` is one run; symbolic
    links are followed, and a directory reached twice (linked from two places, or a link
    cycle) counts once.  Directories are visited top-down in sorted order.

    Returns ``(records, damaged)``: ``records`` a list of
    :class:`analysis.records.RunRecord` (``name`` the run directory as reached
    below ``root``, ``summary`` the summary, ``series`` loading ``series.dat`` up to the
    run's planned last step when called, ``trajectory`` naming the H5MD copy of the dumps
    and the dump parts, ``memo`` keeping analyses of the run in it, :func:`_memo`);
    ``damaged`` the ``(file, problem)`` of every
    summary that cannot be read (missing ``params``, not JSON, unreadable), which the caller
    reports (``granfluct figures`` exits 1) while the others are used.  A ``root`` that is
    not a directory gives ``([], [])``.
    """
    import functools

    from analysis.homogeneous import load_series
    from analysis.records import RunRecord
    from analysis.results import SchemaError, summary_from_dict

    root = Path(root)
    records, damaged, seen = [], [], set()
    if not root.is_dir():
        return records, damaged
    for top, dirs, files in os.walk(root, followlinks=True):
        real = os.path.realpath(top)
        if real in seen:  # a link cycle or a run linked twice
            dirs[:] = []
            continue
        seen.add(real)
        dirs.sort()
        if SUMMARY not in files:
            continue
        out = Path(top)
        try:
            summary = read_json(out / SUMMARY, required=("params",))
        except DamagedFileError as exc:
            damaged.append((exc.path, exc.problem))
            continue
        if (out / RUN_JSON).exists():  # a run of ours: its summary and data as sealed
            problem = summary_problem(out, summary)
            if problem is not None:
                damaged.append((out / SUMMARY,
                                f"is not the summary of the stored data ({problem})"))
                continue
        try:
            typed = summary_from_dict(summary)
        except (SchemaError, KeyError, TypeError, ValueError) as exc:
            damaged.append((out / SUMMARY, f"is not a summary this granfluct reads ({exc})"))
            continue
        last_step = None if typed.derived is None else typed.derived.last_step
        records.append(RunRecord(name=str(out), summary=typed,
                                 series=functools.partial(load_series, out / SERIES, last_step),
                                 trajectory=functools.partial(_trajectory, out, summary),
                                 frames=functools.partial(_frames, out, typed),
                                 memo=functools.partial(_memo, out, summary)))
    return records, damaged
