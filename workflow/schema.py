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


def _validate_run_control(run, set_) -> None:
    """Checks shared by every kind of run: equilibration, restarts, the MD contact model."""
    if run.equilibrate is not None:
        set_("equilibrate", _float("equilibrate", run.equilibrate, 0.0, lo_open=False))
    if run.restart_every is not None:
        set_("restart_every", _float("restart_every", run.restart_every, 0.0, lo_open=False))
    set_("overlap", _float("overlap", run.overlap, 0.0, 0.05))
    set_("steps_per_contact", _float("steps_per_contact", run.steps_per_contact, 20.0,
                                     lo_open=False))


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
        _validate_run_control(self, set_)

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


WALLS = ("thermal", "sawtooth", "sine")
VIBRATED_METHODS = ("md-vibrated", "dsmc-vibrated")


@dataclass(frozen=True)
class VibratedRun:
    """A 2D gas between a driving wall (x = 0) and an elastic wall (x = H), paper sec. II.

    Parameters
    ----------
    method : {"md-vibrated", "dsmc-vibrated"}
    N : int
        Number of disks (diameter 1, mass 1), >= 10.
    H : float
        Distance between the walls (sigma), > 2.
    density : float
        Mean number density rho = N/(L H) (sigma^-2), 0 < rho <= 0.3; sets the width L.
    alpha : float
        Disk-disk restitution, 0 < alpha < 1.
    wall : {"thermal", "sawtooth", "sine"}
        Driving wall (fix wall/vibrating): a thermal wall at T0, a sawtooth wall of speed V,
        or a sine wall of amplitude A and angular frequency omega.
    T0, V, A, omega : float
        Wall parameters (T0 for thermal, default 1; V for sawtooth; A and omega for sine).
    alpha_w : float
        Restitution of the moving wall (sawtooth, sine), 0 < alpha_w <= 1.
    seed : int
        >= 1.
    collisions_per_particle : float
        Production length, in collisions per particle at the mean density and the wall's
        temperature scale T_ref (T0, V^2 or (A omega)^2).
    equilibrate : float, optional
        Discarded collisions per particle; default max(5/(1-alpha^2), 2 (H/lambda)^2),
        lambda the mean free path at the mean density (the heat-diffusion time across H).
    sample_every : float
        Collisions per particle between samples of E, E_x, E_y and the injected power.
    dump_every : float
        Collisions per particle between dumps (positions and velocities) for the profiles.
    np : int
        MPI ranks for LAMMPS (MD); DSMC runs on 1.
    dsmc_step : float
        DSMC time step in mean free times (at the mean density and T_ref), 0 < . <= 0.5.
    cell_width : float
        DSMC cell width in mean free paths at the mean density, 0 < . <= 1/3.
    enskog : bool
        DSMC: multiply the collision rate by the contact value chi(n) of the cell density.
    overlap, steps_per_contact : float
        MD contact model, as for HomogeneousRun.
    restart_every : float, optional
        Collisions per particle between restart files (default: about 20 per run).
    """

    method: str
    N: int
    H: float
    alpha: float
    wall: str
    seed: int
    collisions_per_particle: float
    density: float = 0.05
    T0: float = 1.0
    V: Optional[float] = None
    A: Optional[float] = None
    omega: Optional[float] = None
    alpha_w: float = 1.0
    equilibrate: Optional[float] = None
    sample_every: float = 0.1
    dump_every: float = 2.0
    np: int = 1
    dsmc_step: float = 0.05
    cell_width: float = 0.1
    enskog: bool = False
    overlap: float = 0.015
    steps_per_contact: float = 35.0
    restart_every: Optional[float] = None

    d = 2

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        if self.method not in VIBRATED_METHODS:
            _fail("method", self.method, " | ".join(VIBRATED_METHODS))
        if self.wall not in WALLS:
            _fail("wall", self.wall, " | ".join(WALLS))
        set_("N", _int("N", self.N, 10, 10_000_000))
        set_("H", _float("H", self.H, 2.0))
        set_("density", _float("density", self.density, 0.0, 0.3))
        set_("alpha", _float("alpha", self.alpha, 0.0, 1.0, hi_open=True))
        set_("alpha_w", _float("alpha_w", self.alpha_w, 0.0, 1.0))
        set_("seed", _int("seed", self.seed, 1, 2**31 - 1))
        set_("T0", _float("T0", self.T0, 0.0))
        if self.wall == "sawtooth":
            if self.V is None:
                _fail("V", None, "V > 0 (required for the sawtooth wall)")
            set_("V", _float("V", self.V, 0.0))
        elif self.V is not None:
            _fail("V", self.V, "unset unless wall = sawtooth")
        if self.wall == "sine":
            if self.A is None or self.omega is None:
                _fail("A" if self.A is None else "omega", None,
                      "A > 0 and omega > 0 (required for the sine wall)")
            set_("A", _float("A", self.A, 0.0))
            set_("omega", _float("omega", self.omega, 0.0))
        elif self.A is not None or self.omega is not None:
            _fail("A" if self.A is not None else "omega", self.A if self.A is not None else self.omega,
                  "unset unless wall = sine")
        for name in ("collisions_per_particle", "sample_every", "dump_every"):
            set_(name, _float(name, getattr(self, name), 0.0))
        if self.sample_every > self.collisions_per_particle / 20:
            _fail("sample_every", self.sample_every,
                  f"0 < sample_every <= collisions_per_particle/20 = {self.collisions_per_particle / 20:g}")
        set_("np", _int("np", self.np, 1, 100_000))
        if self.method == "dsmc-vibrated" and self.np != 1:
            _fail("np", self.np, "1 for dsmc-vibrated")
        set_("dsmc_step", _float("dsmc_step", self.dsmc_step, 0.0, 0.5))
        set_("cell_width", _float("cell_width", self.cell_width, 0.0, 1.0 / 3.0))
        if not isinstance(self.enskog, bool):
            _fail("enskog", self.enskog, "true | false")
        _validate_run_control(self, set_)
        if self.L < 2.0:
            _fail("density", self.density, f"a width L = N/(H density) >= 2 (here {self.L:g})")

    # -- derived ----------------------------------------------------------------
    @property
    def L(self) -> float:
        """Width of the periodic direction, L = N/(H density)."""
        return self.N / (self.H * self.density)

    @property
    def template(self) -> str:
        return "md_vibrated.in" if self.method == "md-vibrated" else "dsmc_vibrated.in"

    @property
    def T_ref(self) -> float:
        """Temperature scale of the wall: T0, V^2 or (A omega)^2."""
        return {"thermal": self.T0, "sawtooth": (self.V or 0.0) ** 2,
                "sine": ((self.A or 0.0) * (self.omega or 0.0)) ** 2}[self.wall]

    @property
    def mean_free_path(self) -> float:
        """lambda = 1/(c_2 sigma n) at the mean density (paper eq. lscale, c_2 = 2 sqrt 2)."""
        return 1.0 / (2.0 * math.sqrt(2.0) * self.density)

    @property
    def equilibrate_cpp(self) -> float:
        if self.equilibrate is not None:
            return self.equilibrate
        return max(5.0 / (1.0 - self.alpha**2), 2.0 * (self.H / self.mean_free_path) ** 2)

    @property
    def restart_every_cpp(self) -> float:
        if self.restart_every is not None:
            return self.restart_every
        return (self.equilibrate_cpp + self.collisions_per_particle) / 20.0

    def wall_arguments(self) -> str:
        """Arguments of fix wall/vibrating after the face."""
        if self.wall == "thermal":
            return f"thermal {self.T0:.17g} seed {self.seed}"
        if self.wall == "sawtooth":
            return f"sawtooth {self.V:.17g} alpha_w {self.alpha_w:.17g}"
        return f"sine {self.A:.17g} {self.omega:.17g} alpha_w {self.alpha_w:.17g} position 0.0"

    as_dict = HomogeneousRun.as_dict
    key = HomogeneousRun.key
    from_mapping = classmethod(HomogeneousRun.from_mapping.__func__)

    def label(self) -> str:
        return (f"{self.method} N={self.N} H={self.H:g} rho={self.density:g} alpha={self.alpha:g} "
                f"{self.wall} seed={self.seed}")


def run_from_mapping(params: dict):
    """A HomogeneousRun or, for the methods of VIBRATED_METHODS, a VibratedRun, validated."""
    cls = VibratedRun if params.get("method") in VIBRATED_METHODS else HomogeneousRun
    return cls.from_mapping(params)
