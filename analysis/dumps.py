"""The dump parts of a run: LAMMPS ``dump custom/gz`` text frames, checked and sealed.

A vibrated-gas run writes its positions and velocities with LAMMPS's in-process
``dump custom/gz`` style, which ends every frame with a zlib sync flush
(``dump_modify flush yes``, LAMMPS's default).  A process killed at any instant
(SIGKILL of the whole process group, as a cluster's time limit does) therefore leaves
a gzip stream whose decompressible prefix ends at a frame boundary or inside the frame
being written, without the gzip trailer.  :func:`scan_dump` reads such a part up to
its last complete frame; :func:`seal_dump` rewrites a cut part as a valid gzip file of
its complete frames and says what it dropped, so that every reader (MDAnalysis among
them) sees whole frames only.  Which files are a run's dump parts is the run directory's
business (workflow.rundir.dump_parts): this module is given their paths.

A frame is::

    ITEM: TIMESTEP / <step> / ITEM: NUMBER OF ATOMS / <n> / ITEM: BOX BOUNDS ... /
    3 bound lines / ITEM: ATOMS <columns> / n atom lines

that is ``9 + n`` newline-terminated lines.
"""
from __future__ import annotations

import gzip
import os
import tempfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

from .io import DamagedFileError, open_data

FRAME_HEAD = b"ITEM: TIMESTEP\n"
HEADER_LINES = 9
CHUNK = 1 << 20


@dataclass
class DumpScan:
    """What :func:`scan_dump` found in one dump part.

    Attributes
    ----------
    steps : list of int, the step of every complete frame, in file order.
    good_bytes : int, uncompressed length of the complete frames.
    total_bytes : int, uncompressed bytes that could be read at all.
    sealed : bool, the gzip stream ends properly (its trailer is there) and holds only
        complete frames.
    problem : str, what is wrong when not ``sealed`` ("" otherwise).
    """

    steps: list = field(default_factory=list)
    good_bytes: int = 0
    total_bytes: int = 0
    sealed: bool = True
    problem: str = ""


def _decompressed_chunks(path: Path, scan: DumpScan):
    """Yield the decompressed bytes of a (possibly multi-member, possibly cut) gzip file;
    set ``scan.sealed``/``scan.problem`` when the stream is cut or corrupt."""
    d = zlib.decompressobj(wbits=31)
    fed = False  # the current member has received input
    with open_data(path) as fh:
        while raw := fh.read(CHUNK):
            while raw:
                fed = True
                try:
                    out = d.decompress(raw)
                except zlib.error as exc:
                    scan.sealed, scan.problem = False, f"not a readable gzip stream ({exc})"
                    return
                if out:
                    yield out
                if not d.eof:
                    break
                # a gzip file may hold several members one after the other
                raw, d, fed = d.unused_data, zlib.decompressobj(wbits=31), False
    if fed and not d.eof:  # the writer was killed inside a member (no gzip trailer)
        scan.sealed, scan.problem = False, scan.problem or "cut off (the gzip stream has no end)"


def scan_dump(path) -> DumpScan:
    """Read a dump part frame by frame, with bounded memory (one chunk and one frame).

    Raises
    ------
    DamagedFileError
        if the file is missing, is not gzip data, or holds text that is not LAMMPS dump
        frames before its first complete frame.
    """
    path = Path(path)
    if not path.is_file():
        raise DamagedFileError(path, "is missing")
    scan = DumpScan()
    buf = bytearray()
    consumed = 0  # uncompressed offset of buf[0]

    def frames_in_buffer(final: bool):
        nonlocal buf, consumed
        while buf:
            if not buf.startswith(FRAME_HEAD[:len(buf)]):  # (a short buffer: its prefix)
                return f"no LAMMPS dump frame at byte {consumed} of the uncompressed text"
            nxt = buf.find(FRAME_HEAD, len(FRAME_HEAD))
            if nxt < 0 and not final:
                return None  # the frame may go on in the next chunk
            frame = bytes(buf if nxt < 0 else buf[:nxt])
            lines = frame.split(b"\n", HEADER_LINES)
            try:
                step, n = int(lines[1]), int(lines[3])
            except (IndexError, ValueError):
                if nxt < 0:
                    return None  # a cut header: the frame being written
                return f"a damaged frame header at byte {consumed}"
            complete = frame.count(b"\n") == HEADER_LINES + n and frame.endswith(b"\n")
            if not complete:
                if nxt < 0:
                    return None  # the last frame, cut off
                return f"a damaged frame (step {step}) at byte {consumed}"
            scan.steps.append(step)
            consumed += len(frame)
            scan.good_bytes = consumed
            del buf[:len(frame)]
        return None

    try:
        for chunk in _decompressed_chunks(path, scan):
            scan.total_bytes += len(chunk)
            buf += chunk
            problem = frames_in_buffer(final=False)
            if problem:
                scan.sealed, scan.problem = False, problem
                break
        else:
            problem = frames_in_buffer(final=True)
            if problem:
                scan.sealed, scan.problem = False, problem
    except OSError as exc:
        raise DamagedFileError(path, f"cannot be read ({exc})") from None
    if scan.good_bytes < scan.total_bytes and scan.sealed:
        scan.sealed = False
        scan.problem = "its last frame is cut off"
    if not scan.steps and scan.problem and not scan.problem.startswith("cut off"):
        raise DamagedFileError(path, f"holds no complete frame: {scan.problem}")
    return scan


def seal_dump(path, scan: DumpScan | None = None) -> dict | None:
    """Make a cut-off dump part whole: keep its complete frames, drop the rest.

    Returns None when the part is already sealed, else a record of what was dropped:
    ``{"file", "problem", "frames_kept", "last_step", "dropped_bytes"}`` (uncompressed
    bytes).  The part is rewritten atomically (a temporary file, then a rename), so a
    kill during the repair leaves the cut part as it was.
    """
    path = Path(path)
    scan = scan if scan is not None else scan_dump(path)
    if scan.sealed:
        return None
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        left = scan.good_bytes
        with gzip.open(tmp, "wb", compresslevel=6) as out:
            for chunk in _decompressed_chunks(path, DumpScan()):
                if left <= 0:
                    break
                out.write(chunk[:left])
                left -= len(chunk[:left])
        os.chmod(tmp, path.stat().st_mode & 0o777)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return {"file": path.name, "problem": scan.problem, "frames_kept": len(scan.steps),
            "last_step": scan.steps[-1] if scan.steps else None,
            "dropped_bytes": scan.total_bytes - scan.good_bytes}


def missing_steps(steps, every: int, last: int, first: int = 0) -> list[int]:
    """The multiples of ``every`` in [first, last] that are not in ``steps``."""
    have = set(int(s) for s in steps)
    return [s for s in range(first, last + 1, every) if s not in have]


def describe_steps(steps: list[int], every: int) -> str:
    """'4200-5800 (9 frames)' style summary of a sorted list of missing steps."""
    if not steps:
        return "none"
    runs, start, prev = [], steps[0], steps[0]
    for s in steps[1:]:
        if s != prev + every:
            runs.append((start, prev))
            start = s
        prev = s
    runs.append((start, prev))
    text = ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in runs[:5])
    more = "" if len(runs) <= 5 else f", ... ({len(runs)} gaps)"
    return f"steps {text}{more} ({len(steps)} frame(s) every {every} steps)"
