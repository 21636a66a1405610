"""Typed, validated parameter sets of the runs.

Every parameter is checked once, here, at the boundary: a bad value raises
:class:`ParameterError` naming the parameter, its value as the user typed it and the valid
range (one line, ``<name>=<value> is invalid: valid range is ...``, made by :func:`fail`)
before any file is written or any LAMMPS process starts.  The checks are strict about types:
a string or a bool where a number belongs is an error, never a coercion; an integer
parameter takes an integer or an integral float (TOML ``N = 1e3``, ``--N 1e3``).  A
parameter that the run would ignore (``xi2`` under the Gaussian thermostat, ``overlap`` of
a DSMC run, ``T0`` of a sawtooth wall, ...) is an error too.  The bounds keep every derived
quantity finite and sane (see docs/bad_inputs.md); :mod:`workflow.checks` then bounds what a
run costs (LAMMPS steps, disk).  A validated :class:`HomogeneousParameters` is immutable; its
:meth:`~HomogeneousParameters.key` (a hash of every parameter that changes the numbers, with the
code version; not the rank count of dsmc-vibrated, :meth:`VibratedParameters.identity`) names its
run directory, so a sweep reuses finished runs.

Each parameter is described once, in its field's metadata (:func:`parameter`: ``help``,
``unit``, ``choices``, ``default`` for a computed default); the ``granfluct run`` options
and their help are generated from it (:func:`cli_parameters`).  The numpydoc docstrings of
the classes give the full ranges; tests/test_validation.py checks that every field has both.

The validators :func:`fail`, :func:`check_int`, :func:`check_float`, :func:`check_choice`,
:func:`check_bool`, :func:`check_path`, the strict reader of command-line numbers
:func:`parse_number` and the message helper :func:`short_number` are public: plan, preset,
sweep, studies, the API and the command use them for inputs of their own, with the same
one-line messages.

Units: LAMMPS ``lj`` with m = sigma = k_B = 1 (see ARCHITECTURE.md).
"""
from __future__ import annotations

import dataclasses
import decimal
import errno
import hashlib
import json
import math
import numbers
import os
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, get_type_hints

from analysis.geometry import close_packing_density

from .errors import ParameterError  # raised here; defined (and exit 2) in workflow.errors

METHODS = ("dsmc", "md-homogeneous", "edmd-homogeneous")
THERMOSTATS = ("stochastic", "gaussian")
#: the thermostats of edmd-homogeneous (fix edmd: `thermostat gaussian gamma`, `thermostat
#: noise xi2 seed`); a thermostat left out here is refused for edmd-homogeneous
EDMD_THERMOSTATS = THERMOSTATS
#: the LAMMPS input template of each method (lammps_inputs/)
TEMPLATES = {"dsmc": "dsmc_homogeneous.in", "md-homogeneous": "md_homogeneous.in",
             "edmd-homogeneous": "edmd_homogeneous.in", "md-vibrated": "md_vibrated.in",
             "dsmc-vibrated": "dsmc_vibrated.in", "edmd-vibrated": "edmd_vibrated.in"}
#: fix edmd's cell lists need at least 3 cells of side sigma (1 + 1e-10) along each periodic
#: side of the box: the side in sigma must be at least this
EDMD_SIDE_MIN = 3.0 * (1.0 + 1e-9)

#: temperature scale of a run (predicted T of the homogeneous gas, T_ref of the wall):
#: 40 decades around the unit temperature of the lj units.  Beyond, sums of |c|^4 over
#: 1e7 particles and the MD spring constant leave the double range, and the value is a typo.
T_MIN, T_MAX = 1e-20, 1e20
#: number densities below this are a typo (mean free path > 3.5e8 sigma); in DSMC the
#: density only sets the unit of time, so a larger one gives the same physics
DENSITY_MIN = 1e-9
#: longest run length, mean free times (checks.py refuses long runs much earlier)
DURATION_MAX = 1e12
#: a production too short for its error bars is continued, at most to this multiple of the
#: requested length (workflow.runner); the bounds on sample_every assume it
EXTEND_MAX_FACTOR = 4.0
#: finest sampling, dump and DSMC step intervals (mean free times)
INTERVAL_MIN = 1e-4
N_MAX = 10_000_000
#: snapshots of every disk in a vibrated run by default (VibratedParameters.snapshot_every)
SNAPSHOTS_PER_RUN = 20
#: the default frame interval of a vibrated run, mean free times (VibratedParameters.
#: dump_interval): the profile's per-strip sums decorrelate in about one frame at this
#: interval (their tau_int, 1.1 frames in the N = 1000 square box), so that sparser frames
#: lose statistics: frames every 16 mean free times gave the fitted T0 a seed-to-seed
#: scatter 3.5 +- 2 times that of frames every 2 (3 and 4 seeds, docs/validation/output.md)
DUMP_EVERY_DEFAULT = 2.0
#: the default sample interval of a vibrated run (VibratedParameters.sample_interval), mean
#: free times: the energy's correlation time is tens to hundreds of them, and an exact sample
#: of every disk costs about a DSMC step of 0.1 (docs/validation/vibrated.md, "Output")
SAMPLE_EVERY_DEFAULT = 1.0
#: the largest seed: LAMMPS's Park-Miller generator (create_atoms random, velocity create)
#: needs 0 < seed < 2^31 - 1 (2^31 - 1 itself makes it return 0 for ever: the run hangs)
SEED_MAX = 2**31 - 2
NP_MAX = 100_000


def close_packing_text(d: int) -> str:
    """The close-packing bound of the density in dimension ``d``, for messages."""
    if d == 2:
        return ("below close packing of disks, n < 2/sqrt(3): packing fraction "
                "pi n/4 < pi/(2 sqrt 3) = 0.9069")
    return ("below close packing of spheres, n < sqrt(2): packing fraction "
            "pi n/6 < pi/(3 sqrt 2) = 0.7405")


class _Missing:
    def __repr__(self):
        return "(missing)"


#: the value of a required parameter that was not given
MISSING = _Missing()


class TypedFloat(float):
    """A float that remembers the text it was parsed from (for error messages)."""
    typed: str


class TypedInt(int):
    """An int that remembers the text it was parsed from (for error messages)."""
    typed: str


#: the text of an integer on the command line: ASCII digits, an optional sign
INTEGER_TEXT = re.compile(r"[+-]?[0-9]+")
#: the text of a real number on the command line: a plain ASCII decimal or scientific
#: literal (1, 1.5, .5, 5., 1e3, -2.5E-3), or nan, inf (never valid, refused with the range)
REAL_TEXT = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:nan|inf)")


def parse_number(text: str):
    """The number a command-line text is, strictly: :data:`INTEGER_TEXT` an int,
    :data:`REAL_TEXT` a float, anything else (``1_0``, `` 10``, ``١٠``, ``0x10``,
    ``Infinity``, ``1e3 ``) None, although Python's int() or float() would take some."""
    if not isinstance(text, str):
        return None
    if INTEGER_TEXT.fullmatch(text):
        try:
            return int(text)
        except ValueError:  # more digits than int() converts (sys.get_int_max_str_digits)
            return float(text)
    if REAL_TEXT.fullmatch(text):
        return float(text)
    return None


def cli_number(text: str):
    """argparse ``type`` of every numeric option: the number (:func:`parse_number`: only
    plain ASCII literals), remembering the text as typed, or the text itself when it is no
    number (then the validators reject it, with the valid range, instead of argparse)."""
    number = parse_number(text)
    if number is None:
        return text
    value = (TypedInt if isinstance(number, int) else TypedFloat)(number)
    value.typed = text
    return value


def shown(value) -> str:
    """A value as the user typed it (command line) or as the file held it (repr; an integer
    of more digits than Python converts to text, by its size)."""
    typed = getattr(value, "typed", None)
    if typed is not None:
        return typed
    if isinstance(value, int) and value.bit_length() > 4000:
        return f"<an integer of about {int(value.bit_length() * 0.30103)} digits>"
    return repr(value)


def _remember_typed(run) -> None:
    """Keep the text of the values typed on the command line (not a field: no effect on the
    key or on equality), for messages about derived quantities (:func:`typed`)."""
    object.__setattr__(run, "_typed", {f.name: getattr(run, f.name)
                                       for f in dataclasses.fields(run)
                                       if getattr(getattr(run, f.name), "typed", None)})


def typed(run, name: str):
    """The value of ``run.name`` as the user typed it (for messages), else the value."""
    return getattr(run, "_typed", {}).get(name, getattr(run, name))


def fail(name: str, value, valid: str):
    """Raise the one-line error of a bad input, a :class:`ParameterError`:
    ``name=value is invalid: valid range is <valid>`` (``value`` as typed, see :func:`shown`),
    or ``name is required: valid range is <valid>`` for :data:`MISSING`."""
    if value is MISSING:
        raise ParameterError(f"{name} is required: valid range is {valid}")
    raise ParameterError(f"{name}={shown(value)} is invalid: valid range is {valid}")


def short_number(x) -> str:
    """A computed bound for a message: 4 significant digits (``f"{x:.4g}"``)."""
    return f"{x:.4g}"


def _bound(x) -> str:
    """A literal bound for a message: as written (0.0, 0.05), big or tiny ones as 1e+12."""
    return f"{x:g}" if x and not 1e-3 <= abs(x) < 1e6 else str(x)


def _is_number(value) -> bool:
    """A real number (int, float, or another numbers.Real such as numpy's int64, float32),
    never a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _typed_integral(value) -> bool:
    """Whether a number typed on the command line is integral as typed (``50.000000000000001``
    rounds to the float 50.0, but is no integer): its decimal text, exactly."""
    text = getattr(value, "typed", None)
    if text is None:
        return True
    try:
        return decimal.Decimal(text) == decimal.Decimal(text).to_integral_value()
    except (decimal.InvalidOperation, ValueError):
        return False


def check_int(name, value, lo, hi=None, why=""):
    """An integer ``lo <= value <= hi`` (``hi`` None: no upper bound), as an int.

    Takes an integer (int, numpy's int64, ...) or an integral finite real (TOML ``N = 1e3``);
    a bool, a string, a fraction or a non-finite float is a :class:`ParameterError` (via
    :func:`fail`) naming ``name``, the value as typed and the range (with ``why`` in
    parentheses).
    """
    valid = (f"an integer {lo} <= {name}" + (f" <= {hi}" if hi is not None else "")
             + (f" ({why})" if why else ""))
    if not _is_number(value):
        fail(name, value, valid)
    if isinstance(value, numbers.Integral):
        n = int(value)
    else:
        try:
            x = float(value)
        except OverflowError:  # a Fraction beyond the double range
            fail(name, value, valid)
        if not (math.isfinite(x) and x.is_integer()) or not _typed_integral(value):
            fail(name, value, valid)
        n = int(x)
    if n < lo or (hi is not None and n > hi):
        fail(name, value, valid)
    return n


def check_float(name, value, lo=None, hi=None, lo_open=True, hi_open=False, why="", valid=None):
    """A finite real number within the bounds (ints accepted; bools, strings, ... not).

    ``lo``/``hi``: bounds (None: none), open or closed by ``lo_open``/``hi_open``; ``why``
    is appended to the range in the message, ``valid`` replaces it.  Returns a plain float
    (-0.0 becomes 0.0); raises :class:`ParameterError` via :func:`fail`.
    """
    if valid is None:
        lb = "" if lo is None else f"{_bound(lo)} {'<' if lo_open else '<='} "
        hb = "" if hi is None else f" {'<' if hi_open else '<='} {_bound(hi)}"
        valid = (f"{lb}{name}{hb}" if lb or hb else f"a finite real number {name}")
        valid += f" ({why})" if why else ""
    if not _is_number(value):
        fail(name, value, valid)
    try:
        x = float(value)
    except OverflowError:
        fail(name, value, valid)
    bad = not math.isfinite(x)
    if lo is not None:
        bad |= x <= lo if lo_open else x < lo
    if hi is not None:
        bad |= x >= hi if hi_open else x > hi
    if bad:
        fail(name, value, valid)
    return x + 0.0


def check_path(name, value):
    """``value`` if it is a path as the API takes one, a str or an os.PathLike whose path is
    a str (not bytes, None, a number: ``out=5`` is no directory name one meant), else a
    :class:`ParameterError`; whether the path can be used is the caller's check."""
    if isinstance(value, os.PathLike):
        try:
            text = os.fspath(value)
        except TypeError:  # __fspath__ returned neither str nor bytes
            text = None
    else:
        text = value
    if not isinstance(text, str):
        fail(name, value, "a path: a str or an os.PathLike (pathlib.Path)")
    if "\x00" in text:
        fail(name, text, "a path without a NUL character")
    try:
        os.lstat(text)
    except FileNotFoundError:
        pass
    except OSError as exc:  # a name too long, a component that is a file ...
        if exc.errno not in (errno.ENOENT, errno.ENOTDIR):
            fail(name, text, f"a path the system accepts ({exc.strerror})")
    return value


def check_bool(name, value):
    """``value`` if it is True or False (not 1, "yes", None), else a :class:`ParameterError`."""
    if not isinstance(value, bool):
        fail(name, value, "True | False")
    return value


def check_choice(name, value, choices):
    """``value`` if it is one of the strings ``choices``, else a :class:`ParameterError`
    listing them (``a | b | c``)."""
    if not isinstance(value, str) or value not in choices:
        fail(name, value, " | ".join(choices))
    return value


def parameter(default=dataclasses.MISSING, *, help: str, unit: str = "", choices=None,
              default_text: str = ""):
    """A run parameter: a dataclass field whose metadata describes it, once.

    help : what it is (one line, lower case, no default: the command adds it).
    unit : its unit ("mean free times", "sigma"), if any.
    choices : the valid strings of a str parameter (validated by the class, listed in help).
    default_text : the default of a parameter whose default (None) is computed.
    """
    meta = {"help": help, "unit": unit, "choices": tuple(choices or ()),
            "default_text": default_text}
    return dataclasses.field(default=default, metadata=meta)


def _default_text(f) -> str:
    """The default of field ``f`` for a help text ("" if it is required or computed)."""
    if f.metadata.get("default_text"):
        return ": " + f.metadata["default_text"]
    if f.default is dataclasses.MISSING or f.default is None:
        return ""
    if isinstance(f.default, bool):
        return " yes" if f.default else " no"
    return f" {f.default:g}" if _is_number(f.default) else f" {f.default}"


def describe(cls, name: str, default: bool = True, choices: bool = True) -> str:
    """One line for the parameter ``name`` of ``cls``, from its field metadata: the help, the
    unit, the choices (a bool: yes | no) and the default, each unless turned off, e.g.
    ``driving wall (thermal | sawtooth | sine)``, ``MD: overlap ... [sigma] (default 0.015)``."""
    f = {f.name: f for f in dataclasses.fields(cls)}[name]
    meta = f.metadata
    text = meta["help"]
    if meta["unit"]:
        text += f" [{meta['unit']}]"
    valid = ("yes", "no") if isinstance(f.default, bool) else meta["choices"]
    if choices and valid:
        text += f" ({' | '.join(valid)})"
    if default and _default_text(f):
        text += f" (default{_default_text(f)})"
    return text


def cli_parameters() -> dict:
    """Every parameter of HomogeneousParameters and VibratedParameters but ``method``: name -> (type, help),
    in field order (HomogeneousParameters's first).  ``type`` is ``int``, ``float``, ``str`` or
    ``bool`` (Optional removed).  The help is :func:`describe`'s; a parameter of one class
    only, or one whose two descriptions differ, says which gas each is for ("homogeneous
    gas: ...; vibrated gas: ..."), and one whose defaults only differ gives both.  The
    ``granfluct run`` options are made from it."""
    classes = ((HomogeneousParameters, "homogeneous gas"), (VibratedParameters, "vibrated gas"))
    types, entries = {}, {}
    for cls, who in classes:
        hints = get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if f.name == "method":
                continue
            typ = hints[f.name]
            typ = next((t for t in getattr(typ, "__args__", ()) if t is not type(None)), typ)
            if types.setdefault(f.name, typ) is not typ:
                raise TypeError(f"{f.name} is {types[f.name]} and {typ} in the two run classes")
            entries.setdefault(f.name, []).append((who, cls, f))
    out = {}
    for name, entry in entries.items():
        full = [(who, describe(cls, name)) for who, cls, _ in entry]
        bare = {describe(cls, name, default=False) for _, cls, _ in entry}
        if len(entry) < len(classes) or len(bare) > 1:
            text = "; ".join(f"{who}: {t}" for who, t in full)
        elif len({t for _, t in full}) == 1:
            text = full[0][1]
        else:  # the same parameter, other defaults
            text = bare.pop() + " (default" + ",".join(
                f" {who}{_default_text(f)}" for who, _, f in entry) + ")"
        out[name] = (types[name], text)
    return out


def _unused(run, name: str, why: str) -> None:
    """``name`` must keep its default: the run does not use it (``why`` says when it does)."""
    default = {f.name: f.default for f in dataclasses.fields(run)}[name]
    value = getattr(run, name)
    if not (value is default or (_is_number(value) and _is_number(default) and value == default)
            or (isinstance(value, bool) and value == default)
            or (isinstance(value, str) and value == default)):  # a str read back from JSON
        fail(name, value, f"unset ({why}; this run would ignore it)")


def thermostat_range(thermostat: str, alpha: float, d: int, density: float,
                     rate_factor: float = 1.0) -> tuple:
    """(lo, hi, T1): the xi2 (stochastic) or gamma (gaussian) values whose predicted
    temperature lies in [T_MIN, T_MAX], and T1, the temperature at xi2 or gamma = 1.

    T = T1 xi2^(2/3) (analysis.theory.temperature_stochastic), T = T1 gamma^2
    (analysis.theory.temperature_gaussian), of a gas whose collision rate is rate_factor
    times Boltzmann's (workflow.plan.collision_rate_factor: T1 is then that of 1/rate_factor).
    """
    from analysis import theory

    if thermostat == "stochastic":
        T1 = float(theory.temperature_stochastic(1.0 / rate_factor, alpha, d, density))
        return (T_MIN / T1) ** 1.5, (T_MAX / T1) ** 1.5, T1
    T1 = float(theory.temperature_gaussian(1.0 / rate_factor, alpha, d, density))
    return math.sqrt(T_MIN / T1), math.sqrt(T_MAX / T1), T1


def _exp10_text(log10: float) -> str:
    """10**log10 as text (3 digits), also beyond the range of a double: ``3.3e-21``."""
    e = math.floor(log10)
    return f"{10 ** (log10 - e):.3g}e{e:+d}"


def check_thermostat_parameter(name: str, value, thermostat: str, alpha: float, d: int,
                               density: float, rate_factor: float = 1.0) -> float:
    """xi2 or gamma (under ``name``): > 0 and a predicted temperature in [T_MIN, T_MAX]
    (``rate_factor``: :func:`thermostat_range`)."""
    x = check_float(name, value, 0.0)
    lo, hi, T1 = thermostat_range(thermostat, alpha, d, density, rate_factor)
    if not lo <= x <= hi:
        power = 2.0 / 3.0 if thermostat == "stochastic" else 2.0
        log_T = math.log10(T1) + power * math.log10(x)
        law = "xi2^(2/3)" if thermostat == "stochastic" else "gamma^2"
        inside = (lambda y: lo <= y <= hi)  # the printed bounds are valid as typed
        fail(name, value, f"{short_number(_round_up_valid(lo, inside))} <= {name} <= "
                          f"{short_number(_round_down_valid(hi, inside))} at "
                          f"alpha={alpha:g}, d={d}, density={density:g} (the predicted "
                          f"temperature T = {short_number(T1)} {law} = {_exp10_text(log_T)} "
                          f"must lie within [{T_MIN:g}, {T_MAX:g}])")
    return x


def _validate_run_control(run, set_, md: bool) -> None:
    """Checks shared by every kind of run: lengths, equilibration, restarts, the MD contact,
    the EDMD TC model."""
    set_("production", check_float(
        "production", run.production, 1.0, DURATION_MAX, lo_open=False,
        why="the production, in mean free times"))
    production = run.production
    from analysis.homogeneous import MIN_PRODUCTION_SAMPLES

    least = round(MIN_PRODUCTION_SAMPLES / EXTEND_MAX_FACTOR)
    if run.sample_every is not None:  # else the default, within this range
        set_("sample_every", check_float(
            "sample_every", run.sample_every, INTERVAL_MIN, production / least, lo_open=False,
            valid=f"{INTERVAL_MIN:g} <= sample_every <= production/{least} = "
                  f"{short_number(production / least)} (at least {least} samples: extended at "
                  f"most {EXTEND_MAX_FACTOR:g} times, the production reaches the "
                  f"{MIN_PRODUCTION_SAMPLES} the statistics need)"))
    if run.equilibrate is not None:
        set_("equilibrate", check_float("equilibrate", run.equilibrate, 0.0, DURATION_MAX, lo_open=False))
    if run.restart_every is not None:
        total = run.equilibration + production
        set_("restart_every", check_float(
            "restart_every", run.restart_every, 0.0, total, lo_open=False,
            valid=f"0 (no restart files) or 0 < restart_every <= equilibration + production = "
                  f"{short_number(total)} mean free times"))
    if run.method.startswith("edmd"):
        set_("tc", check_float("tc", run.tc, 0.0, TC_MAX, lo_open=False,
                               why="mean free times; 0: no TC model"))
    else:
        _unused(run, "tc", "tc is the TC model of the event-driven MD, edmd-*")
    if md:
        set_("overlap", check_float("overlap", run.overlap, 1e-3, 0.05, lo_open=False,
                               why="sigma; a stiffer contact only costs time steps"))
        set_("steps_per_contact", check_float("steps_per_contact", run.steps_per_contact, 20.0,
                                         200.0, lo_open=False))
    else:
        contact = ("the soft contact of the md-* methods: the disks of fix edmd are hard "
                   "(exact collisions, no contact time)" if run.method.startswith("edmd")
                   else "the MD contact")
        _unused(run, "overlap", f"overlap is a parameter of {contact}")
        _unused(run, "steps_per_contact", f"steps_per_contact is a parameter of {contact}")


def _check_edmd_side(run, name: str, area: float, d: int, limit: str) -> None:
    """fix edmd's box: each periodic side (area^(1/d) for the homogeneous gas, the width L
    for the vibrated one, area = L) at least EDMD_SIDE_MIN; else ``name`` is refused, its
    valid range ``name <= limit``."""
    if area ** (1.0 / d) < EDMD_SIDE_MIN:
        fail(name, typed(run, name), f"{name} <= {limit} for {run.method} (fix edmd's cell "
             f"lists need a box side of at least {EDMD_SIDE_MIN:.4g} diameters)")


def slab_count(H: float, width: float) -> int:
    """The slabs of fix dsmc along x (cell_shape slab): NX = max(1, ceil(H/width))."""
    return max(1, math.ceil(H / width))


def grid_cells(H: float, L: float, side: float) -> tuple[int, int]:
    """The grid of fix dsmc (cell_shape grid) of cells of about ``side`` by ``side`` (sigma)
    in H x L: NX = max(1, round(H/side)), NY = max(1, round(L/side)) rounded down to a
    multiple of 16 from 32 on and of 4 from 8 on (:data:`CELLS_Y_MULTIPLES`), so that 1, 2,
    4, 8 and 16 ranks divide it (the ranks cut the grid along y).  Independent of the rank
    count: the same seed gives the same numbers on any."""
    nx, ny = max(1, round(H / side)), max(1, round(L / side))
    for least, multiple in CELLS_Y_MULTIPLES:
        if ny >= least:
            ny -= ny % multiple
            break
    return nx, ny


def _round_up_valid(x: float, ok) -> float:
    """A bound for a message: the smallest number of 4 significant digits >= ``x`` (about)
    for which ``ok`` holds, so that the value the message gives is valid as typed."""
    step = 10.0 ** (math.floor(math.log10(x)) - 3)
    y = float(f"{math.ceil(x / step) * step:.4g}")
    while not ok(y):
        y = float(f"{y + step:.4g}")
    return y


def _round_down_valid(x: float, ok) -> float:
    """The largest number of 4 significant digits <= ``x`` (about) for which ``ok`` holds: an
    upper bound for a message, valid as typed (see :func:`_round_up_valid`)."""
    step = 10.0 ** (math.floor(math.log10(x)) - 3)
    y = float(f"{math.floor(x / step) * step:.4g}")
    while not ok(y) and y > step:
        y = float(f"{y - step:.4g}")
    return y


def _validate_vibrated_analysis(run) -> None:
    """What the analysis of the vibrated gas (analysis.vibrated.summarize_run) needs of a
    run, checked before it is simulated (each limit is the analysis's own, from its
    functions and constants): the coefficient a(alpha) of the temperature profile positive
    (theory.a_profile_alpha_min), enough profile bins for the T0 fit (H from below,
    limits.min_fit_wall_distance), the E_y pdf's k grid within its cap (H from above,
    limits.max_pdf_wall_distance), and samples in which the paper's strip holds a disk
    (sample_every, limits.strip_samples_needed)."""
    from analysis import estimators, theory
    from analysis import vibrated_limits as limits

    alpha_min = theory.a_profile_alpha_min(2)
    if not run.alpha > alpha_min:
        lo = _round_up_valid(alpha_min, lambda y: y > alpha_min)
        fail("alpha", typed(run, "alpha"), f"{lo:g} <= alpha < 1 for {run.method} (the "
             f"analysis fits the temperature profile of eq. tempprofile, whose coefficient "
             f"a(alpha) is positive only for alpha > {alpha_min:.6g})")
    top = run.A if run.wall == "sine" else 0.0
    need = limits.FIT_MIN_BINS + limits.FIT_BINS_MARGIN
    have = limits.predicted_fit_bins(run.H, run.density, top)
    at = f"density={run.density:g}" + (f", A={run.A:g}" if run.wall == "sine" else "")
    if have < need:
        def fits(H):
            return limits.predicted_fit_bins(H, run.density, top) >= need
        lo = _round_up_valid(limits.min_fit_wall_distance(run.density, top), fits)
        fail("H", typed(run, "H"), f"H >= {lo:g} at {at} (the T0 fit needs "
             f"{limits.FIT_MIN_BINS} profile bins at l >= {limits.FIT_ELL_MIN:g}, l in mean "
             f"free paths from the driving wall; the gas at its mean density must give {need}, "
             f"as it is denser at the far wall: here it gives {have} of "
             f"{limits.profile_bins(run.H, run.mean_free_path)})")
    limit = theory.CHARFUN_MAX_K_POINTS
    points = limits.energy_y_pdf_k_points(run.N, run.H, run.density, run.alpha)
    if points > limit:
        hi = limits.max_pdf_wall_distance(run.N, run.density, run.alpha, run.H)

        def small(H):
            return limits.energy_y_pdf_k_points(run.N, H, run.density, run.alpha) <= limit
        lo = limits.min_fit_wall_distance(run.density, top)
        valid = ("none" if hi is None or hi < lo else
                 f"{_round_up_valid(lo, lambda H: H >= lo):g} <= H <= "
                 f"{_round_down_valid(hi, small):g}")
        X = math.sqrt(float(theory.a_profile(run.alpha, 2))) * run.H / run.mean_free_path
        fail("H", typed(run, "H"), f"{valid} at N={run.N}, {at}, alpha={run.alpha!r} (the "
             f"theory's pdf of E_y, eq. charfunen on the fitted profile, needs about N e^X k "
             f"points, X = sqrt(a(alpha)) H/lambda = {X:.3g}: here {points:.3g}, more than "
             f"its {limit})")
    samples = limits.strip_samples_needed(run.N, run.H, run.density, run.alpha)
    samples = math.ceil(samples) if math.isfinite(samples) else samples
    production = run.production
    adapted = (run.sample_every is None and math.isfinite(samples)
               and run.sample_interval > INTERVAL_MIN)  # the default fits the strip by design
    if not adapted and production / run.sample_interval < samples:
        occupation = limits.paper_strip_occupation(run.N, run.H, run.density, run.alpha)
        valid = ("none: the theory's profile leaves it empty (a smaller H)"
                 if not math.isfinite(samples) else
                 f"{INTERVAL_MIN:g} <= sample_every <= production/"
                 f"{samples} = {short_number(production / samples)}")
        given = typed(run, "sample_every") if run.sample_every is not None else run.sample_interval
        fail("sample_every", given, f"{valid} (the paper's strip, "
             f"{limits.PAPER_STRIP_WIDTH:g} wide at H/2, holds {occupation:.3g} disks on "
             f"average by the theory's profile: the pdf of its energy needs "
             f"{estimators.TAU_MIN_SAMPLES} samples in which it holds one, the "
             f"production {limits.STRIP_SAMPLES_MARGIN:g} times as many expected, "
             f"{samples} samples)")


def _divisors(n: int) -> list[int]:
    small = [k for k in range(1, math.isqrt(n) + 1) if n % k == 0]
    return sorted(set(small + [n // k for k in small]))


def _validate_dsmc_cells(run, set_) -> None:
    """dsmc-vibrated: cell_shape, its cell_width (slab) or cell_size (grid), at most N cells
    (fix dsmc's floor of one atom per cell on average), and np a divisor of the cells along
    the direction the ranks cut (NY of a grid, NX of the slabs)."""
    if run.cell_shape is None:
        set_("cell_shape", DEFAULT_CELL_SHAPE)
    check_choice("cell_shape", run.cell_shape, CELL_SHAPES)
    lam = run.mean_free_path
    if run.cell_shape == "slab":
        _unused(run, "cell_size", "cell_size is the side of the cells of cell_shape grid")
        set_("cell_width", check_float("cell_width", run.cell_width, 1e-3, 1.0 / 3.0,
                                       lo_open=False, valid="0.001 <= cell_width <= 1/3 (mean "
                                       "free paths)"))
        nx = run.cells[0]
        if nx > run.N:
            def ok(w):
                return slab_count(run.H, w * lam) <= run.N
            lo = _round_up_valid(run.H / (run.N * lam), ok)
            valid = (f"{lo:g} <= cell_width <= 1/3 here" if lo <= 1.0 / 3.0 else
                     f"{lo:g} <= cell_width <= 1/3, none here (use cell_shape grid)")
            fail("cell_width", typed(run, "cell_width"), f"{valid} (it gives NX = {nx} slabs "
                 f"for N = {run.N} atoms: slabs finer than the atoms can fill; fix dsmc needs "
                 "at least one atom per cell on average)")
        count, name, where = nx, "NX", "the slabs along x, which the ranks cut: processors np 1 1"
    else:
        _unused(run, "cell_width", "cell_width is the width of the slabs of cell_shape slab")
        lo, hi = CELL_SIZE_RANGE
        set_("cell_size", check_float("cell_size", run.cell_size, lo, hi, lo_open=False,
                                      valid=f"{lo:g} <= cell_size <= {hi:g} (mean free paths "
                                      "at the mean density)"))
        nx, ny = run.cells
        if nx * ny > run.N:
            def ok(c):
                gx, gy = grid_cells(run.H, run.L, c * lam)
                return gx * gy <= run.N
            a, b = lo, hi  # ok(b): a cell of side 10 lambda holds 12.5/density >= 41 atoms
            for _ in range(100):
                m = 0.5 * (a + b)
                a, b = (a, m) if ok(m) else (m, b)
            finest = _round_up_valid(b, ok)
            fail("cell_size", typed(run, "cell_size"), f"{finest:g} <= cell_size <= {hi:g} "
                 f"here (it gives NX x NY = {nx} x {ny} = {nx * ny} cells for N = {run.N} "
                 "atoms: a cell grid finer than the atoms can fill; fix dsmc needs at least "
                 "one atom per cell on average)")
        count, name, where = ny, "NY", "the grid's cells along y, which the ranks cut: processors 1 np 1"
    if count % run.np:
        divisors = _divisors(count)
        shown_ = ", ".join(map(str, divisors[:16])) + (", ..." if len(divisors) > 16 else "")
        fail("np", typed(run, "np"), f"a divisor of {name} = {count} ({where}; each rank owns "
             f"whole cells): np = {shown_}")


# descriptions shared by the two run classes (field metadata, see parameter())
_MFT = "mean free times"
_T1 = "the value whose predicted temperature is 1"
_OVERLAP = ("soft MD (md-*): overlap of a head-on collision at relative speed 4 sqrt(T) "
            "(sets the stiffness), 0.001 to 0.05")
_STEPS_PER_CONTACT = "soft MD (md-*): contact time over time step, 20 to 200"
_NP = "MPI ranks for LAMMPS (soft MD only: the homogeneous DSMC and EDMD run on 1)"
_NP_VIBRATED = ("MPI ranks for LAMMPS (md-vibrated; dsmc-vibrated: a divisor of the cells "
                "along the cut direction, the same numbers on any count; EDMD runs on 1)")
_TC = ("EDMD (edmd-*): t_c of the TC model, a collision of an atom within t_c of its "
       "previous one is elastic (0: off)")
#: largest t_c of the TC model (mean free times): beyond, ~1 % of the collisions are elastic
TC_MAX = 0.01
_KICK = ("edmd-homogeneous, white noise: the interval tau_k between the kicks of every "
         "atom (fix edmd keyword kick), the exact Wiener increment of tau_k each")
#: the range of the kick interval (mean free times at the expected temperature)
KICK_RANGE = (1e-3, 30.0)


@dataclass(frozen=True)
class HomogeneousParameters:
    """One homogeneously driven gas (paper sec. III), by DSMC, by LAMMPS soft MD or by
    event-driven MD of hard disks/spheres (fix edmd).

    Parameters
    ----------
    method : {"dsmc", "md-homogeneous", "edmd-homogeneous"}
    N : int
        Number of particles, 2 <= N <= 1e7 (MD: >= 4).
    alpha : float
        Normal restitution coefficient, 0 < alpha < 1 (a steady state needs
        dissipation; the elastic limit is studied as alpha -> 1).
    thermostat : {"stochastic", "gaussian"}
        edmd-homogeneous: those of EDMD_THERMOSTATS (fix edmd's noise and gaussian).
    xi2 : float, optional
        White-noise strength xi0^2 (velocity^2/time), > 0; default: the value
        whose stationary temperature (paper, stochastic T_g) is 1.  Its predicted
        temperature must lie within [T_MIN, T_MAX].
    gamma : float, optional
        Anti-drag rate (1/time), > 0; default: the value giving T = 1
        (paper eq. temperaturegauss); predicted temperature within [T_MIN, T_MAX].
    d : {2, 3}
        Space dimension (md-homogeneous: 2 only).
    density : float
        Number density n (sigma^-d), DENSITY_MIN <= n below close packing (2/sqrt 3 for
        disks, sqrt 2 for spheres; MD and EDMD: <= 0.3, a dilute gas, inserted at random;
        EDMD: also a box side (N/n)^(1/d) >= EDMD_SIDE_MIN, fix edmd's 3 cells).
    seed : int
        1 <= seed <= 2^31 - 2 (SEED_MAX).
    production : float
        Length of the production part of the run, a duration in mean free times
        1/nu (nu: analysis.theory.collision_frequency at the planned temperature),
        1 <= . <= 1e12.  A duration, not a count: the summary's
        production_collisions_per_particle counts the collisions made (DSMC, EDMD).
    equilibrate : float, optional
        Mean free times discarded at the start; default
        max(20, 2/(1 - alpha^2)) (a few energy relaxation times).
    sample_every : float
        Mean free times between samples of the energy, 1e-4 <= . <=
        production/50 (default 0.5; at least 50 samples, which the automatic
        extension of the production can take to the 200 the statistics need).
    np : int
        MPI ranks for LAMMPS; DSMC and EDMD run on 1.
    restart_every : float
        Mean free times between restart files (0: none; default: about
        20 files per run); at most the whole run.
    overlap : float
        md-homogeneous only: maximal overlap, in sigma, of a head-on collision at relative
        speed 4 sqrt(T) (sets the spring stiffness), 1e-3 <= overlap <= 0.05.
    steps_per_contact : float
        md-homogeneous only: contact time over time step, 20 <= . <= 200 (default 35).
    tc : float
        edmd-homogeneous only: t_c of the TC model (fix edmd keyword tc; Luding & McNamara
        1998), in mean free times at the expected temperature, 0 (off) <= tc <= TC_MAX.
        Without it, an inelastic collapse (clusters of a large inelastic gas under the
        Gaussian thermostat) stops the run with an error that names it.
    kick_interval : float, optional
        edmd-homogeneous with the white noise only: the interval tau_k between kicks, in
        mean free times at the expected temperature, KICK_RANGE[0] <= . <= KICK_RANGE[1]
        (default :func:`workflow.plan.kick_interval`: the interval in which the noise
        injects plan.KICK_HEATING = 1 % of the kinetic energy, at most one Enskog mean
        free time, 1/chi; `granfluct study kick-interval` measures sigma_E^2 and a2 against it).
    """

    method: str = parameter(help="simulation method", choices=METHODS)
    N: int = parameter(help="number of particles")
    alpha: float = parameter(help="restitution coefficient, 0 < alpha < 1")
    thermostat: str = parameter(help="driving by white-noise kicks or by an anti-drag force",
                                choices=THERMOSTATS)
    seed: int = parameter(help="random seed, 1 <= seed <= 2^31 - 2")
    production: float = parameter(
        help="production length, a duration in mean free times 1/nu at the planned "
        "temperature (the summary's production_collisions_per_particle counts the collisions "
        "made, DSMC and EDMD)", unit=_MFT)
    xi2: Optional[float] = parameter(None, help="white-noise strength xi0^2",
                                     unit="velocity^2/time", default_text=_T1)
    gamma: Optional[float] = parameter(None, help="anti-drag rate", unit="1/time",
                                       default_text=_T1)
    d: int = parameter(2, help="dimension, 2 or 3 (MD: 2)")
    density: float = parameter(0.04, help="number density n", unit="sigma^-d")
    equilibrate: Optional[float] = parameter(None, help="equilibration (discarded)",
                                             unit=_MFT, default_text="max(20, 2/(1-alpha^2))")
    sample_every: float = parameter(0.5, help="interval between samples", unit=_MFT)
    np: int = parameter(1, help=_NP)
    restart_every: Optional[float] = parameter(
        None, help="interval between restart files (0: none)", unit=_MFT,
        default_text="about 20 per run")
    overlap: float = parameter(0.015, help=_OVERLAP, unit="sigma")
    steps_per_contact: float = parameter(35.0, help=_STEPS_PER_CONTACT)
    tc: float = parameter(0.0, help=_TC, unit="mean free times")
    kick_interval: Optional[float] = parameter(None, help=_KICK, unit="mean free times",
                                               default_text="1 % heating per kick, <= 1/chi")

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        _remember_typed(self)
        check_choice("method", self.method, METHODS)
        check_choice("thermostat", self.thermostat, THERMOSTATS)
        if (self.method == "edmd-homogeneous" and self.thermostat == "stochastic"
                and self.kick_interval is not None):
            set_("kick_interval", check_float("kick_interval", self.kick_interval, *KICK_RANGE,
                                              lo_open=False, why="mean free times"))
        elif not (self.method == "edmd-homogeneous" and self.thermostat == "stochastic"):
            _unused(self, "kick_interval", "kick_interval is the white-noise kick interval of "
                    "edmd-homogeneous")
        md = self.method == "md-homogeneous"
        edmd = self.method == "edmd-homogeneous"
        set_("N", check_int("N", self.N, 4 if md else 2, N_MAX))
        set_("alpha", check_float("alpha", self.alpha, 0.0, 1.0, hi_open=True))
        set_("d", check_int("d", self.d, 2, 3))
        if md and self.d != 2:
            fail("d", typed(self, "d"), "2 for md-homogeneous (the MD input is a 2D box)")
        if md or edmd:
            set_("density", check_float("density", self.density, DENSITY_MIN, 0.3, lo_open=False,
                                   why="the MD of a dilute gas"))
            if edmd:
                _check_edmd_side(self, "density", self.N / self.density, self.d,
                                 f"N/{EDMD_SIDE_MIN:.4g}^{self.d} = "
                                 f"{short_number(self.N / EDMD_SIDE_MIN ** self.d)}")
        else:
            ncp = close_packing_density(self.d)
            set_("density", check_float(
                "density", self.density, DENSITY_MIN, ncp, lo_open=False, hi_open=True,
                valid=f"{DENSITY_MIN:g} <= density < {ncp:.6g} for d={self.d} "
                      f"({close_packing_text(self.d)})"))
        set_("seed", check_int("seed", self.seed, 1, SEED_MAX))
        set_("np", check_int("np", self.np, 1, NP_MAX))
        if self.method == "dsmc" and self.np != 1:
            fail("np", typed(self, "np"), "1 for dsmc (np must be 1 for the homogeneous DSMC: "
                 "a homogeneous DSMC is one cell on one rank; run independent systems in "
                 "parallel with a sweep, mpirun -np P granfluct sweep ...)")
        if not md and self.np != 1:
            fail("np", typed(self, "np"), f"1 for {self.method} (run independent systems in "
                 "parallel with `granfluct sweep`)")
        if edmd and self.thermostat not in EDMD_THERMOSTATS:
            fail("thermostat", typed(self, "thermostat"), " | ".join(EDMD_THERMOSTATS)
                 + " for edmd-homogeneous (fix edmd has no such thermostat)")
        from .plan import collision_rate_factor

        chi = collision_rate_factor(self)    # the predicted temperature at the run's rate
        if self.thermostat == "stochastic":
            if self.gamma is not None:
                fail("gamma", typed(self, "gamma"),
                      "unset for the stochastic thermostat (give xi2)")
            if self.xi2 is not None:
                set_("xi2", check_thermostat_parameter("xi2", self.xi2, "stochastic", self.alpha,
                                                       self.d, self.density, chi))
        else:
            if self.xi2 is not None:
                fail("xi2", typed(self, "xi2"), "unset for the gaussian thermostat (give gamma)")
            if self.gamma is not None:
                set_("gamma", check_thermostat_parameter("gamma", self.gamma, "gaussian",
                                                         self.alpha, self.d, self.density, chi))
        _validate_run_control(self, set_, md)

    # -- derived quantities -------------------------------------------------
    @property
    def dof(self) -> int:
        """Degrees of freedom of the centre-of-mass-frame energy, (N - 1) d."""
        return (self.N - 1) * self.d

    @property
    def equilibration(self) -> float:
        """Mean free times discarded as transient (equilibrate, or its default)."""
        if self.equilibrate is not None:
            return self.equilibrate
        from analysis import theory

        return theory.equilibration_time(self.alpha, "homogeneous")

    @property
    def restart_every_collisions(self) -> float:
        if self.restart_every is not None:
            return self.restart_every
        return (self.equilibration + self.production) / 20.0

    @property
    def sample_interval(self) -> float:
        """Mean free times between samples (sample_every)."""
        return self.sample_every

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    @property
    def template(self) -> str:
        """The LAMMPS input template (lammps_inputs/) of this run."""
        return TEMPLATES[self.method]

    @property
    def box_side(self) -> float:
        """Side of the periodic box of the MD and EDMD inputs, (N/density)^(1/d)."""
        return (self.N / self.density) ** (1.0 / self.d)

    def identity(self) -> dict:
        """The parameters that set the run's numbers (:meth:`key`): all of them."""
        return self.as_dict()

    def key(self, code_version: str) -> str:
        """Hash of every parameter that sets the numbers (:meth:`identity`) and of the code
        version: the run directory's name."""
        blob = json.dumps({"params": self.identity(), "code": code_version}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def label(self) -> str:
        th = f"xi2={self.xi2:g}" if self.xi2 is not None else (
            f"gamma={self.gamma:g}" if self.gamma is not None else "T=1")
        return (f"{self.method} d={self.d} N={self.N} alpha={self.alpha!r} "
                f"{self.thermostat} {th} seed={self.seed}")

    @classmethod
    def from_mapping(cls, data: dict) -> "HomogeneousParameters":
        """Build from a dict (e.g. a TOML table): an unknown key or a missing required
        parameter is an error, named like any other bad input."""
        if not isinstance(data, dict):
            fail("run", data, "a table of run parameters")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        names = list(fields)
        if "method" in data:  # first: the other keys are checked against the method's class
            check_choice("method", data["method"], fields["method"].metadata["choices"])
        unknown = sorted(set(data) - set(names), key=str)
        if unknown:
            k = unknown[0]
            fail(str(k), data[k], f"unset: {k} is not a parameter of method "
                  f"{data.get('method', '?')} (its parameters: {', '.join(names)})")
        required = {f.name: MISSING for f in dataclasses.fields(cls)
                    if f.default is dataclasses.MISSING}
        return cls(**dict(required, **data))


def load_toml(path, name: str = "config") -> dict:
    """Read a TOML file, with a one-line error (naming the option ``name``) for a missing,
    unreadable or malformed file."""
    if not str(path).strip():  # Path("") is the current directory
        fail(name, str(path), "a TOML file (the path is empty)")
    path = Path(path)
    if path.is_dir():
        fail(name, str(path), "a TOML file (this is a directory)")
    if path.exists() and not path.is_file():
        fail(name, str(path), "a TOML file (this is not a regular file: a FIFO or a device)")
    if not path.is_file():
        fail(name, str(path), "a TOML file (no such file)")
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        fail(name, str(path), f"a TOML file (not valid TOML: {exc})")
    except UnicodeDecodeError:
        fail(name, str(path), "a TOML file (not UTF-8 text)")
    except RecursionError:
        fail(name, str(path), "a TOML file (its values nest too deep to read)")
    except OSError as exc:
        fail(name, str(path), f"a readable TOML file ({exc.strerror})")


def run_table(data: dict) -> dict:
    """The run parameters of a ``--config`` file: its ``[run]`` table, or its top-level keys
    when it has none.  Keys beside ``[run]`` (they would be ignored) are errors."""
    if "run" not in data:
        return dict(data)
    extra = sorted(k for k in data if k != "run")
    if extra:
        k = extra[0]
        fail(k, data[k], "unset: a config file with a [run] table holds nothing else (this "
              "key would be ignored; put it inside [run])")
    if not isinstance(data["run"], dict):
        fail("run", data["run"], "a table [run] of run parameters")
    return dict(data["run"])


WALLS = ("thermal", "sawtooth", "sine")
VIBRATED_METHODS = ("md-vibrated", "dsmc-vibrated", "edmd-vibrated")
#: the sine wall's stroke 2A may take at most this fraction of H (the gas keeps >= 3H/4)
SINE_STROKE_MAX = 0.5
#: smallest sine-wall amplitude (sigma): below, (A omega)^2 needs omega beyond any time step
A_MIN = 1e-6
#: packing fraction of the random insertion of the MD disks (create_atoms ... overlap 1.0)
#: in 0.6 < x < H - 0.6; random sequential adsorption of disks jams at 0.547
MD_INSERT_PACKING_MAX = 0.4
#: the DSMC cells of dsmc-vibrated (fix dsmc cells NX [NY]): a grid of NX x NY cells of side
#: about cell_size mean free paths, or NX slabs along x of width cell_width spanning L
CELL_SHAPES = ("grid", "slab")
#: the cell shape of dsmc-vibrated when none is given (the one line to change once the
#: convergence study of the grid is in)
DEFAULT_CELL_SHAPE = "slab"
#: the side of the grid's cells when none is given, in mean free paths at the mean density
DEFAULT_CELL_SIZE = 1.0
#: the range of cell_size (mean free paths)
CELL_SIZE_RANGE = (0.05, 10.0)
#: the grid's cells along y are rounded down to a multiple of m when there are at least k
#: of them ((k, m), first match): 1, 2, 4, 8, 16 ranks then divide them
CELLS_Y_MULTIPLES = ((32, 16), (8, 4))


@dataclass(frozen=True)
class VibratedParameters:
    """A 2D gas between a driving wall (x = 0) and an elastic wall (x = H), paper sec. II.

    Parameters
    ----------
    method : {"md-vibrated", "dsmc-vibrated", "edmd-vibrated"}
        LAMMPS soft MD, DSMC, or event-driven MD of hard disks (fix edmd with its walls).
    N : int
        Number of disks (diameter 1, mass 1), 10 <= N <= 1e7.
    H : float
        Distance between the walls (sigma), 2 < H <= N/(2 density) (a width L >= 2;
        edmd-vibrated: L >= EDMD_SIDE_MIN, fix edmd's 3 cells).  The analysis also needs
        H >= analysis.vibrated_limits.min_fit_wall_distance (profile bins for the T0 fit; a sine
        wall's A counts) and a k grid of the E_y pdf within theory.CHARFUN_MAX_K_POINTS
        (analysis.vibrated_limits.energy_y_pdf_k_points, about N e^X, X = sqrt(a) H/lambda).
    density : float
        Mean number density rho = N/(L H) (sigma^-2), DENSITY_MIN <= rho <= 0.3; sets the
        width L.  MD and EDMD: the disks must also fit, without overlap, in
        0.6 < x < H - 0.6 at a packing fraction <= MD_INSERT_PACKING_MAX.
    alpha : float
        Disk-disk restitution, theory.a_profile_alpha_min(2) = 0.3449 < alpha < 1 (below,
        the coefficient a(alpha) of the temperature profile the analysis fits is negative).
    wall : {"thermal", "sawtooth", "sine"}
        Driving wall (fix wall/vibrating): a thermal wall at T0, a sawtooth wall of speed V,
        or a sine wall of amplitude A and angular frequency omega.
    T0, V, A, omega : float
        Wall parameters (T0 for thermal, default 1; V for sawtooth; A and omega for sine);
        the wall's temperature scale T_ref (T0, V^2 or (A omega)^2) lies within
        [T_MIN, T_MAX]; the sine wall's stroke 2A is at most H/2 (the box is [-A, H]).
    alpha_w : float
        Restitution of the moving wall (sawtooth, sine), 0 < alpha_w <= 1.
    seed : int
        1 <= seed <= 2^31 - 2 (SEED_MAX).
    production : float
        Production length, a duration in nominal mean free times 1/nu, nu the collision
        frequency at the mean density and the wall's temperature scale T_ref (T0, V^2 or
        (A omega)^2).  A duration, not a count: the gas near the elastic wall is denser
        and colder, and the summary's production_collisions_per_particle counts the
        collisions made (DSMC, EDMD).
    equilibrate : float, optional
        Mean free times discarded at the start; default max(5/(1-alpha^2), 2 (H/lambda)^2),
        lambda the mean free path at the mean density (the heat-diffusion time across H).
    sample_every : float
        Mean free times between samples of E, E_x, E_y, the injected power and the paper's
        strip (default 1: the energy's correlation time is tens to hundreds of mean free
        times, and an exact sample of every disk costs as much as a DSMC step of 0.1 mean
        free times, docs/validation/vibrated.md "Output").
    dump_every : float, optional
        Mean free times between frames (strips.dat: the per-strip sums of compute
        strip/sums, analysis.strips) for the profiles, strip energies and covariances,
        1e-4 <= . <= production/25 (at least 25 frames, which the extension
        of the production, at most EXTEND_MAX_FACTOR times, takes to the 100 of
        analysis.vibrated_limits.fewest_production_frames).  The paper's strip at H/2 is
        sampled with the series: ``sample_every`` must be small enough that it holds a
        disk in enough samples (analysis.vibrated_limits.strip_samples_needed).
    np : int
        MPI ranks for LAMMPS, 1 <= np <= NP_MAX.  md-vibrated: any.  dsmc-vibrated: a divisor
        of the cells along the direction it cuts (the grid's NY along y, ``processors 1 np
        1``; the slabs' NX along x, ``processors np 1 1``), each rank owning whole cells;
        the numbers do not depend on it (fix dsmc is rank-independent bit for bit), so it
        is no part of the run's key: a run may resume on another rank count.  EDMD: 1.
    dsmc_step : float
        DSMC time step in mean free times (at the mean density and T_ref), 1e-4 <= . <= 0.5.
    cell_shape : {"grid", "slab"}, optional
        dsmc-vibrated: the DSMC cells, a grid of NX x NY cells (fix dsmc ``cells NX NY``)
        or NX slabs along x spanning the width L (``cells NX``); when unset,
        DEFAULT_CELL_SHAPE, resolved here (so ``run.json`` records the shape: a change of
        the default leaves the runs made before it what they were).  Unset for md-vibrated
        and edmd-vibrated.
    cell_width : float
        cell_shape slab only: the slab width in mean free paths lambda at the mean density,
        1e-3 <= . <= 1/3; NX = ceil(H/(cell_width lambda)) slabs, at most N (at least one
        atom per slab on average).
    cell_size : float
        cell_shape grid only: the side of the cells in mean free paths lambda at the mean
        density, CELL_SIZE_RANGE (0.05 <= . <= 10; default DEFAULT_CELL_SIZE = 1).
        NX = max(1, round(H/(cell_size lambda))), NY = max(1, round(L/(cell_size lambda)))
        rounded down to a multiple of 16 from 32 on, of 4 from 8 on (CELLS_Y_MULTIPLES:
        1, 2, 4, 8 and 16 ranks divide it); NX NY <= N (at least one atom per cell on
        average).  Neither depends on np.
    enskog : bool
        DSMC: multiply the collision rate by the contact value chi(n) of the cell density
        (the rate only, no collisional transfer: not the disks' finite-density physics,
        docs/methods.md; default False, the Boltzmann gas).
    overlap, steps_per_contact : float
        Soft MD contact model (md-vibrated only), as for HomogeneousParameters.
    tc : float
        edmd-vibrated only: the TC model, as for HomogeneousParameters (mean free times at the mean
        density and T_ref).
    restart_every : float, optional
        Mean free times between restart files (default: about 20 per run).
    snapshot_every : float, optional
        Mean free times between snapshots of every disk (positions and velocities, the
        dump parts MDAnalysis reads, ``RunRecord.trajectory``), 0 (none) or at most the
        whole run; default: SNAPSHOTS_PER_RUN per run.  The analysis does not need them:
        the profiles come from the frames of the strips' sums (``dump_every``).
    """

    method: str = parameter(help="simulation method", choices=VIBRATED_METHODS)
    N: int = parameter(help="number of particles")
    H: float = parameter(help="distance between the walls", unit="sigma")
    alpha: float = parameter(help="restitution coefficient, 0 < alpha < 1")
    wall: str = parameter(help="driving wall", choices=WALLS)
    seed: int = parameter(help="random seed, 1 <= seed <= 2^31 - 2")
    production: float = parameter(
        help="production length, a duration in nominal mean free times 1/nu at the mean "
        "density and T_ref (the gas near the elastic wall is denser and colder: the summary's "
        "production_collisions_per_particle counts the collisions made, DSMC and EDMD)",
        unit=_MFT)
    density: float = parameter(0.05, help="mean number density N/(L H), sets the width L",
                               unit="sigma^-2")
    T0: float = parameter(1.0, help="thermal wall temperature")
    V: Optional[float] = parameter(None, help="sawtooth wall speed")
    A: Optional[float] = parameter(None, help="sine wall amplitude (at most H/4)",
                                   unit="sigma")
    omega: Optional[float] = parameter(None, help="sine wall angular frequency",
                                       unit="1/time")
    alpha_w: float = parameter(1.0, help="restitution of the moving (sawtooth, sine) wall")
    equilibrate: Optional[float] = parameter(
        None, help="equilibration (discarded)", unit=_MFT,
        default_text="max(5/(1-alpha^2), 2 (H/lambda)^2)")
    sample_every: Optional[float] = parameter(
        None, help="interval between samples", unit=_MFT,
        default_text="1, or less if the paper's strip needs more samples")
    dump_every: Optional[float] = parameter(
        None, help="interval between frames (the strips' sums: profiles, strip energies, "
        "covariances)", unit=_MFT, default_text="2, at most production/25")
    np: int = parameter(1, help=_NP_VIBRATED)
    dsmc_step: float = parameter(0.1, help="DSMC time step", unit="mean free times")
    cell_shape: Optional[str] = parameter(None, help="DSMC cells: a grid of NX x NY cells or "
                                          "NX slabs along x", choices=CELL_SHAPES,
                                          default_text=DEFAULT_CELL_SHAPE)
    cell_width: float = parameter(0.1, help="DSMC slab width (cell_shape slab)",
                                  unit="mean free paths")
    cell_size: float = parameter(DEFAULT_CELL_SIZE, help="DSMC grid: side of the cells "
                                 "(cell_shape grid)", unit="mean free paths")
    enskog: bool = parameter(False, help="DSMC: multiply the collision rate by the contact "
                                         "value chi(n)")
    overlap: float = parameter(0.015, help=_OVERLAP, unit="sigma")
    steps_per_contact: float = parameter(35.0, help=_STEPS_PER_CONTACT)
    tc: float = parameter(0.0, help=_TC, unit="mean free times")
    restart_every: Optional[float] = parameter(
        None, help="interval between restart files (0: none)", unit=_MFT,
        default_text="about 20 per run")
    snapshot_every: Optional[float] = parameter(
        None, help="interval between snapshots of every disk, for MDAnalysis (0: none)",
        unit=_MFT, default_text=f"{SNAPSHOTS_PER_RUN} per run")

    d = 2

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        _remember_typed(self)
        check_choice("method", self.method, VIBRATED_METHODS)
        check_choice("wall", self.wall, WALLS)
        md = self.method == "md-vibrated"
        edmd = self.method == "edmd-vibrated"
        set_("N", check_int("N", self.N, 10, N_MAX))
        set_("density", check_float("density", self.density, DENSITY_MIN, 0.3, lo_open=False))
        set_("H", check_float("H", self.H, 2.0, self.N / (2.0 * self.density), valid=(
            f"2 < H <= N/(2 density) = {short_number(self.N / (2.0 * self.density))} (a width "
            "L = N/(H density) >= 2)")))
        if edmd:
            _check_edmd_side(self, "H", self.L, 1, "N/(density "
                             f"{EDMD_SIDE_MIN:.4g}) = {short_number(self.L * self.H / EDMD_SIDE_MIN)}")
        if md or edmd:
            free = self.H - 1.2  # create_atoms ... inner: 0.6 < x < H - 0.6
            phi = self.N * math.pi / 4.0 / (free * self.L)
            if phi > MD_INSERT_PACKING_MAX:
                n_max = MD_INSERT_PACKING_MAX * free / (self.H * math.pi / 4.0)
                fail("density", typed(self, "density"), f"density <= {short_number(n_max)} for "
                      f"{self.method} at H={self.H:g} (the disks are inserted without overlap in 0.6 < x < H-0.6, "
                      f"at a packing fraction <= {MD_INSERT_PACKING_MAX:g}; here {phi:.3g})")
        set_("alpha", check_float("alpha", self.alpha, 0.0, 1.0, hi_open=True))
        set_("seed", check_int("seed", self.seed, 1, SEED_MAX))
        t_range = f"[{T_MIN:g}, {T_MAX:g}]"
        if self.wall == "thermal":
            set_("T0", check_float("T0", self.T0, T_MIN, T_MAX, lo_open=False,
                              why="the wall temperature"))
            _unused(self, "alpha_w", "the thermal wall re-emits disks at T0: alpha_w is the "
                    "restitution of the sawtooth and sine walls")
        else:
            _unused(self, "T0", f"T0 is the thermal wall's temperature; the {self.wall} wall's "
                    "scale is " + ("V^2" if self.wall == "sawtooth" else "(A omega)^2"))
            set_("alpha_w", check_float("alpha_w", self.alpha_w, 0.0, 1.0))
        if self.wall == "sawtooth":
            if self.V is None:
                fail("V", None, "V > 0 (required for the sawtooth wall)")
            v_lo, v_hi = math.sqrt(T_MIN), math.sqrt(T_MAX)
            set_("V", check_float("V", self.V, v_lo, v_hi, lo_open=False,
                             why=f"the temperature scale V^2 within {t_range}"))
        elif self.V is not None:
            fail("V", typed(self, "V"), "unset unless wall = sawtooth")
        if self.wall == "sine":
            if self.A is None or self.omega is None:
                fail("A" if self.A is None else "omega", MISSING,
                      "A > 0 and omega > 0 (required for the sine wall)")
            a_max = SINE_STROKE_MAX * self.H / 2.0
            set_("A", check_float("A", self.A, A_MIN, a_max, lo_open=False, valid=(
                f"{A_MIN:g} <= A <= H/4 = {short_number(a_max)} (the wall moves between x = -A and "
                f"x = A: its stroke 2A may take at most half of H={self.H:g})")))
            set_("omega", check_float("omega", self.omega, 0.0))
            v_lo, v_hi = math.sqrt(T_MIN) / self.A, math.sqrt(T_MAX) / self.A
            if not v_lo <= self.omega <= v_hi:
                fail("omega", typed(self, "omega"), f"{short_number(v_lo)} <= omega <= "
                     f"{short_number(v_hi)} at A={self.A:g} (the temperature scale "
                     f"(A omega)^2 within {t_range})")
        elif self.A is not None or self.omega is not None:
            fail("A" if self.A is not None else "omega", self.A if self.A is not None else self.omega,
                  "unset unless wall = sine")
        set_("np", check_int("np", self.np, 1, NP_MAX))
        if edmd and self.np != 1:
            fail("np", typed(self, "np"), f"1 for {self.method}")
        if md or edmd:
            _unused(self, "dsmc_step", "dsmc_step is the DSMC time step")
            _unused(self, "cell_shape", "cell_shape is the shape of the DSMC cells")
            _unused(self, "cell_width", "cell_width is the width of the DSMC slabs")
            _unused(self, "cell_size", "cell_size is the side of the DSMC grid's cells")
            _unused(self, "enskog", "enskog is an option of the DSMC")
        else:
            set_("dsmc_step", check_float("dsmc_step", self.dsmc_step, INTERVAL_MIN, 0.5,
                                     lo_open=False, why="mean free times"))
            _validate_dsmc_cells(self, set_)
            if not isinstance(self.enskog, bool):
                fail("enskog", typed(self, "enskog"), "true | false (command line: yes | no)")
        _validate_run_control(self, set_, md)
        from analysis.vibrated_limits import fewest_production_frames

        production = self.production
        fewest = fewest_production_frames()
        least = math.ceil(fewest / EXTEND_MAX_FACTOR)
        if self.dump_every is not None:
            set_("dump_every", check_float(
                "dump_every", self.dump_every, INTERVAL_MIN, production / least, lo_open=False,
                valid=f"{INTERVAL_MIN:g} <= dump_every <= production/{least} = "
                      f"{short_number(production / least)} (at least {least} frames: extended "
                      f"at most {EXTEND_MAX_FACTOR:g} times, the production reaches the "
                      f"{fewest} the profile's error bars need)"))
        if self.snapshot_every is not None:
            total = self.equilibration + production
            set_("snapshot_every", check_float(
                "snapshot_every", self.snapshot_every, 0.0, total, lo_open=False,
                valid=f"0 (no snapshots) or 0 < snapshot_every <= equilibration + production = "
                      f"{short_number(total)} mean free times"))
        _validate_vibrated_analysis(self)

    # -- derived ----------------------------------------------------------------
    @property
    def L(self) -> float:
        """Width of the periodic direction, L = N/(H density)."""
        return self.N / (self.H * self.density)

    template = HomogeneousParameters.template

    @property
    def T_ref(self) -> float:
        """Temperature scale of the wall: T0, V^2 or (A omega)^2."""
        return {"thermal": self.T0, "sawtooth": (self.V or 0.0) ** 2,
                "sine": ((self.A or 0.0) * (self.omega or 0.0)) ** 2}[self.wall]

    @property
    def mean_free_path(self) -> float:
        """lambda at the mean density (:func:`analysis.theory.mean_free_path`)."""
        from analysis import theory

        return theory.mean_free_path(self.density, 2)

    @property
    def equilibration(self) -> float:
        """Mean free times discarded as transient (equilibrate, or its default)."""
        if self.equilibrate is not None:
            return self.equilibrate
        from analysis import theory

        return theory.equilibration_time(self.alpha, "vibrated",
                                               self.H / self.mean_free_path)

    @property
    def restart_every_collisions(self) -> float:
        if self.restart_every is not None:
            return self.restart_every
        return (self.equilibration + self.production) / 20.0

    @property
    def dump_interval(self) -> float:
        """Mean free times between frames: dump_every, or DUMP_EVERY_DEFAULT, at most
        production/25 (the frames the validation asks of a given dump_every) and at least
        sample_every."""
        if self.dump_every is not None:
            return self.dump_every
        from analysis.vibrated_limits import fewest_production_frames

        least = math.ceil(fewest_production_frames() / EXTEND_MAX_FACTOR)
        return max(min(DUMP_EVERY_DEFAULT, self.production / least), self.sample_interval)

    @property
    def sample_interval(self) -> float:
        """Mean free times between samples: sample_every, or SAMPLE_EVERY_DEFAULT, at most
        production/50 (the samples the validation asks of a given sample_every) and
        production over the samples the paper's strip needs
        (analysis.vibrated_limits.strip_samples_needed), at least INTERVAL_MIN."""
        if self.sample_every is not None:
            return self.sample_every
        from analysis.homogeneous import MIN_PRODUCTION_SAMPLES
        from analysis.vibrated_limits import strip_samples_needed

        least = round(MIN_PRODUCTION_SAMPLES / EXTEND_MAX_FACTOR)
        every = min(SAMPLE_EVERY_DEFAULT, self.production / least)
        needed = strip_samples_needed(self.N, self.H, self.density, self.alpha)
        if math.isfinite(needed):
            every = min(every, self.production / math.ceil(needed))
        return max(every, INTERVAL_MIN)

    @property
    def snapshot_interval(self) -> float:
        """Mean free times between snapshots: snapshot_every, or the run over
        SNAPSHOTS_PER_RUN (0: none)."""
        if self.snapshot_every is not None:
            return self.snapshot_every
        return (self.equilibration + self.production) / SNAPSHOTS_PER_RUN

    def wall_arguments(self) -> str:
        """Arguments of fix wall/vibrating after the face."""
        if self.wall == "thermal":
            return f"thermal {self.T0:.17g} seed {self.seed}"
        if self.wall == "sawtooth":
            return f"sawtooth {self.V:.17g} alpha_w {self.alpha_w:.17g}"
        return f"sine {self.A:.17g} {self.omega:.17g} alpha_w {self.alpha_w:.17g} position 0.0"

    @property
    def cells(self) -> tuple[int, int]:
        """(NX, NY): the cells of fix dsmc (dsmc-vibrated), NX = :func:`slab_count` slabs of
        width cell_width lambda (NY = 1) or the :func:`grid_cells` of side cell_size lambda;
        independent of np."""
        lam = self.mean_free_path
        if self.cell_shape == "slab":
            return slab_count(self.H, self.cell_width * lam), 1
        return grid_cells(self.H, self.L, self.cell_size * lam)

    def identity(self) -> dict:
        """The parameters that set the run's numbers (:meth:`key`): every field but np of
        dsmc-vibrated (fix dsmc gives the same numbers on any rank count, so a run may be
        resumed on another; np is an execution detail, recorded in the provenance) and, for
        md-vibrated and edmd-vibrated, the DSMC's cell_shape and cell_size (their keys are
        those of before the grid)."""
        out = self.as_dict()
        drop = ("np",) if self.method == "dsmc-vibrated" else ("cell_shape", "cell_size")
        for name in drop:
            del out[name]
        return out

    as_dict = HomogeneousParameters.as_dict
    key = HomogeneousParameters.key
    from_mapping = classmethod(HomogeneousParameters.from_mapping.__func__)

    def label(self) -> str:
        return (f"{self.method} N={self.N} H={self.H:g} rho={self.density:g} alpha={self.alpha!r} "
                f"{self.wall} seed={self.seed}")


def run_from_mapping(params: dict):
    """A HomogeneousParameters or, for the methods of VIBRATED_METHODS, a VibratedParameters, validated."""
    if not isinstance(params, dict):
        fail("run", params, "a table of run parameters")
    check_choice("method", params.get("method", MISSING), METHODS + VIBRATED_METHODS)
    cls = VibratedParameters if params["method"] in VIBRATED_METHODS else HomogeneousParameters
    return cls.from_mapping(params)
