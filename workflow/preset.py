"""Presets of ``granfluct reproduce``: which runs regenerate the paper, at what statistics.

A preset is a TOML file (``presets/quick.toml``, ``presets/paper.toml``; copy one and edit
it).  :func:`load_preset` validates it once, against :class:`Preset`, before anything runs:
an unknown table or key, or a value outside its range, is a :class:`ParameterError` that
names the file, the key, the value and the valid range.  :meth:`Preset.groups` turns it
into the run parameter sets (``HomogeneousParameters`` / ``VibratedParameters``, validated in turn),
grouped by the figure or number they feed.
"""
from __future__ import annotations

import math
import sys
import unicodedata
from dataclasses import dataclass, fields
from pathlib import Path

import contextlib

from .schema import (DURATION_MAX, DENSITY_MIN, N_MAX, NP_MAX, SEED_MAX, THERMOSTATS,
                     WALLS, HomogeneousParameters, ParameterError, VibratedParameters,
                     check_float, check_int, load_toml)


@dataclass(frozen=True)
class Homogeneous:
    """[homogeneous]: DSMC of paper sec. III (Figs. ealphadriven ... figenpdfcool).

    production : production, mean free times, at alpha = 0.5 (scaled by 1/(1-alpha^2)),
        > 0.  sizes : N values (>= 10).  alphas : restitutions in (0, 1).
    xi2_factors : white-noise strengths at alpha = 0.5 as multiples of the T = 1 value.
    elastic_production, elastic_sizes, elastic_alphas : white-noise runs towards alpha -> 1
        (correction C5, docs/theory.md §C5); empty sizes for none.
    """
    production: float = 8000.0
    sizes: tuple = (100, 1000)
    alphas: tuple = (0.3, 0.5, 0.7, 0.9, 0.99)
    xi2_factors: tuple = (0.25, 1.0, 4.0)
    elastic_production: float = 2000.0
    elastic_sizes: tuple = (100,)
    elastic_alphas: tuple = (0.995, 0.999)


@dataclass(frozen=True)
class MDHomogeneous:
    """[md_homogeneous]: LAMMPS MD beside the DSMC (stochastic thermostat).

    production : production, mean free times, (0: no MD run).  N >= 10, alpha in (0, 1),
    np : MPI ranks of the LAMMPS run (>= 1).
    """
    production: float = 500.0
    N: int = 100
    alpha: float = 0.5
    np: int = 1


@dataclass(frozen=True)
class EDMDHomogeneous:
    """[edmd_homogeneous]: event-driven MD (fix edmd) beside the DSMC.

    production : production, mean free times, (0: no EDMD run).  N >= 10,
    alpha in (0, 1); thermostats : a run for each (stochastic, gaussian).
    """
    production: float = 0.0
    N: int = 100
    alpha: float = 0.5
    thermostats: tuple = THERMOSTATS


@dataclass(frozen=True)
class Vibrated:
    """[vibrated]: the Fig. profiles system (paper sec. II) with every wall mode.

    N, H, density, alpha : the system (1000, 200, 0.05, 0.99 in the paper).
    walls : wall modes run by DSMC (thermal T0 = 1; sawtooth V = 1; sine A = 0.5,
        omega = 2).  dsmc_production : DSMC production, mean free times (> 0).
    edmd_production : event-driven MD (fix edmd, the paper's method) production
        of the same system for each wall mode of edmd_walls (0: no EDMD run).
    md_production : soft-contact MD production of the thermal-wall system (0: no
        MD run); md_overlap : the MD contact's overlap at 4 sqrt(T0) (0 < md_overlap <=
        0.05); md_np : ranks.
    """
    N: int = 1000
    H: float = 200.0
    density: float = 0.05
    alpha: float = 0.99
    walls: tuple = WALLS
    dsmc_production: float = 25000.0
    edmd_production: float = 0.0
    edmd_walls: tuple = WALLS
    md_production: float = 0.0
    md_overlap: float = 0.04
    md_np: int = 1


@dataclass(frozen=True)
class Scans:
    """[scans]: N_f(N) and T_E(N) at rho = 0.04, alpha = 0.99, thermal wall, by DSMC.

    square, L, H : the N of each scan (empty: skip it); base_side : the fixed side of the
    L and H scans; relax_factor : production in heat-diffusion times (H/lambda)^2
    (>= 20: the blocked jackknife needs about 200 tau_int, tau_int ~ 0.1 (H/lambda)^2);
    production_floor : least production, mean free times.
    """
    square: tuple = (100, 300, 1000, 3000)
    L: tuple = (100, 300, 1000, 3000)
    H: tuple = (100, 300, 1000)
    base_side: float = 50.0
    relax_factor: float = 30.0
    production_floor: float = 4000.0


@dataclass(frozen=True)
class LocalEnergy:
    """[localenergy]: Fig. localenergypdf (N = 100 square box, rho = 0.04, alpha = 0.95).

    production : DSMC production, mean free times (0: skip).
    """
    N: int = 100
    density: float = 0.04
    alpha: float = 0.95
    production: float = 40000.0


SECTIONS = {"homogeneous": Homogeneous, "md_homogeneous": MDHomogeneous,
            "edmd_homogeneous": EDMDHomogeneous, "vibrated": Vibrated, "scans": Scans,
            "localenergy": LocalEnergy}


@dataclass(frozen=True)
class Preset:
    """A whole preset: its name, a note printed in the report, the seed, and the sections."""
    name: str
    note: str
    seed: int
    homogeneous: Homogeneous
    md_homogeneous: MDHomogeneous
    edmd_homogeneous: EDMDHomogeneous
    vibrated: Vibrated
    scans: Scans
    localenergy: LocalEnergy
    source: str = ""

    # ------------------------------------------------------------------ runs
    def groups(self) -> dict[str, list]:
        """Run parameter sets by group; a group's runs share a directory tree.

        Keys: "section3" (homogeneous DSMC, MD and EDMD), "profiles" (vibrated, every wall and
        method), "scan_square", "scan_L", "scan_H", "localenergy".  Empty groups are omitted.
        """
        from .studies import section2_size_scan, section3_runs

        h = self.homogeneous
        with _gives("[homogeneous]"):
            spec = {"production": h.production, "sizes": h.sizes, "alphas": h.alphas,
                    "xi2_factors": h.xi2_factors,
                    "elastic": ({"production": h.elastic_production, "sizes": h.elastic_sizes,
                                 "alphas": h.elastic_alphas} if h.elastic_sizes else {})}
            out = {"section3": list(dict.fromkeys(section3_runs(spec, seed=self.seed)))}
        m = self.md_homogeneous
        if m.production > 0:
            with _gives("[md_homogeneous]"):
                out["section3"].append(HomogeneousParameters(
                    method="md-homogeneous", N=m.N, alpha=m.alpha, thermostat="stochastic",
                    seed=self.seed, production=m.production, sample_every=0.25, np=m.np))
        e = self.edmd_homogeneous
        if e.production > 0:
            with _gives("[edmd_homogeneous]"):
                out["section3"] += [HomogeneousParameters(
                    method="edmd-homogeneous", N=e.N, alpha=e.alpha, thermostat=t, seed=self.seed,
                    production=e.production) for t in e.thermostats]
        v = self.vibrated
        wall_args = {"thermal": {"T0": 1.0}, "sawtooth": {"V": 1.0},
                     "sine": {"A": 0.5, "omega": 2.0}}
        with _gives("[vibrated]"):
            def profiles(method, walls, production):
                return [VibratedParameters(method=method, N=v.N, H=v.H, density=v.density,
                                           alpha=v.alpha, wall=w, seed=self.seed,
                                           production=production, sample_every=0.5,
                                           dump_every=production / 2000, **wall_args[w]) for w in walls]

            prof = profiles("dsmc-vibrated", v.walls, v.dsmc_production)
            if v.edmd_production > 0:
                prof += profiles("edmd-vibrated", v.edmd_walls, v.edmd_production)
            if v.md_production > 0:
                prof.append(VibratedParameters(method="md-vibrated", N=v.N, H=v.H, density=v.density,
                                               alpha=v.alpha, wall="thermal", T0=1.0, seed=self.seed,
                                               production=v.md_production, sample_every=0.5,
                                               dump_every=v.md_production / 300, overlap=v.md_overlap,
                                               np=v.md_np))
        if prof:
            out["profiles"] = prof
        s = self.scans
        for kind in ("square", "L", "H"):
            sizes = getattr(s, kind)
            if sizes:
                with _gives(f"[scans] {kind}"):
                    out[f"scan_{kind}"] = section2_size_scan(
                        kind, sizes=sizes, seed=self.seed, base_side=s.base_side,
                        relax_factor=s.relax_factor, production_floor=s.production_floor)
        e = self.localenergy
        if e.production > 0:
            H = math.sqrt(e.N / e.density)
            with _gives("[localenergy]"):
                out["localenergy"] = [VibratedParameters(
                    method="dsmc-vibrated", N=e.N, H=H, density=e.density, alpha=e.alpha,
                    wall="thermal", T0=1.0, seed=self.seed, production=e.production,
                    sample_every=0.5, dump_every=e.production / 2000)]
        return out


@contextlib.contextmanager
def _gives(section: str):
    """A run the section makes is invalid: say which section made it."""
    try:
        yield
    except ParameterError as exc:
        raise ParameterError(f"{section} gives an invalid run: {exc}") from None


def _check_section(path: str, name: str, cls, table) -> object:
    if not isinstance(table, dict):
        raise ParameterError(f"preset {path}: {name}={table!r} is invalid: valid range is a "
                             f"table [{name}]")
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(table) - set(known))
    if unknown:
        raise ParameterError(f"preset {path}: [{name}] {unknown[0]}={table[unknown[0]]!r} is "
                             f"invalid: valid range is unset: [{name}] has unknown key(s) "
                             f"{unknown}; valid keys are {sorted(known)}")
    values = {}
    for key, value in table.items():
        default = known[key].default
        q = f"[{name}] {key}"
        try:
            if isinstance(default, tuple):
                if not isinstance(value, list):
                    raise ParameterError(f"{q}={value!r} is invalid: valid range is a list")
                proto = default[0] if default else 0.0
                values[key] = tuple(_item(q, proto, x, STRING_CHOICES.get(key, WALLS))
                                    for x in value)
                repeated = [x for i, x in enumerate(values[key]) if x in values[key][:i]]
                if repeated:
                    raise ParameterError(f"{q}={value!r} is invalid: valid range is a list of "
                                         f"distinct values ({repeated[0]!r} is repeated: the "
                                         "same run twice)")
            else:
                values[key] = _item(q, default, value)
        except ParameterError as exc:
            raise ParameterError(f"preset {path}: {exc}") from None
    obj = cls(**values)
    _check_ranges(path, name, obj)
    return obj


#: the valid entries of the lists of strings of a preset (other lists of strings: WALLS)
STRING_CHOICES = {"thermostats": THERMOSTATS}


def _item(q: str, proto, x, choices=WALLS):
    """x converted to the type of the default value proto (str: one of ``choices``)."""
    if isinstance(proto, str):
        if x not in choices:
            raise ParameterError(f"{q} entry {x!r} is invalid: valid range is "
                                 f"{' | '.join(choices)}")
        return x
    if isinstance(proto, int):
        return check_int(q, x, 1, N_MAX)
    return check_float(q, x, 0.0, DURATION_MAX, lo_open=False)


def _check_ranges(path: str, name: str, obj) -> None:
    def bad(key, value, valid):
        raise ParameterError(f"preset {path}: [{name}] {key}={value!r} is invalid: valid range "
                             f"is {valid}")
    for f in fields(obj):
        value = getattr(obj, f.name)
        items = value if isinstance(value, tuple) else (value,)
        if f.name in ("alphas", "elastic_alphas", "alpha"):
            for a in items:
                if not 0.0 < a < 1.0:
                    bad(f.name, value, "0 < alpha < 1")
        if f.name in ("sizes", "elastic_sizes", "N", "square", "L") or (
                f.name == "H" and name == "scans"):
            if any(n < 10 for n in items):
                bad(f.name, value, "N >= 10")
        if f.name in ("production", "elastic_production") and name == "homogeneous" and value <= 0:
            bad(f.name, value, "> 0")
        if f.name == "dsmc_production" and name == "vibrated" and value <= 0:
            bad(f.name, value, "> 0")
        if f.name in ("H", "base_side") and name in ("vibrated", "scans") and isinstance(
                value, float) and value <= 2:
            bad(f.name, value, f"{f.name} > 2 (sigma)")
        if f.name in ("np", "md_np") and value > NP_MAX:
            bad(f.name, value, f"1 <= {f.name} <= {NP_MAX}")
        if f.name == "relax_factor" and not 20 <= value <= 1e6:
            bad(f.name, value, ">= 20 (about 200 tau_int per run) and <= 1e6")
        if f.name == "md_overlap" and not 0 < value <= 0.05:
            bad(f.name, value, "0 < md_overlap <= 0.05")
        if f.name in ("density",) and not DENSITY_MIN <= value <= 0.3:
            bad(f.name, value, f"0 < density <= 0.3 (and >= {DENSITY_MIN:g})")
        if f.name in ("xi2_factors",) and any(x <= 0 for x in items):
            bad(f.name, value, "every factor > 0")
    for key, when in NON_EMPTY.get(name, {}).items():
        if not getattr(obj, key) and (when is None or getattr(obj, when)):
            bad(key, getattr(obj, key), "a non-empty list (an empty one would leave the runs out "
                + ("silently" if when is None else f"that {when} = {getattr(obj, when)!r} asks for")
                + ")")


#: the lists of a preset that must not be empty: {section: {key: None (always) or the key
#: that asks for its runs (when non-zero or non-empty)}}; the scans' lists may be (empty:
#: no scan), and so may xi2_factors (runs beside the alphas') and elastic_sizes (none)
NON_EMPTY = {"homogeneous": {"sizes": None, "alphas": None, "elastic_alphas": "elastic_sizes"},
             "edmd_homogeneous": {"thermostats": "production"},
             "vibrated": {"walls": None, "edmd_walls": "edmd_production"}}


#: the longest file name of the common file systems, in bytes (a preset's name is the default
#: output directory's)
NAME_MAX = 255


def _directory_name(name) -> bool:
    """Whether ``name`` names a directory as it reads: a string, not empty, without '/' or a
    control character (NUL, tab, newline, ...: unicodedata category Cc), not blank at
    either end (``"   "`` or ``" x"`` would name a directory no one sees), not . or ..,
    at most NAME_MAX bytes of UTF-8 (a lone surrogate has none)."""
    if not isinstance(name, str) or not name or name != name.strip() or name in (".", ".."):
        return False
    if "/" in name or any(unicodedata.category(c) in ("Cc", "Cs") for c in name):
        return False
    return len(name.encode("utf-8")) <= NAME_MAX


def load_preset(path) -> Preset:
    """Read and validate a preset file (see the module docstring); nothing runs here."""
    path = Path(path)
    data = load_toml(path, name="preset")
    top = {"name", "note", "seed"} | set(SECTIONS)
    unknown = sorted(set(data) - top)
    if unknown:
        raise ParameterError(f"preset {path}: {unknown[0]}={data[unknown[0]]!r} is invalid: valid "
                             f"range is unset: unknown key(s) or table(s) {unknown}; valid are "
                             f"{sorted(top)}")
    name = data.get("name", path.stem)
    if not _directory_name(name):
        raise ParameterError(f"preset {path}: name={name!r} is invalid: valid range is a non-empty "
                             "string usable as a directory name (the default output is "
                             f"results/<name>): no '/', no control character, no blank at "
                             f"either end, not . or .., at most {NAME_MAX} bytes of UTF-8")
    note = data.get("note", "")
    if not isinstance(note, str):
        raise ParameterError(f"preset {path}: note={note!r} is invalid: valid range is a string")
    try:
        seed = check_int("seed", data.get("seed", 1), 1, SEED_MAX)
    except ParameterError as exc:
        raise ParameterError(f"preset {path}: {exc}") from None
    sections = {k: _check_section(str(path), k, cls, data.get(k, {})) for k, cls in SECTIONS.items()}
    preset = Preset(name=name, note=note, seed=seed, source=str(path), **sections)
    try:
        preset.groups()  # every run validated (HomogeneousParameters / VibratedParameters) before anything runs
    except ParameterError as exc:
        raise ParameterError(f"preset {path}: {exc}") from None
    return preset
