"""Typed, validated parameter sets of the runs.

Every parameter is checked once, here, at the boundary: a bad value raises
:class:`ParameterError` naming the parameter, its value and the valid range
before any file is written or any LAMMPS process starts.  A validated
:class:`HomogeneousRun` is immutable; its :meth:`~HomogeneousRun.key` (a hash of
every parameter that changes the numbers, with the code version) names its run
directory, so a sweep reuses finished runs.

Units: LAMMPS ``lj`` with m = sigma = k_B = 1 (see ARCHITECTURE.md).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

METHODS = ("dsmc", "md-homogeneous")
THERMOSTATS = ("stochastic", "gaussian")


class ParameterError(ValueError):
    """A parameter is outside its valid range (the message names it, its value and the range)."""


def _fail(name: str, value, valid: str):
    raise ParameterError(f"{name}={value!r} is invalid: valid range is {valid}")


def _int(name, value, lo, hi=None):
    integral = isinstance(value, int) or (isinstance(value, float) and value.is_integer())
    if isinstance(value, bool) or not integral:
        _fail(name, value, f"an integer >= {lo}" + (f" and <= {hi}" if hi else ""))
    value = int(value)
    if value < lo or (hi is not None and value > hi):
        _fail(name, value, f"{lo} <= {name}" + (f" <= {hi}" if hi is not None else ""))
    return value


def _float(name, value, lo=None, hi=None, lo_open=True, hi_open=False):
    try:
        value = float(value)
    except (TypeError, ValueError):
        _fail(name, value, "a real number")
    bad = not math.isfinite(value)
    if lo is not None:
        bad |= value <= lo if lo_open else value < lo
    if hi is not None:
        bad |= value >= hi if hi_open else value > hi
    if bad:
        lb = "" if lo is None else f"{lo} {'<' if lo_open else '<='} "
        hb = "" if hi is None else f" {'<' if hi_open else '<='} {hi}"
        _fail(name, value, f"{lb}{name}{hb}")
    return value


@dataclass(frozen=True)
class HomogeneousRun:
    """One homogeneously driven gas (paper sec. III), by DSMC or by LAMMPS MD.

    Parameters
    ----------
    method : {"dsmc", "md-homogeneous"}
    N : int
        Number of particles, >= 2 (MD: >= 4).
    alpha : float
        Normal restitution coefficient, 0 < alpha < 1 (a steady state needs
        dissipation; the elastic limit is studied as alpha -> 1).
    thermostat : {"stochastic", "gaussian"}
    xi2 : float, optional
        White-noise strength xi0^2 (velocity^2/time), > 0; default: the value
        whose stationary temperature (paper, stochastic T_g) is 1.
    gamma : float, optional
        Anti-drag rate (1/time), > 0; default: the value giving T = 1
        (paper eq. temperaturegauss).
    d : {2, 3}
        Space dimension (MD: 2 only).
    density : float
        Number density n (sigma^-d), > 0 (MD: <= 0.3, a dilute gas).
    seed : int
        >= 1.
    collisions_per_particle : float
        Length of the production part of the run, in collisions per particle, > 0.
    equilibrate : float, optional
        Collisions per particle discarded at the start; default
        max(20, 2/(1 - alpha^2)) (a few energy relaxation times).
    sample_every : float
        Collisions per particle between samples of the energy, > 0 (default 0.5).
    np : int
        MPI ranks for LAMMPS; DSMC runs on 1.
    restart_every : float
        Collisions per particle between restart files (0: none; default: about
        20 files per run).
    overlap : float
        MD only: maximal overlap, in sigma, of a head-on collision at relative
        speed 4 sqrt(T) (sets the spring stiffness), 0 < overlap <= 0.05.
    steps_per_contact : float
        MD only: contact time over time step, >= 20 (default 35).
    """

    method: str
    N: int
    alpha: float
    thermostat: str
    seed: int
    collisions_per_particle: float
    xi2: Optional[float] = None
    gamma: Optional[float] = None
    d: int = 2
    density: float = 0.04
    equilibrate: Optional[float] = None
    sample_every: float = 0.5
    np: int = 1
    restart_every: Optional[float] = None
    overlap: float = 0.015
    steps_per_contact: float = 35.0

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        if self.method not in METHODS:
            _fail("method", self.method, " | ".join(METHODS))
        if self.thermostat not in THERMOSTATS:
            _fail("thermostat", self.thermostat, " | ".join(THERMOSTATS))
        md = self.method == "md-homogeneous"
        set_("N", _int("N", self.N, 4 if md else 2, 10_000_000))
        set_("alpha", _float("alpha", self.alpha, 0.0, 1.0, hi_open=True))
        set_("d", _int("d", self.d, 2, 3))
        if md and self.d != 2:
            _fail("d", self.d, "2 for md-homogeneous (the MD input is a 2D box)")
        set_("density", _float("density", self.density, 0.0, 0.3 if md else None))
        set_("seed", _int("seed", self.seed, 1, 2**31 - 1))
        set_("collisions_per_particle", _float("collisions_per_particle",
                                               self.collisions_per_particle, 0.0))
        set_("sample_every", _float("sample_every", self.sample_every, 0.0))
        if self.sample_every > self.collisions_per_particle / 20:
            _fail("sample_every", self.sample_every,
                  f"0 < sample_every <= collisions_per_particle/20 = {self.collisions_per_particle / 20:g}")
        set_("np", _int("np", self.np, 1, 100_000))
        if not md and self.np != 1:
            _fail("np", self.np, "1 for dsmc (run independent systems in parallel with `granfluct sweep`)")
        if self.thermostat == "stochastic":
            if self.gamma is not None:
                _fail("gamma", self.gamma, "unset for the stochastic thermostat (give xi2)")
            if self.xi2 is not None:
                set_("xi2", _float("xi2", self.xi2, 0.0))
        else:
            if self.xi2 is not None:
                _fail("xi2", self.xi2, "unset for the gaussian thermostat (give gamma)")
            if self.gamma is not None:
                set_("gamma", _float("gamma", self.gamma, 0.0))
        if self.equilibrate is not None:
            set_("equilibrate", _float("equilibrate", self.equilibrate, 0.0, lo_open=False))
        if self.restart_every is not None:
            set_("restart_every", _float("restart_every", self.restart_every, 0.0, lo_open=False))
        set_("overlap", _float("overlap", self.overlap, 0.0, 0.05))
        set_("steps_per_contact", _float("steps_per_contact", self.steps_per_contact, 20.0,
                                         lo_open=False))

    # -- derived quantities -------------------------------------------------
    @property
    def dof(self) -> int:
        """Degrees of freedom of the centre-of-mass-frame energy, (N - 1) d."""
        return (self.N - 1) * self.d

    @property
    def equilibrate_cpp(self) -> float:
        """Collisions per particle discarded as transient."""
        if self.equilibrate is not None:
            return self.equilibrate
        return max(20.0, 2.0 / (1.0 - self.alpha**2)) if self.alpha < 1 else 20.0

    @property
    def restart_every_cpp(self) -> float:
        if self.restart_every is not None:
            return self.restart_every
        return (self.equilibrate_cpp + self.collisions_per_particle) / 20.0

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    @property
    def template(self) -> str:
        """The LAMMPS input template (lammps_inputs/) of this run."""
        return "dsmc_homogeneous.in" if self.method == "dsmc" else "md_homogeneous.in"

    def key(self, code_version: str) -> str:
        """Hash of every parameter (and the code version): the run directory's name."""
        blob = json.dumps({"params": self.as_dict(), "code": code_version}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def label(self) -> str:
        th = f"xi2={self.xi2:g}" if self.xi2 is not None else (
            f"gamma={self.gamma:g}" if self.gamma is not None else "T=1")
        return (f"{self.method} d={self.d} N={self.N} alpha={self.alpha:g} "
                f"{self.thermostat} {th} seed={self.seed}")

    @classmethod
    def from_mapping(cls, data: dict) -> "HomogeneousRun":
        """Build from a dict (e.g. a TOML table); unknown keys are an error."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ParameterError(f"unknown parameter(s) {unknown}; valid: {sorted(names)}")
        missing = sorted(f.name for f in dataclasses.fields(cls)
                         if f.default is dataclasses.MISSING and f.name not in data)
        if missing:
            raise ParameterError(f"missing required parameter(s) {missing}")
        return cls(**data)


def load_toml(path: Path) -> dict:
    """Read a TOML file, with a clear error for a missing or malformed file."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"config={str(path)!r} is invalid: no such file")
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"config={str(path)!r} is not valid TOML: {exc}") from exc
