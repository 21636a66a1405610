"""Analysis of the vibrated gas (paper sec. II): frames -> profiles on the l scale.

Pipeline of one run (the caller, workflow.runner, names its files: the series, the frames,
the dump parts of the snapshots, their H5MD copy):

1. :func:`profile_from_frames` turns the production's frames (``strips.dat``: the per-strip
   sums compute strip/sums made inside LAMMPS, :mod:`analysis.strips`) into the density
   n(x), temperatures T_x, T_y, T = (T_x + T_y)/2, kurtosis excesses, and the energies of
   the strips (effective density); errors from the blocked jackknife of
   analysis.estimators over blocks of 10 tau_int frames.  :class:`LayerAnalysis` (an
   MDAnalysis ``AnalysisBase``) does the same for any trajectory, reducing each of its
   frames to the same sums (:func:`analysis.strips.reduce_particles`);
2. :func:`ingest_h5md` streams the snapshots' dump parts (read by MDAnalysis) into an H5MD
   file (written by MDAnalysis's H5MDWriter), one frame at a time, with the run's
   parameters and provenance as attributes of the ``/parameters/granfluct`` group (for
   the user's own analyses; the summary does not read it);
3. :func:`ell_transform` maps x to the l scale of eq. (lscale) and :func:`fit_T0`
   fits eq. (tempprofile) with T0 the only free parameter;
4. :func:`summarize_run` adds the statistics of the total energy (N_f, T_E) beside
   the closed forms of docs/theory.md §V5.

Units: m = sigma = k_B = 1.  MDAnalysis shifts positions by the box's lower corner:
the true x is the stored x plus ``xlo``.
"""
from __future__ import annotations

import errno
import gc
import io
import json
import math
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase, Results

from . import dumps, estimators, seriesfile, strips, theory
from .geometry import close_packing_density, disk_centres_bound
from .homogeneous import counters, production, production_window, realised_collisions
from .io import FILE_MODE, DamagedFileError, UnsafePathError
from .vibrated_limits import FIT_ELL_MIN, FIT_MIN_BINS, PAPER_STRIP_WIDTH, profile_bins



# ---------------------------------------------------------------------------
# 1. ingest

def _universe(path: Path):
    import MDAnalysis as mda

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MDAnalysis warns about missing masses etc.
        return mda.Universe(str(path), topology_format="LAMMPSDUMP", format="LAMMPSDUMP")


def ingest_h5md(dump, h5md: Path, attrs: dict, every: int | None = None,
                last_step: int | None = None) -> Path:
    """Stream LAMMPS dump parts into H5MD with bounded memory; parameters as attributes.

    Parameters
    ----------
    dump : path of a ``dump custom`` file with ``id type x y z vx vy vz`` (.gz), or a list of
        such files, read in order (the parts of a resumed run, :func:`workflow.rundir.dump_parts`).
    h5md : output path; written to a temporary file in the same directory, then renamed.
    attrs : JSON-serialisable dict (run parameters, provenance) stored as JSON strings
        in the attributes of ``/parameters/granfluct``.
    every, last_step : when given, the frames must cover every multiple of ``every`` from 0
        to ``last_step`` (frames after ``last_step`` are left out).

    Returns
    -------
    Path of the H5MD file.  Memory use is one frame.  Every part is checked first
    (:func:`analysis.dumps.scan_dump`): a part cut off by a kill is sealed at its last
    complete frame (:func:`analysis.dumps.seal_dump`); what was dropped is recorded in the
    attribute ``dump_repairs`` (a list).  Frames whose step does not exceed the last one
    written (a resumed run's dump repeats the steps after its restart file) are skipped.

    Raises
    ------
    DamagedFileError
        naming a part that is not a dump, or the parts and the steps they miss.
    """
    import h5py

    parts = [Path(p) for p in (dump if isinstance(dump, (list, tuple)) else [dump])]
    h5md = Path(h5md)
    repairs, plan, last = [], [], None
    for part in parts:  # which frames of which part, checked before anything is written
        scan = dumps.scan_dump(part)
        if not scan.sealed:
            repairs.append(dumps.seal_dump(part, scan))
        take = [s for s in scan.steps if (last is None or s > last)
                and (last_step is None or s <= last_step)]
        if take:
            plan.append((part, set(take)))
            last = take[-1]
    have = sorted(set().union(*(t for _, t in plan)))
    if every is not None and last_step is not None:
        missing = dumps.missing_steps(have, every, last_step)
        if missing:
            held = "; ".join(f"{p.name}: steps {min(t)}-{max(t)}" for p, t in plan) or "no frames"
            raise DamagedFileError(parts[0].parent, f"holds dump parts ({held}) that miss "
                                   f"{dumps.describe_steps(missing, every)}: a dump part is "
                                   "missing or damaged; `--force` simulates the run again")
    if not plan:
        raise DamagedFileError(parts[0], "holds no frame")
    u = _universe(plan[0][0])
    check_space(h5md, h5md_bytes(u.atoms.n_atoms, len(have)))
    fd, tmp = tempfile.mkstemp(dir=h5md.parent, prefix=f".{h5md.name}.", suffix=".tmp")
    os.close(fd)
    fh = _CheckedFile(tmp)  # HDF5 swallows write errors: the file object keeps them
    try:
        _write_frames(fh, u, plan)
        gc.collect()  # the writer's datasets released: HDF5 has closed the file (and flushed)
        if not fh.errors:
            fh.seek(0)
            with h5py.File(fh, "a") as f:
                g = f.require_group("parameters").require_group("granfluct")
                for k, v in dict(attrs, dump_repairs=repairs, dump_topology=plan[0][0].name,
                                 dump_steps=[have[0], have[-1], len(have)]).items():
                    g.attrs[k] = json.dumps(v, sort_keys=True, default=str)
        fh.sync(h5md)
        if _h5md_frames(tmp) != len(have):
            raise OSError(errno.EIO, f"the H5MD copy was not written whole ({len(have)} frames "
                          "expected)", str(h5md))
        os.chmod(tmp, FILE_MODE)
        if h5md.is_symlink():  # planted while it was written: never replaced, named
            raise UnsafePathError(h5md, "is a symbolic link that granfluct did not make")
        os.replace(tmp, h5md)
    except BaseException:
        fh.close()
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return h5md


def _write_frames(fh, u, plan) -> None:
    """The frames ``plan`` ([(part, steps to take)]) of the dump parts into the H5MD file
    object ``fh`` (MDAnalysis's H5MDWriter); stops at the first failed write."""
    import MDAnalysis as mda

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with mda.Writer(fh, n_atoms=u.atoms.n_atoms, format="H5MD", positions=True,
                        velocities=True, forces=False, creator="granfluct",
                        convert_units=False) as w:  # LAMMPS lj units: no conversion
            for part, take in plan:
                up = u if part == plan[0][0] else _universe(part)
                for ts in up.trajectory:
                    # a resume re-dumps the steps between its restart file and the
                    # interruption: keep each step once (the first copy; they are equal)
                    if ts.data.get("step", ts.frame) in take:
                        w.write(up.atoms)
                    if fh.errors:
                        return


#: bytes of an H5MD frame per atom as MDAnalysis writes them (float32 positions and
#: velocities), the margin for HDF5's chunks, and its metadata and per-frame records
H5MD_ATOM_BYTES, H5MD_MARGIN, H5MD_FIXED, H5MD_FRAME = 24, 1.05, 65536, 64


def h5md_bytes(n_atoms: int, n_frames: int) -> int:
    """An estimate from above of the size of the H5MD copy of ``n_frames`` frames of
    ``n_atoms`` atoms (the N = 200, 240-frame copy of the tests: 1.26 MB, estimated 1.29)."""
    return int(H5MD_MARGIN * (H5MD_ATOM_BYTES * n_atoms + H5MD_FRAME) * n_frames) + H5MD_FIXED


def check_space(path: Path, needed: int) -> None:
    """OSError (ENOSPC, naming ``path``) when the file system of ``path`` has less than
    ``needed`` bytes free for its user, before anything is written."""
    st = os.statvfs(Path(path).parent)
    free = st.f_bavail * st.f_frsize
    if free < needed:
        raise OSError(errno.ENOSPC, f"No space left on device (the file needs about "
                      f"{needed / 1e6:.3g} MB, {free / 1e6:.3g} MB are free)", str(path))


class _CheckedFile(io.FileIO):
    """A file HDF5 writes through (h5py's file-object driver) that keeps the system's write
    errors instead of passing them to HDF5, which would only report them as ignored
    exceptions and leave its objects in a state that can crash the process at exit.

    After the first failed write (a full disk), writes, truncations and flushes are
    dropped and reported done: HDF5 finishes a file that is then discarded.
    :meth:`check` raises the first error as one OSError naming the final file.
    """

    def __init__(self, path):
        super().__init__(path, "r+")
        self.errors: list[OSError] = []

    def write(self, data) -> int:
        view = memoryview(data).cast("B")
        done = 0
        while not self.errors and done < len(view):
            try:
                n = super().write(view[done:])
            except OSError as exc:
                self.errors.append(exc)
                break
            if not n:
                self.errors.append(OSError(errno.EIO, "the system wrote nothing"))
            done += n or 0
        return len(view)

    def truncate(self, size=None) -> int:
        if not self.errors:
            try:
                return super().truncate(size)
            except OSError as exc:
                self.errors.append(exc)
        return self.tell() if size is None else size

    def flush(self) -> None:
        if not self.errors:
            try:
                super().flush()
            except OSError as exc:
                self.errors.append(exc)

    def check(self, final: Path) -> None:
        """OSError naming ``final`` if a write has failed."""
        if self.errors:
            e = self.errors[0]
            raise OSError(e.errno or errno.EIO, e.strerror or str(e), str(final))

    def sync(self, final: Path) -> None:
        """fsync, then close; OSError naming ``final`` when a write or the sync failed."""
        if not self.errors:
            try:
                os.fsync(self.fileno())
            except OSError as exc:
                self.errors.append(exc)
        self.close()
        self.check(final)


def _h5md_frames(path) -> int | None:
    """The number of frames of an H5MD file's positions (None when it cannot be read)."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            groups = list(f["particles"].values())
            return int(groups[0]["position"]["value"].shape[0])
    except (OSError, KeyError, IndexError, ValueError):
        return None


def read_h5md_attrs(h5md: Path) -> dict:
    """The ``/parameters/granfluct`` attributes of an H5MD file written by :func:`ingest_h5md`;
    DamagedFileError naming the file when it cannot be read."""
    import h5py

    try:
        with h5py.File(h5md, "r") as f:
            g = f["parameters/granfluct"]
            return {k: json.loads(v) for k, v in g.attrs.items()}
    except (OSError, KeyError, ValueError) as exc:
        raise DamagedFileError(h5md, f"is not a readable granfluct H5MD file ({exc})") from None


# ---------------------------------------------------------------------------
# 2. profiles

def check_strips(analysis, atomgroup, H, L, nbins, xlo, block_len, min_bins: int) -> None:
    """Check the strips of an analysis of the gas between the walls (H > 0, L > 0, nbins >=
    ``min_bins``, block_len None or >= 1 frames; ValueError otherwise) and set them as its
    attributes ``ag``, ``H``, ``L``, ``nbins``, ``xlo``, ``block_len``."""
    if not (H > 0 and L > 0):
        raise ValueError(f"H={H}, L={L}: valid are H > 0 and L > 0")
    if int(nbins) < min_bins:
        raise ValueError(f"nbins={nbins} is invalid: valid range is nbins >= {min_bins}")
    if block_len is not None and int(block_len) < 1:
        raise ValueError(f"block_len={block_len} is invalid: valid is None or >= 1 frames")
    analysis.ag, analysis.H, analysis.L, analysis.nbins = atomgroup, float(H), float(L), int(nbins)
    analysis.xlo = float(xlo)
    analysis.block_len = None if block_len is None else int(block_len)


#: smallest side (sigma) of the cells whose occupation the profile watches (analysis.strips)
WATCH_CELL = strips.WATCH_CELL


class LayerAnalysis(AnalysisBase):
    """Profiles along x and strip energies of a 2D gas between walls, in one pass.

    Parameters
    ----------
    atomgroup : MDAnalysis AtomGroup (with velocities).
    H : float, distance between the walls (the gas occupies 0 < x < H).
    L : float, width of the periodic direction y.
    nbins : int, number of bins (strips) of equal width H/nbins.
    xlo : float, the box's lower x (added back to MDAnalysis positions).
    keep : int, the strip whose energy time series is kept (default: the middle one).
    strip : (centre, width) or None: also keep the energy and occupation time series of
        this strip (e.g. the paper's Fig. localenergypdf strip, width 1.66 at x = H/2).
    block_len : int or None, the jackknife block length in frames; None (default): the
        rule of every error bar, :func:`analysis.estimators.block_length` (see Errors).

    Errors
    ------
    Every profile value is a function of the time averages of 7 per-frame sums of its
    bin: the count, sum v_x^2, sum v_y^2, sum v_x^4, sum v_y^4, the strip energy
    eps = sum |v|^2/2 and eps^2.  The errors are the blocked jackknife of
    :func:`analysis.estimators.blocked_jackknife` (mode "means") over these per-frame
    sums, with blocks of 10 tau_int (:func:`analysis.estimators.block_length`), tau_int
    (in frames) being the largest integrated autocorrelation time of those sums over
    every bin (:func:`analysis.estimators.series_tau`): the series the estimates are
    functions of, as for every other error bar (estimators.default_block_len), and one
    block length for the whole profile, so that every bin is blocked alike.  The total
    energy is not an input of any bin's estimate and does not enter (its tau is that of
    the slow global mode; it sets the errors of N_f and T_E, estimators.energy_statistics).

    A production too short for that rule (fewer than 20 blocks) gets no error bar: the
    values are computed, every ``_err`` is NaN, ``errors_problem`` says why and
    ``n_frames_needed`` how many frames the rule needs (:func:`summarize_run` then raises
    SeriesTooShortError, which the runner answers by extending the run, as it does for the
    energy's).

    Memory: the 7 sums of every bin and frame (56 bytes per bin and frame: 6 MB for the
    paper's profile, 57 bins and 2000 frames), one float per frame for ``keep`` and two for
    ``strip``.

    Results (``self.results``)
    --------------------------
    x : bin centres (sigma).  n, n_err : number density (sigma^-2).
    T_x, T_y, T (= (T_x + T_y)/2) and ``_err`` (energy, m = k_B = 1).
    kappa_x, kappa_y : kurtosis excesses <v^4>/<v^2>^2 - 3, with ``_err``.
    mean_N (disks per strip, n(x) dx L), mean_eps, var_eps, and n_f_over_n =
    (d(d+2)/d^2) <eps>^2/<eps^2>_c / <N> (the paper's effective density over the true
    one, correction C8, docs/theory.md §V9; 1 for uncorrelated Gaussian velocities, eq.
    localcumulant), each with ``_err``.
    eps_keep, x_keep : time series and position of the kept strip.  n_frames.
    eps_strip, N_strip : energy and number of disks of ``strip`` per frame (if given).
    cell_dx, cell_dy : the cells whose occupation is watched, a grid of side
        WATCH_CELL to 2 WATCH_CELL sigma (H/floor(H/4), L/floor(L/4): large enough that a
        point gas far below close packing does not exceed Groemer's bound by chance);
        max_cell_count : per frame, the most disks in one of them (the excluded-volume
        check of :func:`packing_check`; disks outside 0 <= x < H, as beyond a sine wall's
        rest position, are not counted, as in the profile's histogram).
    tau_int (frames), block_len (frames), n_blocks : the blocking of the errors.
    errors_problem : None, or why there is no error bar; n_frames_needed : 0, or the
    frames the rule needs.
    """

    NSUM = 7

    def __init__(self, atomgroup, H, L, nbins=100, xlo=0.0, keep=None, strip=None,
                 block_len=None, **kwargs):
        super().__init__(atomgroup.universe.trajectory, **kwargs)
        check_strips(self, atomgroup, H, L, nbins, xlo, block_len, min_bins=1)
        self.keep = self.nbins // 2 if keep is None else int(keep)
        if strip is not None and not (0 < strip[1] <= H and 0 <= strip[0] <= H):
            raise ValueError(f"strip={strip!r} is invalid: valid is (centre, width) with "
                             f"0 <= centre <= H and 0 < width <= H = {H}")
        self.strip = strip

    def _prepare(self):
        self.layout = strips.nominal_layout(self.H, self.L, self.nbins, 0)
        self._rows = np.zeros((self.n_frames, self.layout.size))
        self._strip_eps, self._strip_n = [], []

    def _single_frame(self):
        pos = self.ag.positions
        x = pos[:, 0].astype(float) + self.xlo
        v = self.ag.velocities.astype(float)
        self._rows[self._frame_index] = strips.reduce_particles(
            self.layout, x, pos[:, 1].astype(float), v[:, 0], v[:, 1])
        if self.strip is not None:
            inside = np.abs(x - self.strip[0]) < 0.5 * self.strip[1]
            self._strip_eps.append(0.5 * float(np.sum(v[inside, 0] ** 2 + v[inside, 1] ** 2)))
            self._strip_n.append(int(inside.sum()))

    def _conclude(self):
        r = profile_from_frames(strips.StripFrames(self.layout, self._rows), self.keep,
                                self.block_len)
        r.eps_strip, r.N_strip = np.array(self._strip_eps), np.array(self._strip_n)
        self.results = r


def _profile_stats(S, d=2):
    """Profile and strip statistics (10, nbins) from the time averages S (7, nbins) of the
    per-frame sums (count, v_x^2, v_y^2, v_x^4, v_y^4, eps, eps^2)."""
    c, sx2, sy2, sx4, sy4, se, se2 = S
    with np.errstate(invalid="ignore", divide="ignore"):
        tx, ty = sx2 / c, sy2 / c
        var = se2 - se * se
        return np.array([c, tx, ty, 0.5 * (tx + ty), sx4 / c / tx**2 - 3.0,
                         sy4 / c / ty**2 - 3.0, c, se, var,
                         (d * (d + 2) / d**2) * se * se / var / c])


def profile_from_frames(frames: strips.StripFrames, keep: int | None = None,
                        block_len: int | None = None) -> Results:
    """The profiles along x and the strip statistics of :class:`LayerAnalysis` (its Errors
    and Results, without the paper strip's series) from frames of per-strip sums
    (:class:`analysis.strips.StripFrames`: compute strip/sums' frames of a run, or the
    frames of a trajectory reduced by :func:`analysis.strips.reduce_particles`).

    Parameters
    ----------
    frames : StripFrames, the production's frames, strips of [0, H] (layout.xlo = 0).
    keep : int, the strip whose energy series is kept (default: the middle one).
    block_len : int or None, as :class:`LayerAnalysis`.
    """
    lay = frames.layout
    nbins, H, L = lay.nbins, lay.xhi - lay.xlo, lay.L
    keep = nbins // 2 if keep is None else int(keep)
    eps = frames.energy
    X = np.stack([frames.count, frames.vx2, frames.vy2, frames.vx4, frames.vy4, eps,
                  eps * eps], axis=1)                          # per frame, sum, bin
    F = X.shape[0]
    with np.errstate(invalid="ignore"):
        full = _profile_stats(X.mean(axis=0) if F else np.full(X.shape[1:], np.nan))
    b = estimators.blocked_errors(_profile_stats, X, block_len=block_len,
                                  name="the profile's production (frames)")
    err = np.full_like(full, np.nan) if b.err is None else b.err
    dx = H / nbins
    r = Results()
    r.x = lay.xlo + dx * (np.arange(nbins) + 0.5)
    r.n, r.n_err = full[0] / (L * dx), err[0] / (L * dx)
    names = ("T_x", "T_y", "T", "kappa_x", "kappa_y", "mean_N", "mean_eps", "var_eps",
             "n_f_over_n")
    for i, k in enumerate(names, start=1):
        r[k], r[k + "_err"] = full[i], err[i]
    r.eps_keep = eps[:, keep].copy()
    r.eps_strip, r.N_strip = np.array([]), np.array([], dtype=np.int64)
    r.x_keep = float(r.x[keep])
    r.n_frames = int(F)
    nx, ny = lay.cells
    r.cell_dx, r.cell_dy = (H / nx, L / ny) if nx > 0 else (math.nan, math.nan)
    r.max_cell_count = (frames.max_cell.copy() if frames.max_cell is not None
                        else np.zeros(F, dtype=np.int64))
    r.tau_int, r.block_len, r.n_blocks = float(b.tau), int(b.block_len), int(b.n_blocks)
    r.errors_problem, r.n_frames_needed = b.problem, int(b.n_needed)
    r.units = {"x": "sigma", "n": "sigma^-2", "T": "energy (m = k_B = 1)",
               "kappa": "dimensionless", "eps": "energy", "mean_N": "disks per strip",
               "tau_int": "frames", "block_len": "frames"}
    return r


def strip_pdf(eps, mean_N: float, T: float, tau: float | None = None, bins: int = 40) -> dict:
    """pdf of a strip's energy against eqs. (eq:pdfstripe1/2) (correction C3, docs/theory.md §C3).

    The continuous part is theory.strip_energy_pdf; the empty strip has probability
    theory.strip_empty_probability (e^{-<N>}), compared with the measured fraction of
    frames with eps = 0.  ``eps`` is the strip's energy frame by frame (in time order);
    the histogram's errors (estimators.histogram_pdf) are inflated by its autocorrelation
    time ``tau`` (samples of ``eps``; default: estimators.series_tau of ``eps``).
    """
    eps = np.asarray(eps, dtype=float)
    if tau is None:
        tau = estimators.series_tau(eps)
    empty = float(np.mean(eps == 0.0))
    pos = eps[eps > 0]
    hist = estimators.histogram_pdf(pos, bins=bins, tau=tau)
    scale = len(pos) / len(eps)   # density of the continuous part
    return {"eps": hist.centres.tolist(), "density": (hist.density * scale).tolist(),
            "err": (hist.err * scale).tolist(),
            "theory": np.asarray(theory.strip_energy_pdf(hist.centres, mean_N, T, d=2)).tolist(),
            "empty_fraction": empty,
            "empty_theory": float(theory.strip_empty_probability(mean_N)), "mean_N": mean_N, "T": T}


def open_h5md(h5md: Path, topology: Path):
    """The MDAnalysis Universe of an H5MD file written by :func:`ingest_h5md`, with the dump
    part ``topology`` as its topology (LAMMPS lj units: no conversion).  Every analysis of
    the frames (:func:`profiles`, :mod:`analysis.covariance`) opens them so."""
    import MDAnalysis as mda

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MDAnalysis warns about missing masses etc.
        return mda.Universe(str(topology), str(h5md), topology_format="LAMMPSDUMP",
                            format="H5MD", convert_units=False)


def box_xlo(wall: str, A: float | None) -> float:
    """The box's lower x of a vibrated run (added back to MDAnalysis positions): -A for the
    sine wall (the box reaches down to the wall's lowest point), else 0."""
    return 0.0 if wall != "sine" else -float(A)


def profiles(h5md: Path, topology: Path, H: float, L: float, nbins: int, xlo: float,
             start: int = 0, keep=None, strip=None, stop: int | None = None):
    """Run :class:`LayerAnalysis` over the frames ``start`` to ``stop`` (excluded; None: the
    last) of an H5MD file."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u = open_h5md(h5md, topology)
        return LayerAnalysis(u.atoms, H, L, nbins=nbins, xlo=xlo, keep=keep,
                             strip=strip).run(start=start, stop=stop).results


# ---------------------------------------------------------------------------
# 3. the l scale and the hydrodynamic profile

def ell_transform(x, n, dx: float, d: int = 2, sigma: float = 1.0):
    """l at the bin centres, eq. (lscale): dl = dx/lambda(x), 1/lambda = c_d sigma^(d-1) n(x).

    Parameters
    ----------
    x : bin centres (sigma), equally spaced by ``dx`` from 0.
    n : number density in each bin (sigma^-d).
    Returns (l at the centres, l_m = l at x = H), dimensionless.
    """
    n = np.asarray(n, dtype=float)
    if np.any(n < 0) or not np.all(np.isfinite(n)):
        raise ValueError("n must be finite and >= 0 in every bin")
    c = theory.ell_scale_constant(d) * sigma ** (d - 1)
    cum = np.concatenate([[0.0], np.cumsum(n * dx)])
    return c * 0.5 * (cum[1:] + cum[:-1]), c * cum[-1]


def fit_T0(ell, T, T_err, alpha: float, ell_m: float, ell_min: float = FIT_ELL_MIN,
           d: int = 2) -> dict:
    """Fit eq. (tempprofile), T(l) = T0 f(l), with T0 the only free parameter.

    Weighted least squares over the bins with l >= ell_min (the hydrodynamic bulk;
    the layer next to the wall is excluded).  Returns T0, T0_err, chi2_dof, the rms
    relative deviation of T from the fit in the bulk, and the bins used.
    """
    ell, T, T_err = map(lambda a: np.asarray(a, dtype=float), (ell, T, T_err))
    f = np.asarray(theory.temperature_profile(ell, 1.0, alpha, ell_m, d))
    use = (ell >= ell_min) & np.isfinite(T) & np.isfinite(T_err) & (T_err > 0)
    if use.sum() < FIT_MIN_BINS:
        raise ValueError(f"only {int(use.sum())} usable bins with l >= {ell_min}; need >= "
                         f"{FIT_MIN_BINS}")
    w = 1.0 / T_err[use] ** 2
    T0 = float(np.sum(w * T[use] * f[use]) / np.sum(w * f[use] ** 2))
    T0_err = float(1.0 / np.sqrt(np.sum(w * f[use] ** 2)))
    resid = T[use] - T0 * f[use]
    return {"T0": T0, "T0_err": T0_err, "chi2_dof": float(np.sum(w * resid**2) / (use.sum() - 1)),
            "rms_relative_deviation": float(np.sqrt(np.mean((resid / (T0 * f[use])) ** 2))),
            "bins_used": int(use.sum()), "ell_min": ell_min}


def fit_T0_a(ell, T, T_err, ell_m: float, a_guess: float, ell_min: float = 3.0) -> dict:
    """Fit eq. (tempprofile) with T0 and a both free (a test of a(alpha), docs/theory.md §V3).

    Weighted least squares (scipy.optimize.curve_fit, absolute errors) over the bins
    with l >= ell_min (default 3: outside the Knudsen layer of the wall, l being
    counted in local mean free paths).  Returns T0, a with their errors and chi2/dof.
    """
    from scipy.optimize import curve_fit

    ell, T, T_err = map(lambda v: np.asarray(v, dtype=float), (ell, T, T_err))
    use = (ell >= ell_min) & np.isfinite(T) & (T_err > 0)
    if use.sum() < 4:
        raise ValueError(f"only {int(use.sum())} usable bins with l >= {ell_min}; need >= 4")

    def model(l, T0, a):
        return theory.temperature_profile_a(l, T0, abs(a), ell_m)

    popt, pcov = curve_fit(model, ell[use], T[use], p0=(T[use][0], a_guess), sigma=T_err[use],
                           absolute_sigma=True)
    resid = (T[use] - model(ell[use], *popt)) / T_err[use]
    return {"T0": float(popt[0]), "T0_err": float(np.sqrt(pcov[0, 0])), "a": float(abs(popt[1])),
            "a_err": float(np.sqrt(pcov[1, 1])), "chi2_dof": float(np.sum(resid**2) / (use.sum() - 2)),
            "bins_used": int(use.sum()), "ell_min": ell_min}


# ---------------------------------------------------------------------------
# 4. the energy against the characteristic-function theory

def profile_function(T0: float, alpha: float, ell_m: float, d: int = 2):
    """T(l) of eq. (tempprofile) with the fitted T0, as a callable of l."""
    return lambda ell: theory.temperature_profile(ell, T0, alpha, ell_m, d)


def energy_y_pdf(Ey, T0: float, alpha: float, ell_m: float, N: int, stats_y: dict,
                 tau: float, bins: int = 60) -> dict:
    """pdf of E_y = sum v_y^2 (Fig. figenpdf: no factor 1/2) and its three models.

    - ``charfun``: the inverse Fourier transform of eq. (charfunen) for one velocity
      component (d = 1) on the fitted profile: E_y/2 has the pdf of
      theory.pdf_energy_charfun(..., d=1), so P(E_y) = P_1(E_y/2)/2;
    - ``gamma_same_moments``: the chi^2 (gamma) law with the measured mean and variance;
    - ``gamma_Tg``: the chi^2 law with N degrees of freedom and the granular
      temperature, E_y/(T_g) ~ chi^2_N, T_g = <E_y>/N.
    Energies are in units of the fitted T0 in the returned arrays (``E_over_T0``).
    """
    hist = estimators.histogram_pdf(Ey, bins=bins, tau=tau)
    E = hist.centres
    T = profile_function(T0, alpha, ell_m, 2)
    charfun = 0.5 * np.asarray(theory.pdf_energy_charfun(0.5 * E, T, ell_m, N, 1))
    mean, var = stats_y["mean_E"], stats_y["var_E"]
    same = estimators.gamma_pdf(E, mean * mean / var, var / mean)  # estimators.gamma_same_moments
    Tg = stats_y["mean_E"] / N
    g_tg = estimators.gamma_pdf(E, N / 2.0, 2.0 * Tg)
    return {"E_over_T0": (E / T0).tolist(), "density_T0": (hist.density * T0).tolist(),
            "err_T0": (hist.err * T0).tolist(), "charfun_T0": (charfun * T0).tolist(),
            "gamma_same_moments_T0": (same * T0).tolist(),
            "gamma_Tg_T0": (g_tg * T0).tolist(), "T0": T0,
            "units": "E in units of T0; densities per unit E/T0"}


def energy_cumulants(E, T0: float, alpha: float, ell_m: float, N: int, d: int,
                     stats: dict) -> dict:
    """Cumulants of E (p = 1, 2, 3) against eq. (energymom) with the (p-1)! of correction C1
    (docs/theory.md §C1)."""
    T = profile_function(T0, alpha, ell_m, d)
    th = {p: float(theory.cumulant_energy(p, T, ell_m, N, d)) for p in (1, 2, 3)}
    E = np.asarray(E, dtype=float)
    k3 = float(np.mean((E - E.mean()) ** 3))
    return {"measured": {"1": stats["mean_E"], "1_err": stats["mean_E_err"],
                         "2": stats["var_E"], "2_err": stats["var_E_err"], "3": k3},
            "theory": {str(p): v for p, v in th.items()},
            "ratio": {"1": stats["mean_E"] / th[1], "2": stats["var_E"] / th[2], "3": k3 / th[3]}}





# ---------------------------------------------------------------------------
# 5. one run

def _h5md_copy(parts, h5: Path, run, derived) -> tuple[Path, Path, list[str]]:
    """The H5MD copy ``h5`` of the dump ``parts`` (in the order they were written),
    (re)built from them unless it covers them up to ``derived.last_step``; returns it,
    the dump part that serves as its topology, and what was repaired (the cut dump parts,
    a damaged copy) in words."""
    parts, h5, notes = [Path(p) for p in parts], Path(h5), []
    by_name = {p.name: p for p in parts}
    every = int(round(derived.snapshot_dt / derived.dt))
    last = int(derived.last_step or 0) or None
    if last is not None:
        last -= last % every  # the last snapshot
    attrs = None
    if h5.exists():
        try:
            attrs = _current_attrs(h5, by_name, last)
        except DamagedFileError as exc:
            notes.append(f"{exc}: rebuilt from the dump parts")
    if attrs is None:
        ingest_h5md(parts, h5, {"params": run.as_dict(), "derived": derived.as_dict()},
                    every=every if last else None, last_step=last)
        attrs = read_h5md_attrs(h5)
    for r in attrs["dump_repairs"]:
        notes.append(f"{by_name.get(r['file'], r['file'])} was {r['problem']}: kept its "
                     f"{r['frames_kept']} complete frame(s), up to step {r['last_step']}, and "
                     f"dropped the {r['dropped_bytes']} bytes of a cut frame")
    return h5, by_name[attrs["dump_topology"]], notes


def _current_attrs(h5: Path, by_name: dict, last: int | None) -> dict | None:
    """The attributes of the H5MD copy ``h5`` if it covers the dump parts ``by_name`` ({file
    name: path}) up to step ``last`` (None: any), else None; DamagedFileError when it cannot
    be read."""
    attrs = read_h5md_attrs(h5)
    if (last is not None and attrs.get("dump_steps", [None] * 2)[1] != last) \
            or attrs.get("dump_topology") not in by_name:
        return None
    return attrs


def h5md_steps(h5md: Path) -> np.ndarray:
    """The step of every frame of an H5MD file written by :func:`ingest_h5md`;
    DamagedFileError naming the file when it cannot be read."""
    import h5py

    try:
        with h5py.File(h5md, "r") as f:
            return np.asarray(f["particles/trajectory/position/step"][:], dtype=np.int64)
    except (OSError, KeyError, ValueError) as exc:
        raise DamagedFileError(h5md, f"is not a readable granfluct H5MD file ({exc})") from None


def packing_check(prof, N: int, H: float, L: float, X: float,
                  label: str) -> tuple[dict, list[str]]:
    """The excluded-volume check of a run's profile (docs/theory.md §V6).

    Parameters
    ----------
    prof : LayerAnalysis results of the production frames.
    N : the run's number of disks.
    H, L : its wall distance and box width (sigma).
    X : sqrt(a) l_m of the theory.
    label : how the warnings name the run.

    Returns
    -------
    packing : dict for the summary: the watched cell (dx, dy, sigma), Groemer's bound of
        disks in it (:func:`analysis.geometry.disk_centres_bound`), the most disks seen in one
        (over the frames), the fraction of frames beyond the bound, the largest packing
        fraction of the density profile and the theory's at the far wall (at the mean
        density times :func:`analysis.theory.far_wall_density_ratio`).
    warnings : a line if the theory's own profile puts the far wall beyond close packing
        (its premise, a dilute gas, fails there, whatever the method), and a line if some
        cell held more disks than hard disks can (possible only without excluded volume:
        the DSMC).  Neither says that a run without them is dilute: hard disks near close
        packing (EDMD) pass the second.
    """
    bound = disk_centres_bound(prof.cell_dx, prof.cell_dy)
    counts = np.asarray(prof.max_cell_count)
    most = int(counts.max()) if counts.size else 0
    nbar = N / (H * L)
    phi_far = float(nbar * theory.far_wall_density_ratio(X)) * math.pi / 4.0
    packing = {"cell_dx": float(prof.cell_dx), "cell_dy": float(prof.cell_dy),
               "bound": bound, "max_count": most,
               "frames_beyond": float(np.mean(counts > bound)) if counts.size else 0.0,
               "phi_max_profile": float(np.nanmax(prof.n)) * math.pi / 4.0,
               "phi_far_wall_theory": phi_far}
    warnings_ = []
    phi_cp = close_packing_density(2) * math.pi / 4.0
    if phi_far > phi_cp:
        warnings_.append(
            f"{label}: the theory's profile puts the far wall at packing fraction "
            f"{phi_far:.3g}, beyond close packing ({phi_cp:.3f}): the dilute gas "
            f"it assumes does not exist there (measured profile: at most "
            f"{packing['phi_max_profile']:.3g}; docs/theory.md §V6)")
    if most > bound:
        warnings_.append(
            f"{label}: up to {most} disks in one cell of {prof.cell_dx:.3g} x "
            f"{prof.cell_dy:.3g} sigma^2, more than hard disks can fill ({bound}, Groemer's "
            f"bound), in {100 * packing['frames_beyond']:.3g} % of the frames: there the gas "
            f"was denser than disks can be (docs/theory.md §V6)")
    return packing, warnings_


def summarize_run(data: np.ndarray, run, derived, *, parts, h5md: Path, frames: Path) -> dict:
    """Energy statistics, profiles, l-scale fit and theory for one vibrated-gas run.

    Parameters
    ----------
    data : the run's series (analysis.homogeneous.load_series, up to its last step), columns
        :data:`analysis.seriesfile.COLUMNS` of its template.
    run : workflow.schema.VibratedParameters.
    derived : the run's derived values (time step, sample and dump intervals,
        equilibrate_steps) and, from the workflow, ``last_step``: the series and the dumps
        must reach it.
    parts : the dump parts (the snapshots), in the order they were written.
    h5md : path of their H5MD copy (a cache: read if it covers the parts up to
        ``last_step``, else (re)written; none without snapshots).
    frames : path of the frames, ``strips.dat`` (:mod:`analysis.strips`): the profiles,
        strip statistics and the occupation watch come from them.

    The production is :func:`analysis.homogeneous.production_window` of the series rows and
    of the frames alike.  SeriesTooShortError (in samples of the series) when the
    series has fewer than MIN_PRODUCTION_SAMPLES production rows, when the energy is too
    short for its error bars, or when the profiles' frames are too few for theirs
    (:class:`LayerAnalysis`): the runner extends the run.
    """
    prod = production(data, derived)
    E, Ey = prod[:, 1], 2.0 * prod[:, 3]   # E_y = sum v_y^2 (Fig. figenpdf, no 1/2)
    N, d = run.N, 2
    stats = estimators.energy_statistics(E, N, d, dof=N * d, dt=derived.sample_dt)
    stats_y = estimators.energy_statistics(Ey, N, 1, dof=N, dt=derived.sample_dt)
    summary = {"params": run.as_dict(), "derived": derived.as_dict()}
    for k in ("mean_E", "mean_E_err", "N_f", "N_f_err", "T_E", "T_E_err", "T_g", "T_g_err",
              "sigma_E2", "sigma_E2_err", "tau_int", "tau_int_time", "n_samples"):
        summary[k] = stats[k]
    summary["E_y"] = {k: stats_y[k] for k in ("mean_E", "mean_E_err", "N_f", "N_f_err", "T_E",
                                             "T_E_err")}
    summary["power_mean"] = float(np.mean(prod[:, 5]))
    columns = seriesfile.columns(derived.template)
    summary.update(counters(data[-1], columns))
    summary.update(realised_collisions(prod, columns, N))

    # the snapshots' H5MD copy (for MDAnalysis; the analysis does not read it)
    summary["repairs"] = []
    if derived.snapshot_dt:
        summary["repairs"] = _h5md_copy(parts, h5md, run, derived)[2]
    # profiles from the frames of the strips' sums (the production's)
    layout = strips.nominal_layout(run.H, run.L, int(derived.frame_bins),
                                   int(derived.frame_modes))
    every = int(round(derived.dump_dt / derived.dt))
    nbins = layout.nbins
    prof = profile_from_frames(strips.production_frames(frames, layout, every, derived))
    if prof.errors_problem is not None:
        per_frame = max(1, int(round(derived.dump_dt / derived.sample_dt)))
        raise estimators.SeriesTooShortError(
            f"{prof.errors_problem} (profiles of {prof.n_frames} frames after "
            f"equilibration, tau_int = {prof.tau_int:.3g} frames)", len(prod),
            prof.n_frames_needed * per_frame)
    cols = seriesfile.columns(derived.template)
    strip_n = prod[:, cols.index("strip_count")]
    prof.N_strip = strip_n.astype(np.int64)
    prof.eps_strip = 0.5 * (prod[:, cols.index("strip_vx2")] + prod[:, cols.index("strip_vy2")])
    ell, ell_m_meas = ell_transform(prof.x, prof.n, run.H / nbins)
    st = prof
    summary["strips"] = {"x": st.x.tolist(), "n_f_over_n": st.n_f_over_n.tolist(),
                         "n_f_over_n_err": st.n_f_over_n_err.tolist(),
                         "mean_N": st.mean_N.tolist(), "dx": run.H / nbins,
                         # the paper's strip (width 1.66 at H/2), with its own mean occupation
                         # and the temperature profile interpolated at H/2
                         "pdf_mid": dict(strip_pdf(st.eps_strip, float(np.mean(st.N_strip)),
                                                   float(np.interp(0.5 * run.H, prof.x, prof.T))),
                                         dx=PAPER_STRIP_WIDTH, x=0.5 * run.H)}
    ell_m = theory.ell_max(N, run.L, d)
    fit = fit_T0(ell, prof.T, prof.T_err, run.alpha, ell_m)
    try:  # a system of a few mean free paths has too few bins beyond l = 3 for a
        fit_free_a = fit_T0_a(ell, prof.T, prof.T_err, ell_m, float(theory.a_profile(run.alpha, d)))
    except ValueError as exc:
        fit_free_a = None
        summary["fit_free_a_unavailable"] = str(exc)
    X = float(np.sqrt(theory.a_profile(run.alpha, d)) * ell_m)
    summary["profile"] = {k: np.asarray(prof[k]).tolist() for k in
                          ("x", "n", "n_err", "T", "T_err", "T_x", "T_x_err", "T_y", "T_y_err",
                           "kappa_x", "kappa_x_err", "kappa_y", "kappa_y_err")}
    summary["profile"]["ell"] = ell.tolist()
    summary["profile"]["n_frames"] = int(prof.n_frames)
    # the blocking of the profile's errors (LayerAnalysis: blocks of 10 tau_int)
    summary["profile"].update(tau_int_frames=float(prof.tau_int), block_len=int(prof.block_len),
                              n_blocks=int(prof.n_blocks))
    summary["packing"], found = packing_check(prof, N, run.H, run.L, X, run.label())
    if found:
        summary["warnings"] = found
    summary["fit"] = fit
    if fit_free_a is not None:
        summary["fit_free_a"] = fit_free_a
    summary["theory"] = {
        "ell_m": ell_m, "ell_m_measured": ell_m_meas, "a": float(theory.a_profile(run.alpha, d)),
        "X": X, "N_f_over_Nd": float(theory.nf_over_Nd(X)),
        "T_E_over_T0": float(theory.te_over_t0(X)), "T_g_over_T0": float(theory.tg_over_t0(X))}
    summary["pdf_E_y"] = energy_y_pdf(Ey, fit["T0"], run.alpha, ell_m, N, stats_y,
                                      tau=stats_y["tau_int"])
    summary["cumulants"] = energy_cumulants(E, fit["T0"], run.alpha, ell_m, N, d, stats)
    summary["measured_over_theory"] = {
        "N_f_over_Nd": stats["N_f"] / (N * d), "N_f_over_Nd_err": stats["N_f_err"] / (N * d),
        "T_E_over_T0": stats["T_E"] / fit["T0"],
        "T_E_over_T0_err": abs(stats["T_E"] / fit["T0"]) * np.hypot(
            stats["T_E_err"] / stats["T_E"], fit["T0_err"] / fit["T0"]),
        "T_g_over_T0": stats["T_g"] / fit["T0"]}
    return summary


# ---------------------------------------------------------------------------
# 6. size scans

def fit_power_law(N, y, y_err) -> dict:
    """Weighted fit y = c N^beta in log-log (errors dy/y); returns beta, its error, chi2/dof."""
    N, y, y_err = (np.asarray(v, dtype=float) for v in (N, y, y_err))
    if len(N) < 2 or np.any(y <= 0) or np.any(y_err <= 0):
        raise ValueError("need >= 2 points with y > 0 and y_err > 0")
    X, Y, w = np.log(N), np.log(y), (y / y_err) ** 2
    A = np.vstack([np.ones_like(X), X]).T
    cov = np.linalg.inv(A.T @ (w[:, None] * A))
    c = cov @ (A.T @ (w * Y))
    chi2 = float(np.sum(w * (Y - A @ c) ** 2))
    dof = max(1, len(N) - 2)
    return {"beta": float(c[1]), "beta_err": float(np.sqrt(cov[1, 1])),
            "prefactor": float(np.exp(c[0])), "chi2_dof": chi2 / dof}
