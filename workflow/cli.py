"""The ``granfluct`` command.

    granfluct run dsmc|md-homogeneous|edmd-homogeneous --N 100 --alpha 0.5 \
        --thermostat stochastic [--xi2 X | --gamma G] [--d 2|3] [--density n] --seed S \
        --production T [--np P] --out DIR      (or --config run.toml; T: mean free times)
    granfluct run md-vibrated|dsmc-vibrated|edmd-vibrated --N 1000 --H 200 --density 0.05 \
        --alpha 0.99 --wall thermal|sawtooth|sine [--T0 | --V | --A --omega] --seed S \
        --production T --out DIR
    granfluct sweep --config sweep.toml --out ROOT [--jobs J]
    granfluct study section3 [--statistics demo|full] --out DIR
    granfluct study section2-scan [--scan square|L|H] [--sizes N,N,...] --out DIR
    granfluct theory sigma_E2|a2|temperature --thermostat gaussian --alpha 0.5 --d 2
    granfluct figures --runs ROOT --out DIR
    granfluct demo --out DIR
    granfluct reproduce [--preset quick|paper|FILE.toml] [--out DIR] [--jobs J]
    granfluct status [DIR]

``--quiet`` (``-q``), before or after the command, silences the progress lines
(:func:`workflow.progress.configure`) and the command's own notes on stderr; warnings and
errors are still printed.

The options of ``run`` are generated from the fields of the run classes
(:func:`workflow.schema.cli_parameters`: name, type, help from the field metadata).

Every input is validated before anything is written: the parameters (workflow.schema), the
plan of every run (workflow.checks: LAMMPS steps, disk), the output directory.  A bad input is
one line, ``granfluct: error: <name>=<value as typed> is invalid: valid range is ...``, and
exit code 2 (an :class:`~workflow.errors.InputError`); the other exit codes are those of
:mod:`workflow.errors`.  Any other exception is a bug and keeps its traceback.
"""
from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import sys
import traceback
from pathlib import Path

from .errors import InputError
from .schema import (METHODS, THERMOSTATS, VIBRATED_METHODS, HomogeneousParameters, VibratedParameters,
                     cli_number, cli_parameters, describe, fail, load_toml)

NUMBER = cli_number  # every numeric option: validated (with its range) by the schema


def yes_no(text: str):
    """argparse ``type`` of a bool option: True for yes, False for no, else the text itself
    (then the schema rejects it, with the valid range, instead of argparse)."""
    return {"yes": True, "no": False}.get(text, text)


#: the argparse type of each kind of run parameter (schema.cli_parameters)
CLI_TYPES = {int: NUMBER, float: NUMBER, str: str, bool: yes_no}

#: the options of ``granfluct run``: option name -> (argparse type, help), one per parameter
#: of HomogeneousParameters and VibratedParameters (method is the positional argument), from the schema
RUN_OPTIONS = {name: (CLI_TYPES[typ], help_) for name, (typ, help_) in cli_parameters().items()}

#: the notes of the command on stderr (not warnings, not errors) are silenced by --quiet
_quiet = False


def note(text: str) -> None:
    """A note of the command on stderr (what it is about to do), unless --quiet."""
    if not _quiet:
        print(text, file=sys.stderr)


def _add_run_options(p: argparse.ArgumentParser) -> None:
    for name, (typ, help_) in RUN_OPTIONS.items():
        # argparse expands %-formats in help texts: a literal % ("1 % heating") is %%
        p.add_argument("--" + name.replace("_", "-"), dest=name, type=typ,
                       help=help_.replace("%", "%%"),
                       metavar="yes|no" if typ is yes_no else None)


#: the options of ``granfluct run`` that are no run parameters: a --config file may not set
#: them (the command line gives them)
RUN_COMMAND_OPTIONS = ("out", "force", "config")


def _run_params(args, method: str | None) -> dict:
    """The run parameters of ``granfluct run``: the --config file's, then the options'.  A
    config file may not set the command's own options (:data:`RUN_COMMAND_OPTIONS`), nor a
    method other than the one given on the command line (it would switch the parameters
    of the file to another kind of run)."""
    from .schema import run_table

    params = run_table(load_toml(args.config)) if args.config is not None else {}
    for name in RUN_COMMAND_OPTIONS:
        if name in params:
            fail(name, params[name], f"unset in a config file ({name} is an option of "
                 f"granfluct run, --{name} on the command line, not a run parameter)")
    if method is not None:
        if "method" in params and params["method"] != method:
            fail("method", params["method"], f"{method} (the method given on the command "
                 "line) or unset in the config file")
        params["method"] = method
    for name in RUN_OPTIONS:
        value = getattr(args, name)
        if value is not None:
            params[name] = value
    return params


def _unset(args, command: str, names, why: str) -> None:
    """Options given to a command that would ignore them are errors."""
    for name in names:
        value = getattr(args, name)
        if value is not None and value is not False:
            fail(name, value, f"unset for {command} ({why})")


def cmd_run(args) -> int:
    from . import api
    from .schema import MISSING
    from .sweep import mpi_comm

    comm = mpi_comm()
    if comm is not None:
        raise InputError(
            f"granfluct run is one system, but it was started on {comm.Get_size()} MPI ranks: "
            "run it without mpirun and give --np P for the ranks of an MD system, or put many "
            "systems in a sweep (mpirun -np P granfluct sweep ...)")
    params = _run_params(args, args.method)
    run = api.run(params.pop("method", MISSING), args.out, force=args.force, **params)
    s = run.summary
    names = ("sigma_E2", "N_f", "T_E", "mean_E") + (("a2",) if run.kind == "homogeneous" else ())
    for k in names:
        print(f"{k:10s} = {getattr(s, k)}")
    print(f"{'tau_int':10s} = {s.tau_int:.3g} samples ({s.tau_int_time:.3g} time units)")
    if s.production_collisions_per_particle is not None:
        ext = s.derived.production_extended
        length = (f"{ext:.6g} mean free times, extended from the {run.params.production:g} "
                  "asked" if ext is not None else f"{run.params.production:g} mean free times")
        print(f"{'collisions':10s} = {s.production_collisions_per_particle:.4g} per particle in "
              f"the production ({length} at the planned collision rate)")
    if run.kind == "vibrated":
        print(f"{'T0 (fit)':10s} = {s.fit.T0}")
        mt = s.measured_over_theory
        print(f"measured/theory: N_f/(N d) = {mt.N_f_over_Nd}, T_E/T0 = {mt.T_E_over_T0}, "
              f"T_g/T0 = {mt.T_g_over_T0:.4g}")
    theory = {k: v for k, v in dataclasses.asdict(s.theory).items() if v is not None}
    print(f"theory: {json.dumps(theory, default=float)}")
    print(f"summary: {run.directory.summary_file}")
    return 0


def cmd_sweep(args) -> int:
    from . import api
    from .checks import check_jobs
    from .sweep import load_sweep_file

    check_jobs(args.jobs)
    cfg = load_sweep_file(args.config)
    api.sweep(cfg["base"], cfg["grid"], args.out, jobs=args.jobs, note=note)
    return 0


def _sizes(text: str) -> tuple:
    """study --sizes: distinct integers 10 <= N <= N_MAX, comma-separated, each a number as
    :func:`schema.parse_number` reads it (no blanks: ``100, 300`` is refused)."""
    from .schema import N_MAX, parse_number

    valid = (f"a comma-separated list of distinct integers 10 <= N <= {N_MAX} (e.g. "
             "100,300,1000)")
    out = []
    for item in text.split(","):
        value = parse_number(item)
        if value is None or (isinstance(value, float) and not value.is_integer()) or not (
                10 <= value <= N_MAX):
            fail("sizes", text, valid)
        if int(value) in out:
            fail("sizes", text, f"{valid}: {int(value)} is repeated (the same run twice)")
        out.append(int(value))
    return tuple(out)


def cmd_study(args) -> int:
    from .checks import check_jobs, check_output_dir, check_runs
    from .schema import SEED_MAX, check_choice, check_float, check_int
    from .studies import SCANS, SECTION3_METHODS, STATISTICS, section2_size_scan, section3_runs
    from .studies_validation import VALIDATION_STUDIES, study_command
    from .sweep import is_root, run_sweep

    if args.name in VALIDATION_STUDIES:  # the tables of docs/validation/
        return study_command(args, None if args.sizes is None else _sizes(args.sizes), note)
    _unset(args, f"study {args.name}", ["config", "production"],
           "an option of the validation studies: " + ", ".join(VALIDATION_STUDIES))
    jobs = check_jobs(args.jobs)
    seed = check_int("seed", args.seed, 1, SEED_MAX)
    if args.name == "section2-scan":
        _unset(args, "study section2-scan", ["statistics"],
               "--statistics sets the statistics of section3")
        scan = check_choice("scan", "square" if args.scan is None else args.scan, SCANS)
        extra = {}
        if args.sizes is not None:
            extra["sizes"] = _sizes(args.sizes)
        if args.relax_factor is not None:
            extra["relax_factor"] = check_float("relax_factor", args.relax_factor, 20.0, 1e6,
                                                lo_open=False, why="heat-diffusion times per run")
        if args.method is not None:
            extra["method"] = check_choice("method", args.method, VIBRATED_METHODS)
        if args.overlap is not None:
            extra["overlap"] = args.overlap
        check_output_dir("out", args.out)
        runs = section2_size_scan(scan, seed=seed, **extra)
        plans = check_runs(runs, context=lambda r: (
            f"study section2-scan, scan {scan} (production max(production_floor, "
            f"relax_factor (H/lambda)^2): choose smaller --sizes or --relax-factor): the run "
            f"{r.label()}"))
        note(f"section II, {scan} scan: {len(runs)} runs in {args.out}")
        run_sweep(runs, Path(args.out), jobs=jobs, plans=plans)
        if not args.no_figures and is_root():
            from analysis.figures_vibrated import scan_figures

            for f in scan_figures(_study_records(args.out), Path(args.out) / "figures", scan):
                print(f)
        return 0
    _unset(args, "study section3", ["scan", "sizes", "relax_factor", "overlap"],
           "it is an option of study section2-scan")
    statistics = check_choice("statistics", "demo" if args.statistics is None else
                              args.statistics, tuple(STATISTICS))
    method = check_choice("method", "dsmc" if args.method is None else args.method,
                          SECTION3_METHODS)
    check_output_dir("out", args.out)
    runs = section3_runs(statistics, seed=seed, method=method)
    plans = check_runs(runs, context=lambda r: f"study section3, statistics {statistics}: "
                                               f"the run {r.label()}")
    note(f"section III, statistics {statistics}, {method}: {len(runs)} runs in {args.out}")
    run_sweep(runs, Path(args.out), jobs=jobs, plans=plans)
    if not args.no_figures and is_root():
        from analysis.figures import homogeneous_figures

        for f in homogeneous_figures(_study_records(args.out), Path(args.out) / "figures"):
            print(f)
    return 0


def cmd_theory(args) -> int:
    from analysis import theory

    from .schema import (DENSITY_MIN, check_choice, check_float, check_int,
                         check_thermostat_parameter, close_packing_density, close_packing_text)

    th = check_choice("thermostat", args.thermostat, THERMOSTATS)
    temperature = args.quantity == "temperature"
    a = check_float("alpha", args.alpha, 0.0, 1.0, hi_open=temperature,
                    why="a steady state needs alpha < 1" if temperature else "")
    d = check_int("d", 2 if args.d is None else args.d, 2, 3)
    if not temperature:
        _unset(args, f"theory {args.quantity}", ["density", "param"],
               "only theory temperature depends on it")
        density = param = None
    else:
        ncp = close_packing_density(d)
        density = check_float("density", 0.04 if args.density is None else args.density,
                              DENSITY_MIN, ncp, lo_open=False, hi_open=True,
                              valid=f"{DENSITY_MIN:g} <= density < {ncp:.6g} for d={d} "
                                    f"({close_packing_text(d)})")
        param = check_thermostat_parameter("param", 1.0 if args.param is None else args.param,
                                           th, a, d, density)
    if args.quantity == "sigma_E2":
        rows = [("sigma_E2_uncorrelated (eq. sigmauncorr)",
                 theory.sigma_E2_uncorrelated(a, d, thermostat=th))]
        if th == "gaussian":
            rows += [("sigma_E2_brey (eq. sigmaegauss, a2 corrected)", theory.sigma_E2_brey(a, d)),
                     ("sigma_E2_brey (eq. sigmaegauss, a2 as printed)",
                      theory.sigma_E2_brey(a, d, variant="printed"))]
            if d != 2:
                rows += [("eq. sigmaegauss as printed: Var E/(N T^2)",
                          theory.sigma_E2_brey(a, d, normalisation="printed"))]
    elif args.quantity == "a2":
        rows = ([("a2 (van Noije-Ernst)", theory.a2_stochastic(a, d))] if th == "stochastic" else
                [("a2 (eq. a2gauss, corrected)", theory.a2_gaussian(a, d)),
                 ("a2 (eq. a2gauss, as printed)", theory.a2_gaussian(a, d, variant="printed"))])
    else:
        if th == "stochastic":
            rows = [("T_g (stochastic, xi2 = %g)" % param,
                     theory.temperature_stochastic(param, a, d, density))]
        else:
            rows = [("T (eq. temperaturegauss, gamma = %g)" % param,
                     theory.temperature_gaussian(param, a, d, density))]
    for name, value in rows:
        x = float(value)  # six decimals, or six significant digits when they would show none
        print(f"{name:48s} {x:.6f}" if x == 0 or 1e-3 <= abs(x) < 1e15 else f"{name:48s} {x:.6e}")
    return 0


def _study_records(out) -> list:
    """The records of a study's runs (the sweep above has just finished or failed them all);
    a damaged one is named in a note and left out of the figures."""
    from . import rundir

    records, damaged = rundir.runs_below(Path(out))
    for path, problem in damaged:
        note(f"granfluct: note: figures without {path}: {problem}")
    return records


def _check_runs_tree(runs: Path) -> tuple[list, list]:
    """figures --runs: an existing directory with at least one finished run below it;
    returns its runs (:func:`rundir.runs_below`: the records and the damaged ones)."""
    from . import rundir

    if not runs.exists():
        fail("runs", str(runs), "a directory of run directories (no such directory)")
    if not runs.is_dir():
        fail("runs", str(runs), "a directory of run directories (it is a file)")
    records, damaged = rundir.runs_below(runs)
    if not records and not damaged:
        fail("runs", str(runs), "a directory of run directories (no finished run, i.e. no "
             f"{rundir.SUMMARY}, below it)")
    return records, damaged


def _covariance_figures(records, out: Path, single: bool) -> tuple[list, list]:
    """The strip-covariance figures (docs/theory.md §V10): of the one vibrated run
    ``records[0]`` (``single``), else the scan figure of the vibrated runs among ``records``
    (none: nothing).  Returns (files, damaged): a run whose frames (strips.dat) cannot be
    used is left out and named in ``damaged``."""
    from analysis.covariance import covariance_of_run, covariance_table
    from analysis.figures_vibrated import covariance_figures, covariance_scan_figure
    from analysis.io import DamagedFileError

    if single:
        try:
            return covariance_figures(covariance_of_run(records[0]), out), []
        except DamagedFileError as exc:
            return [], [(exc.path, exc.problem)]
    vibrated = [r for r in records if getattr(r.summary, "fit", None) is not None]
    if not vibrated:
        return [], []
    rows, damaged = covariance_table(vibrated)
    return covariance_scan_figure(rows, out), damaged


def cmd_figures(args) -> int:
    """Section III figures from a tree of homogeneous runs (and the strip-covariance scan of
    the vibrated runs among them), or section II figures of a vibrated run directory (one
    whose summary holds a profile fit) with its strip covariances."""
    from analysis.figures import homogeneous_figures
    from analysis.figures_vibrated import vibrated_figures

    from .checks import check_output_dir

    if not args.runs.strip():  # Path("") is the current directory
        fail("runs", args.runs, "a directory of run directories (the path is empty)")
    runs = Path(args.runs)
    records, damaged = _check_runs_tree(runs)
    check_output_dir("out", args.out)
    own = [r for r in records if Path(r.name) == runs]  # --runs is itself a run directory
    if own and getattr(own[0].summary, "fit", None) is not None:
        files = vibrated_figures(own[0], Path(args.out))
        more, bad = _covariance_figures(own, Path(args.out), single=True)
    else:
        files = homogeneous_figures(records, Path(args.out))
        more, bad = _covariance_figures(records, Path(args.out), single=False)
    files, damaged = files + more, damaged + bad
    for f in files:
        print(f)
    # a damaged run does not stop the figures of the others, but the command fails
    for path, problem in damaged:
        print(f"granfluct: error: {path} {problem}: left out of the figures", file=sys.stderr)
    return 1 if damaged else 0


def cmd_reproduce(args) -> int:
    from .checks import check_jobs, check_output_dir
    from .preset import load_preset
    from .reproduce import plan_preset, reproduce, resolve_preset

    jobs = check_jobs(args.jobs)
    if not args.preset.strip():
        fail("preset", args.preset, "quick | paper | crosscheck (presets/) or the path of a preset TOML "
             "file (it is empty)")
    path = resolve_preset(args.preset)
    if not path.exists():
        fail("preset", args.preset, f"quick | paper | crosscheck (presets/) or the path of a preset TOML "
             f"file (there is no file {path})")
    preset = load_preset(path)
    check_output_dir("out", f"results/{preset.name}" if args.out is None else args.out)
    plans = plan_preset(preset)
    reproduce(args.preset, None if args.out is None else Path(args.out), jobs=jobs,
              plans=plans)
    return 0


def cmd_status(args) -> int:
    from .status import format_states, run_states

    from .status import BAD_STATES

    if not args.dir.strip():  # Path("") is the current directory
        fail("DIR", args.dir, "a directory of run directories (the path is empty)")
    root = Path(args.dir)
    states = run_states(root)
    print(format_states(states, root), end="")
    return 1 if any(s["state"] in BAD_STATES for s in states) else 0


def cmd_demo(args) -> int:
    from .checks import check_jobs, check_output_dir, check_runs
    from .demo import demo, demo_runs

    jobs = check_jobs(args.jobs)
    check_output_dir("out", args.out)
    plans = check_runs(demo_runs())
    demo(Path(args.out), jobs=jobs, plans=plans)
    return 0


QUIET_HELP = ("no progress lines and no notes on stderr (warnings and errors are still "
              "printed); before or after the command")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="granfluct", description=__doc__.splitlines()[0])
    parser.add_argument("-q", "--quiet", action="store_true", help=QUIET_HELP)
    # --quiet after the command too: SUPPRESS keeps a command's parser from resetting it
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                        help=QUIET_HELP)
    sub = parser.add_subparsers(dest="command", required=True)
    command = functools.partial(sub.add_parser, parents=[common])

    p = command("run", help="run one system into its own directory")
    p.add_argument("method", choices=METHODS + VIBRATED_METHODS, nargs="?",
                   help=describe(HomogeneousParameters, "method", choices=False))
    _add_run_options(p)
    p.add_argument("--config", help="TOML file with the parameters (options override them; "
                   "not out or force, nor another method than the one given)")
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--force", action="store_true", help="rerun even if finished")
    p.set_defaults(func=cmd_run)

    p = command("sweep", help="run a grid of systems in parallel, reusing finished runs")
    p.add_argument("--config", required=True, help="TOML with [base] parameters and [grid] lists")
    p.add_argument("--out", required=True, help="root directory of the run directories")
    p.add_argument("--jobs", type=NUMBER, help="simultaneous runs (default: number of cores)")
    p.set_defaults(func=cmd_sweep)

    from .studies_validation import VALIDATION_STUDIES

    p = command("study", help="the runs behind the paper's section III (section3) or a "
                                     "section II size scan (section2-scan), then the figures; "
                                     "or a table of docs/validation/ ("
                                     + ", ".join(VALIDATION_STUDIES) + ")")
    p.add_argument("name", choices=["section3", "section2-scan", *VALIDATION_STUDIES])
    p.add_argument("--statistics", help="section3: demo (default, minutes) | full (the paper's "
                                        "error bars, about half an hour on 2 cores)")
    p.add_argument("--scan", help="section2-scan: square (default) | L | H")
    p.add_argument("--sizes", help="section2-scan: comma-separated N (default 100,300,1000,3000); "
                   "kick-interval: one N (default 100); homogeneous-methods: N (default 100,1000)")
    p.add_argument("--relax-factor", type=NUMBER,
                   help="section2-scan: production in heat-diffusion times (H/lambda)^2 (default 150)")
    p.add_argument("--method", help="section3: dsmc (default) | edmd-homogeneous (its "
                   "thermostats' runs only); section2-scan: " + " | ".join(VIBRATED_METHODS)
                   + " (default dsmc-vibrated)")
    p.add_argument("--overlap", type=NUMBER,
                   help="section2-scan, " + describe(VibratedParameters, "overlap"))
    p.add_argument("--seed", type=NUMBER, default=1,
                   help=describe(HomogeneousParameters, "seed") + " (default 1)")
    p.add_argument("--out", required=True)
    p.add_argument("--jobs", type=NUMBER)
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--config", help="vibrated-runs | replicas: the TOML file of the runs "
                   "(docs/validation/*.toml)")
    p.add_argument("--production", type=NUMBER,
                   help="kick-interval | homogeneous-methods: production at alpha = 0.5 "
                   "(default 10000 | 4000) [mean free times]")
    p.set_defaults(func=cmd_study)

    p = command("theory", help="print analytic values")
    p.add_argument("quantity", choices=["sigma_E2", "a2", "temperature"])
    p.add_argument("--thermostat", choices=THERMOSTATS, required=True)
    p.add_argument("--alpha", type=NUMBER, required=True)
    p.add_argument("--d", type=NUMBER, help="dimension, 2 (default) or 3")
    p.add_argument("--density", type=NUMBER, help="temperature: number density (default 0.04)")
    p.add_argument("--param", type=NUMBER, help="temperature: xi2 or gamma (default 1)")
    p.set_defaults(func=cmd_theory)

    p = command("figures", help="figures of paper sec. III (a tree of runs; its vibrated runs: "
                                      "the strip-covariance scan) or sec. II (one vibrated run "
                                      "directory, with its strip covariances)")
    p.add_argument("--runs", required=True)
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_figures)

    p = command("demo", help="short homogeneous-gas study: runs, figures, summary")
    p.add_argument("--out", default="results/demo")
    p.add_argument("--jobs", type=NUMBER)
    p.set_defaults(func=cmd_demo)

    p = command("reproduce", help="every run of the paper's figures and numbers (cached, "
                                         "resumable), the figures and an HTML report")
    p.add_argument("--preset", default="quick",
                   help="quick | paper | crosscheck (files in presets/) or the path of a preset TOML file")
    p.add_argument("--out", help="output directory (default results/<preset name>)")
    p.add_argument("--jobs", type=NUMBER, help="simultaneous runs (default: number of cores)")
    p.set_defaults(func=cmd_reproduce)

    p = command("status", help="the state of every run directory below DIR (finished, "
                                      "running, simulated, interrupted) and its progress")
    p.add_argument("dir", nargs="?", default="results", metavar="DIR")
    p.set_defaults(func=cmd_status)
    return parser


def main(argv=None) -> int:
    """Run the command; expected failures are one line and an exit code
    (:mod:`workflow.errors`), SIGTERM and SIGINT stop the runs cleanly (resumable).

    Under mpirun, bad inputs and failed runs are raised on every rank alike (the ranks
    gather their failures first); any other exception, expected (a damaged file, a full
    disk) or not, may be one rank's only, so it aborts every rank instead of leaving the
    others waiting in a collective.
    """
    from .errors import RunError, exit_code
    from .io import describe_os_error
    from .launch import Interrupted, install_signal_handlers
    from .sweep import mpi_comm

    global _quiet
    args = build_parser().parse_args(argv)
    _quiet = args.quiet
    from . import progress  # imported here: cli.py imports without it

    progress.configure(quiet=args.quiet)
    install_signal_handlers()
    try:
        return args.func(args)
    except Interrupted as exc:
        print(f"granfluct: interrupted by {exc}: LAMMPS was stopped; the runs keep their restart "
              "files, and the same command resumes them", file=sys.stderr)
        return exit_code(exc)
    except Exception as exc:
        code = exit_code(exc)  # None: a bug (a plain ValueError too), with its traceback
        comm = mpi_comm()
        if code is not None and (comm is None or isinstance(exc, (InputError, RunError))):
            text = describe_os_error(exc) if isinstance(exc, OSError) else str(exc)
            print(f"granfluct: error: {text}", file=sys.stderr)
            return code
        if comm is None:
            raise
        if code is not None:
            text = describe_os_error(exc) if isinstance(exc, OSError) else str(exc)
            print(f"granfluct: error (rank {comm.Get_rank()}): {text}", file=sys.stderr)
        else:
            traceback.print_exc()
        sys.stderr.flush()
        comm.Abort(1)
        raise


if __name__ == "__main__":
    sys.exit(main())
