"""The frames of the vibrated gas: per-strip sums of a 2D gas between walls.

A frame is what LAMMPS's ``compute strip/sums`` (src_fix/compute_strip_sums.h) computes at
a step and ``fix sample/series ... c_ID[*]`` writes as one row of ``strips.dat``: for each of
S + 2 slots (slot 0: the disks below ``xlo``; slots 1..S the strips of width
dx = (xhi - xlo)/S; slot S + 1: the disks above ``xhi``) the K = 6 + 2M mass-free sums

    count, sum v_x^2, sum v_y^2, sum v_x^4, sum v_y^4, sum e^2   (e = |v|^2/2)
    Re, Im of sum e exp(i k_m y), k_m = 2 pi m / L, m = 1..M

and, with cells, the most disks in one cell of an NX x NY grid (the excluded-volume watch
of :func:`analysis.vibrated.packing_check`).  The profiles, the strip energies, their
covariances and transverse spectra are functions of these sums, so that a frame is
(S + 2) K numbers whatever the number of disks, computed in LAMMPS at the frame's step.

This module owns that layout: :class:`StripLayout` (the grid), :func:`reduce_particles`
(the same sums from positions and velocities: a dump frame, an MDAnalysis frame; the
twin of the compute, tested against it) and :class:`StripFrames` (a stack of frames, read
by name).  Units: m = sigma = k_B = 1.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["BASE_SUMS", "FRAME_MODES", "StripLayout", "StripFrames", "nominal_layout",
           "production_frames", "read_frames", "reduce_particles", "run_layout",
           "summary_frames", "transverse_modes", "watch_cells"]

#: the sums of a slot before its modes: count, vx^2, vy^2, vx^4, vy^4, e^2
BASE_SUMS = 6
#: the transverse modes m = 1..FRAME_MODES of a run's frames (wavelengths L/m; the spectra
#: of analysis.covariance)
FRAME_MODES = 8
#: cells of the occupation watch: side WATCH_CELL to 2 WATCH_CELL sigma (:func:`watch_cells`)
WATCH_CELL = 4.0


def watch_cells(H: float, L: float) -> tuple[int, int]:
    """The grid of the occupation watch over H x L: (floor(H/4), floor(L/4)), at least 1
    each: cells of side 4 to 8 sigma, large enough that a point gas far below close packing
    does not exceed Groemer's bound by chance (analysis.vibrated.packing_check)."""
    return max(1, int(H // WATCH_CELL)), max(1, int(L // WATCH_CELL))


@dataclass(frozen=True)
class StripLayout:
    """The grid of a frame: strips of [xlo, xhi] along x, the period L along y.

    Parameters
    ----------
    xlo, xhi : float
        The range cut into strips (sigma), xlo < xhi.
    nbins : int
        S >= 1 strips.
    L : float
        The period along y (sigma).
    modes : int
        M >= 0 transverse modes besides m = 0.
    cells : (int, int)
        (NX, NY) of the occupation watch; (0, 0): none.
    """

    xlo: float
    xhi: float
    nbins: int
    L: float
    modes: int = 0
    cells: tuple[int, int] = (0, 0)

    @property
    def per_slot(self) -> int:
        """K = 6 + 2M sums per slot."""
        return BASE_SUMS + 2 * self.modes

    @property
    def size(self) -> int:
        """Numbers in a frame: (S + 2) K, plus 1 with cells."""
        return (self.nbins + 2) * self.per_slot + (1 if self.cells[0] > 0 else 0)

    @property
    def dx(self) -> float:
        return (self.xhi - self.xlo) / self.nbins

    def compute_arguments(self) -> str:
        """The arguments of ``compute ID group strip/sums`` for this layout."""
        args = f"{self.xlo!r} {self.xhi!r} {self.nbins} modes {self.modes}"
        return args + (f" cells {self.cells[0]} {self.cells[1]}" if self.cells[0] > 0 else "")

    def slots(self, x: np.ndarray) -> np.ndarray:
        """The slot of every x: 0 below xlo, 1..S the strips (x = xhi: S), S + 1 above."""
        x = np.asarray(x, dtype=float)
        s = np.clip(np.floor((x - self.xlo) * (self.nbins / (self.xhi - self.xlo))), 0,
                    self.nbins - 1).astype(np.int64) + 1
        s[x < self.xlo] = 0
        s[x > self.xhi] = self.nbins + 1
        return s


def transverse_modes(strip: np.ndarray, y: np.ndarray, e: np.ndarray, L: float, nbins: int,
                     modes: int) -> np.ndarray:
    """ê_s(k_m) = sum_{i in s} e_i exp(i k_m y_i), k_m = 2 pi m / L, for m = 0..modes.

    Parameters
    ----------
    strip : int array (n,), the strip of every particle, in [0, nbins).
    y : array (n,), positions along the periodic direction (sigma; any origin).
    e : array (n,), energies of the particles.
    L : float, the period along y.   nbins : int, S.   modes : int, M >= 0.

    Returns
    -------
    complex ndarray of shape (S, M + 1); column 0 is the strip energies E_s.
    """
    m = np.arange(modes + 1)
    w = e[:, None] * np.exp(2j * np.pi * np.outer(np.asarray(y, dtype=float) / L, m))
    idx = (np.asarray(strip)[:, None] * (modes + 1) + m).ravel()
    size = nbins * (modes + 1)
    re = np.bincount(idx, w.real.ravel(), size)
    im = np.bincount(idx, w.imag.ravel(), size)
    return (re + 1j * im).reshape(nbins, modes + 1)


def reduce_particles(layout: StripLayout, x, y, vx, vy) -> np.ndarray:
    """One frame's sums (``layout.size`` numbers, the layout of the module docstring) from
    the disks' positions and velocities: what ``compute strip/sums`` gives at that step, to
    round-off (the compute sums exactly; here numpy sums doubles).

    Parameters
    ----------
    layout : StripLayout.
    x, y : arrays (n,), positions (sigma; y with the box's lower y at 0).
    vx, vy : arrays (n,), velocities.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    vx2, vy2 = np.asarray(vx, dtype=float) ** 2, np.asarray(vy, dtype=float) ** 2
    e = 0.5 * (vx2 + vy2)
    slot = layout.slots(x)
    S2, K, M = layout.nbins + 2, layout.per_slot, layout.modes
    out = np.zeros((S2, K))
    for q, w in enumerate((None, vx2, vy2, vx2 * vx2, vy2 * vy2, e * e)):
        out[:, q] = np.bincount(slot, w, S2)
    if M:
        modes = transverse_modes(slot, np.mod(y, layout.L), e, layout.L, S2, M)[:, 1:]
        out[:, BASE_SUMS:BASE_SUMS + M] = modes.real
        out[:, BASE_SUMS + M:] = modes.imag
    flat = out.ravel()
    nx, ny = layout.cells
    if nx > 0:
        inside = (x >= layout.xlo) & (x < layout.xhi)
        ix = np.minimum(((x[inside] - layout.xlo) * (nx / (layout.xhi - layout.xlo))
                         ).astype(np.int64), nx - 1)
        iy = np.minimum((np.mod(y[inside], layout.L) * (ny / layout.L)).astype(np.int64),
                        ny - 1)
        most = np.bincount(ix * ny + iy).max() if ix.size else 0
        flat = np.concatenate([flat, [float(most)]])
    return flat


class StripFrames:
    """A stack of F frames of one layout, read by name.

    Parameters
    ----------
    layout : StripLayout.
    rows : array (F, layout.size), one frame per row (``strips.dat`` without its step
        column, or :func:`reduce_particles` of each frame).
    steps : array (F,), optional, the frames' steps.

    Attributes (strips 1..S only, the disks outside excluded, unless named)
    ----------
    count, vx2, vy2, vx4, vy4, e2 : arrays (F, S), the sums of each strip.
    energy : (F, S), the strip energies (vx2 + vy2)/2.
    modes : complex (F, S, M + 1), sum e exp(i k_m y) for m = 0..M (m = 0: ``energy``).
    max_cell : (F,) int or None, the most disks in one watched cell.
    outside : (F,) int, the disks outside [xlo, xhi].
    """

    def __init__(self, layout: StripLayout, rows: np.ndarray, steps=None):
        rows = np.asarray(rows, dtype=float)
        if rows.ndim != 2 or rows.shape[1] != layout.size:
            raise ValueError(f"frames of shape {rows.shape} do not fit the layout of "
                             f"{layout.size} numbers a frame ({layout})")
        self.layout = layout
        self.steps = None if steps is None else np.asarray(steps)
        S2, K = layout.nbins + 2, layout.per_slot
        self._slots = rows[:, :S2 * K].reshape(len(rows), S2, K)
        self.max_cell = (rows[:, -1].astype(np.int64) if layout.cells[0] > 0 else None)

    def __len__(self) -> int:
        return self._slots.shape[0]

    def _sum(self, q: int, outside: bool = False) -> np.ndarray:
        a = self._slots[:, :, q]
        if not outside:
            return a[:, 1:-1]
        inner = a[:, 1:-1].copy()
        inner[:, 0] += a[:, 0]
        inner[:, -1] += a[:, -1]
        return inner

    count = property(lambda self: self._sum(0))
    vx2 = property(lambda self: self._sum(1))
    vy2 = property(lambda self: self._sum(2))
    vx4 = property(lambda self: self._sum(3))
    vy4 = property(lambda self: self._sum(4))
    e2 = property(lambda self: self._sum(5))

    @property
    def energy(self) -> np.ndarray:
        return 0.5 * (self.vx2 + self.vy2)

    @property
    def outside(self) -> np.ndarray:
        return (self._slots[:, 0, 0] + self._slots[:, -1, 0]).astype(np.int64)

    def clamped(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(count, energy, e2, modes) with the disks outside counted in the first or last
        strip (so that the strip energies sum to the total energy in every frame)."""
        count, e2 = self._sum(0, True), self._sum(5, True)
        energy = 0.5 * (self._sum(1, True) + self._sum(2, True))
        return count, energy, e2, self._modes(energy, True)

    @property
    def modes(self) -> np.ndarray:
        return self._modes(self.energy, False)

    def _modes(self, energy: np.ndarray, outside: bool) -> np.ndarray:
        M = self.layout.modes
        out = np.empty(energy.shape + (M + 1,), dtype=complex)
        out[..., 0] = energy
        for m in range(M):
            out[..., m + 1] = (self._sum(BASE_SUMS + m, outside)
                               + 1j * self._sum(BASE_SUMS + M + m, outside))
        return out

    def with_modes(self, modes: int) -> "StripFrames":
        """The same frames with the first ``modes`` <= M transverse modes only."""
        M = self.layout.modes
        if not 0 <= int(modes) <= M:
            raise ValueError(f"modes={modes} is invalid: valid range is 0 <= modes <= {M} "
                             "(the modes of the frames)")
        m = int(modes)
        sl = self._slots
        slots = np.concatenate([sl[:, :, :BASE_SUMS], sl[:, :, BASE_SUMS:BASE_SUMS + m],
                                sl[:, :, BASE_SUMS + M:BASE_SUMS + M + m]], axis=2)
        layout = dataclasses.replace(self.layout, modes=m)
        rows = slots.reshape(len(self), -1)
        if self.max_cell is not None:
            rows = np.concatenate([rows, self.max_cell[:, None].astype(float)], axis=1)
        return StripFrames(layout, rows, self.steps)

    def select(self, start: int, stop: int | None = None) -> "StripFrames":
        """Frames start..stop-1 (a production window)."""
        rows = self._rows()[start:stop]
        steps = None if self.steps is None else self.steps[start:stop]
        return StripFrames(self.layout, rows, steps)

    def _rows(self) -> np.ndarray:
        flat = self._slots.reshape(len(self), -1)
        if self.max_cell is None:
            return flat
        return np.concatenate([flat, self.max_cell[:, None].astype(float)], axis=1)


def run_layout(H: float, L: float, mean_free_path: float) -> StripLayout:
    """The frames' layout of a vibrated run (workflow.plan passes it to compute strip/sums):
    the profile's bins (analysis.vibrated_limits.profile_bins, about half a mean free path
    wide) over [0, H], FRAME_MODES transverse modes, the watch cells."""
    from .vibrated_limits import profile_bins

    return nominal_layout(H, L, profile_bins(H, mean_free_path), FRAME_MODES)


def nominal_layout(H: float, L: float, nbins: int, modes: int) -> StripLayout:
    """The frames' layout of a run between walls at x = 0 and x = H (width L): S = nbins
    strips of [0, H], ``modes`` transverse modes, the watch cells of :func:`watch_cells`."""
    if not (math.isfinite(H) and H > 0):
        raise ValueError(f"H={H!r} is invalid: valid range is H > 0")
    return StripLayout(0.0, float(H), int(nbins), float(L), int(modes), watch_cells(H, L))


def read_frames(path, layout: StripLayout, every: int, last_step: int | None = None
                ) -> StripFrames:
    """The frames of a run's ``strips.dat`` (fix sample/series of compute strip/sums, binary;
    resumes appended), up to ``last_step``: :func:`analysis.homogeneous.load_series` (the
    rows a resume superseded dropped, a damaged file named), then checked against the
    layout (its numbers a frame) and the frame interval ``every`` (steps: every multiple
    of it from 0 to ``last_step``).

    Raises
    ------
    DamagedFileError
        naming the file when it is missing, damaged, of another layout or misses frames.
    """
    from pathlib import Path

    from .homogeneous import load_series
    from .io import DamagedFileError

    path = Path(path)
    data = load_series(path, last_step)
    if data.shape[1] != layout.size + 1:
        raise DamagedFileError(path, f"holds frames of {data.shape[1] - 1} numbers, not the "
                               f"{layout.size} of this run's strips ({layout.nbins} strips, "
                               f"{layout.modes} modes)")
    steps = data[:, 0].astype(np.int64)
    if last_step is not None:
        want = np.arange(0, int(last_step) // every * every + 1, every)
        if len(steps) != len(want) or np.any(steps != want):
            raise DamagedFileError(path, f"holds the frames of {len(steps)} steps "
                                   f"({steps[0] if len(steps) else '-'} to "
                                   f"{steps[-1] if len(steps) else '-'}), not those of every "
                                   f"{every} steps from 0 to {want[-1]}")
    return StripFrames(layout, data[:, 1:], steps)


def production_frames(path, layout: StripLayout, every: int, derived) -> StripFrames:
    """The production's frames of a run's ``strips.dat`` (:func:`read_frames`: every
    multiple of ``every`` steps up to ``derived.last_step``), by
    :func:`analysis.homogeneous.production_window` with its ``equilibrate_steps``."""
    from .homogeneous import production_window

    frames = read_frames(path, layout, every, derived.last_step)
    keep = np.flatnonzero(production_window(frames.steps, derived.equilibrate_steps,
                                            derived.last_step))
    return frames.select(int(keep[0]), int(keep[-1]) + 1) if keep.size else frames.select(0, 0)


def summary_frames(path, summary) -> StripFrames:
    """The production's frames of the vibrated run whose summary is ``summary`` (an
    :class:`analysis.results.VibratedSummary`) and whose ``strips.dat`` is ``path``: the
    layout and the frame interval are those of its plan (``derived``)."""
    from .io import DamagedFileError

    der = summary.derived
    if der.frame_bins is None or der.frame_modes is None:
        raise DamagedFileError(path, "is not part of this run: its summary predates the frames "
                               "(strips.dat); `--force` simulates the run again")
    layout = nominal_layout(summary.params["H"], der.L, int(der.frame_bins),
                            int(der.frame_modes))
    return production_frames(path, layout, int(round(der.dump_dt / der.dt)), der)
