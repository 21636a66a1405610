"""Bad inputs of every command: one line ``granfluct: error: <name>=<value
as typed> is invalid: valid range is ...``, exit code 2, nothing written, no LAMMPS.

Each case is an argv (with files written first: run configs, sweep files, presets) and the
text the error line must hold.  The commands' workers are replaced by stubs that raise
``Accepted`` (a bad input that reaches them was accepted silently), and the MD restitution
calibration by the identity, so no case starts LAMMPS.  A few good inputs at the edges must
reach the stubs.  ``python tests/test_validation.py`` prints how each case fares (used for
docs/bad_inputs.md, also against an older tree put first on PYTHONPATH).
"""
from __future__ import annotations

import contextlib
import importlib
import io
import os
import subprocess
import sys
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from unittest import mock

import numpy as np
import pytest


class Accepted(BaseException):
    """A worker stub was reached: the input passed validation."""


def _accept(*args, **kwargs):
    raise Accepted()


STUBS = [("workflow.runner", "run_system", _accept), ("workflow.sweep", "run_sweep", _accept),
         ("workflow.reproduce", "reproduce", _accept), ("workflow.demo", "demo", _accept),
         ("analysis.figures", "homogeneous_figures", _accept),
         ("analysis.figures_vibrated", "vibrated_figures", _accept),
         ("workflow.plan", "measure_restitution", lambda alpha, *a, **k: alpha)]


@dataclass
class Case:
    id: str
    argv: list
    expect: str = ""           # substring of the error line (the parameter and its value)
    name: str = ""             # the parameter the message must name (looser check)
    files: dict = field(default_factory=dict)  # name -> text (or bytes), under the tmp dir
    good: bool = False         # a valid input at an edge: must reach the worker stub
    argparse: bool = False     # left to argparse (usage + one line, exit 2)
    pre: str = ""              # "outfile": --out exists as a file; "runs": a tree of runs

    def __post_init__(self):
        if not self.name and self.expect:
            self.name = self.expect.split("=")[0].split(" is required")[0].split(" entry")[0]


CASES: list[Case] = []


def add(*cases):
    CASES.extend(cases)


# ---------------------------------------------------------------------------- run
BASE = {"dsmc": ["--N", "100", "--alpha", "0.5", "--thermostat", "stochastic", "--seed", "1",
                 "--production", "1000"],
        "md-homogeneous": ["--N", "100", "--alpha", "0.5", "--thermostat", "stochastic",
                           "--seed", "1", "--production", "100"],
        "dsmc-vibrated": ["--N", "1000", "--H", "200", "--density", "0.05", "--alpha", "0.99",
                          "--wall", "thermal", "--seed", "1", "--production", "1000"],
        "md-vibrated": ["--N", "100", "--H", "20", "--density", "0.05", "--alpha", "0.9",
                        "--wall", "thermal", "--seed", "1", "--production", "100"]}
BASE["edmd-homogeneous"] = [{"stochastic": "gaussian"}.get(w, w) for w in BASE["dsmc"]]
BASE["edmd-vibrated"] = list(BASE["md-vibrated"])


def run(method, *opts, out="{out}"):
    """argv of `granfluct run METHOD` with the base options, overridden by opts (an option
    followed by None is removed)."""
    base = list(BASE[method])
    opts = list(opts)
    while opts:
        k, v = opts.pop(0), opts.pop(0)
        if k in base:
            i = base.index(k)
            del base[i:i + 2]
        if v is not None:
            base += [k, v]
    return ["run", method] + base + ["--out", out]


def bad_run(method, opt, value, expect=None, *more, **kw):
    name = opt.lstrip("-").replace("-", "_")
    try:
        shown = (float(value), value)[1]  # a number: as typed
    except ValueError:
        shown = repr(value)  # text given for a number: quoted
    if value == "-inf":  # argparse takes it for an option: its own error, naming --alpha
        kw.update(argparse=True, name=opt)
    return Case(f"run-{method}-{name}={value}" + "".join(f"_{m}" for m in more),
                run(method, opt, value, *more), expect or f"{name}={shown}", **kw)


for method in BASE:
    for value in ("1e308", "-0.0", "1", "nan", "inf", "-inf", "0.99999999999999999", "abc", "1.5",
                  "0"):
        add(bad_run(method, "--alpha", value))
    for value in ("1", "0", "-5", "1.5", "1e8", "9223372036854775808", "1e308", "nan", "true"):
        add(bad_run(method, "--N", value))
    for value in ("0", "-1", "2147483648", "1.5", "1e10"):
        add(bad_run(method, "--seed", value))
    for value in ("1e308", "0", "-0.0", "5e-324", "1e15", "nan"):
        add(bad_run(method, "--production", value))
    for value in ("-1", "1e308"):
        add(bad_run(method, "--equilibrate", value))
    for value in ("5e-324", "0", "1e308"):
        add(bad_run(method, "--sample-every", value))
    for value in ("-1", "1e308"):
        add(bad_run(method, "--restart-every", value))
    add(bad_run(method, "--np", "0"))
    add(Case(f"run-{method}-seed-missing", run(method, "--seed", None), "seed is required"))
    add(bad_run(method, "--density", "1e308"), bad_run(method, "--density", "5e-324"),
        bad_run(method, "--density", "-0.0"))

for method in ("dsmc", "md-homogeneous"):
    add(bad_run(method, "--xi2", "1e308"), bad_run(method, "--xi2", "5e-324"),
        bad_run(method, "--xi2", "-1"), bad_run(method, "--xi2", "nan"),
        bad_run(method, "--gamma", "1.0"),
        bad_run(method, "--gamma", "1e308", None, "--thermostat", "gaussian"),
        bad_run(method, "--gamma", "5e-324", None, "--thermostat", "gaussian"),
        bad_run(method, "--gamma", "1e200", None, "--thermostat", "gaussian"),
        bad_run(method, "--xi2", "1.0", None, "--thermostat", "gaussian"),
        bad_run(method, "--d", "4"), bad_run(method, "--d", "2.5"),
        bad_run(method, "--thermostat", "andersen", "thermostat='andersen'"),
        bad_run(method, "--H", "5", "H=5"), bad_run(method, "--wall", "sine", "wall='sine'"),
        bad_run(method, "--enskog", "yes", "enskog=True"))

add(bad_run("dsmc", "--density", "1.2"),
    bad_run("dsmc", "--density", "1.42", None, "--d", "3"),
    bad_run("dsmc", "--density", "1.1548"),
    bad_run("dsmc", "--np", "2"),
    bad_run("dsmc", "--overlap", "0.02"),
    bad_run("dsmc", "--steps-per-contact", "40"),
    bad_run("dsmc", "--alpha", "0.99999999"),                 # default equilibration: 45 GB
    bad_run("dsmc", "--production", "1e11"),     # plan: steps
    bad_run("dsmc", "--equilibrate", "1e11"),
    bad_run("dsmc", "--sample-every", "1e-05"),
    bad_run("dsmc", "--restart-every", "1e300"),
    Case("run-dsmc-N-1e7-long", run("dsmc", "--N", "1e7", "--production", "1e8",
                                    "--sample-every", "1000"), "production=1e8"),
    Case("run-no-method", ["run"] + BASE["dsmc"] + ["--out", "{out}"], "method is required"),
    Case("run-out-missing", ["run", "dsmc"] + BASE["dsmc"], argparse=True, name="--out"),
    Case("run-out-empty", run("dsmc", out=""), "out=''"),
    Case("run-out-file", run("dsmc"), "out=", pre="outfile"),
    Case("run-out-under-file", run("dsmc", out="{out}/sub"), "out=", pre="outfile"),
    )

add(bad_run("md-homogeneous", "--d", "3"), bad_run("md-homogeneous", "--density", "0.5"),
    bad_run("md-homogeneous", "--density", "1e-09"),       # plan: 1e12 steps per collision
    bad_run("md-homogeneous", "--overlap", "1e-09"), bad_run("md-homogeneous", "--overlap", "0.1"),
    bad_run("md-homogeneous", "--steps-per-contact", "1e308"),
    bad_run("md-homogeneous", "--steps-per-contact", "5"),
    bad_run("md-homogeneous", "--np", "1e6"), bad_run("md-homogeneous", "--N", "3"),
    bad_run("md-homogeneous", "--alpha", "0.9999999"),      # default equilibration: 2e11 steps
    bad_run("md-homogeneous", "--production", "1e6"),
    Case("run-md-N-1e7", run("md-homogeneous", "--N", "1e7", "--production", "1000"),
         "production=1000"),                  # 2e14 atom-steps
    )

for method in ("dsmc-vibrated", "md-vibrated", "edmd-vibrated"):
    add(bad_run(method, "--H", "2"), bad_run(method, "--H", "1"), bad_run(method, "--H", "1e308"),
        bad_run(method, "--H", "1e5"), bad_run(method, "--H", "nan"),
        bad_run(method, "--density", "0.31"), bad_run(method, "--density", "0"),
        bad_run(method, "--T0", "0"), bad_run(method, "--T0", "1e308"),
        bad_run(method, "--T0", "5e-324"), bad_run(method, "--T0", "1e21"),
        bad_run(method, "--wall", "sawtooth", "V=None"),
        bad_run(method, "--V", "1", "V=1"),
        bad_run(method, "--V", "1e308", None, "--wall", "sawtooth"),
        bad_run(method, "--V", "5e-324", None, "--wall", "sawtooth"),
        bad_run(method, "--A", "60" if method == "dsmc-vibrated" else "6", None, "--wall", "sine",
                "--omega", "2"),
        bad_run(method, "--omega", "1e308", None, "--wall", "sine", "--A", "0.5"),
        bad_run(method, "--A", "5e-324", None, "--wall", "sine", "--omega", "2"),
        bad_run(method, "--wall", "sine", "omega is required", "--A", "0.5"),
        bad_run(method, "--A", "0.5", "A=0.5"),
        bad_run(method, "--alpha-w", "0", None, "--wall", "sawtooth", "--V", "1"),
        bad_run(method, "--alpha-w", "1.5", None, "--wall", "sawtooth", "--V", "1"),
        bad_run(method, "--alpha-w", "0.5"),
        bad_run(method, "--T0", "2", None, "--wall", "sawtooth", "--V", "1"),
        bad_run(method, "--dump-every", "1e308"), bad_run(method, "--dump-every", "5e-324"),
        bad_run(method, "--wall", "piston", "wall='piston'"),
        bad_run(method, "--xi2", "1", "xi2=1"),
        bad_run(method, "--alpha", "0.9999999999"),        # default equilibration: plan
        bad_run(method, "--production", "1e11"))

add(bad_run("dsmc-vibrated", "--cell-width", "0.5"),
    bad_run("dsmc-vibrated", "--cell-width", "5e-324"),
    bad_run("dsmc-vibrated", "--dsmc-step", "1"), bad_run("dsmc-vibrated", "--dsmc-step", "5e-324"),
    bad_run("dsmc-vibrated", "--dsmc-step", "0"),
    bad_run("dsmc-vibrated", "--enskog", "maybe", "enskog='maybe'"),
    bad_run("dsmc-vibrated", "--np", "2", None, "--cell-shape", "slab"),  # NX = 283 slabs
    bad_run("dsmc-vibrated", "--np", "5", "np=5 is invalid: valid range is a divisor of NY = 12",
            "--cell-shape", "grid"),                                  # 28 x 12 cells
    bad_run("dsmc-vibrated", "--cell-size", "0.1", "cell_size=0.1 is invalid: valid range is "
            "0.6018 <= cell_size <= 10 here (it gives NX x NY = 283 x 128 = 36224 cells for "
            "N = 1000 atoms", "--cell-shape", "grid"),
    bad_run("dsmc-vibrated", "--cell-size", "0.01", None, "--cell-shape", "grid"),
    bad_run("dsmc-vibrated", "--cell-size", "11", None, "--cell-shape", "grid"),
    bad_run("dsmc-vibrated", "--cell-size", "abc", "cell_size='abc'", "--cell-shape", "grid"),
    bad_run("dsmc-vibrated", "--cell-width", "0.2", None, "--cell-shape", "grid"),
    bad_run("dsmc-vibrated", "--cell-size", "2", None, "--cell-shape", "slab"),
    bad_run("dsmc-vibrated", "--cell-shape", "hex", "cell_shape='hex'"),
    bad_run("dsmc-vibrated", "--cell-width", "0.001", None, "--cell-shape", "slab", "--N", "30",
            "--H", "200"),                                            # 28285 slabs, 30 atoms
    bad_run("md-vibrated", "--cell-size", "2"), bad_run("edmd-vibrated", "--cell-size", "2"),
    bad_run("dsmc-vibrated", "--overlap", "0.02"),
    Case("run-dsmc-vibrated-dumps", run("dsmc-vibrated", "--N", "9e6", "--H", "100",
                                        "--snapshot-every", "10"),
         "of frames and snapshots (> 20 GB)"),
    Case("run-dsmc-vibrated-diffusion", run("dsmc-vibrated", "--N", "1e6", "--density", "0.3",
                                            "--H", "3000", "--alpha", "0.999999",
                                            "--dump-every", "40", "--cell-shape", "slab"),
         "H=3000"),
    Case("run-dsmc-vibrated-cells", run("dsmc-vibrated", "--N", "2e6", "--H", "7.8e5",
                                        "--alpha", "0.999999999", "--equilibrate", "0",
                                        "--dump-every", "40", "--cell-shape", "slab"),
         "cell_width=0.1"),
    bad_run("md-vibrated", "--density", "0.3", None, "--H", "2.5"),
    bad_run("md-vibrated", "--enskog", "yes", "enskog=True"),
    bad_run("md-vibrated", "--cell-width", "0.2"), bad_run("md-vibrated", "--dsmc-step", "0.2"),
    bad_run("md-vibrated", "--overlap", "1e-09"))

# event-driven MD: the soft contact's parameters, more ranks, fix edmd's box of >= 3 cells;
# the TC model of edmd only
for method in ("edmd-homogeneous", "edmd-vibrated"):
    add(bad_run(method, "--overlap", "0.02"), bad_run(method, "--steps-per-contact", "40"),
        bad_run(method, "--np", "2", f"np=2 is invalid: valid range is 1 for {method}"),
        bad_run(method, "--tc", "-1"),
        bad_run(method, "--tc", "0.5"), bad_run(method, "--tc", "nan"))
for method in ("dsmc", "md-homogeneous", "dsmc-vibrated", "md-vibrated"):
    add(bad_run(method, "--tc", "1e-4"))
# the white-noise kick interval of edmd-homogeneous: its range, and no other run takes it
for value in ("0", "1e-4", "50", "nan", "inf"):
    add(bad_run("edmd-homogeneous", "--kick-interval", value, None, "--thermostat",
                "stochastic"))
add(bad_run("edmd-homogeneous", "--kick-interval", "0.1", "kick_interval=0.1 is invalid: valid "
            "range is unset (kick_interval is the white-noise kick interval of edmd-homogeneous"),
    bad_run("dsmc", "--kick-interval", "0.1", None, "--thermostat", "stochastic"),
    bad_run("md-homogeneous", "--kick-interval", "0.1", None, "--thermostat", "stochastic"),
    Case("good-edmd-kick-interval", run("edmd-homogeneous", "--thermostat", "stochastic",
                                        "--kick-interval", "1e-3"), good=True))
add(bad_run("edmd-homogeneous", "--xi2", "1.0"), bad_run("edmd-homogeneous", "--density", "0.31"),
    bad_run("edmd-homogeneous", "--density", "0.3", None, "--d", "3", "--N", "2"),
    bad_run("edmd-homogeneous", "--d", "4"),
    bad_run("edmd-homogeneous", "--gamma", "1e308"),
    bad_run("edmd-vibrated", "--H", "700"),                 # width L = 2.9 < 3 cells
    bad_run("edmd-vibrated", "--density", "0.3", None, "--H", "2.5"),
    bad_run("edmd-vibrated", "--enskog", "yes", "enskog=True"),
    bad_run("edmd-vibrated", "--cell-width", "0.2"), bad_run("edmd-vibrated", "--dsmc-step", "0.2"),
    bad_run("edmd-homogeneous", "--production", "1e11"))

# good inputs at the edges: validation must let them through
add(Case("good-dsmc-alpha-5e-324", run("dsmc", "--alpha", "5e-324"), good=True),
    Case("good-dsmc-alpha-0.999-equilibrate", run("dsmc", "--alpha", "0.999999",
                                                  "--equilibrate", "100"), good=True),
    Case("good-dsmc-N-1e3", run("dsmc", "--N", "1e3"), good=True),
    Case("good-dsmc-seed-max", run("dsmc", "--seed", "2147483646"), good=True),
    bad_run("dsmc", "--seed", "2147483647", "seed=2147483647 is invalid: valid range is an "
            "integer 1 <= seed <= 2147483646"),
    Case("good-dsmc-density-2d", run("dsmc", "--density", "1.1547"), good=True),
    Case("good-dsmc-density-3d", run("dsmc", "--density", "1.414", "--d", "3"), good=True),
    Case("good-dsmc-xi2", run("dsmc", "--xi2", "1e-20"), good=True),
    Case("good-dsmc-equilibrate--0", run("dsmc", "--equilibrate", "-0.0"), good=True),
    Case("good-md-alpha-0.999", run("md-homogeneous", "--alpha", "0.999",
                                    "--equilibrate", "20"), good=True),
    Case("good-md-overlap", run("md-homogeneous", "--overlap", "0.001"), good=True),
    Case("good-md-density", run("md-homogeneous", "--density", "0.3"), good=True),
    Case("good-vib-sine", run("dsmc-vibrated", "--wall", "sine", "--A", "50", "--omega", "0.02"),
         good=True),
    Case("good-vib-sawtooth", run("dsmc-vibrated", "--wall", "sawtooth", "--V", "1e-10",
                                  "--alpha-w", "5e-324"), good=True),
    Case("good-vib-density", run("dsmc-vibrated", "--density", "0.3", "--H", "50",
                                 "--cell-shape", "slab"), good=True),
    Case("good-vib-density-grid", run("dsmc-vibrated", "--density", "0.3", "--H", "50",
                                      "--cell-shape", "grid", "--cell-size", "2"), good=True),
    Case("good-vib-grid-edges", run("dsmc-vibrated", "--cell-shape", "grid", "--cell-size",
                                    "0.6018"), good=True),
    Case("good-md-vib-density", run("md-vibrated", "--density", "0.2", "--H", "4"), good=True),
    Case("good-md-vib-thermal", run("md-vibrated", "--T0", "1e20"), good=True),
    Case("good-edmd-3d", run("edmd-homogeneous", "--d", "3", "--N", "9", "--density", "0.3"),
         good=True),
    Case("good-edmd-tc", run("edmd-homogeneous", "--tc", "0.01"), good=True),
    Case("good-edmd-white-noise", run("edmd-homogeneous", "--thermostat", "stochastic",
                                      "--xi2", "1e-20"), good=True),
    Case("good-edmd-vib-sine", run("edmd-vibrated", "--wall", "sine", "--A", "0.5", "--omega",
                                   "2", "--tc", "1e-5"), good=True),
    Case("good-edmd-vib-width", run("edmd-vibrated", "--H", "600", "--alpha", "0.99",
                                    "--dump-every", "0.1"), good=True))

# what the analysis of the vibrated gas needs (analysis.vibrated), refused before the run
# (before: accepted, then a ValueError traceback after the whole simulation)
for method in ("dsmc-vibrated", "md-vibrated", "edmd-vibrated"):
    # a grid of few cells: the 100 disks of a long box fill at most 100 DSMC cells
    cells = ["--cell-shape", "grid", "--cell-size", "10"] if method == "dsmc-vibrated" else []
    add(bad_run(method, "--H", "6", "H=6 is invalid: valid range is H >= 11.17 at density=0.05"),
        bad_run(method, "--H", "9.5", "H=9.5 is invalid: valid range is H >= 11.17"),
        bad_run(method, "--H", "12", "H=12 is invalid: valid range is H >= 13.43 at "
                "density=0.05, A=3", "--wall", "sine", "--A", "3", "--omega", "0.3"),
        bad_run(method, "--alpha", "0.3", "alpha=0.3 is invalid: valid range is 0.345 <= alpha"),
        bad_run(method, "--alpha", "0.3449", "alpha=0.3449 is invalid: valid range is 0.345"),
        bad_run(method, "--alpha", "0.345", "H=", "--N", "100", "--H", "20"),  # a(alpha) ~ 1e4
        bad_run(method, "--H", "538", "H=538 is invalid: valid range is 11.17 <= H <= 537.5",
                "--N", "100", "--alpha", "0.9", "--dump-every", "0.01", *cells),  # E_y pdf
        Case(f"good-{method}-H-fit-edge", run(method, "--H", "11.17", "--N", "100",
                                              "--alpha", "0.9"), good=True),
        Case(f"good-{method}-sine-H-fit-edge", run(method, "--H", "13.43", "--N", "100",
                                                   "--alpha", "0.9", "--wall", "sine", "--A", "3",
                                                   "--omega", "0.3"), good=True),
        Case(f"good-{method}-alpha-0.4", run(method, "--alpha", "0.4", "--N", "100",
                                             "--H", "20"), good=True),
        Case(f"good-{method}-H-pdf-edge", run(method, "--H", "537", "--N", "100", "--alpha",
                                              "0.9", "--sample-every", "0.04", *cells),
             good=True))
add(bad_run("dsmc-vibrated", "--N", "1e7", "H=200 is invalid: valid range is 11.17 <= H <= 167.2"),
    bad_run("dsmc-vibrated", "--dump-every", "50", "dump_every=50 is invalid: valid range is "
            "0.0001 <= dump_every <= production/25 = 40"),     # 20 frames < 25
    bad_run("md-vibrated", "--dump-every", "5", "dump_every=5 is invalid: valid range is 0.0001 "
            "<= dump_every <= production/25 = 4"),
    bad_run("dsmc-vibrated", "--H", "400", "sample_every=2 is invalid: valid range is 0.0001 <= "
            "sample_every <= production/1316", "--N", "100", "--alpha", "0.9",
            "--cell-shape", "grid", "--cell-size", "5", "--sample-every", "2"),  # strip empty
    Case("good-dsmc-vibrated-dump-edge", run("dsmc-vibrated", "--dump-every", "40"), good=True),
    Case("good-md-vibrated-dump-edge", run("md-vibrated", "--dump-every", "4"), good=True))

# strict numbers: what Python's int() and float() also take is text, refused with the range
for text in ("1_0", " 1", "1 ", "\u0661\u0660", "0x10", "1e", "+", "", "\uff11"):
    add(bad_run("dsmc", "--seed", text, f"seed={text!r} is invalid: valid range is an integer"))
for text in ("infinity", "Infinity", "NaN", "0.5_0", " 0.5", "0.5\n", "\u0660.5", "1e-1_0"):
    add(bad_run("dsmc", "--alpha", text, f"alpha={text!r} is invalid: valid range is 0.0 < alpha"))
add(bad_run("dsmc-vibrated", "--H", "2_00", "H='2_00' is invalid"),
    bad_run("md-homogeneous", "--overlap", "1e-2_0", "overlap='1e-2_0' is invalid"),
    Case("good-dsmc-seed-plus", run("dsmc", "--seed", "+5"), good=True),
    Case("good-dsmc-alpha-dot", run("dsmc", "--alpha", ".5", "--N", "1E2"), good=True),
    Case("good-dsmc-seed-leading-zeros", run("dsmc", "--seed", "007"), good=True))

# ---------------------------------------------------------------------------- run --config
RUN_TOML = ('method = "dsmc"\nN = 100\nalpha = 0.5\nthermostat = "stochastic"\nseed = 1\n'
            'production = 1000.0\n')
RUN_TABLE = "[run]\n" + RUN_TOML


def config_case(id, text, expect, good=False, binary=False):
    return Case(f"config-{id}", ["run", "--config", "{tmp}/run.toml", "--out", "{out}"], expect,
                files={"run.toml": text.encode("latin-1") if binary else text}, good=good)


add(config_case("key-beside-run", "seed = 2\n" + RUN_TABLE, "seed=2"),
    config_case("table-beside-run", RUN_TABLE + "[extra]\nx = 1\n", "extra={'x': 1}"),
    config_case("run-not-table", "run = 5\n", "run=5"),
    config_case("N-string", RUN_TOML.replace("N = 100", 'N = "100"'), "N='100'"),
    config_case("N-bool", RUN_TOML.replace("N = 100", "N = true"), "N=True"),
    config_case("alpha-string", RUN_TOML.replace("alpha = 0.5", 'alpha = "0.5"'), "alpha='0.5'"),
    config_case("alpha-bool", RUN_TOML.replace("alpha = 0.5", "alpha = false"), "alpha=False"),
    config_case("alpha-list", RUN_TOML.replace("alpha = 0.5", "alpha = [0.5]"), "alpha=[0.5]"),
    config_case("seed-float", RUN_TOML.replace("seed = 1", "seed = 1.5"), "seed=1.5"),
    config_case("cpp-string", RUN_TOML.replace("1000.0", '"1000"'),
                "production='1000'"),
    config_case("cpp-inf", RUN_TOML.replace("1000.0", "inf"), "production=inf"),
    config_case("unknown-key", RUN_TABLE + "colour = 3\n", "colour=3"),
    config_case("nested-table", RUN_TABLE + "[run.sub]\nx = 1\n", "sub={'x': 1}"),
    config_case("flat-table", RUN_TOML + "[foo]\nx = 1\n", "foo={'x': 1}"),
    config_case("density-1e308", RUN_TOML + "density = 1e308\n", "density=1e+308"),
    config_case("thermostat-int", RUN_TOML.replace('"stochastic"', "1"), "thermostat=1"),
    config_case("method-missing", RUN_TOML.replace('method = "dsmc"\n', ""), "method is required"),
    config_case("enskog-int", 'method = "dsmc-vibrated"\nN = 1000\nH = 200.0\nalpha = 0.9\n'
                'wall = "thermal"\nseed = 1\nproduction = 1000.0\nenskog = 1\n',
                "enskog=1"),
    config_case("invalid-toml", "N = = 3\n", "config="),
    config_case("not-utf8", "N = '\xe9'\n", "config=", binary=True),
    config_case("good-N-float", RUN_TOML.replace("N = 100", "N = 100.0"), "", good=True),
    config_case("good-table", RUN_TABLE, "", good=True),
    Case("config-missing", ["run", "--config", "{tmp}/nope.toml", "--out", "{out}"], "config="),
    Case("config-dir", ["run", "--config", "{tmp}", "--out", "{out}"], "config="))

# ---------------------------------------------------------------------------- sweep
SWEEP_BASE = ('[base]\nmethod = "dsmc"\nthermostat = "gaussian"\nseed = 1\nN = 100\n'
              'production = 1000.0\n')


def sweep_case(id, text, expect, *extra, good=False):
    return Case(f"sweep-{id}", ["sweep", "--config", "{tmp}/sweep.toml", "--out", "{out}",
                                *extra], expect, files={"sweep.toml": text}, good=good)


add(sweep_case("xi2-under-gaussian", SWEEP_BASE + "[grid]\nalpha = [0.5]\nxi2 = [1.0, 2.0]\n",
               "[grid] xi2=[1.0, 2.0]"),
    sweep_case("gamma-under-stochastic", SWEEP_BASE.replace("gaussian", "stochastic")
               + "[grid]\ngamma = [1.0]\nalpha = [0.5]\n", "[grid] gamma=[1.0]"),
    sweep_case("xi2-both-thermostats", SWEEP_BASE.replace('thermostat = "gaussian"\n', "")
               + "[grid]\nthermostat = ['stochastic', 'gaussian']\nxi2 = [1.0]\nalpha = [0.5]\n",
               "[grid] xi2=[1.0]"),
    sweep_case("unknown-key", SWEEP_BASE + "[grid]\ncolour = [1]\n", "[grid] colour=[1]"),
    sweep_case("not-list", SWEEP_BASE + "[grid]\nalpha = 0.5\n", "[grid] alpha=0.5"),
    sweep_case("empty-list", SWEEP_BASE + "[grid]\nalpha = []\n", "[grid] alpha=[]"),
    sweep_case("top-level-key", "jobs = 2\n" + SWEEP_BASE + "[grid]\nalpha = [0.5]\n", "jobs=2"),
    sweep_case("extra-table", SWEEP_BASE + "[grid]\nalpha = [0.5]\n[extra]\nx = 1\n",
               "extra={'x': 1}"),
    sweep_case("no-grid", SWEEP_BASE, "grid is required"),
    sweep_case("base-not-table", "base = 3\n[grid]\nalpha = [0.5]\n", "base=3"),
    sweep_case("alpha-1.5", SWEEP_BASE + "[grid]\nalpha = [0.5, 1.5]\n", "alpha=1.5"),
    sweep_case("alpha-string", SWEEP_BASE + "[grid]\nalpha = ['0.5']\n", "alpha='0.5'"),
    sweep_case("N-bool", SWEEP_BASE.replace("N = 100\n", "") + "[grid]\nN = [true]\nalpha = [0.5]\n",
               "N=True"),
    sweep_case("N-fraction", SWEEP_BASE.replace("N = 100\n", "")
               + "[grid]\nN = [100.5]\nalpha = [0.5]\n", "N=100.5"),
    sweep_case("cpp-string", SWEEP_BASE.replace("1000.0", '"1000"') + "[grid]\nalpha = [0.5]\n",
               "production='1000'"),
    sweep_case("seed-2^31", SWEEP_BASE.replace("seed = 1", "seed = 2147483648")
               + "[grid]\nalpha = [0.5]\n", "seed=2147483648"),
    sweep_case("vibrated-method", SWEEP_BASE.replace('"dsmc"', '"dsmc-vibrated"')
               + "[grid]\nalpha = [0.5]\n", "method='dsmc-vibrated'"),
    sweep_case("gamma-1e308", SWEEP_BASE + "gamma = 1e308\n[grid]\nalpha = [0.5]\n",
               "gamma=1e+308"),
    sweep_case("density-1.2", SWEEP_BASE + "[grid]\nalpha = [0.5]\ndensity = [0.1, 1.2]\n",
               "density=1.2"),
    sweep_case("too-many-runs", SWEEP_BASE.replace("seed = 1\n", "").replace("N = 100\n", "")
               + "[grid]\nalpha = [%s]\nseed = [%s]\nN = [%s]\n" % (
                   ", ".join(f"0.{i + 1:03d}" for i in range(100)),
                   ", ".join(str(i + 1) for i in range(100)),
                   ", ".join(str(i + 10) for i in range(100))), "[grid]="),
    sweep_case("plan-alpha", SWEEP_BASE + "[grid]\nalpha = [0.5, 0.99999999]\n",
               "alpha=0.99999999"),
    sweep_case("jobs-0", SWEEP_BASE + "[grid]\nalpha = [0.5]\n", "jobs=0", "--jobs", "0"),
    sweep_case("jobs--1", SWEEP_BASE + "[grid]\nalpha = [0.5]\n", "jobs=-1", "--jobs", "-1"),
    sweep_case("jobs-1.5", SWEEP_BASE + "[grid]\nalpha = [0.5]\n", "jobs=1.5", "--jobs", "1.5"),
    sweep_case("jobs-1e9", SWEEP_BASE + "[grid]\nalpha = [0.5]\n", "jobs=1e9", "--jobs", "1e9"),
    sweep_case("good", SWEEP_BASE + "equilibrate = 30.0\n[grid]\nalpha = [0.5, 0.999]\n", "",
               good=True),
    sweep_case("good-jobs-1", SWEEP_BASE + "[grid]\nalpha = [0.5]\n", "", "--jobs", "1", good=True),
    sweep_case("good-grid-overrides-base", SWEEP_BASE + "alpha = 0.3\n[grid]\nalpha = [0.5]\n",
               "", good=True),
    Case("sweep-out-file", ["sweep", "--config", "{tmp}/sweep.toml", "--out", "{out}"], "out=",
         files={"sweep.toml": SWEEP_BASE + "[grid]\nalpha = [0.5]\n"}, pre="outfile"),
    Case("sweep-config-missing", ["sweep", "--config", "{tmp}/nope.toml", "--out", "{out}"],
         "config="))

# ---------------------------------------------------------------------------- study
S3 = ["study", "section3", "--out", "{out}"]
S2 = ["study", "section2-scan", "--out", "{out}"]
add(Case("study-jobs-0", S3 + ["--jobs", "0"], "jobs=0"),
    Case("study-seed-0", S3 + ["--seed", "0"], "seed=0"),
    Case("study-seed-2^31", S3 + ["--seed", "2147483648"], "seed=2147483648"),
    Case("study-seed-abc", S3 + ["--seed", "abc"], "seed='abc'"),
    Case("study-statistics", S3 + ["--statistics", "huge"], "statistics='huge'"),
    Case("study-s3-scan", S3 + ["--scan", "L"], "scan='L'"),
    Case("study-s3-sizes", S3 + ["--sizes", "100"], "sizes='100'"),
    Case("study-s3-relax", S3 + ["--relax-factor", "30"], "relax_factor=30"),
    Case("study-s3-overlap", S3 + ["--overlap", "0.02"], "overlap=0.02"),
    Case("study-out-file", S3, "out=", pre="outfile"),
    Case("study-s2-scan", S2 + ["--scan", "X"], "scan='X'"),
    Case("study-s2-sizes-5", S2 + ["--sizes", "5"], "sizes='5'"),
    Case("study-s2-sizes-abc", S2 + ["--sizes", "100,abc"], "sizes='100,abc'"),
    Case("study-s2-sizes-1e8", S2 + ["--sizes", "1e8"], "sizes='1e8'"),
    Case("study-s2-sizes-frac", S2 + ["--sizes", "100.5"], "sizes='100.5'"),
    Case("study-s2-relax-1", S2 + ["--relax-factor", "1"], "relax_factor=1"),
    Case("study-s2-relax-1e308", S2 + ["--relax-factor", "1e308"], "relax_factor=1e308"),
    Case("study-s2-relax-nan", S2 + ["--relax-factor", "nan"], "relax_factor=nan"),
    Case("study-s2-relax-plan", S2 + ["--relax-factor", "1e6"], "production="),
    Case("study-s2-statistics", S2 + ["--statistics", "full"], "statistics='full'"),
    Case("study-s2-overlap-dsmc", S2 + ["--overlap", "0.02"], "overlap=0.02"),
    Case("study-s2-overlap-md", S2 + ["--method", "md-vibrated", "--overlap", "1e-9"],
         "overlap=1e-9"),
    Case("study-s2-md-long", S2 + ["--method", "md-vibrated"], "production="),
    Case("study-s2-jobs", S2 + ["--jobs", "-3"], "jobs=-3"),
    Case("study-s3-method", S3 + ["--method", "md-vibrated"], "method='md-vibrated'"),
    Case("study-s2-method", S2 + ["--method", "edmd-homogeneous"], "method='edmd-homogeneous'"),
    Case("study-s2-overlap-edmd", S2 + ["--method", "edmd-vibrated", "--overlap", "0.02"],
         "overlap=0.02"),
    Case("good-study-s3-edmd", S3 + ["--method", "edmd-homogeneous"], good=True),
    Case("good-study-s2-edmd", S2 + ["--method", "edmd-vibrated", "--sizes", "100,300"],
         good=True),
    Case("good-study-s3", S3 + ["--seed", "1e3"], good=True),
    Case("good-study-s3-full", S3 + ["--statistics", "full"], good=True),
    Case("good-study-s2", S2 + ["--sizes", "100,300", "--relax-factor", "20"], good=True),
    Case("good-study-s2-md", S2 + ["--method", "md-vibrated", "--sizes", "100,300"], good=True))

# ---------------------------------------------------------------------------- reproduce
def preset_case(id, text, expect, *extra, good=False):
    return Case(f"reproduce-{id}", ["reproduce", "--preset", "{tmp}/p.toml", "--out", "{out}",
                                    *extra], expect, files={"p.toml": text}, good=good)


add(Case("reproduce-missing", ["reproduce", "--preset", "nonexistent", "--out", "{out}"],
         "preset='nonexistent'"),
    Case("reproduce-dir", ["reproduce", "--preset", "{tmp}", "--out", "{out}"], "preset="),
    preset_case("invalid-toml", "[homogeneous\n", "preset="),
    preset_case("production-string", "[homogeneous]\nproduction = 'lots'\n", "[homogeneous] production='lots'"),
    preset_case("production-bool", "[homogeneous]\nproduction = true\n", "[homogeneous] production=True"),
    preset_case("production-1e308", "[homogeneous]\nproduction = 1e308\n", "[homogeneous] production=1e+308"),
    preset_case("production-run", "[homogeneous]\nproduction = 1e11\n", "production="),
    preset_case("production-plan", "[homogeneous]\nproduction = 1e8\n", "production="),
    preset_case("sizes-frac", "[homogeneous]\nsizes = [100.5]\n", "[homogeneous] sizes=100.5"),
    preset_case("sizes-1e9", "[homogeneous]\nsizes = [1000000000]\n", "[homogeneous] sizes="),
    preset_case("alphas", "[homogeneous]\nalphas = [0.5, 1.2]\n", "[homogeneous] alphas="),
    preset_case("alphas-plan", "[homogeneous]\nalphas = [0.99999999]\n",
                "production="),
    preset_case("xi2-factors", "[homogeneous]\nxi2_factors = [1e-40]\n", "xi2="),
    preset_case("seed-2^31", "seed = 2147483648\n", "seed=2147483648"),
    preset_case("seed-bool", "seed = true\n", "seed=True"),
    preset_case("name-path", "name = '../x'\n", "name='../x'"),
    preset_case("name-int", "name = 5\n", "name=5"),
    preset_case("section-not-table", "homogeneous = 5\n", "homogeneous=5"),
    preset_case("unknown-table", "[md]\ncpp = 1.0\n", "md={'cpp': 1.0}"),
    preset_case("unknown-top-key", "foo = 1\n", "foo=1"),
    preset_case("unknown-key", "[homogeneous]\nsize = [100]\n", "[homogeneous] size=[100]"),
    preset_case("vib-N-string", "[vibrated]\nN = '1000'\n", "[vibrated] N='1000'"),
    preset_case("vib-density", "[vibrated]\ndensity = 0.5\n", "[vibrated] density=0.5"),
    preset_case("vib-H-1e308", "[vibrated]\nH = 1e308\n", "[vibrated] H=1e+308"),
    preset_case("vib-H-run", "[vibrated]\nH = 1e9\n", "H=1000000000.0"),
    preset_case("vib-walls", "[vibrated]\nwalls = ['thermal', 'piston']\n", "walls entry 'piston'"),
    preset_case("vib-md-overlap", "[vibrated]\nmd_overlap = 0.2\n", "md_overlap=0.2"),
    preset_case("md-np-0", "[md_homogeneous]\nnp = 0\n", "[md_homogeneous] np=0"),
    preset_case("md-np-1e6", "[md_homogeneous]\nnp = 1000000\n", "np=1000000"),
    preset_case("relax-5", "[scans]\nrelax_factor = 5.0\n", "relax_factor=5.0"),
    preset_case("relax-1e308", "[scans]\nrelax_factor = 1e308\n", "relax_factor=1e+308"),
    preset_case("local-density", "[localenergy]\ndensity = 1e-12\n", "density=1e-12"),
    preset_case("jobs-0", "", "jobs=0", "--jobs", "0"),
    preset_case("good-mini", (Path(__file__).parent / "data" / "mini.toml").read_text(), "",
                good=True),
    Case("reproduce-out-file", ["reproduce", "--preset", "{tmp}/p.toml", "--out", "{out}"],
         "out=", files={"p.toml": ""}, pre="outfile"),
    Case("reproduce-out-under-file", ["reproduce", "--preset", "{tmp}/p.toml", "--out",
                                      "{out}/x"], "out=", files={"p.toml": ""}, pre="outfile"))

# ---------------------------------------------------------------------------- theory
T = ["theory"]
add(Case("theory-alpha-1e308", T + ["sigma_E2", "--thermostat", "gaussian", "--alpha", "1e308"],
         "alpha=1e308"),
    Case("theory-alpha--0", T + ["a2", "--thermostat", "gaussian", "--alpha", "-0.0"],
         "alpha=-0.0"),
    Case("theory-alpha-nan", T + ["sigma_E2", "--thermostat", "stochastic", "--alpha", "nan"],
         "alpha=nan"),
    Case("theory-alpha-abc", T + ["sigma_E2", "--thermostat", "stochastic", "--alpha", "abc"],
         "alpha='abc'"),
    Case("theory-alpha-1-temperature", T + ["temperature", "--thermostat", "gaussian",
                                            "--alpha", "1"], "alpha=1"),
    Case("theory-d-4", T + ["sigma_E2", "--thermostat", "gaussian", "--alpha", "0.5", "--d", "4"],
         "d=4"),
    Case("theory-d-2.5", T + ["a2", "--thermostat", "gaussian", "--alpha", "0.5", "--d", "2.5"],
         "d=2.5"),
    Case("theory-density-1.2", T + ["temperature", "--thermostat", "gaussian", "--alpha", "0.5",
                                    "--density", "1.2"], "density=1.2"),
    Case("theory-density-1e-308", T + ["temperature", "--thermostat", "stochastic", "--alpha",
                                       "0.5", "--density", "1e-308"], "density=1e-308"),
    Case("theory-density-sigma_E2", T + ["sigma_E2", "--thermostat", "gaussian", "--alpha", "0.5",
                                       "--density", "0.1"], "density=0.1"),
    Case("theory-param-1e308", T + ["temperature", "--thermostat", "gaussian", "--alpha", "0.5",
                                    "--param", "1e308"], "param=1e308"),
    Case("theory-param-5e-324", T + ["temperature", "--thermostat", "stochastic", "--alpha", "0.5",
                                     "--param", "5e-324"], "param=5e-324"),
    Case("theory-param-0", T + ["temperature", "--thermostat", "stochastic", "--alpha", "0.5",
                                "--param", "0"], "param=0"),
    Case("theory-param-a2", T + ["a2", "--thermostat", "stochastic", "--alpha", "0.5",
                                 "--param", "2"], "param=2"),
    Case("theory-thermostat", T + ["a2", "--thermostat", "andersen", "--alpha", "0.5"],
         argparse=True, name="--thermostat"),
    Case("theory-quantity", T + ["nonsense", "--thermostat", "gaussian", "--alpha", "0.5"],
         argparse=True, name="quantity"))

# ---------------------------------------------------------------------------- figures, demo
add(Case("figures-runs-missing", ["figures", "--runs", "{tmp}/nope", "--out", "{out}"], "runs="),
    Case("figures-runs-empty", ["figures", "--runs", "{tmp}/empty", "--out", "{out}"], "runs=",
         files={"empty/README": "no runs"}),
    Case("figures-runs-file", ["figures", "--runs", "{tmp}/f.txt", "--out", "{out}"], "runs=",
         files={"f.txt": "x"}),
    Case("figures-out-file", ["figures", "--runs", "{tmp}/runs", "--out", "{out}"], "out=",
         pre="outfile runs"),
    Case("good-figures", ["figures", "--runs", "{tmp}/runs", "--out", "{out}"], pre="runs",
         good=True),
    Case("demo-jobs-0", ["demo", "--out", "{out}", "--jobs", "0"], "jobs=0"),
    Case("demo-jobs-abc", ["demo", "--out", "{out}", "--jobs", "abc"], "jobs='abc'"),
    Case("demo-out-file", ["demo", "--out", "{out}"], "out=", pre="outfile"),
    Case("demo-out-under-file", ["demo", "--out", "{out}/x/y"], "out=", pre="outfile"),
    Case("demo-out-empty", ["demo", "--out", ""], "out=''"))


# ---------------------------------------------------------------------------- no input
# reaches a traceback.  A config file's keys that are options of the command, not run
# parameters (before: TypeError: multiple values for 'out'), and a method that clashes
add(config_case("out", RUN_TABLE + 'out = "elsewhere"\n', "out='elsewhere' is invalid: valid "
                "range is unset in a config file"),
    config_case("out-flat", RUN_TOML + 'out = "elsewhere"\n', "out='elsewhere'"),
    config_case("force", RUN_TABLE + "force = true\n", "force=True is invalid: valid range is "
                "unset in a config file"),
    config_case("config", RUN_TABLE + 'config = "other.toml"\n', "config='other.toml'"),
    Case("config-method-clash", ["run", "md-homogeneous", "--config", "{tmp}/run.toml", "--out",
                                 "{out}"], "method='dsmc' is invalid: valid range is "
         "md-homogeneous (the method given on the command line)", files={"run.toml": RUN_TOML}),
    Case("good-config-method-same", ["run", "dsmc", "--config", "{tmp}/run.toml", "--out",
                                     "{out}"], files={"run.toml": RUN_TABLE}, good=True),
    Case("config-empty-path", ["run", "dsmc", "--config", "", "--out", "{out}"] + BASE["dsmc"],
         "config='' is invalid: valid range is a TOML file (the path is empty)"))

# repeated values: the same run twice (before: deduplicated in silence, or computed twice
# into one directory)
NO_N = SWEEP_BASE.replace("N = 100\n", "")
add(sweep_case("N-repeated-as-float", NO_N + "[grid]\nN = [100, 100.0]\nalpha = [0.5]\n",
               "[grid] N=[100, 100.0] is invalid: valid range is a list of distinct N values"),
    sweep_case("N-repeated-1e2", NO_N + "[grid]\nN = [100, 1e2]\nalpha = [0.5]\n",
               "[grid] N=[100, 100.0] is invalid"),
    sweep_case("seed-repeated", SWEEP_BASE.replace("seed = 1\n", "")
               + "[grid]\nseed = [1, 1.0]\nalpha = [0.5]\n", "[grid] seed=[1, 1.0] is invalid"),
    sweep_case("thermostat-repeated", SWEEP_BASE.replace('thermostat = "gaussian"\n', "")
               + "[grid]\nthermostat = ['gaussian', 'gaussian']\nalpha = [0.5]\n",
               "[grid] thermostat=['gaussian', 'gaussian'] is invalid"),
    sweep_case("jobs-underscore", SWEEP_BASE + "[grid]\nalpha = [0.5]\n", "jobs='2_0'",
               "--jobs", "2_0"),
    sweep_case("good-alpha-close", SWEEP_BASE + "[grid]\nalpha = [0.5, 0.5000000000000001]\n",
               "", good=True),
    Case("sweep-config-empty-path", ["sweep", "--config", "", "--out", "{out}"], "config=''"),
    Case("study-s2-sizes-repeated", S2 + ["--sizes", "100,100"], "sizes='100,100' is invalid: "
         "valid range is a comma-separated list of distinct integers"),
    Case("study-s2-sizes-repeated-1e2", S2 + ["--sizes", "100,1e2"], "sizes='100,1e2'"),
    Case("study-s2-sizes-blank", S2 + ["--sizes", "100, 300"], "sizes='100, 300'"),
    Case("study-s2-sizes-underscore", S2 + ["--sizes", "1_00"], "sizes='1_00'"),
    Case("study-seed-underscore", S3 + ["--seed", "1_0"], "seed='1_0'"),
    Case("study-s2-relax-blank", S2 + ["--relax-factor", " 30"], "relax_factor=' 30'"),
    Case("study-s2-scan-empty", S2 + ["--scan", ""], "scan=''"),
    Case("study-s3-method-empty", S3 + ["--method", ""], "method=''"),
    Case("good-study-s2-sizes-1e2", S2 + ["--sizes", "1e2,300"], good=True),
    Case("theory-d-blank", T + ["a2", "--thermostat", "gaussian", "--alpha", "0.5", "--d", " 2"],
         "d=' 2'"),
    Case("theory-alpha-infinity", T + ["a2", "--thermostat", "gaussian", "--alpha", "Infinity"],
         "alpha='Infinity'"),
    Case("demo-jobs-arabic", ["demo", "--out", "{out}", "--jobs", "\u0661"], "jobs='\u0661'"),
    Case("figures-runs-empty-path", ["figures", "--runs", "", "--out", "{out}"], "runs=''"),
    Case("status-empty-path", ["status", ""], "DIR=''"),
    Case("reproduce-preset-empty-path", ["reproduce", "--preset", "", "--out", "{out}"],
         "preset=''"),
    Case("reproduce-out-empty-path", ["reproduce", "--preset", "{tmp}/p.toml", "--out", ""],
         "out=''", files={"p.toml": ""}))

# a preset's name is the default output directory: one that reads as it is named
for what, name in (("blank", "   "), ("leading-blank", " quick"), ("trailing-blank", "quick "),
                   ("tab", "a\\tb"), ("newline", "a\\nb"), ("escape", "a\\u001bb"), ("dot", "."),
                   ("dotdot", ".."), ("256-bytes", "x" * 256), ("256-bytes-utf8", "\\u00e9" * 128)):
    add(preset_case(f"name-{what}", f'name = "{name}"\n', "name="))
add(preset_case("good-name-unicode", 'name = "r\u00e9sultats 2"\n', "", good=True))

# repeated and empty lists of a preset
for section, key, value in (("vibrated", "walls", "['thermal', 'thermal']"),
                            ("homogeneous", "sizes", "[100, 100]"),
                            ("homogeneous", "sizes", "[100, 100.0]"),
                            ("homogeneous", "alphas", "[0.5, 0.5]"),
                            ("homogeneous", "xi2_factors", "[1.0, 4.0, 4.0]"),
                            ("homogeneous", "elastic_sizes", "[100, 100]"),
                            ("homogeneous", "elastic_alphas", "[0.995, 0.995]"),
                            ("scans", "square", "[100, 100]"), ("scans", "L", "[300, 300]"),
                            ("scans", "H", "[100, 100]")):
    add(preset_case(f"{section}-{key}-{value}", f"[{section}]\n{key} = {value}\n",
                    f"[{section}] {key}={value} is invalid: valid range is a list of distinct"))
add(preset_case("edmd-walls-repeated", "[vibrated]\nedmd_production = 100.0\n"
                "edmd_walls = ['sine', 'sine']\n", "[vibrated] edmd_walls=['sine', 'sine']"),
    preset_case("thermostats-repeated", "[edmd_homogeneous]\nproduction = 100.0\n"
                "thermostats = ['gaussian', 'gaussian']\n", "thermostats=['gaussian', "),
    preset_case("sizes-empty", "[homogeneous]\nsizes = []\n", "[homogeneous] sizes=() is invalid:"
                " valid range is a non-empty list"),
    preset_case("alphas-empty", "[homogeneous]\nalphas = []\n", "[homogeneous] alphas=()"),
    preset_case("walls-empty", "[vibrated]\nwalls = []\n", "[vibrated] walls=()"),
    preset_case("edmd-walls-empty", "[vibrated]\nedmd_production = 100.0\n"
                "edmd_walls = []\n", "[vibrated] edmd_walls=()"),
    preset_case("thermostats-empty", "[edmd_homogeneous]\nproduction = 100.0\n"
                "thermostats = []\n", "[edmd_homogeneous] thermostats=()"),
    preset_case("elastic-alphas-empty", "[homogeneous]\nelastic_sizes = [100]\n"
                "elastic_alphas = []\n", "[homogeneous] elastic_alphas=()"),
    preset_case("vib-H-fit", "[vibrated]\nH = 6.0\n", "[vibrated] gives an invalid run: H=6.0 "
                "is invalid: valid range is H >= 11.17"),
    preset_case("vib-alpha-pole", "[vibrated]\nalpha = 0.3\n", "alpha=0.3 is invalid"),
    preset_case("good-scans-empty", "[scans]\nsquare = []\nL = []\nH = []\n", "", good=True),
    preset_case("good-xi2-factors-empty", "[homogeneous]\nxi2_factors = []\n", "", good=True))


# ---------------------------------------------------------------------------- the harness
def _prepare(case: Case, tmp: Path) -> list:
    for name, text in case.files.items():
        f = tmp / name
        f.parent.mkdir(parents=True, exist_ok=True)
        (f.write_bytes if isinstance(text, bytes) else f.write_text)(text)
    out = tmp / "out"
    if "outfile" in case.pre:
        out.write_text("not a directory\n")
    if "runs" in case.pre:
        (tmp / "runs" / "r1").mkdir(parents=True)
        (tmp / "runs" / "r1" / "summary.json").write_text("{}")
    return [a.format(out=out, tmp=tmp) for a in case.argv]


def execute(case: Case, tmp: Path, stubs=STUBS) -> dict:
    """Run the case in-process; the outcome, exit code, stderr and whether --out was written."""
    from workflow.cli import main

    argv = _prepare(case, tmp)
    out = tmp / "out"
    before = out.read_text() if out.is_file() else None
    err = io.StringIO()
    result = {"outcome": None, "rc": None, "argparse": False, "tb": ""}
    # every stubbed module imported before the first stub is in place: a module imported
    # under a stub (sweep's `from .runner import run_system`) would keep the stub for good
    modules = [importlib.import_module(mod) for mod, _, _ in stubs]
    with contextlib.ExitStack() as stack:
        for module, (_, attr, new) in zip(modules, stubs):
            stack.enter_context(mock.patch.object(module, attr, new))
        stack.enter_context(contextlib.redirect_stderr(err))
        stack.enter_context(contextlib.redirect_stdout(io.StringIO()))
        try:
            result["rc"] = main(argv)
        except Accepted as exc:
            result["outcome"], result["then"] = "accepted", str(exc)
        except SystemExit as exc:
            result["rc"], result["argparse"] = exc.code, True
        except Exception:
            result["outcome"], result["tb"] = "traceback", traceback.format_exc()
    result["err"] = err.getvalue()
    result["wrote"] = (out.read_text() != before) if before is not None else out.exists()
    return result


def classify(case: Case, r: dict) -> str:
    """ok | silent | traceback | wrong message | late (for the table of docs/bad_inputs.md)."""
    if case.good:
        return "ok" if r["outcome"] == "accepted" else "rejected"
    if r["outcome"] == "accepted":
        return "silent"
    if r["outcome"] == "traceback":
        return "traceback"
    if r["wrote"]:
        return "late"
    if r["rc"] == 0:
        return "silent"
    if r["argparse"] and not case.argparse:  # argparse's own error (type=int, float)
        option = "--" + case.name.replace("_", "-")
        return "argparse" if option in r["err"] else "wrong message"
    named = (f"{case.name}=" in r["err"] or f"{case.name} is required" in r["err"]
             or (case.expect and case.expect in r["err"]) or (case.argparse and case.name in r["err"]))
    return "ok" if named else "wrong message"


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_input(case, tmp_path):
    r = execute(case, tmp_path)
    if case.good:
        assert r["outcome"] == "accepted", (r["rc"], r["err"], r["tb"])
        return
    assert r["outcome"] is None, (r["outcome"], r["tb"] or "reached the worker: accepted")
    assert r["rc"] == 2, r["err"]
    assert not r["wrote"], "--out was written"
    lines = [ln for ln in r["err"].splitlines() if ln.strip()]
    if case.argparse:
        assert lines[-1].startswith("granfluct") and case.name in lines[-1], r["err"]
        return
    assert len(lines) == 1, r["err"]
    line = lines[0]
    assert line.startswith("granfluct: error: "), line
    assert case.expect in line, line
    assert "is invalid: valid range is" in line or "is required: valid range is" in line, line


API_RUN = dict(N=100, alpha=0.5, thermostat="stochastic", seed=1, production=1000.0)
API_BASE = dict(API_RUN, method="dsmc")


class _BytesPath:
    def __fspath__(self):
        return b"out"


@pytest.mark.parametrize("call, expect", [
    (lambda g, t: g.run("dsmc", None, **API_RUN), "out=None is invalid: valid range is a path"),
    (lambda g, t: g.run("dsmc", 5, **API_RUN), "out=5 is invalid: valid range is a path"),
    (lambda g, t: g.run("dsmc", b"out", **API_RUN), "out=b'out' is invalid"),
    (lambda g, t: g.run("dsmc", _BytesPath(), **API_RUN), "out=<"),
    (lambda g, t: g.run("dsmc", t / "out", force="yes", **API_RUN),
     "force='yes' is invalid: valid range is True | False"),
    (lambda g, t: g.run("dsmc", t / "out", force=1, **API_RUN), "force=1 is invalid"),
    (lambda g, t: g.run("dsmc", t / "out", force=None, **API_RUN), "force=None is invalid"),
    (lambda g, t: g.run(3, t / "out", **API_RUN), "method=3 is invalid: valid range is dsmc | "),
    (lambda g, t: g.run(None, t / "out", **API_RUN), "method=None is invalid"),
    (lambda g, t: g.run("dsmc", t / "out", **dict(API_RUN, N=True)), "N=True is invalid"),
    (lambda g, t: g.run("dsmc", t / "out", **dict(API_RUN, alpha=False)), "alpha=False is invalid"),
    (lambda g, t: g.run("dsmc", t / "out", **dict(API_RUN, N=np.float64(100.5))),
     "N=np.float64(100.5) is invalid"),
    (lambda g, t: g.run("dsmc", t / "out", **dict(API_RUN, seed=np.bool_(True))),
     "seed=np.True_ is invalid"),
    (lambda g, t: g.run("dsmc", t / "out", colour=1, **API_RUN), "colour=1 is invalid"),
    (lambda g, t: g.open_run(None), "path=None is invalid: valid range is a path"),
    (lambda g, t: g.open_run(5), "path=5 is invalid"),
    (lambda g, t: g.open_run(t / "none"), "is invalid: valid range is a granfluct run directory"),
    (lambda g, t: g.sweep([], {"alpha": [0.5]}, t / "out"), "base=[] is invalid"),
    (lambda g, t: g.sweep(API_BASE, 5, t / "out"), "grid=5 is invalid"),
    (lambda g, t: g.sweep(API_BASE, {"seed": (1, 2)}, t / "out"), "[grid] seed=(1, 2) is invalid"),
    (lambda g, t: g.sweep(API_BASE, {"seed": [1, 1.0]}, t / "out"), "[grid] seed=[1, 1.0] is"),
    (lambda g, t: g.sweep(API_BASE, {"seed": [1]}, t / "out", jobs="2"), "jobs='2' is invalid"),
    (lambda g, t: g.sweep(API_BASE, {"seed": [1]}, t / "out", jobs=True), "jobs=True is invalid"),
    (lambda g, t: g.sweep(API_BASE, {"seed": [1]}, t / "out", jobs=0), "jobs=0 is invalid"),
    (lambda g, t: g.sweep(API_BASE, {"seed": [1]}, None), "out=None is invalid"),
    (lambda g, t: g.sweep(API_BASE, {"seed": [1]}, 5), "out=5 is invalid"),
    (lambda g, t: g.sweep(API_BASE, {"seed": [1]}, t / "out", note=5), "note=5 is invalid"),
])
def test_api_arguments_are_checked(call, expect, tmp_path, monkeypatch):
    """Every argument of the public API (granfluct.run, open_run, sweep) is type-checked
    like the command line's: a ParameterError of one line, ``<name>=<value> is invalid:
    valid range is ...``, before anything is written (before: bare TypeErrors, or out=5
    and force="yes" taken as they came)."""
    import granfluct
    from workflow import runner, sweep
    from workflow.schema import ParameterError

    monkeypatch.setattr(runner, "run_system", _accept)
    monkeypatch.setattr(sweep, "run_sweep", _accept)
    monkeypatch.chdir(tmp_path)  # a relative out (out=5 once was the directory "5")
    with pytest.raises(ParameterError) as exc:
        call(granfluct, tmp_path)
    msg = str(exc.value)
    assert "\n" not in msg and expect in msg, msg
    assert " is invalid: valid range is " in msg, msg
    assert list(tmp_path.iterdir()) == []


def test_api_takes_numpy_numbers(tmp_path, monkeypatch):
    """A numpy integer or float is a number of the run (stored as int and float): the
    values of an array are what a script passes."""
    import granfluct
    from workflow import runner, schema

    seen = []
    monkeypatch.setattr(runner, "run_system",
                        lambda run, out, force, plan: seen.append(run) or _accept())
    with pytest.raises(Accepted):
        granfluct.run("dsmc", tmp_path / "out", **dict(API_RUN, N=np.int64(100),
                                                       alpha=np.float64(0.5)))
    assert type(seen[0].N) is int and type(seen[0].alpha) is float
    assert seen[0].key("v") == schema.HomogeneousParameters(
        method="dsmc", **API_RUN).key("v")


def test_the_analysis_limits_are_the_analysis_own():
    """The limits the schema checks for the vibrated gas are those of the functions the
    analysis runs: the k grid that theory.charfun_k_points counts is the one
    pdf_energy_charfun refuses beyond its cap; a(alpha) changes sign at a_profile_alpha_min;
    the T0 fit's bins are profile_bins's, and H >= min_fit_wall_distance gives the bins."""
    from analysis import theory
    from analysis import vibrated_limits as vibrated

    T, ell_m = vibrated._theory_profile(30, 20.0, 0.05, 0.9)
    E = np.linspace(1.0, 40.0, 7)
    n = theory.charfun_k_points(float(E.max()), T, ell_m, 30, 1)
    theory.pdf_energy_charfun(E, T, ell_m, 30, 1, max_k_points=n)
    with pytest.raises(ValueError, match=f"needs {n} k points"):
        theory.pdf_energy_charfun(E, T, ell_m, 30, 1, max_k_points=n - 1)
    alpha_min = theory.a_profile_alpha_min(2)
    assert theory.a_profile(alpha_min * (1 + 1e-9), 2) > 0
    assert theory.a_profile(alpha_min * (1 - 1e-9), 2) < 0
    need = vibrated.FIT_MIN_BINS + vibrated.FIT_BINS_MARGIN
    for density in (1e-3, 0.05, 0.3):
        for top in (0.0, 2.0):
            H = vibrated.min_fit_wall_distance(density, top)
            assert vibrated.predicted_fit_bins(H, density, top) >= need
            assert vibrated.predicted_fit_bins(H * (1 - 1e-9), density, top) < need
    assert vibrated.fewest_production_frames() == 100  # 20 blocks of 10 x tau_int 1/2


def test_enough_cases():
    assert sum(not c.good for c in CASES) >= 150
    assert len({c.id for c in CASES}) == len(CASES)


def test_output_dir_not_writable(tmp_path, monkeypatch):
    from workflow import checks

    target = tmp_path / "ro"
    target.mkdir()
    monkeypatch.setattr(checks.os, "access", lambda p, mode: Path(p) != target.resolve())
    with pytest.raises(checks.ParameterError, match=r"out='.*ro/new' is invalid: valid range is a "
                                                    r"writable directory"):
        checks.check_output_dir("out", target / "new")
    assert not (target / "new").exists()
    checks.check_output_dir("out", tmp_path / "fine" / "deeper")  # a new path is fine


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_output_dir_read_only_for_real(tmp_path):
    from workflow.cli import main

    ro = tmp_path / "ro"
    ro.mkdir(mode=0o500)
    assert main(["demo", "--out", str(ro / "demo"), "--jobs", "1"]) == 2
    assert not (ro / "demo").exists()


def test_plan_numbers_name_the_users_parameter():
    """The default equilibration of alpha -> 1 is refused naming alpha, with the numbers."""
    from workflow.checks import check_plan
    from workflow.plan import make_plan
    from workflow.schema import HomogeneousParameters, ParameterError

    run = HomogeneousParameters(method="dsmc", N=100, alpha=0.99999999,
                                thermostat="stochastic", seed=1, production=1000.0)
    with pytest.raises(ParameterError) as exc:
        check_plan(run, make_plan(run))
    msg = str(exc.value)
    assert msg.startswith("alpha=0.99999999 is invalid: valid range is alpha <= 0.99999")
    # the homogeneous DSMC's binary series: 3.2 GB of file, the memory 10 GB of text would take
    assert "1e+08 mean free times" in msg and "of series.dat (> 3.2 GB)" in msg
    assert "give --equilibrate" in msg
    ok = HomogeneousParameters(method="dsmc", N=100, alpha=0.99999999, thermostat="stochastic",
                               seed=1, production=1000.0, equilibrate=1000.0)
    check_plan(ok, make_plan(ok))


def test_every_shipped_configuration_passes_the_plan(monkeypatch):
    """The presets, studies and the demo stay well inside the limits."""
    from workflow import plan
    from workflow.demo import demo_runs
    from workflow.checks import check_runs
    from workflow.preset import load_preset
    from workflow.reproduce import resolve_preset
    from workflow.studies import section2_size_scan, section3_runs

    monkeypatch.setattr(plan, "measure_restitution", lambda alpha, *a, **k: alpha)
    runs = section3_runs("demo") + section3_runs("full") + demo_runs()
    presets = ("quick", "paper", "crosscheck", str(Path(__file__).parent / "data" / "mini.toml"))
    for name in presets:
        for group in load_preset(resolve_preset(name)).groups().values():
            runs += group
    for kind in ("square", "L", "H"):
        runs += section2_size_scan(kind)
    assert len(check_runs(runs)) == len(runs)


@pytest.mark.parametrize("argv, expect", [
    (["run", "dsmc", "--N", "100", "--alpha", "1e308", "--thermostat", "stochastic", "--seed", "1",
      "--production", "100", "--out", "{out}"], "alpha=1e308"),
    (["run", "dsmc", "--N", "100", "--alpha", "0.99999999", "--thermostat", "gaussian",
      "--seed", "1", "--production", "100", "--out", "{out}"], "alpha=0.99999999"),
    (["theory", "temperature", "--thermostat", "gaussian", "--alpha", "0.5", "--param", "1e308"],
     "param=1e308"),
    (["figures", "--runs", "{out}/none", "--out", "{out}"], "runs="),
    (["reproduce", "--preset", "nonexistent", "--out", "{out}"], "preset='nonexistent'"),
])
def test_end_to_end_no_traceback(argv, expect, tmp_path):
    """As a user runs it: a separate process, one line, exit 2, nothing written."""
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "granfluct"] + [a.format(out=out) for a in argv],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("granfluct: error: ") and expect in lines[0]
    assert not out.exists()


RUN_OK = run("dsmc")


@pytest.mark.parametrize("error", [ValueError, TypeError, KeyError, ZeroDivisionError])
def test_a_bug_is_a_traceback_not_a_usage_error(error, tmp_path, monkeypatch):
    """Only an InputError (ParameterError) is exit 2: the ValueError, TypeError, KeyError of a
    bug inside a command propagates out of main() (Python prints it: exit 1, traceback)."""
    from workflow import runner
    from workflow.cli import main

    def bug(*args, **kwargs):
        raise error("injected bug")

    monkeypatch.setattr(runner, "run_system", bug)
    with pytest.raises(error, match="injected bug"):
        main([a.format(out=tmp_path / "out") for a in RUN_OK])


def test_a_bug_in_the_theory_is_not_a_usage_error(monkeypatch):
    """The theory's ValueErrors were once taken for bad inputs (exit 2): inputs are validated
    before, so a ValueError there is a bug."""
    from analysis import theory
    from workflow.cli import main

    def bug(*args, **kwargs):
        raise ValueError("injected bug")

    monkeypatch.setattr(theory, "sigma_E2_brey", bug)
    with pytest.raises(ValueError, match="injected bug"):
        main(["theory", "sigma_E2", "--thermostat", "gaussian", "--alpha", "0.5"])


def test_a_bug_exits_1_with_its_traceback(tmp_path):
    """As a user meets it: a separate process, exit 1, the traceback, no usage error line."""
    script = ("import sys\n"
              "from workflow import cli, runner\n"
              "def bug(*a, **k):\n"
              "    raise ValueError('injected bug')\n"
              "runner.run_system = bug\n"
              "sys.exit(cli.main(sys.argv[1:]))\n")
    proc = subprocess.run([sys.executable, "-c", script] + [a.format(out=tmp_path / "out")
                                                             for a in RUN_OK],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" in proc.stderr and "ValueError: injected bug" in proc.stderr
    assert "granfluct: error" not in proc.stderr


def test_input_errors_are_their_own_class():
    """ParameterError (schema) is the InputError of workflow.errors, exit 2, and no ValueError:
    an ``except ValueError`` does not take it, a ValueError is not taken for it."""
    from workflow import errors, schema

    assert schema.ParameterError is errors.ParameterError
    assert issubclass(errors.ParameterError, errors.InputError)
    assert not issubclass(errors.InputError, ValueError)
    assert errors.exit_code(schema.ParameterError("x=1 is invalid")) == 2
    assert errors.exit_code(errors.InputError("bad")) == 2
    for exc in (ValueError("v"), TypeError("t"), KeyError("k")):
        assert errors.exit_code(exc) is None


@pytest.mark.parametrize("argv, quiet", [(["--quiet", "status", "{tmp}"], True),
                                         (["status", "{tmp}", "-q"], True),
                                         (["-q", "status", "{tmp}", "--quiet"], True),
                                         (["status", "{tmp}"], False)])
def test_quiet_flag_configures_the_progress(argv, quiet, tmp_path, monkeypatch):
    """--quiet (-q), before or after the command: workflow.progress.configure(quiet=True);
    without it, quiet=False (main() called twice in one process does not stay quiet)."""
    from workflow import progress
    from workflow.cli import main

    seen = []
    monkeypatch.setattr(progress, "configure", lambda quiet=False: seen.append(quiet))
    with contextlib.redirect_stdout(io.StringIO()):
        assert main([a.format(tmp=tmp_path) for a in argv]) == 0
    assert seen == [quiet]


def test_quiet_flag_silences_the_notes(tmp_path):
    """The command's notes ("N runs in DIR") go with --quiet; warnings stay."""
    r = execute(Case("s3", S3, good=True), tmp_path / "a")
    assert "section III, statistics demo" in r["err"]
    r = execute(Case("s3-quiet", ["--quiet"] + S3, good=True), tmp_path / "b")
    assert r["outcome"] == "accepted" and r["err"] == ""
    r = execute(Case("s3-quiet-last", S3 + ["--statistics", "demo", "-q"], good=True),
                tmp_path / "c")
    assert r["outcome"] == "accepted" and r["err"] == ""
    from workflow import progress
    progress.configure(quiet=False)


def _documented(cls) -> set:
    """The names of the numpydoc Parameters section of cls ("a, b : float" lines)."""
    import re

    section = cls.__doc__.split("Parameters\n    ----------\n", 1)[1]
    names = set()
    for line in section.splitlines():
        m = re.match(r"^    (\w+(?:, \w+)*) :", line)
        if m:
            names.update(n.strip() for n in m.group(1).split(","))
    return names


@pytest.mark.parametrize("cls_name", ["HomogeneousParameters", "VibratedParameters"])
def test_every_run_parameter_is_described_once_and_documented(cls_name):
    """Each field has its help in the metadata (the one place the command's help comes from),
    is in the numpydoc Parameters section, and is an option of `granfluct run` with that help."""
    import argparse
    import dataclasses

    from workflow import cli, schema

    cls = getattr(schema, cls_name)
    fields = [f for f in dataclasses.fields(cls)]
    assert fields and all(f.metadata.get("help") for f in fields), cls_name
    assert {f.name for f in fields} - _documented(cls) == set()
    assert _documented(cls) - {f.name for f in fields} == set()
    run_parser = next(a for a in cli.build_parser()._actions
                      if isinstance(a, argparse._SubParsersAction)).choices["run"]
    options = {a.dest: a for a in run_parser._actions}
    for f in fields:
        if f.name == "method":
            assert set(options["method"].choices) == set(schema.METHODS + schema.VIBRATED_METHODS)
            continue
        action = options[f.name]
        assert action.option_strings == ["--" + f.name.replace("_", "-")]
        assert schema.describe(cls, f.name, default=False) in action.help
        assert action.type is cli.CLI_TYPES[{"int": int, "float": float, "str": str,
                                             "bool": bool}[str(f.type).replace(
                                                 "Optional[", "").rstrip("]")]]
    assert set(options) >= set(cli.RUN_OPTIONS)


def test_run_options_parse_as_before():
    """The generated options: numbers through cli_number (text kept), --enskog yes|no."""
    from workflow.cli import build_parser

    args = build_parser().parse_args(["run", "dsmc-vibrated", "--N", "1e3", "--alpha", "0.5",
                                      "--wall", "sine", "--enskog", "yes", "--out", "x"])
    assert args.N == 1000 and args.N.typed == "1e3" and args.wall == "sine"
    assert args.enskog is True and args.thermostat is None
    assert build_parser().parse_args(["run", "--enskog", "no", "--out", "x"]).enskog is False
    assert build_parser().parse_args(["run", "--enskog", "maybe", "--out", "x"]).enskog == "maybe"


def _cli(argv, capsys) -> tuple[int, str]:
    from workflow.cli import main

    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err, err
    return code, err


SMALL = ["run", "dsmc", "--N", "50", "--alpha", "0.5", "--thermostat", "gaussian",
         "--production", "400"]


def test_the_largest_seed_and_the_smallest_xi2_run_to_their_end(tmp_path, capsys):
    """Values at the edge of their documented range run through (seed 2^31 - 1 hung LAMMPS's
    Park-Miller generator; a tiny xi2 started the gas at T = 1, 1e20 times its stationary
    temperature, and every DSMC step held 1e10 collisions)."""
    from workflow.schema import SEED_MAX

    assert _cli(SMALL + ["--seed", str(SEED_MAX), "--out", str(tmp_path / "a")], capsys)[0] == 0
    stochastic = [a if a != "gaussian" else "stochastic" for a in SMALL]
    assert _cli(stochastic + ["--seed", "3", "--xi2", "5.36e-32", "--out", str(tmp_path / "b")],
                capsys)[0] == 0


def test_typed_numbers_are_taken_as_typed(tmp_path, capsys):
    """An integer typed as a decimal that rounds to one is no integer; a printed bound is
    valid as typed; an unset parameter a wall needs is required."""
    code, err = _cli(SMALL + ["--seed", "2147483646.0000001", "--out", str(tmp_path / "x")],
                     capsys)
    assert code == 2 and "seed=2147483646.0000001 is invalid" in err
    code, err = _cli(SMALL + ["--seed", "1", "--gamma", "1e9", "--out", str(tmp_path / "x")],
                     capsys)
    hi = err.split(" <= gamma <= ")[1].split(" ")[0]
    code, _ = _cli(SMALL + ["--seed", "1", "--gamma", hi, "--production", "1",
                            "--out", str(tmp_path / "x")], capsys)
    assert not (code == 2 and "gamma=" in _), "the printed bound itself is refused"
    code, err = _cli(["run", "dsmc-vibrated", "--N", "200", "--H", "30", "--alpha", "0.9",
                      "--wall", "sine", "--omega", "1", "--seed", "1",
                      "--production", "2000", "--out", str(tmp_path / "x")], capsys)
    assert code == 2 and err.startswith("granfluct: error: A is required: valid range is")


def test_paths_the_system_refuses_are_bad_inputs(tmp_path, capsys):
    import granfluct
    from workflow.schema import ParameterError

    for bad in ("a\x00b", "a" * 5000):
        with pytest.raises(ParameterError, match="is invalid: valid range is a path"):
            granfluct.open_run(bad)
        with pytest.raises(ParameterError, match="is invalid: valid range is a path"):
            granfluct.Run(bad)
    with pytest.raises(ParameterError, match="path='/nonexistent' is invalid: valid range is "
                                             "a granfluct run directory"):
        granfluct.Run("/nonexistent")
    code, err = _cli(SMALL + ["--seed", "1", "--out", str(tmp_path / ("a" * 300))], capsys)
    assert code == 2 and "valid range is a path the system accepts (File name too long)" in err
    code, err = _cli(["status", str(tmp_path / "nowhere")], capsys)
    assert code == 2 and f"DIR='{tmp_path / 'nowhere'}' is invalid: valid range is a directory" in err
    sweep = tmp_path / "s.toml"
    sweep.write_text('[base]\nmethod = "dsmc"\nN = 50\nthermostat = "gaussian"\nseed = 1\n'
                     "production = 400.0\n[grid]\n")
    code, err = _cli(["sweep", "--config", str(sweep), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "grid={} is invalid" in err and not (tmp_path / "o").exists()


if __name__ == "__main__":  # the table of docs/bad_inputs.md: how each case fares
    import collections
    import tempfile

    def _then(runs, *args, **kwargs):
        """What the runner would have made of the accepted runs (LAMMPS variables)."""
        from workflow.plan import lammps_variables

        notes = []
        for run in (runs[:50] if isinstance(runs, list) else [runs]):
            try:
                v, _ = lammps_variables(run)
                notes.append(f"{v['nsteps']:.2g} steps")
            except Exception as exc:
                raise Accepted(f"then {type(exc).__name__}: {str(exc)[:80]}") from None
        raise Accepted(f"then {max(notes, key=lambda n: float(n.split()[0]))}" if notes else "")

    # reproduce() and demo() run for real up to run_sweep (stubbed): what they validate counts
    deep = [s for s in STUBS if s[1] not in ("reproduce", "demo", "run_system", "run_sweep")]
    deep += [("workflow.runner", "run_system", _then), ("workflow.sweep", "run_sweep", _then)]
    # reproduce and demo hold their own reference to run_sweep (imported by name): stubbed
    # there too, or their cases would start LAMMPS
    deep += [("workflow.reproduce", "run_sweep", _then),
             ("workflow.demo", "run_sweep", _then)]
    counts = collections.Counter()
    for c in CASES:
        with tempfile.TemporaryDirectory() as tmp:
            r = execute(c, Path(tmp), deep)
        verdict = classify(c, r)
        counts[verdict, c.good] += 1
        line = (r["err"].strip().splitlines() or [r["tb"].strip().splitlines()[-1]
                                                   if r["tb"] else ""])[-1]
        if r["outcome"] == "accepted":
            line = r.get("then", "")
        print(f"{verdict:14s} | {c.id} | {line[:200]}")
    for (verdict, good), n in sorted(counts.items()):
        print(f"{'good' if good else 'bad'} inputs {verdict}: {n}", file=sys.stderr)


@pytest.mark.parametrize("argv", [
    ["--help"], *[["run", m, "--help"] for m in (
        "md-homogeneous", "dsmc", "edmd-homogeneous", "md-vibrated", "dsmc-vibrated",
        "edmd-vibrated")],
    *[[c, "--help"] for c in ("sweep", "study", "theory", "figures", "demo", "reproduce",
                              "status")]])
def test_every_help_prints(argv):
    """Every command's --help prints its help and exits 0 (argparse expands %-formats in
    help texts: a parameter's "1 % heating" once made `run ... --help` a traceback)."""
    proc = subprocess.run([sys.executable, "-m", "granfluct", *argv], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.startswith("usage: granfluct") and "Traceback" not in proc.stderr
