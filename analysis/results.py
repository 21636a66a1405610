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

Units: LAMMPS ``lj``, m = sigma = k_B = 1 (energies in units of the temperature scale of the
run: T = 1 by default for the homogeneous gas, the wall's T_ref for the vibrated gas).
Errors are blocked-jackknife errors with blocks of 10 tau_int (docs/theory.md §M).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping, Optional

import numpy as np

#: version of the layout of summary.json; raised when a key changes meaning or goes away
SCHEMA_VERSION = 1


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


def quantity(key: str, unit: str, doc: str, error: bool = True):
    """A field of a summary dataclass: the JSON ``key`` (its error under ``key + "_err"``
    when ``error``), the unit and the meaning (for docs/summary_schema.md)."""
    return field(default=None, metadata={"key": key, "unit": unit, "doc": doc, "error": error})


def _read(cls, data: Mapping) -> dict:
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


def entry(key: str, doc: str):
    """A field holding a JSON entry as it is (text, integer, mapping)."""
    return field(default=None, metadata={"key": key, "unit": None, "doc": doc, "error": False})


def nested(key: str, cls, doc: str):
    """A field holding a JSON object read as the dataclass ``cls``."""
    return field(default=None, metadata={"key": key, "unit": None, "doc": doc, "error": False,
                                     "nested": cls})


class _FromDict:
    @classmethod
    def from_dict(cls, data: Mapping):
        return cls(**_read(cls, data))


# ---------------------------------------------------------------------------
# the parts of a vibrated-gas summary

@dataclass(frozen=True)
class Profile(_FromDict):
    """Profiles across the gap (bins in x), averaged over the production's dump frames.

    Arrays of one value per bin; ``*_err`` the blocked-jackknife errors.
    """

    x: np.ndarray = entry("x", "bin centre (sigma)")
    ell: np.ndarray = entry("ell", "l scale at the bin centre, paper eq. lscale (1)")
    n: np.ndarray = entry("n", "number density (sigma^-2)")
    n_err: np.ndarray = entry("n_err", "its error")
    T: np.ndarray = entry("T", "granular temperature (energy)")
    T_err: np.ndarray = entry("T_err", "its error")
    T_x: np.ndarray = entry("T_x", "temperature of the x motion (energy)")
    T_y: np.ndarray = entry("T_y", "temperature of the y motion (energy)")
    n_frames: int = entry("n_frames", "dump frames averaged")

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, list):
                object.__setattr__(self, f.name, np.asarray(v, dtype=float))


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
    pdf_mid: Optional[dict] = entry("pdf_mid", "pdf of the energy per particle of the middle "
                                    "strip, with its theory (eps, density, err, theory)")

    __post_init__ = Profile.__post_init__


@dataclass(frozen=True)
class EnergyY(_FromDict):
    """Statistics of E_y, the energy of the motion parallel to the walls."""

    mean_E: Measurement = quantity("mean_E", "energy", "mean of E_y")
    N_f: Measurement = quantity("N_f", "1", "fluctuating degrees of freedom of E_y, "
                                "2 <E_y>^2 / Var E_y")
    T_E: Measurement = quantity("T_E", "energy", "Var E_y / <E_y>")


@dataclass(frozen=True)
class WallFit(_FromDict):
    """Fit of the temperature profile T(l) to the theory (docs/theory.md §V3)."""

    T0: Measurement = quantity("T0", "energy", "temperature at the driving wall (l = 0)")
    chi2_dof: float = quantity("chi2_dof", "1", "chi^2 per degree of freedom", error=False)
    bins_used: int = entry("bins_used", "bins entering the fit")


# ---------------------------------------------------------------------------
# the summaries

@dataclass(frozen=True)
class _Summary(_FromDict):
    kind: ClassVar[str] = ""
    schema_version: int = entry("schema_version", "version of this layout (SCHEMA_VERSION)")
    key: str = entry("key", "the run's cache key (hash of parameters and code)")
    params: dict = entry("params", "the validated parameters (workflow.schema)")
    derived: dict = entry("derived", "the run's plan: time step, sampling, lengths (run.json)")
    provenance: dict = entry("provenance", "versions, hashes and host of the first launch")
    theory: dict = entry("theory", "the theory's values for this run (docs/theory.md)")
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
                            "cumulative (homogeneous DSMC; EDMD)")
    cell_crossings: int = entry("cell_crossings", "cell crossings of fix edmd's cell lists, "
                                "cumulative (EDMD)")
    tc_elastic_collisions: int = entry("tc_elastic_collisions", "collisions the TC model made "
                                       "elastic, cumulative (EDMD)")
    energy_injected: float = quantity("energy_injected", "energy", "energy the thermostat "
                                      "(homogeneous) or the driving wall (vibrated) injected, "
                                      "cumulative", error=False)
    energy_dissipated: float = quantity("energy_dissipated", "energy", "energy the collisions "
                                        "dissipated, cumulative (DSMC; EDMD)", error=False)
    raw: Mapping[str, Any] = field(default=None, repr=False, compare=False)

    @classmethod
    def from_dict(cls, data: Mapping):
        return cls(raw=dict(data), **_read(cls, data))


@dataclass(frozen=True)
class HomogeneousSummary(_Summary):
    """Summary of a homogeneously driven gas (paper sec. III; methods dsmc, md-homogeneous,
    edmd-homogeneous)."""

    kind: ClassVar[str] = "homogeneous"
    var_E: Measurement = quantity("var_E", "energy^2", "Var E")
    a2: Measurement = quantity("a2", "1", "second Sonine coefficient, "
                               "d <c^4> / ((d + 2) <c^2>^2) - 1")
    skewness: Measurement = quantity("skewness", "1", "skewness of E")
    excess_kurtosis: Measurement = quantity("excess_kurtosis", "1", "excess kurtosis of E")
    T_expected: float = quantity("T_expected", "energy", "temperature the run was planned for",
                                 error=False)
    tau_int_collisions: float = quantity("tau_int_collisions", "collisions per particle",
                                         "tau_int in collisions per particle", error=False)
    n_eff: float = quantity("n_eff", "samples", "effective independent samples", error=False)
    kicks: int = entry("kicks", "white-noise kicks of every particle at once, cumulative "
                       "(EDMD)")
    majorant_violations: int = entry("majorant_violations", "DSMC candidates above their "
                                     "majorant (white noise; ARCHITECTURE.md)")


@dataclass(frozen=True)
class VibratedSummary(_Summary):
    """Summary of a gas between a driving and an elastic wall (paper sec. II; methods
    dsmc-vibrated, md-vibrated, edmd-vibrated)."""

    kind: ClassVar[str] = "vibrated"
    power_mean: float = quantity("power_mean", "energy/time", "mean power injected by the "
                                 "driving wall", error=False)
    wall_events: int = entry("wall_events", "impacts on the driving wall, cumulative")
    E_y: EnergyY = nested("E_y", EnergyY, "statistics of the energy of the y motion")
    fit: WallFit = nested("fit", WallFit, "fit of T(l) to the theory: T0")
    measured_over_theory: dict = entry("measured_over_theory", "N_f/(N d), T_E/T0, T_g/T0 "
                                       "with errors")
    cumulants: dict = entry("cumulants", "cumulants of E: measured, theory, ratio")
    profile: Profile = nested("profile", Profile, "profiles across the gap")
    strips: Strips = nested("strips", Strips, "strip numbers and energies")
    pdf_E_y: dict = entry("pdf_E_y", "pdf of E_y beside eq. charfunen")
    packing: dict = entry("packing", "the excluded-volume check (docs/theory.md §V6): watched "
                          "cell, Groemer's bound, most disks in one, fraction of frames beyond, "
                          "largest packing fraction of the profile, the theory's at the far wall")
    warnings: list = entry("warnings", "the run's warnings (absent: none), e.g. beyond close "
                           "packing")


SUMMARIES = {cls.kind: cls for cls in (HomogeneousSummary, VibratedSummary)}


def kind_of_method(method: str) -> str:
    """"vibrated" for the methods of the gas between walls, else "homogeneous"."""
    return "vibrated" if method.endswith("-vibrated") else "homogeneous"


def summary_from_dict(data: Mapping) -> _Summary:
    """The typed summary of a ``summary.json`` mapping.

    A summary without ``kind`` (written before schema version 1) takes the kind of its
    method.  SchemaError for an unknown kind or a later schema version.
    """
    kind = data.get("kind") or kind_of_method(str(data.get("params", {}).get("method", "")))
    if kind not in SUMMARIES:
        raise SchemaError(f"kind={kind!r} is not a summary kind ({', '.join(SUMMARIES)})")
    version = data.get("schema_version", SCHEMA_VERSION)
    if not isinstance(version, int) or version > SCHEMA_VERSION:
        raise SchemaError(f"schema_version={version!r} is newer than this granfluct's "
                          f"{SCHEMA_VERSION}: update granfluct")
    return SUMMARIES[kind].from_dict(dict(data, schema_version=version))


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

    def table(cls, prefix=""):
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
        lines += [f"## kind = \"{kind}\" (`{cls.__name__}`)", "", cls.__doc__.split("\n\n")[0]
                  .replace("\n", " "), "", "| key | unit | meaning |", "|---|---|---|"]
        lines += table(cls) + [""]
    return "\n".join(lines)


if __name__ == "__main__":
    print(schema_markdown(), end="")


# ---------------------------------------------------------------------------
# the time series

class Series(Mapping):
    """The time series of a run (``series.dat``): named columns of numpy arrays.

    ``series["E"]`` is a column; ``series.names`` the column names (the first is ``step``,
    the LAMMPS time step); ``series.time`` the time (step dt); ``series.production`` the
    boolean mask of the production rows (after the equilibration, up to the last step).

    Parameters
    ----------
    data : ndarray, shape (rows, columns)
        The rows, as :func:`analysis.homogeneous.load_series` reads them.
    names : sequence of str
        The column names (:func:`series_columns`).
    dt : float
        The time step (time units).
    production : ndarray of bool
        The production rows.
    """

    def __init__(self, data: np.ndarray, names, dt: float, production: np.ndarray):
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

    def __iter__(self):
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)

    @property
    def time(self) -> np.ndarray:
        """Time of each row (step dt)."""
        return self["step"] * self.dt

    def to_array(self) -> np.ndarray:
        """The rows as one 2D array (columns in the order of :attr:`names`)."""
        return self._data

    def __repr__(self) -> str:
        return (f"Series({len(self._data)} rows, {int(self.production.sum())} in production; "
                f"columns {', '.join(self.names)})")


def series_columns(template: str) -> tuple:
    """The column names of ``series.dat`` for a run of the LAMMPS input ``template``."""
    if template.endswith("_vibrated.in"):
        from .vibrated import EDMD_SERIES_COLUMNS, SERIES_COLUMNS
        return EDMD_SERIES_COLUMNS if template == "edmd_vibrated.in" else SERIES_COLUMNS
    from .homogeneous import DSMC_COLUMNS, EDMD_COLUMNS, MD_COLUMNS
    return {"dsmc_homogeneous.in": DSMC_COLUMNS,
            "edmd_homogeneous.in": EDMD_COLUMNS}.get(template, MD_COLUMNS)
