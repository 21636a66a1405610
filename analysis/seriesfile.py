"""The time-series file of fix sample/series, in either of its formats: the one reader.

``format text`` (the default of the fix): comment lines (``#``, one header per LAMMPS
launch) and rows of numbers, the step first, each value the shortest decimal that reads
back as the same double.  ``format binary`` (what the homogeneous DSMC and the vibrated gas write: a row per
25 collisions at N = 100 costs there as much as the collisions, and its text four times
as much as its bytes): one text line

    # granfluct binary series v1, rows of C float64 little-endian: TimeStep f_gas[6] ...

then rows of C raw doubles in that byte order (the step, exact below 2^53, then the
values), appended by resumes without a further header.  Both hold the same numbers: a
binary row is the doubles a text row reads back as.  ``head -1`` names the columns;
:func:`read_rows` (or ``granfluct.open_run(dir).series()``) reads either.

A killed run may leave a last row cut short (text: no newline; binary: a part of a row):
it is not a row, and the fix cuts it before appending.
"""
from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from .io import DamagedFileError, open_data

#: the columns of the vibrated gas's series (md_vibrated.in; dsmc_vibrated.in and
#: edmd_vibrated.in add their engine's tallies): the step, the energies E, E_x, E_y, the
#: wall's cumulative injected energy, its power and impacts
VIBRATED_COLUMNS = ("step", "E", "E_x", "E_y", "energy_injected", "power", "wall_collisions")
#: the last columns of the vibrated gas's series: the paper's strip (Fig. localenergypdf,
#: width 1.66 at x = H/2; compute strip/sums): its disks, sum v_x^2 and sum v_y^2
PAPER_STRIP_COLUMNS = ("strip_count", "strip_vx2", "strip_vy2")
#: the series.dat columns of each LAMMPS input, in the order of its fix sample/series (the
#: step first): the one layout (``tests/test_series.py`` checks it against the inputs)
COLUMNS = {
    "md_homogeneous.in": ("step", "E", "sum_c2", "sum_c4", "energy_injected", "E_x", "E_y"),
    "dsmc_homogeneous.in": ("step", "E", "sum_c2", "sum_c4", "energy_injected",
                            "energy_dissipated", "collisions", "candidates",
                            "majorant_violations"),
    "edmd_homogeneous.in": ("step", "E", "sum_c2", "sum_c4", "energy_injected",
                            "energy_dissipated", "collisions", "cell_crossings",
                            "tc_elastic_collisions", "kicks"),
    "md_vibrated.in": VIBRATED_COLUMNS + PAPER_STRIP_COLUMNS,
    "dsmc_vibrated.in": VIBRATED_COLUMNS + ("energy_dissipated", "collisions")
    + PAPER_STRIP_COLUMNS,
    "edmd_vibrated.in": VIBRATED_COLUMNS + ("collisions", "cell_crossings", "energy_dissipated",
                                            "tc_elastic_collisions") + PAPER_STRIP_COLUMNS,
}
#: the cumulative tallies among those columns: a summary holds each one's value at the last
#: row under the same name (counts as integers, energies as floats)
COUNTERS = ("collisions", "candidates", "majorant_violations", "cell_crossings",
            "wall_collisions", "tc_elastic_collisions", "kicks", "energy_injected",
            "energy_dissipated")


def columns(template: str) -> tuple:
    """The column names of ``series.dat`` for a run of the LAMMPS input ``template``
    (:data:`COLUMNS`)."""
    return COLUMNS[template]


#: the first bytes of a binary series (then its column count)
BINARY_MAGIC = b"# granfluct binary series v1, rows of "
#: bytes read from the end of a text series for its last row
TAIL_BYTES = 65536


def binary_layout(path: Path):
    """The layout of a binary series: ``(header bytes, numpy dtype, columns)``, or None
    for a text series (a file that does not start with :data:`BINARY_MAGIC`).

    A file that is only the start of a header (a run killed as it began) holds no row: its
    layout puts the rows after the file's end.  Raises DamagedFileError when the first line
    is a binary header it cannot parse.
    """
    with open_data(path) as fh:
        head = fh.readline(1 << 20)
        cut = not head.endswith(b"\n") and not fh.read(1)
    if not head.startswith(BINARY_MAGIC):
        return None
    if cut:
        return len(head), np.dtype("<f8"), 1
    end = len(head) - 1
    try:
        count, rest = head[len(BINARY_MAGIC):end].split(b" ", 1)
        kind, order = rest.split(b":", 1)[0].split(b" ")
        ncol = int(count)
        names = head[:end].split(b":", 1)[1].split()
        if kind != b"float64" or order not in (b"little-endian", b"big-endian") or ncol < 1 \
                or len(names) != ncol:
            raise ValueError
    except (ValueError, IndexError):
        raise DamagedFileError(path, "starts with a damaged binary-series header "
                               f"({head[:80]!r})") from None
    dtype = np.dtype("<f8" if order == b"little-endian" else ">f8")
    return end + 1, dtype, ncol


def _whole_steps(path: Path, steps: np.ndarray, first: int = 1) -> None:
    """A binary series' steps are whole numbers from 0 to 2^53: rows shifted by lost or
    added bytes are not (DamagedFileError naming the first such row)."""
    bad = ~((steps >= 0) & (steps <= 2.0**53) & (steps == np.floor(steps)))
    if np.any(bad):
        i = int(np.argmax(bad))
        raise DamagedFileError(path, f"holds a damaged row (row {first + i}: step "
                               f"{steps[i]!r} is not a whole number from 0 to 2^53; bytes were "
                               f"lost or added)")


def read_rows(path: Path) -> np.ndarray:
    """Every complete row of a series file, as a 2-D array (rows x columns, the step first).

    Raises DamagedFileError when the file is missing, holds no row, a text row is not
    numbers (the reason, from numpy), or a binary row's step is not a whole number (bytes
    lost or added shift the rows after them).
    """
    path = Path(path)
    try:
        layout = binary_layout(path)
    except FileNotFoundError:
        raise DamagedFileError(path, "is missing") from None
    if layout is not None:
        start, dtype, ncol = layout
        flat = np.fromfile(path, dtype=dtype, offset=start)
        data = flat[:len(flat) // ncol * ncol].reshape(-1, ncol).astype(float, copy=False)
        _whole_steps(path, data[:, 0])
    else:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # "empty input file": reported below
                data = np.loadtxt(path, comments="#", ndmin=2)
        except (ValueError, UnicodeDecodeError) as exc:
            why = str(exc).split(";")[0][:100]  # numpy's reason, without its advice
            raise DamagedFileError(path, f"holds a damaged row ({why})") from None
    if data.size == 0:
        raise DamagedFileError(path, "holds no row")
    return data


def last_row(path: Path, stop_at_header: bool = False,
             tail_bytes: int = TAIL_BYTES) -> list[float] | None:
    """The last complete row of a series file, from its end only (a seek, never the whole
    file); None when there is none yet.

    Parameters
    ----------
    path : Path
        The file; missing: None.
    stop_at_header : bool
        Text: None when a header line (``#``) comes after the last row in the tail (a
        launch has started and not written a row yet).  A binary series has one header.
    tail_bytes : int
        Text: the bytes read from the end (its last row must be shorter).

    Raises DamagedFileError when a text series ends in bytes that are not text, or in a
    row that is not numbers; when a binary series' last row has a step that is not a whole
    number.
    """
    path = Path(path)
    if not path.exists():
        return None
    layout = binary_layout(path)
    with open_data(path) as fh:
        size = fh.seek(0, os.SEEK_END)
        if layout is not None:
            start, dtype, ncol = layout
            rows = (size - start) // (8 * ncol)
            if rows < 1:
                return None
            fh.seek(start + (rows - 1) * 8 * ncol)
            raw = fh.read(8 * ncol)
            if len(raw) < 8 * ncol:  # cut (by a resume's fix) since the size was read
                return None
            row = np.frombuffer(raw, dtype=dtype).astype(float)
            _whole_steps(path, row[:1], first=rows)
            return [float(x) for x in row]
        fh.seek(max(0, size - tail_bytes))
        tail = fh.read()
    try:
        text = tail.decode("ascii")
    except UnicodeDecodeError:
        raise DamagedFileError(path, "ends in binary data, not rows of numbers") from None
    lines = text.split("\n")[:-1]  # the last piece is an unfinished row
    if size > tail_bytes:
        lines = lines[1:]  # the first line of the tail may be a part of a row
    for line in reversed(lines):
        if line.startswith("#"):
            if stop_at_header:
                return None
            continue
        if line.strip():
            try:
                return [float(x) for x in line.split()]
            except ValueError:
                raise DamagedFileError(path, f"ends in a row that is not numbers "
                                       f"({line[:40]!r})") from None
    return None
