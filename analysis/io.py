"""Crash-safe file writing and reading: write to a temporary file in the same directory,
then rename; a file that cannot be read is named in one :class:`DamagedFileError`.

Used by analysis/ (figure indexes) and, through workflow.io, by the workflow.  Files are
created with the mode the user's umask gives (as ``open`` would), so that collaborators
on a shared cluster can read the results."""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path


class DamagedFileError(ValueError):
    """A file of a run cannot be used; the message names the file and what is wrong.

    Parameters
    ----------
    path : the file.  problem : what is wrong, as a phrase ("is not valid JSON (...)").
    """

    def __init__(self, path, problem: str):
        self.path, self.problem = Path(path), problem
        super().__init__(f"{path} {problem}")


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: permission bits of a new file (0666 minus the umask, read once at import)
FILE_MODE = 0o666 & ~_umask()


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see the old or the new file, never a part."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, FILE_MODE)  # mkstemp creates 0600
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_json(path: Path, data) -> None:
    """JSON version of :func:`atomic_write_text` (sorted keys, NaN written as null)."""
    text = json.dumps(json_ready(data), indent=2, sort_keys=True, default=str)
    atomic_write_text(path, text + "\n")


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


def read_json(path: Path, required=()):
    """The JSON object in ``path``; DamagedFileError naming the file if it is missing,
    unreadable, not JSON, not an object, or lacks one of the ``required`` keys."""
    path = Path(path)
    try:
        with open(path) as fh:
            data = json.load(fh)
    except FileNotFoundError:
        raise DamagedFileError(path, "is missing") from None
    except UnicodeDecodeError:
        raise DamagedFileError(path, "is not text (binary data)") from None
    except json.JSONDecodeError as exc:
        raise DamagedFileError(path, f"is not valid JSON ({exc})") from None
    except OSError as exc:
        raise DamagedFileError(path, f"cannot be read ({exc.strerror})") from None
    if not isinstance(data, dict):
        raise DamagedFileError(path, f"holds a JSON {type(data).__name__}, not an object")
    missing = [k for k in required if k not in data]
    if missing:
        raise DamagedFileError(path, f"lacks the key(s) {', '.join(missing)}")
    return data

