"""The ``granfluct`` command.

    granfluct run dsmc|md-homogeneous --N 100 --alpha 0.5 --thermostat stochastic \
        [--xi2 X | --gamma G] [--d 2|3] [--density n] --seed S \
        --collisions-per-particle C [--np P] --out DIR      (or --config run.toml)
    granfluct run md-vibrated|dsmc-vibrated --N 1000 --H 200 --density 0.05 --alpha 0.99 \
        --wall thermal|sawtooth|sine [--T0 | --V | --A --omega] --seed S \
        --collisions-per-particle C --out DIR
    granfluct sweep --config sweep.toml --out ROOT [--jobs J]
    granfluct theory sigma2|a2|temperature --thermostat gaussian --alpha 0.5 --d 2
    granfluct figures --runs ROOT --out DIR
    granfluct demo --out DIR
    granfluct reproduce [--preset quick|paper|FILE.toml] [--out DIR] [--jobs J]

Every input is validated before anything is written: the parameters (workflow.schema), the
plan of every run (workflow.plan: LAMMPS steps, disk), the output directory.  A bad input is
one line, ``granfluct: error: <name>=<value as typed> is invalid: valid range is ...``, and
exit code 2.
"""
from __future__ import annotations

import argparse
import json
import sys
import traceback
from pathlib import Path

from .schema import ParameterError, cli_number, load_toml

NUMBER = cli_number  # every numeric option: validated (with its range) by the schema

RUN_OPTIONS = {
    # option: (type, help)
    "N": (NUMBER, "number of particles"),
    "alpha": (NUMBER, "restitution coefficient, 0 < alpha < 1"),
    "thermostat": (str, "stochastic | gaussian"),
    "xi2": (NUMBER, "white-noise strength xi0^2 (default: the value giving T = 1)"),
    "gamma": (NUMBER, "anti-drag rate (default: the value giving T = 1)"),
    "d": (NUMBER, "dimension, 2 or 3 (MD: 2)"),
    "density": (NUMBER, "number density n sigma^d (default 0.04)"),
    "seed": (NUMBER, "random seed >= 1"),
    "collisions_per_particle": (NUMBER, "production length in collisions per particle"),
    "equilibrate": (NUMBER, "collisions per particle discarded first (default max(20, 2/(1-alpha^2)))"),
    "sample_every": (NUMBER, "collisions per particle between samples (default 0.5)"),
    "np": (NUMBER, "MPI ranks for LAMMPS (MD only)"),
    "restart_every": (NUMBER, "collisions per particle between restart files"),
    "overlap": (NUMBER, "MD: overlap of a head-on collision at 4 sqrt(T), sigma units "
                        "(sets k_n; default 0.015, 0.001 to 0.05)"),
    "steps_per_contact": (NUMBER, "MD: contact time over time step (default 35, 20 to 200)"),
    # vibrated gas (md-vibrated, dsmc-vibrated)
    "H": (NUMBER, "vibrated gas: distance between the walls"),
    "wall": (str, "vibrated gas: thermal | sawtooth | sine"),
    "T0": (NUMBER, "thermal wall temperature (default 1)"),
    "V": (NUMBER, "sawtooth wall speed"),
    "A": (NUMBER, "sine wall amplitude (at most H/4)"),
    "omega": (NUMBER, "sine wall angular frequency"),
    "alpha_w": (NUMBER, "restitution of the moving wall (default 1)"),
    "dump_every": (NUMBER, "collisions per particle between dumps (profiles)"),
    "cell_width": (NUMBER, "DSMC cell width in mean free paths (default 0.1)"),
    "dsmc_step": (NUMBER, "DSMC step in mean free times (default 0.05)"),
    "enskog": (lambda v: {"yes": True, "no": False}[v] if v in ("yes", "no") else v,
               "DSMC of the vibrated gas: yes to multiply the collision rate by the contact "
               "value chi(n) (default no)"),
}


def _add_run_options(p: argparse.ArgumentParser) -> None:
    for name, (typ, help_) in RUN_OPTIONS.items():
        p.add_argument("--" + name.replace("_", "-"), dest=name, type=typ, help=help_)


def _run_params(args, method: str | None) -> dict:
    from .schema import run_table

    params = run_table(load_toml(args.config)) if args.config else {}
    if method is not None:
        params["method"] = method
    for name in RUN_OPTIONS:
        value = getattr(args, name)
        if value is not None:
            params[name] = value
    return params


def _unset(args, command: str, names, why: str) -> None:
    """Options given to a command that would ignore them are errors."""
    from .schema import _fail

    for name in names:
        value = getattr(args, name)
        if value is not None and value is not False:
            _fail(name, value, f"unset for {command} ({why})")


def cmd_run(args) -> int:
    from .plan import check_output_dir, check_runs
    from .runner import run_system
    from .schema import VibratedRun, run_from_mapping
    from .sweep import mpi_comm

    comm = mpi_comm()
    if comm is not None:
        raise ParameterError(
            f"granfluct run is one system, but it was started on {comm.Get_size()} MPI ranks: "
            "run it without mpirun and give --np P for the ranks of an MD system, or put many "
            "systems in a sweep (mpirun -np P granfluct sweep ...)")
    run = run_from_mapping(_run_params(args, args.method))
    check_output_dir("out", args.out)
    check_runs([run])
    summary = run_system(run, Path(args.out), force=args.force)
    vibrated = isinstance(run, VibratedRun)
    keys = ("sigma_E2", "N_f", "T_E", "mean_E") + (() if vibrated else ("a2", "tau_int"))
    for k in keys:
        print(f"{k:10s} = {summary[k]:.6g} +- {summary.get(k + '_err', float('nan')):.2g}")
    if vibrated:
        print(f"fit: {json.dumps(summary['fit'])}")
        print(f"measured/theory: {json.dumps(summary['measured_over_theory'], default=float)}")
    print(f"theory: {json.dumps(summary['theory'], default=float)}")
    print(f"summary: {Path(args.out) / 'summary.json'}")
    return 0


def cmd_sweep(args) -> int:
    from .plan import check_jobs, check_output_dir, check_runs
    from .schema import MISSING, _fail
    from .sweep import expand_grid, run_sweep

    jobs = check_jobs(args.jobs)
    cfg = load_toml(args.config)
    extra = sorted(k for k in cfg if k not in ("base", "grid"))
    if extra:
        _fail(extra[0], cfg[extra[0]], "unset: a sweep file holds the tables [base] and [grid] "
              "only (this key would be ignored)")
    for table in ("base", "grid"):
        if table not in cfg:
            _fail(table, MISSING, f"a table [{table}] in {args.config}")
    check_output_dir("out", args.out)
    runs = expand_grid(cfg["base"], cfg["grid"])
    check_runs(runs, context=lambda r: f"sweep run {r.label()}")
    print(f"{len(runs)} runs in {args.out}", file=sys.stderr)
    run_sweep(runs, Path(args.out), jobs=jobs)
    return 0


def _sizes(text: str) -> tuple:
    from .schema import N_MAX, _fail

    valid = f"a comma-separated list of integers 10 <= N <= {N_MAX} (e.g. 100,300,1000)"
    out = []
    for item in text.split(","):
        value = cli_number(item)
        if not isinstance(value, (int, float)) or isinstance(value, bool) or (
                isinstance(value, float) and not value.is_integer()) or not 10 <= value <= N_MAX:
            _fail("sizes", text, valid)
        out.append(int(value))
    return tuple(out)


def cmd_study(args) -> int:
    from .plan import check_jobs, check_output_dir, check_runs
    from .schema import SEED_MAX, _choice, _float, _int
    from .studies import SCANS, section2_size_scan, section3_runs
    from .sweep import is_root, run_sweep

    jobs = check_jobs(args.jobs)
    seed = _int("seed", args.seed, 1, SEED_MAX)
    if args.name == "section2-scan":
        _unset(args, "study section2-scan", ["preset"], "--preset sets the statistics of section3")
        scan = _choice("scan", args.scan or "square", SCANS)
        extra = {}
        if args.sizes is not None:
            extra["sizes"] = _sizes(args.sizes)
        if args.relax_factor is not None:
            extra["relax_factor"] = _float("relax_factor", args.relax_factor, 20.0, 1e6,
                                           lo_open=False, why="heat-diffusion times per run")
        if args.method:
            extra["method"] = args.method
        if args.overlap is not None:
            extra["overlap"] = args.overlap
        check_output_dir("out", args.out)
        runs = section2_size_scan(scan, seed=seed, **extra)
        check_runs(runs, context=lambda r: (
            f"study section2-scan, scan {scan} (production max(collisions_per_particle_floor, relax_factor "
            f"(H/lambda)^2): choose smaller --sizes or --relax-factor): the run {r.label()}"))
        print(f"section II, {scan} scan: {len(runs)} runs in {args.out}", file=sys.stderr)
        run_sweep(runs, Path(args.out), jobs=jobs)
        if not args.no_figures and is_root():
            from granfluct.analysis.figures_vibrated import scan_figures

            for f in scan_figures(Path(args.out), Path(args.out) / "figures", scan):
                print(f)
        return 0
    _unset(args, "study section3", ["scan", "sizes", "relax_factor", "method", "overlap"],
           "it is an option of study section2-scan")
    preset = args.preset or "demo"
    check_output_dir("out", args.out)
    runs = section3_runs(preset, seed=seed)
    check_runs(runs, context=lambda r: f"study section3, preset {preset}: the run {r.label()}")
    print(f"section III, preset {preset}: {len(runs)} runs in {args.out}", file=sys.stderr)
    run_sweep(runs, Path(args.out), jobs=jobs)
    if not args.no_figures and is_root():
        from granfluct.analysis.figures import homogeneous_figures

        for f in homogeneous_figures(Path(args.out), Path(args.out) / "figures"):
            print(f)
    return 0


def cmd_theory(args) -> int:
    from granfluct.analysis import theory

    from .schema import (DENSITY_MIN, THERMOSTATS, _choice, _close_packing_text, _float, _int,
                         check_thermostat_parameter, close_packing_density)

    th = _choice("thermostat", args.thermostat, THERMOSTATS)
    temperature = args.quantity == "temperature"
    a = _float("alpha", args.alpha, 0.0, 1.0, hi_open=temperature,
               why="a steady state needs alpha < 1" if temperature else "")
    d = _int("d", 2 if args.d is None else args.d, 2, 3)
    if not temperature:
        _unset(args, f"theory {args.quantity}", ["density", "param"],
               "only theory temperature depends on it")
        density = param = None
    else:
        ncp = close_packing_density(d)
        density = _float("density", 0.04 if args.density is None else args.density, DENSITY_MIN,
                         ncp, lo_open=False, hi_open=True,
                         valid=f"{DENSITY_MIN:g} <= density < {ncp:.6g} for d={d} "
                               f"({_close_packing_text(d)})")
        param = check_thermostat_parameter("param", 1.0 if args.param is None else args.param,
                                           th, a, d, density)
    if args.quantity == "sigma2":
        rows = [("sigma2_uncorrelated (eq. sigmauncorr)",
                 theory.sigma2_uncorrelated(a, d, thermostat=th))]
        if th == "gaussian":
            rows += [("sigma2_brey (eq. sigmaegauss, a2 corrected)", theory.sigma2_brey(a, d)),
                     ("sigma2_brey (eq. sigmaegauss, a2 as printed)",
                      theory.sigma2_brey(a, d, variant="printed"))]
            if d != 2:
                rows += [("eq. sigmaegauss as printed: Var E/(N T^2)",
                          theory.sigma2_brey(a, d, normalisation="printed"))]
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
        print(f"{name:48s} {float(value):.6f}")
    return 0


def _check_runs_tree(runs: Path) -> None:
    """figures --runs: an existing directory with at least one finished run below it."""
    from .schema import _fail

    if not runs.exists():
        _fail("runs", str(runs), "a directory of run directories (no such directory)")
    if not runs.is_dir():
        _fail("runs", str(runs), "a directory of run directories (it is a file)")
    if not (runs / "summary.json").is_file() and next(runs.rglob("summary.json"), None) is None:
        _fail("runs", str(runs), "a directory of run directories (no finished run, i.e. no "
              "summary.json, below it)")


def cmd_figures(args) -> int:
    """Section III figures from a tree of homogeneous runs, or section II figures of a
    vibrated run directory (one with a summary.json holding a profile fit)."""
    from granfluct.analysis.figures import homogeneous_figures
    from granfluct.analysis.figures_vibrated import vibrated_figures

    from .plan import check_output_dir

    from granfluct.analysis.io import read_json, summaries_below

    runs = Path(args.runs)
    _check_runs_tree(runs)
    check_output_dir("out", args.out)
    summary = runs / "summary.json"
    if summary.is_file() and "fit" in read_json(summary):
        files = vibrated_figures(runs, Path(args.out))
    else:
        files = homogeneous_figures(runs, Path(args.out))
    for f in files:
        print(f)
    # a damaged run does not stop the figures of the others, but the command fails
    _, damaged = summaries_below(runs, "**/summary.json")
    for exc in damaged:
        print(f"granfluct: error: {exc}: left out of the figures", file=sys.stderr)
    return 1 if damaged else 0


#: the preset sections behind each group of runs (for messages)
_GROUP_SOURCES = {"section3": "[homogeneous] and [md_homogeneous]", "profiles": "[vibrated]",
                  "scan_square": "[scans] square", "scan_L": "[scans] L", "scan_H": "[scans] H",
                  "localenergy": "[localenergy]"}


def cmd_reproduce(args) -> int:
    from .plan import check_jobs, check_output_dir, check_runs
    from .preset import load_preset
    from .reproduce import reproduce, resolve_preset
    from .schema import _fail

    jobs = check_jobs(args.jobs)
    path = resolve_preset(args.preset)
    if not path.exists():
        _fail("preset", args.preset, f"quick | paper (presets/) or the path of a preset TOML "
              f"file (there is no file {path})")
    preset = load_preset(path)
    check_output_dir("out", args.out or f"results/{preset.name}")
    for group, runs in preset.groups().items():
        source = _GROUP_SOURCES.get(group, group)
        check_runs(runs, context=lambda r: f"preset {path}: {source} gives the run {r.label()}")
    reproduce(args.preset, Path(args.out) if args.out else None, jobs=jobs)
    return 0


def cmd_status(args) -> int:
    from .status import format_states, run_states

    from .status import BAD_STATES

    root = Path(args.dir)
    states = run_states(root)
    print(format_states(states, root), end="")
    return 1 if any(s["state"] in BAD_STATES for s in states) else 0


def cmd_demo(args) -> int:
    from .demo import demo, demo_runs
    from .plan import check_jobs, check_output_dir, check_runs

    jobs = check_jobs(args.jobs)
    check_output_dir("out", args.out)
    check_runs(demo_runs())
    demo(Path(args.out), jobs=jobs)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="granfluct", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="run one system into its own directory")
    p.add_argument("method", choices=["dsmc", "md-homogeneous", "md-vibrated", "dsmc-vibrated"],
                   nargs="?")
    _add_run_options(p)
    p.add_argument("--config", help="TOML file with the parameters (options override it)")
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--force", action="store_true", help="rerun even if finished")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("sweep", help="run a grid of systems in parallel, reusing finished runs")
    p.add_argument("--config", required=True, help="TOML with [base] parameters and [grid] lists")
    p.add_argument("--out", required=True, help="root directory of the run directories")
    p.add_argument("--jobs", type=NUMBER, help="simultaneous runs (default: number of cores)")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("study", help="the runs behind the paper's section III, then its figures")
    p.add_argument("name", choices=["section3", "section2-scan"])
    p.add_argument("--preset", help="section3: demo (default) | full")
    p.add_argument("--scan", help="section2-scan: square (default) | L | H")
    p.add_argument("--sizes", help="section2-scan: comma-separated N (default 100,300,1000,3000)")
    p.add_argument("--relax-factor", type=NUMBER,
                   help="section2-scan: production in heat-diffusion times (H/lambda)^2 (default 150)")
    p.add_argument("--method", choices=["dsmc-vibrated", "md-vibrated"],
                   help="section2-scan: simulation method (default dsmc-vibrated)")
    p.add_argument("--overlap", type=NUMBER,
                   help="section2-scan, MD: contact overlap at 4 sqrt(T0)")
    p.add_argument("--seed", type=NUMBER, default=1)
    p.add_argument("--out", required=True)
    p.add_argument("--jobs", type=NUMBER)
    p.add_argument("--no-figures", action="store_true")
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("theory", help="print analytic values")
    p.add_argument("quantity", choices=["sigma2", "a2", "temperature"])
    p.add_argument("--thermostat", choices=["stochastic", "gaussian"], required=True)
    p.add_argument("--alpha", type=NUMBER, required=True)
    p.add_argument("--d", type=NUMBER, help="dimension, 2 (default) or 3")
    p.add_argument("--density", type=NUMBER, help="temperature: number density (default 0.04)")
    p.add_argument("--param", type=NUMBER, help="temperature: xi2 or gamma (default 1)")
    p.set_defaults(func=cmd_theory)

    p = sub.add_parser("figures", help="figures of paper sec. III (a tree of runs) or sec. II "
                                      "(one vibrated run directory)")
    p.add_argument("--runs", required=True)
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_figures)

    p = sub.add_parser("demo", help="short homogeneous-gas study: runs, figures, summary")
    p.add_argument("--out", default="results/demo")
    p.add_argument("--jobs", type=NUMBER)
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("reproduce", help="every run of the paper's figures and numbers (cached, "
                                         "resumable), the figures and an HTML report")
    p.add_argument("--preset", default="quick",
                   help="quick | paper (files in presets/) or the path of a preset TOML file")
    p.add_argument("--out", help="output directory (default results/<preset name>)")
    p.add_argument("--jobs", type=NUMBER, help="simultaneous runs (default: number of cores)")
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("status", help="the state of every run directory below DIR (finished, "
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
    from .launch import Interrupted, install_signal_handlers
    from .sweep import mpi_comm

    args = build_parser().parse_args(argv)
    install_signal_handlers()
    try:
        return args.func(args)
    except Interrupted as exc:
        print(f"granfluct: interrupted by {exc}: LAMMPS was stopped; the runs keep their restart "
              "files, and the same command resumes them", file=sys.stderr)
        return exit_code(exc)
    except Exception as exc:
        code = exit_code(exc)
        if code is None and isinstance(exc, ValueError):  # domain errors of the theory
            code = 2
        comm = mpi_comm()
        if code is not None and (comm is None or isinstance(exc, (ParameterError, RunError))):
            print(f"granfluct: error: {exc}", file=sys.stderr)
            return code
        if comm is None:
            raise
        if code is not None:
            print(f"granfluct: error (rank {comm.Get_rank()}): {exc}", file=sys.stderr)
        else:
            traceback.print_exc()
        sys.stderr.flush()
        comm.Abort(1)
        raise


if __name__ == "__main__":
    sys.exit(main())
