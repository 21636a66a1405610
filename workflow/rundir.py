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
                      DSMC: analysis.seriesfile reads both), appended by resumes
    restart.1/.2      rolling restart files;  restart.final  at the last step
    dump.lammpstrj.gz, dump.resume.<ns>.lammpstrj.gz   vibrated gas: the dump parts
    traj.h5md         vibrated gas: the H5MD copy of the dumps (a cache, rebuilt at will)
    covariance.json   vibrated gas: the strip covariances of its frames (a cache of the
                      report's analysis, keyed by the summary and the analysis code)
    lammps.done.json  LAMMPS reached the run's last step (``last_step``, wall time)
    summary.json      results with error bars (written last, atomically)
    .lock             held (flock) by whatever writes into the directory, and by its LAMMPS

A directory is ours when it holds a ``run.json``; an empty directory (or one holding only
``.lock``) may become one.  Anything else is the user's and is never written into.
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
from .io import DamagedFileError, read_json
from .schema import ParameterError

RUN_JSON = "run.json"
SUMMARY = "summary.json"
DONE = "lammps.done.json"
SERIES = "series.dat"
INPUT = "in.lammps"
COMMAND = "command.txt"
LOG = "log.lammps"
INITIAL_STATE = "initial.data"
H5MD = "traj.h5md"
DUMP = "dump.lammpstrj.gz"
LOCK = ".lock"
RESTART_STEM = "restart"
RESTART_FINAL = "restart.final"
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
    fixed = [out / n for n in (SERIES, SUMMARY, DONE, H5MD, DUMP, RESTART_FINAL, COMMAND,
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
    """``run.json`` of ``out``; DamagedFileError naming it when it cannot be used."""
    return read_json(Path(out) / RUN_JSON, required=("key", "params", "lammps_variables",
                                                    "derived", "provenance"))


def check_directory(out: Path, key: str, params: dict, force: bool = False) -> dict | None:
    """Refuse, before anything is written, a ``--out`` that is not this run's directory.

    Returns the directory's ``run.json`` (None for a new or empty directory).  Raises
    ParameterError for a file, or a directory holding files that are not a run's;
    :class:`ForeignRun` for another run's directory; DamagedFileError for a damaged
    ``run.json`` (with ``force``: treated as no record, and the run starts again).
    Nothing in ``out`` is touched.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"out={str(out)!r} is invalid: it is a file; valid is a new, empty "
                             "or granfluct run directory")
    if not out.exists():
        return None
    names = sorted(p.name for p in out.iterdir())
    if RUN_JSON not in names:
        if [n for n in names if n != LOCK]:
            shown = ", ".join(names[:5]) + (", ..." if len(names) > 5 else "")
            raise ParameterError(f"out={str(out)!r} is invalid: it holds files that are not a "
                                 f"granfluct run's ({shown}); valid is a new, empty or granfluct "
                                 "run directory")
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
        self.out.mkdir(parents=True, exist_ok=True)
        fh = open(self.out / LOCK, "a+")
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
        self.fh.seek(0)
        self.fh.truncate()
        self.fh.write(text + "\n")
        self.fh.flush()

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
    if not lock.exists():
        return None
    with open(lock) as fh:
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
    from granfluct.analysis.seriesfile import last_row

    row = last_row(Path(series))
    return None if row is None else int(row[0])


def simulated_step(out: Path) -> int | None:
    """The step ``lammps.done.json`` says LAMMPS reached (None: not finished)."""
    done = Path(out) / DONE
    if not done.exists():
        return None
    return int(read_json(done, required=("last_step",))["last_step"])


def missing_data(out: Path, meta: dict) -> str | None:
    """Why the stored simulation of ``out`` does not cover its plan (None when it does).

    Checks that ``series.dat`` reaches the run's last step and that every dump part a
    launch wrote (``run.json`` ``launches``) is there.  The cheap checks only: the frames
    inside the dump parts are checked when they are read (:mod:`analysis.dumps`).
    """
    out = Path(out)
    nsample = int(meta["lammps_variables"]["nsample"])
    target = target_step(meta) // nsample * nsample  # the last sampled step
    last = series_last_step(out / SERIES)
    if last is None:
        return f"{out / SERIES} is missing or empty (steps 0-{target} are missing)"
    if last < target:
        return (f"{out / SERIES} ends at step {last}, the run's last step is {target}: the rows "
                f"of steps {last + nsample}-{target} are missing")
    for launch in meta.get("launches", []):
        part = None if launch.get("superseded") else launch.get("dump")
        if part and not (out / part).exists():
            return (f"{out / part} is missing: it held the frames of the LAMMPS launch of "
                    f"{launch.get('started', '?')} (resumed from "
                    f"{launch.get('restart_in') or 'the start'})")
    return None


# ---------------------------------------------------------------------------
# is the summary still the summary of these data

EDGE = 65536  # bytes of a file's head and of its tail that its fingerprint hashes


def _file_print(path: Path) -> str:
    """Size and a hash of the first and last 64 KiB: a cut, a lost or an appended part, or
    an edit near either end shows; copies (cp, rsync) of the run keep it."""
    size = path.stat().st_size
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        h.update(fh.read(EDGE))
        if size > EDGE:
            fh.seek(max(EDGE, size - EDGE))
            h.update(fh.read())
    return f"{size}:{h.hexdigest()[:16]}"


def data_fingerprint(out: Path) -> dict:
    """Fingerprints of the stored data a summary was computed from (series, done record,
    dump parts, the H5MD copy)."""
    out = Path(out)
    files = [out / SERIES, out / DONE, out / H5MD] + dump_parts(out)
    return {p.name: _file_print(p) for p in files if p.exists()}


def _digest(summary: dict) -> str:
    body = {k: v for k, v in summary.items() if k != "integrity"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).hexdigest()[:16]


def seal_summary(out: Path, summary: dict) -> dict:
    """``summary`` (JSON-clean) with its ``integrity``: its own digest and the data's
    fingerprints, so that :func:`summary_problem` notices later changes to either."""
    return dict(summary, integrity={"digest": _digest(summary), "data": data_fingerprint(out)})


def summary_problem(out: Path, summary: dict) -> str | None:
    """What changed since ``summary`` was written (None: nothing): the summary itself
    edited, or data files cut, replaced or removed."""
    integrity = summary.get("integrity")
    if not isinstance(integrity, dict) or _digest(summary) != integrity.get("digest"):
        return f"{Path(out) / SUMMARY} was edited after it was written"
    now, then = data_fingerprint(out), integrity.get("data", {})
    changed = sorted(n for n in set(now) | set(then) if now.get(n) != then.get(n))
    if changed:
        return (f"{', '.join(str(Path(out) / n) for n in changed)} changed after the summary "
                "was written")
    return None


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
        """``summary.json``: the results (schema: granfluct.analysis.results)."""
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
        given, names the run (a ParameterError from it: ``run.json`` is damaged).  Nothing is written; the lock is tested for an instant.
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
            elif (problem := self._modified(meta)) is not None:
                entry.update(state="modified", detail=problem + ": the next command checks the "
                             "data and analyses them again")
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
    from granfluct.analysis.results import Measurement

    def m(key):
        return str(Measurement(summary[key], summary.get(key + "_err", float("nan")), "1"))
    return f"sigma_E2 = {m('sigma_E2')}, N_f = {m('N_f')}"


# --- runs below a root (figures, report)

def _trajectory(out: Path) -> tuple[Path, list[Path]]:
    """A run's H5MD copy of its dumps and the dump parts (``RunRecord.trajectory``)."""
    return Path(out) / H5MD, dump_parts(out)


def _memo(out: Path, summary: dict, name: str, params, compute) -> dict:
    """``RunRecord.memo`` of the run in ``out``: the value stored in ``MEMOS[name]`` when its
    key (the summary, ``params`` and the analysis code's hash) is this one, else ``compute()``,
    stored atomically under the run's lock (as JSON reads it back: NaN as None), in a directory
    of ours only (one with run.json).  A stored file that cannot be read is named on stderr and
    replaced; a directory that cannot be written, or whose run is in use, keeps nothing (named
    on stderr)."""
    import sys

    from .io import atomic_write_json, json_ready
    from .provenance import analysis_code_hash

    path = Path(out) / MEMOS[name]
    key = hashlib.sha256(json.dumps([summary, dict(params), analysis_code_hash()],
                                    sort_keys=True, default=str).encode()).hexdigest()
    if path.exists():
        try:
            stored = read_json(path, required=("key", "value"))
            if stored["key"] == key:
                return stored["value"]
        except DamagedFileError as exc:
            print(f"granfluct: note: {exc.path} {exc.problem}: computed again", file=sys.stderr)
    # as it would be read back (NaN -> None), so that a fresh and a stored value are alike
    value = json.loads(json.dumps(json_ready(compute()), default=str))
    if not (Path(out) / RUN_JSON).exists():
        return value  # not a run directory of ours (a summary alone): nothing is written there
    try:
        with RunLock(out):
            atomic_write_json(path, {"key": key, "value": value})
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
    :class:`granfluct.analysis.records.RunRecord` (``name`` the run directory as reached
    below ``root``, ``summary`` the summary, ``series`` loading ``series.dat`` up to the
    run's planned last step when called, ``trajectory`` naming the H5MD copy of the dumps
    and the dump parts, ``memo`` keeping analyses of the run in it, :func:`_memo`);
    ``damaged`` the ``(file, problem)`` of every
    summary that cannot be read (missing ``params``, not JSON, unreadable), which the caller
    reports (``granfluct figures`` exits 1) while the others are used.  A ``root`` that is
    not a directory gives ``([], [])``.
    """
    import functools

    from granfluct.analysis.homogeneous import load_series
    from granfluct.analysis.records import RunRecord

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
        derived = summary.get("derived")
        last_step = derived.get("last_step") if isinstance(derived, dict) else None
        records.append(RunRecord(name=str(out), summary=summary,
                                 series=functools.partial(load_series, out / SERIES, last_step),
                                 trajectory=functools.partial(_trajectory, out),
                                 memo=functools.partial(_memo, out, summary)))
    return records, damaged
