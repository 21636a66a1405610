"""Typed results of one run: what ``summary.json`` holds, with units and errors.

This module is the one definition of the summary's schema.  ``summary.json`` is a flat JSON
object (a value ``x`` with its error under ``x_err``) written by the runner from the
analysis (:func:`analysis.homogeneous.summarize_series`,
:func:`analysis.vibrated.summarize_run`); :func:`summary_from_dict` reads it back as
a :class:`HomogeneousSummary` or a :class:`VibratedSummary`, dataclasses whose fields carry
their JSON key, unit and meaning (``dataclasses.fields(cls)[i].metadata``).
``docs/summary_schema.md`` is generated from them (:func:`schema_markdown`; a test keeps it
current).  Every summary has a ``kind`` ("homogeneous" or "vibrated") and a
``schema_version`` (:data:`SCHEMA_VERSION`); a summary of a later schema version is refused.

Every field is typed but ``params``, the run's validated parameters as a mapping: their type
is :mod:`workflow.schema`'s, which analysis/ does not import (the figures and the report
read them by name, as the parameters' own names).

Units: LAMMPS ``lj``, m = sigma = k_B = 1 (energies in units of the temperature scale of the
run: T = 1 by default for the homogeneous gas, the wall's T_ref for the vibrated gas).
Errors are blocked-jackknife errors with blocks of 10 tau_int (docs/theory.md §M).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, ClassVar, Iterator, Mapping, Optional, Sequence

import numpy as np

#: version of the layout of summary.json; raised when a key changes meaning or goes away
SCHEMA_VERSION = 3


class SchemaError(ValueError):
    """A summary this version cannot read (another kind, a later schema version)."""


@dataclass(frozen=True)
class Measurement:
    """A measured value with its one-standard-error bar and its unit.

    ``error`` is NaN for a value without an error bar.  ``str()`` gives ``value ± error``
    with the error to two significant digits
    (:func:`analysis.formatting.format_measurement`).
    """

    value: float
    error: float
    unit: str

    def __str__(self) -> str:
        from .formatting import format_measurement

        unit = "" if self.unit == "1" else " " + self.unit
        return format_measurement(self.value, self.error) + unit

    def __float__(self) -> float:
        return float(self.value)


def quantity(key: str, unit: str, doc: str, error: bool = True) -> Any:
    """A field of a summary dataclass: the JSON ``key`` (its error under ``key + "_err"``
    when ``error``), the unit and the meaning (for docs/summary_schema.md)."""
    return field(default=None, metadata={"key": key, "unit": unit, "doc": doc, "error": error})


def _read(cls: type, data: Mapping[str, Any]) -> dict[str, Any]:
    """The constructor arguments of the dataclass ``cls`` from the flat mapping ``data``."""
    args = {}
    for f in dataclasses.fields(cls):
        meta = f.metadata
        if not meta:
            continue
        key = meta["key"]
        if "nested" in meta:
            sub = data.get(key)
            args[f.name] = None if sub is None else meta["nested"].from_dict(sub)
        elif meta["unit"] is None:  # a plain entry (text, mapping, integer)
            args[f.name] = data.get(key)
        elif meta["error"]:
            value, err = data.get(key), data.get(key + "_err")
            args[f.name] = (None if value is None else Measurement(
                float(value), float("nan") if err is None else float(err), meta["unit"]))
        else:
            value = data.get(key)
            args[f.name] = None if value is None else float(value)
    return args


def entry(key: str, doc: str) -> Any:
    """A field holding a JSON entry as it is (text, integer, mapping)."""
    return field(default=None, metadata={"key": key, "unit": None, "doc": doc, "error": False})


def nested(key: str, cls: type, doc: str) -> Any:
    """A field holding a JSON object read as the dataclass ``cls``."""
    return field(default=None, metadata={"key": key, "unit": None, "doc": doc, "error": False,
                                     "nested": cls})


class _FromDict:
    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Any:
        return cls(**_read(cls, data))


def _arrays(obj: Any) -> None:
    """The list fields of the frozen dataclass ``obj`` as float arrays (JSON holds lists)."""
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, list):
            object.__setattr__(obj, f.name, np.asarray(v, dtype=float))


# ---------------------------------------------------------------------------
# the parts of a vibrated-gas summary

@dataclass(frozen=True)
class Profile(_FromDict):
    """Profiles across the gap (bins in x), averaged over the production's frames (strips.dat).

    Arrays of one value per bin; ``*_err`` the blocked-jackknife errors.
    """

    x: np.ndarray = entry("x", "bin centre (sigma)")
    ell: np.ndarray = entry("ell", "l scale at the bin centre, paper eq. lscale (1)")
    n: np.ndarray = entry("n", "number density (sigma^-2)")
    n_err: np.ndarray = entry("n_err", "its error")
    T: np.ndarray = entry("T", "granular temperature (energy)")
    T_err: np.ndarray = entry("T_err", "its error")
    T_x: np.ndarray = entry("T_x", "temperature of the x motion (energy)")
    T_x_err: np.ndarray = entry("T_x_err", "its error")
    T_y: np.ndarray = entry("T_y", "temperature of the y motion (energy)")
    T_y_err: np.ndarray = entry("T_y_err", "its error")
    kappa_x: np.ndarray = entry("kappa_x", "excess kurtosis of v_x (1)")
    kappa_x_err: np.ndarray = entry("kappa_x_err", "its error")
    kappa_y: np.ndarray = entry("kappa_y", "excess kurtosis of v_y (1)")
    kappa_y_err: np.ndarray = entry("kappa_y_err", "its error")
    n_frames: int = entry("n_frames", "frames averaged (strips.dat)")
    tau_int_frames: float = entry("tau_int_frames", "tau_int of the per-frame sums (frames)")
    block_len: int = entry("block_len", "frames per jackknife block (10 tau_int)")
    n_blocks: int = entry("n_blocks", "jackknife blocks")

    def __post_init__(self) -> None:
        _arrays(self)


@dataclass(frozen=True)
class StripPdf(_FromDict):
    """pdf of the energy per particle of the paper's strip at x = H/2 against eq.
    (pdfstripe2) (Fig. localenergypdf)."""

    x: float = entry("x", "strip centre (sigma)")
    dx: float = entry("dx", "strip width (sigma)")
    eps: np.ndarray = entry("eps", "energy per particle of the strip, bin centres (energy)")
    density: np.ndarray = entry("density", "pdf at eps (1/energy)")
    err: np.ndarray = entry("err", "its error")
    theory: np.ndarray = entry("theory", "eq. (pdfstripe2) at eps (1/energy)")
    empty_fraction: float = entry("empty_fraction", "fraction of samples with the strip empty")
    empty_theory: float = entry("empty_theory", "its theory, Poisson at mean_N")
    mean_N: float = entry("mean_N", "mean number of particles in the strip")
    T: float = entry("T", "temperature at x = H/2 (energy)")

    def __post_init__(self) -> None:
        _arrays(self)


@dataclass(frozen=True)
class Strips(_FromDict):
    """Strips parallel to the walls: particle numbers and their fluctuations (Fig.
    effectivedensity)."""

    x: np.ndarray = entry("x", "strip centre (sigma)")
    dx: float = entry("dx", "strip width (sigma)")
    mean_N: np.ndarray = entry("mean_N", "mean number of particles in the strip")
    n_f_over_n: np.ndarray = entry("n_f_over_n", "N_f of the strip energy over its mean "
                                   "particle number (1)")
    n_f_over_n_err: np.ndarray = entry("n_f_over_n_err", "its error")
    pdf_mid: Optional[StripPdf] = nested("pdf_mid", StripPdf, "pdf of the energy per particle "
                                         "of the paper's strip at x = H/2")

    def __post_init__(self) -> None:
        _arrays(self)


@dataclass(frozen=True)
class EnergyY(_FromDict):
    """Statistics of E_y, the energy of the motion parallel to the walls."""

    mean_E: Measurement = quantity("mean_E", "energy", "mean of E_y")
    N_f: Measurement = quantity("N_f", "1", "fluctuating degrees of freedom of E_y, "
                                "2 <E_y>^2 / Var E_y")
    T_E: Measurement = quantity("T_E", "energy", "Var E_y / <E_y>")


@dataclass(frozen=True)
class WallFit(_FromDict):
    """Fit of the temperature profile T(l) to the theory at a(alpha) (docs/theory.md §V3)."""

    T0: Measurement = quantity("T0", "energy", "temperature at the driving wall (l = 0)")
    chi2_dof: float = quantity("chi2_dof", "1", "chi^2 per degree of freedom", error=False)
    bins_used: int = entry("bins_used", "bins entering the fit")
    ell_min: float = quantity("ell_min", "1", "smallest l of the bins fitted", error=False)
    rms_relative_deviation: float = quantity("rms_relative_deviation", "1", "rms of T(l)/theory "
                                             "- 1 over the bins fitted", error=False)


@dataclass(frozen=True)
class FreeFit(_FromDict):
    """Fit of T(l) with a free: T0 and a (docs/theory.md §V3)."""

    T0: Measurement = quantity("T0", "energy", "temperature at the driving wall (l = 0)")
    a: Measurement = quantity("a", "1", "the profile's a, against a(alpha)")
    chi2_dof: float = quantity("chi2_dof", "1", "chi^2 per degree of freedom", error=False)
    bins_used: int = entry("bins_used", "bins entering the fit")
    ell_min: float = quantity("ell_min", "1", "smallest l of the bins fitted", error=False)


@dataclass(frozen=True)
class VibratedTheory(_FromDict):
    """The theory's values for a run of the gas between walls (docs/theory.md §V)."""

    ell_m: float = quantity("ell_m", "1", "l at the elastic wall, N/(L rho) in l units "
                            "(eq. lscale)", error=False)
    ell_m_measured: float = quantity("ell_m_measured", "1", "l at the elastic wall from the "
                                     "measured density profile", error=False)
    a: float = quantity("a", "1", "a(alpha) of the temperature profile", error=False)
    X: float = quantity("X", "1", "sqrt(a) l_m", error=False)
    N_f_over_Nd: float = quantity("N_f_over_Nd", "1", "N_f/(N d), uncorrelated theory",
                                  error=False)
    T_E_over_T0: float = quantity("T_E_over_T0", "1", "T_E/T0, uncorrelated theory",
                                  error=False)
    T_g_over_T0: float = quantity("T_g_over_T0", "1", "T_g/T0", error=False)


@dataclass(frozen=True)
class Ratios(_FromDict):
    """Measured values over the fitted wall temperature, and N_f over N d."""

    N_f_over_Nd: Measurement = quantity("N_f_over_Nd", "1", "N_f/(N d)")
    T_E_over_T0: Measurement = quantity("T_E_over_T0", "1", "T_E over the fitted T0")
    T_g_over_T0: float = quantity("T_g_over_T0", "1", "T_g over the fitted T0", error=False)


@dataclass(frozen=True)
class Cumulants:
    """Cumulants <E^p>_c of the total energy, p = 1, 2, 3: measured (with errors where
    estimated), theory (docs/theory.md §C1) and their ratio."""

    measured: dict[int, Measurement]
    theory: dict[int, float]
    ratio: dict[int, float]

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Cumulants":
        m = data["measured"]
        measured = {int(p): Measurement(float(v), float(m.get(f"{p}_err", float("nan"))), "")
                    for p, v in m.items() if not p.endswith("_err")}
        return cls(measured, {int(p): float(v) for p, v in data["theory"].items()},
                   {int(p): float(v) for p, v in data["ratio"].items()})


@dataclass(frozen=True)
class EnergyPdf(_FromDict):
    """pdf of E_y beside the inverse transform of eq. (charfunen) and two chi^2 laws, in units
    of the fitted T0 (Fig. figenpdf)."""

    T0: float = quantity("T0", "energy", "the fitted T0 the energies are divided by",
                         error=False)
    E_over_T0: np.ndarray = entry("E_over_T0", "bin centres E_y/T0")
    density_T0: np.ndarray = entry("density_T0", "pdf of E_y/T0")
    err_T0: np.ndarray = entry("err_T0", "its error")
    charfun_T0: np.ndarray = entry("charfun_T0", "eq. (charfunen) at E_over_T0")
    gamma_Tg_T0: np.ndarray = entry("gamma_Tg_T0", "chi^2 law with T_g and N")
    gamma_same_moments_T0: np.ndarray = entry("gamma_same_moments_T0", "chi^2 law of the same "
                                              "mean and variance")
    units: str = entry("units", "what the arrays are in")

    def __post_init__(self) -> None:
        _arrays(self)


@dataclass(frozen=True)
class Packing(_FromDict):
    """The excluded-volume check (docs/theory.md §V6)."""

    cell_dx: float = quantity("cell_dx", "sigma", "side of the watched cell along x",
                              error=False)
    cell_dy: float = quantity("cell_dy", "sigma", "side of the watched cell along y",
                              error=False)
    bound: int = entry("bound", "Groemer's bound: most disks a cell can hold")
    max_count: int = entry("max_count", "most disks seen in one cell")
    frames_beyond: float = quantity("frames_beyond", "1", "fraction of frames beyond the bound",
                                    error=False)
    phi_max_profile: float = quantity("phi_max_profile", "1", "largest packing fraction of the "
                                      "density profile", error=False)
    phi_far_wall_theory: float = quantity("phi_far_wall_theory", "1", "the theory's packing "
                                          "fraction at the elastic wall", error=False)


@dataclass(frozen=True)
class HomogeneousTheory(_FromDict):
    """The theory's values for a homogeneously driven run (docs/theory.md §H); ``finiteN``
    values carry the centre-of-mass factor N/(N-1); ``printed`` ones the paper's formula as
    printed (docs/theory.md §C)."""

    a2: float = quantity("a2", "1", "a2 of the thermostat (van Noije-Ernst)", error=False)
    a2_printed: Optional[float] = quantity("a2_printed", "1", "a2 as the paper prints it "
                                           "(Gaussian thermostat)", error=False)
    sigma_E2_uncorrelated: float = quantity("sigma_E2_uncorrelated", "1", "eq. (sigmauncorr)",
                                            error=False)
    sigma_E2_uncorrelated_finiteN: float = quantity("sigma_E2_uncorrelated_finiteN", "1",
                                                    "the same x N/(N-1)", error=False)
    sigma_E2_brey: Optional[float] = quantity("sigma_E2_brey", "1", "eq. (sigmaegauss), "
                                              "Gaussian thermostat", error=False)
    sigma_E2_brey_finiteN: Optional[float] = quantity("sigma_E2_brey_finiteN", "1",
                                                      "the same x N/(N-1)", error=False)
    sigma_E2_brey_printed: Optional[float] = quantity("sigma_E2_brey_printed", "1",
                                                      "eq. (sigmaegauss) with a2 as printed",
                                                      error=False)
    sigma_E2_brey_printed_finiteN: Optional[float] = quantity(
        "sigma_E2_brey_printed_finiteN", "1", "the same x N/(N-1)", error=False)


@dataclass(frozen=True)
class Provenance(_FromDict):
    """Where and with what the run was made (its first launch; workflow.provenance)."""

    granfluct_version: str = entry("granfluct_version", "granfluct's version")
    git_commit: Optional[str] = entry("git_commit", "the source tree's commit (None outside git)")
    lammps_version: str = entry("lammps_version", "LAMMPS's version")
    plugin_sha256: str = entry("plugin_sha256", "SHA-256 of the plugin binary")
    mpi_ranks: int = entry("mpi_ranks", "MPI ranks of the first launch")
    host: str = entry("host", "the machine")
    python: str = entry("python", "Python's version")
    numpy: str = entry("numpy", "numpy's version")
    scipy: str = entry("scipy", "scipy's version")


@dataclass(frozen=True)
class Derived(_FromDict):
    """The derived quantities of a run's plan (``derived`` of run.json and summary.json, made
    by :func:`workflow.plan.make_plan`): times in time units, steps in the method's steps of
    ``dt``.  Fields of another method are None.  :meth:`from_dict` refuses a key it does not
    know (nothing is dropped on the way back to JSON); :meth:`as_dict` is the JSON."""

    template: str = entry("template", "the LAMMPS input (lammps_inputs/)")
    dt: float = quantity("dt", "time", "the step (homogeneous DSMC: its sample interval)",
                         error=False)
    sample_dt: float = quantity("sample_dt", "time", "interval between samples", error=False)
    collision_frequency: float = quantity("collision_frequency", "1/time", "collisions per "
                                          "particle and unit time at the planned temperature",
                                          error=False)
    steps_per_mean_free_time: float = quantity(
        "steps_per_mean_free_time", "steps", "LAMMPS steps per mean free time",
        error=False)
    equilibrate_steps: int = entry("equilibrate_steps", "steps before the production")
    last_step: int = entry("last_step", "the run's last step (extensions included)")
    T_expected: Optional[float] = quantity("T_expected", "energy", "temperature the "
                                           "homogeneous run is planned for", error=False)
    thermostat_parameter: Optional[float] = quantity("thermostat_parameter", "", "xi0^2 or "
                                                     "gamma of the thermostat", error=False)
    T_ref: Optional[float] = quantity("T_ref", "energy", "the driving wall's temperature scale",
                                      error=False)
    L: Optional[float] = quantity("L", "sigma", "box side along the walls", error=False)
    mean_free_path: Optional[float] = quantity("mean_free_path", "sigma", "at the mean density",
                                               error=False)
    dump_dt: Optional[float] = quantity("dump_dt", "time", "interval between frames (the "
                                        "strips' sums, strips.dat)", error=False)
    snapshot_dt: Optional[float] = quantity("snapshot_dt", "time", "interval between "
                                            "snapshots of every disk (0: none)", error=False)
    frame_bins: Optional[int] = entry("frame_bins", "strips of the frames (and the profile)")
    frame_modes: Optional[int] = entry("frame_modes", "transverse modes of the frames")
    restitution_realised: Optional[float] = quantity("restitution_realised", "1", "restitution "
                                                     "of the soft contact, measured", error=False)
    production_extended: Optional[float] = quantity(
        "production_extended", "mean free times", "the production after the "
        "runner's extensions", error=False)
    cells: Optional[object] = entry("cells", "fix dsmc's cells argument (NX or \"NX NY\")")
    cell_shape: Optional[str] = entry("cell_shape", "slab or grid")
    cells_x: Optional[int] = entry("cells_x", "DSMC cells along x")
    cells_y: Optional[int] = entry("cells_y", "DSMC cells along y")
    cell_dx: Optional[float] = quantity("cell_dx", "sigma", "DSMC cell side along x",
                                        error=False)
    cell_dy: Optional[float] = quantity("cell_dy", "sigma", "DSMC cell side along y",
                                        error=False)
    atoms_per_cell: Optional[float] = quantity("atoms_per_cell", "1", "N over the cells",
                                               error=False)
    kn: Optional[float] = quantity("kn", "energy/sigma^2", "soft contact stiffness", error=False)
    t_contact: Optional[float] = quantity("t_contact", "time", "soft contact duration",
                                          error=False)
    v_ref: Optional[float] = quantity("v_ref", "sigma/time", "velocity the contact is "
                                      "calibrated at", error=False)
    thermostat_every: Optional[int] = entry("thermostat_every", "MD steps between thermostat "
                                            "applications")
    cells_override: Optional[dict[str, Any]] = entry("cells_override", "fix dsmc's cells set by "
                                                     "granfluct study vibrated-runs, not the "
                                                     "parameters'")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Derived":
        known = {f.metadata["key"] for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise SchemaError(f"derived holds unknown key(s) {unknown}")
        derived: Derived = cls(**_read(cls, data))
        return derived

    def as_dict(self) -> dict[str, Any]:
        """The JSON object: every field that is set, under its key."""
        return {f.metadata["key"]: getattr(self, f.name) for f in dataclasses.fields(self)
                if getattr(self, f.name) is not None}


# ---------------------------------------------------------------------------
# the summaries

@dataclass(frozen=True)
class Summary(_FromDict):
    """What every summary holds (the base of :class:`HomogeneousSummary` and
    :class:`VibratedSummary`)."""

    kind: ClassVar[str] = ""
    schema_version: int = entry("schema_version", "version of this layout (SCHEMA_VERSION)")
    key: str = entry("key", "the run's cache key (hash of parameters and code)")
    params: dict[str, Any] = entry("params", "the validated parameters (workflow.schema)")
    derived: Derived = nested("derived", Derived, "the run's plan: time step, sampling, lengths "
                           "(run.json)")
    provenance: Provenance = nested("provenance", Provenance, "versions, hashes and host of "
                                    "the first launch")
    wall_seconds: float = quantity("wall_seconds", "s", "wall time of every LAMMPS launch",
                                   error=False)
    launches: int = entry("launches", "LAMMPS launches (1 + resumes and extensions)")
    n_samples: int = entry("n_samples", "rows of the production series")
    mean_E: Measurement = quantity("mean_E", "energy", "mean total kinetic energy <E>")
    sigma_E2: Measurement = quantity("sigma_E2", "1", "N Var E / <E>^2 (homogeneous: in the "
                                     "centre-of-mass frame)")
    N_f: Measurement = quantity("N_f", "1", "fluctuating degrees of freedom, 2 <E>^2 / Var E")
    T_E: Measurement = quantity("T_E", "energy", "energy temperature Var E / <E>")
    T_g: Measurement = quantity("T_g", "energy", "granular temperature 2 <E> / dof (homogeneous: dof = (N - 1) d)")
    tau_int: float = quantity("tau_int", "samples", "integrated autocorrelation time of E",
                              error=False)
    tau_int_time: float = quantity("tau_int_time", "time", "tau_int in time units",
                                   error=False)
    collisions: int = entry("collisions", "pair collisions since the start of the run, "
                            "cumulative (DSMC; EDMD)")
    production_collisions_per_particle: float = quantity(
        "production_collisions_per_particle", "collisions per particle", "pair collisions "
        "per particle the production counted, 2 (C_last - C_first)/N, beside the "
        "production asked, a duration in mean free times at the planned collision rate "
        "(DSMC; EDMD)", error=False)
    cell_crossings: int = entry("cell_crossings", "cell crossings of fix edmd's cell lists, "
                                "cumulative (EDMD)")
    tc_elastic_collisions: int = entry("tc_elastic_collisions", "collisions the TC model made "
                                       "elastic, cumulative (EDMD)")
    energy_injected: float = quantity("energy_injected", "energy", "energy the thermostat "
                                      "(homogeneous) or the driving wall (vibrated) injected, "
                                      "cumulative", error=False)
    energy_dissipated: float = quantity("energy_dissipated", "energy", "energy the collisions "
                                        "dissipated, cumulative (DSMC; EDMD)", error=False)
    raw: Optional[Mapping[str, Any]] = field(default=None, repr=False, compare=False)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Any:
        return cls(raw=dict(data), **_read(cls, data))


@dataclass(frozen=True)
class HomogeneousSummary(Summary):
    """Summary of a homogeneously driven gas (paper sec. III; methods dsmc, md-homogeneous,
    edmd-homogeneous)."""

    kind: ClassVar[str] = "homogeneous"
    theory: HomogeneousTheory = nested("theory", HomogeneousTheory, "the theory's values for "
                                       "this run (docs/theory.md §H)")
    var_E: Measurement = quantity("var_E", "energy^2", "Var E")
    a2: Measurement = quantity("a2", "1", "second Sonine coefficient, "
                               "d <c^4> / ((d + 2) <c^2>^2) - 1")
    skewness: Measurement = quantity("skewness", "1", "skewness of E")
    excess_kurtosis: Measurement = quantity("excess_kurtosis", "1", "excess kurtosis of E")
    T_expected: float = quantity("T_expected", "energy", "temperature the run was planned for",
                                 error=False)
    tau_int_mean_free_times: float = quantity("tau_int_mean_free_times", "mean free times",
                                              "tau_int in mean free times 1/nu at the planned "
                                              "temperature", error=False)
    n_eff: float = quantity("n_eff", "samples", "effective independent samples", error=False)
    kicks: int = entry("kicks", "white-noise kicks of every particle at once, cumulative "
                       "(EDMD)")
    candidates: int = entry("candidates", "DSMC candidate pairs, cumulative")
    majorant_violations: int = entry("majorant_violations", "DSMC candidates above their "
                                     "majorant (white noise; ARCHITECTURE.md)")


@dataclass(frozen=True)
class VibratedSummary(Summary):
    """Summary of a gas between a driving and an elastic wall (paper sec. II; methods
    dsmc-vibrated, md-vibrated, edmd-vibrated)."""

    kind: ClassVar[str] = "vibrated"
    theory: VibratedTheory = nested("theory", VibratedTheory, "the theory's values for this "
                                    "run (docs/theory.md §V)")
    power_mean: float = quantity("power_mean", "energy/time", "mean power injected by the "
                                 "driving wall", error=False)
    wall_collisions: int = entry("wall_collisions", "impacts on the driving wall, cumulative")
    E_y: EnergyY = nested("E_y", EnergyY, "statistics of the energy of the y motion")
    fit: WallFit = nested("fit", WallFit, "fit of T(l) to the theory: T0")
    fit_free_a: Optional[FreeFit] = nested("fit_free_a", FreeFit, "fit of T(l) with a free "
                                           "(absent when too few bins)")
    measured_over_theory: Ratios = nested("measured_over_theory", Ratios, "N_f/(N d), T_E/T0, "
                                          "T_g/T0")
    cumulants: Cumulants = nested("cumulants", Cumulants, "cumulants of E: measured, theory, "
                                  "ratio")
    profile: Profile = nested("profile", Profile, "profiles across the gap")
    strips: Strips = nested("strips", Strips, "strip numbers and energies")
    pdf_E_y: EnergyPdf = nested("pdf_E_y", EnergyPdf, "pdf of E_y beside eq. charfunen")
    packing: Packing = nested("packing", Packing, "the excluded-volume check (docs/theory.md "
                              "§V6)")
    warnings: Optional[list[str]] = entry("warnings", "the run's warnings (absent: none), e.g. "
                                          "beyond close packing")


SUMMARIES = {cls.kind: cls for cls in (HomogeneousSummary, VibratedSummary)}


def kind_of_method(method: str) -> str:
    """"vibrated" for the methods of the gas between walls, else "homogeneous"."""
    return "vibrated" if method.endswith("-vibrated") else "homogeneous"


def summary_from_dict(data: Mapping[str, Any]) -> Summary:
    """The typed summary of a ``summary.json`` mapping.

    SchemaError for a missing or unknown kind, or another schema version (an older one is
    recomputed from the stored data by the next ``granfluct run``, ``sweep`` or
    ``reproduce`` of the run).
    """
    kind = data.get("kind")
    if kind not in SUMMARIES:
        raise SchemaError(f"kind={kind!r} is not a summary kind ({', '.join(SUMMARIES)})")
    version = data.get("schema_version", SCHEMA_VERSION)
    if not isinstance(version, int) or version > SCHEMA_VERSION:
        raise SchemaError(f"schema_version={version!r} is newer than this granfluct's "
                          f"{SCHEMA_VERSION}: update granfluct")
    if version < SCHEMA_VERSION:
        raise SchemaError(f"schema_version={version!r} is older than this granfluct's "
                          f"{SCHEMA_VERSION}: granfluct run (or sweep, reproduce) with the "
                          "run's parameters recomputes it from the stored data")
    summary: Summary = SUMMARIES[kind].from_dict(dict(data, schema_version=version))
    return summary


def schema_markdown() -> str:
    """docs/summary_schema.md: every key of summary.json, by kind, with unit and meaning."""
    lines = ["# summary.json", "",
             "Generated from `analysis.results` (`python -m analysis.results"
             " > docs/summary_schema.md`); do not edit by hand.", "",
             f"Schema version {SCHEMA_VERSION}.  A value `x` with an error bar has its one-"
             "standard-error blocked-jackknife error under `x_err`.  Units: lj, "
             "m = sigma = k_B = 1.  Read it in Python with `granfluct.open_run(path).summary`.",
             "", "Every summary also has `kind`, `schema_version`, `integrity` (digest and data "
             "fingerprints, workflow.rundir), `analysis_code_hash`; keys beyond these lists are "
             "diagnostics kept in `summary.raw`.", ""]

    def table(cls: type, prefix: str = "") -> list[str]:
        rows = []
        for f in dataclasses.fields(cls):
            m = f.metadata
            if not m:
                continue
            name = prefix + m["key"]
            if "nested" in m:
                rows.append(f"| `{name}` | object | {m['doc']} |")
                rows += table(m["nested"], prefix=name + ".")
                continue
            unit = m["unit"] if m["unit"] is not None else ""
            err = f" (error: `{m['key']}_err`)" if m["error"] else ""
            rows.append(f"| `{name}` | {unit} | {m['doc']}{err} |")
        return rows

    for kind, cls in SUMMARIES.items():
        doc = (cls.__doc__ or "").split("\n\n")[0].replace("\n", " ")
        lines += [f"## kind = \"{kind}\" (`{cls.__name__}`)", "", doc, "",
                  "| key | unit | meaning |", "|---|---|---|"]
        lines += table(cls) + [""]
    return "\n".join(lines)


if __name__ == "__main__":
    print(schema_markdown(), end="")


# ---------------------------------------------------------------------------
# the time series

class Series(Mapping[str, np.ndarray]):
    """The time series of a run (``series.dat``): named columns of numpy arrays.

    ``series["E"]`` is a column; ``series.names`` the column names (the first is ``step``,
    the LAMMPS time step); ``series.time`` the time (step dt); ``series.production`` the
    boolean mask of the production rows (after the equilibration, up to the last step).

    Parameters
    ----------
    data : ndarray, shape (rows, columns)
        The rows, as :func:`analysis.homogeneous.load_series` reads them.
    names : sequence of str
        The column names (:func:`analysis.seriesfile.columns`).
    dt : float
        The time step (time units).
    production : ndarray of bool
        The production rows.
    """

    def __init__(self, data: np.ndarray, names: Sequence[str], dt: float,
                 production: np.ndarray) -> None:
        if data.shape[1] != len(names):
            raise SchemaError(f"the series has {data.shape[1]} columns, its template "
                              f"{len(names)} ({', '.join(names)})")
        self.names = tuple(names)
        self._data = data
        self.dt = float(dt)
        self.production = np.asarray(production, dtype=bool)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._data[:, self.names.index(name)]
        except ValueError:
            raise KeyError(f"{name!r} is not a column ({', '.join(self.names)})") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)

    @property
    def time(self) -> np.ndarray:
        """Time of each row (step dt)."""
        time: np.ndarray = self["step"] * self.dt
        return time

    def to_array(self) -> np.ndarray:
        """The rows as one 2D array (columns in the order of :attr:`names`)."""
        return self._data

    def __repr__(self) -> str:
        return (f"Series({len(self._data)} rows, {int(self.production.sum())} in production; "
                f"columns {', '.join(self.names)})")
