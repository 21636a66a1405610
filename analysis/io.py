"""Where and how granfluct writes files, and how it reads back what it relies on.

One module owns the rule, used by analysis/ (figures, report) and, through workflow.io, by
the workflow:

* **Only into its own directories.**  granfluct writes into a directory only when it made
  it (the mark :data:`MARK` is in it, or the caller's own record such as a run's
  ``run.json``) or when the directory is empty (:func:`directory_problem`,
  :func:`make_directory`).  The directory itself and what it holds must not be symbolic
  links that granfluct did not make: a link is refused, never followed
  (:class:`UnsafePathError`, naming the path).  The ancestors of a path the user gave
  (``/scratch`` a link to a parallel file system) are the user's business.
* **Atomically.**  A file is written to a temporary file in its directory (created with
  ``O_EXCL``, so never through a link), synced, then renamed over the final name
  (:func:`write_atomic`): a reader sees the old or the new file, never a part; a failed
  write (a full disk) leaves no partial file under the final name and raises one
  ``OSError`` naming the final path.
* **Sealed.**  A JSON record granfluct relies on carries its own digest (``seal``:
  :func:`atomic_write_json` with ``seal=True``, checked by :func:`read_json`); a data file
  is sealed by its size and the SHA-256 of all of its bytes (:func:`file_seal`, streamed,
  about 1.5 GB/s with the CPU's SHA extensions), kept in such a record.  A file that cannot
  be used is named in one :class:`DamagedFileError`.

Files are created with the mode the user's umask gives (as ``open`` would), so that
collaborators on a shared cluster can read the results.
"""
from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import stat
import tempfile
from pathlib import Path

#: the mark of a directory granfluct made (an output root, report/, figures/, view/)
MARK = ".granfluct"
#: the key of a JSON record's own digest (:func:`atomic_write_json`, :func:`read_json`)
SEAL_KEY = "seal"
_CHUNK = 1 << 20


class DamagedFileError(ValueError):
    """A file of a run cannot be used; the message names the file and what is wrong.

    Parameters
    ----------
    path : the file.  problem : what is wrong, as a phrase ("is not valid JSON (...)").
    """

    def __init__(self, path, problem: str):
        self.path, self.problem = Path(path), problem
        super().__init__(f"{path} {problem}")


class UnsafePathError(OSError):
    """granfluct refuses to write at ``path``: a symbolic link it did not make, or a
    directory that is not its own (exit code 1, like the system's refusals)."""

    def __init__(self, path, why: str):
        self.path, self.why = Path(path), why
        super().__init__(errno.EPERM, why, str(path))

    def __str__(self) -> str:
        return (f"{self.path} {self.why}: granfluct writes only into directories it made or "
                "that are empty, never through a link it did not make")


def describe_os_error(exc: OSError) -> str:
    """One line for a refusal of the system: what it said and the path (``No space left on
    device: results/x/traj.h5md``)."""
    if isinstance(exc, UnsafePathError) or not exc.strerror:
        return str(exc)
    where = exc.filename if exc.filename is not None else ""
    return f"{exc.strerror}: {where}" if where else exc.strerror


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: permission bits of a new file (0666 minus the umask, read once at import)
FILE_MODE = 0o666 & ~_umask()


# ---------------------------------------------------------------------------
# whose directory

def _link_text(path: Path) -> str:
    try:
        return f"is a symbolic link (to {os.readlink(path)}) that granfluct did not make"
    except OSError:
        return "is a symbolic link that granfluct did not make"


def directory_problem(path, owned_by=(MARK,)) -> str | None:
    """Why granfluct may not write into the directory ``path`` (None: it may).

    It may when ``path`` does not exist yet (it will be made), or is a real directory (no
    symbolic link) that is empty or holds one of ``owned_by`` as a regular file (the mark
    :data:`MARK`, or a record such as a run's ``run.json``).  Nothing is written.
    """
    path = Path(path)
    if path.is_symlink():
        return _link_text(path)
    if not path.exists():
        return None
    if not path.is_dir():
        return "is a file, not a directory"
    try:
        names = sorted(os.listdir(path))
    except OSError as exc:
        return f"cannot be read ({exc.strerror})"
    if not names:
        return None
    for own in owned_by:
        p = path / own
        if own in names and not p.is_symlink() and p.is_file():
            return None
    shown = ", ".join(names[:5]) + (", ..." if len(names) > 5 else "")
    return f"holds files that are not granfluct's ({shown})"


def make_directory(path, owned_by=(MARK,), mark: bool = True) -> Path:
    """The directory ``path``, made if needed (with its missing parents), after
    :func:`directory_problem` found it granfluct's; with ``mark``, :data:`MARK` is put in
    it (once).  :class:`UnsafePathError` naming ``path`` otherwise."""
    path = Path(path)
    for own in (*owned_by, MARK):
        if (path / own).is_symlink():
            raise UnsafePathError(path / own, _link_text(path / own))
    problem = directory_problem(path, owned_by)
    if problem is not None:
        raise UnsafePathError(path, problem)
    missing = [p for p in [path, *path.parents] if not os.path.lexists(p)][::-1]
    for p in missing:  # the parents granfluct makes are its own too (marked with ``mark``)
        try:
            p.mkdir()
        except FileExistsError:  # made meanwhile (another rank, another command)
            pass
        if p.is_symlink() or not p.is_dir():
            raise UnsafePathError(p, directory_problem(p, owned_by) or "is not a directory")
        if mark and p != path:
            _put_mark(p)
    if mark and not (path / MARK).is_file():
        _put_mark(path)
    return path


def _put_mark(path: Path) -> None:
    try:
        fd = os.open(path / MARK, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW,
                     FILE_MODE)
    except FileExistsError:
        if (path / MARK).is_symlink():
            raise UnsafePathError(path / MARK, _link_text(path / MARK)) from None
        return
    with os.fdopen(fd, "w") as fh:
        fh.write("made by granfluct, which writes here (do not add your own files)\n")


def open_no_follow(path, flags: int = os.O_RDWR | os.O_CREAT) -> int:
    """``os.open`` of ``path`` that refuses a symbolic link there (UnsafePathError)."""
    try:
        return os.open(path, flags | os.O_NOFOLLOW | os.O_CLOEXEC, FILE_MODE)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise UnsafePathError(path, _link_text(Path(path))) from None
        raise


# ---------------------------------------------------------------------------
# atomic writes

def _check_target(path: Path) -> None:
    if path.is_symlink():
        raise UnsafePathError(path, _link_text(path))
    if path.parent.is_symlink():
        raise UnsafePathError(path.parent, _link_text(path.parent))
    if path.is_dir():
        raise UnsafePathError(path, "is a directory")


def write_atomic(path, write) -> None:
    """Write a file with ``write(fh)`` (a binary file object) so that readers see the old or
    the new file, never a part, and never through a symbolic link.

    The missing parents of ``path`` are made.  A failure (a full disk: ``ENOSPC``) removes
    the temporary file and raises the ``OSError`` with the final path as its filename.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _check_target(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        os.fchmod(fd, FILE_MODE)  # mkstemp creates 0600
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        if tmp is not None and os.path.lexists(tmp):
            os.unlink(tmp)
        if isinstance(exc, UnsafePathError):
            raise
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    except BaseException:
        if tmp is not None and os.path.lexists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` with :func:`write_atomic`."""
    data = text.encode()
    write_atomic(path, lambda fh: fh.write(data))


def atomic_copy(src, dst) -> None:
    """Copy the file ``src`` to ``dst`` with :func:`write_atomic`."""
    with open(src, "rb") as fin:
        write_atomic(dst, lambda fh: shutil.copyfileobj(fin, fh, _CHUNK))


def json_digest(body) -> str:
    """The digest of a JSON record (``seal``): SHA-256 of its canonical text (sorted keys,
    no spaces), the first 32 hex digits."""
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def json_clean(data):
    """``data`` as JSON reads it back (numpy values, tuples and NaN made plain)."""
    return json.loads(json.dumps(json_ready(data), default=str))


def atomic_write_json(path: Path, data, seal: bool = False) -> None:
    """JSON version of :func:`atomic_write_text` (sorted keys, NaN written as null); with
    ``seal``, the record carries its own digest under :data:`SEAL_KEY`, which
    :func:`read_json` with ``sealed=True`` checks."""
    body = json_clean(data)
    if seal:
        body.pop(SEAL_KEY, None)
        body[SEAL_KEY] = json_digest(body)
    atomic_write_text(path, json.dumps(body, indent=2, sort_keys=True) + "\n")


def json_ready(obj):
    """Make numpy scalars/arrays and non-finite floats JSON-safe."""
    import math

    import numpy as np

    if isinstance(obj, dict):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [json_ready(v) for v in obj.tolist()]
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def read_json(path: Path, required=(), sealed: bool = False):
    """The JSON object in ``path``; DamagedFileError naming the file if it is missing,
    unreadable, not JSON, not an object, lacks one of the ``required`` keys or (``sealed``)
    its seal, or was changed after it was written (its seal does not match)."""
    path = Path(path)
    try:
        with open_regular(path, "r") as fh:
            data = json.load(fh)
    except FileNotFoundError:
        raise DamagedFileError(path, "is missing") from None
    except UnicodeDecodeError:
        raise DamagedFileError(path, "is not text (binary data)") from None
    except json.JSONDecodeError as exc:
        raise DamagedFileError(path, f"is not valid JSON ({exc})") from None
    except NotRegularFileError as exc:
        raise DamagedFileError(path, exc.strerror) from None
    except OSError as exc:
        raise DamagedFileError(path, f"cannot be read ({exc.strerror})") from None
    if not isinstance(data, dict):
        raise DamagedFileError(path, f"holds a JSON {type(data).__name__}, not an object")
    if sealed:
        body = {k: v for k, v in data.items() if k != SEAL_KEY}
        if SEAL_KEY not in data:
            raise DamagedFileError(path, "carries no seal (granfluct seals every record it "
                                   "writes: it was not written by this version)")
        try:
            digest = json_digest(body)
        except ValueError:  # NaN or Infinity, which granfluct never writes
            digest = None
        if data[SEAL_KEY] != digest:
            raise DamagedFileError(path, "was changed after granfluct wrote it (its seal does "
                                   "not match its content)")
        data = body
    missing = [k for k in required if k not in data]
    if missing:
        raise DamagedFileError(path, f"lacks the key(s) {', '.join(missing)}")
    return data


# ---------------------------------------------------------------------------
# seals of data files

class NotRegularFileError(OSError):
    """A file granfluct reads is a FIFO, a device or a directory (it would block or mislead)."""


def open_regular(path, mode: str = "rb"):
    """``open(path, mode)`` for reading, of a regular file only: a FIFO, a device or a
    directory in its place is a :class:`NotRegularFileError` (opened without blocking)."""
    # one owner of the descriptor from the start (the file object): an exception at any
    # instant (the signal handler's Interrupted) can neither leak it nor close it twice
    fh = open(path, mode, opener=lambda p, flags: os.open(p, flags | os.O_NONBLOCK))
    if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
        fh.close()
        raise NotRegularFileError(errno.EINVAL, "is not a regular file (a FIFO, a device or a "
                                  "directory)", str(path))
    os.set_blocking(fh.fileno(), True)
    return fh

#: seals computed by this process, by the file's identity and change times (a file changed
#: since has another ctime: the kernel sets it on every change, and no call can set it back)
_SEALS: dict = {}


def open_data(path):
    """``path`` opened for binary reading, a regular file only: a FIFO, a device or a
    directory in its place is a :class:`DamagedFileError` naming it."""
    try:
        return open_regular(path, "rb")
    except (NotRegularFileError, IsADirectoryError) as exc:
        raise DamagedFileError(path, exc.strerror) from None


def file_seal(path) -> str:
    """The seal of a data file: ``"<size>:<sha256 of every byte>"`` (streamed in 1 MiB
    chunks; a file this process sealed and that has not changed since, by its inode, size,
    mtime and ctime, is not read again).  OSError when it cannot be read."""
    with open_regular(path, "rb") as fh:
        st = os.fstat(fh.fileno())
        ident = (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)
        if ident in _SEALS:
            return _SEALS[ident]
        h = hashlib.sha256()
        size = 0
        while chunk := fh.read(_CHUNK):
            h.update(chunk)
            size += len(chunk)
    seal = f"{size}:{h.hexdigest()}"
    if size == st.st_size:
        _SEALS[ident] = seal
    return seal


def seal_problem(path, seal: str) -> str | None:
    """What is wrong with the data file ``path`` against its ``seal`` (None: it is whole):
    missing, another size, or other bytes."""
    path = Path(path)
    if not path.is_file() or path.is_symlink():
        return "is missing" if not os.path.lexists(path) else "is no longer a regular file"
    try:
        now = file_seal(path)
    except NotRegularFileError:
        return "is no longer a regular file"
    except OSError as exc:
        return f"cannot be read ({exc.strerror})"
    if now == seal:
        return None
    size, then = now.split(":")[0], str(seal).split(":")[0]
    if size != then:
        return f"was changed after it was sealed ({then} bytes then, {size} now)"
    return "was changed after it was sealed (same size, other bytes)"
