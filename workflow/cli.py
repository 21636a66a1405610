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

Every parameter is validated (workflow.schema) before anything runs.
"""
from __future__ import annotations

import argparse
import json
import sys
import traceback
from pathlib import Path

from .schema import ParameterError, load_toml

RUN_OPTIONS = {
    # option: (type, help)
    "N": (int, "number of particles"),
    "alpha": (float, "restitution coefficient, 0 < alpha < 1"),
    "thermostat": (str, "stochastic | gaussian"),
    "xi2": (float, "white-noise strength xi0^2 (default: the value giving T = 1)"),
    "gamma": (float, "anti-drag rate (default: the value giving T = 1)"),
    "d": (int, "dimension, 2 or 3 (MD: 2)"),
    "density": (float, "number density n sigma^d (default 0.04)"),
    "seed": (int, "random seed >= 1"),
    "collisions_per_particle": (float, "production length in collisions per particle"),
    "equilibrate": (float, "collisions per particle discarded first (default max(20, 2/(1-alpha^2)))"),
    "sample_every": (float, "collisions per particle between samples (default 0.5)"),
    "np": (int, "MPI ranks for LAMMPS (MD only)"),
    "restart_every": (float, "collisions per particle between restart files"),
    "overlap": (float, "MD: overlap of a head-on collision at 4 sqrt(T), sigma units "
                       "(sets k_n; default 0.015, at most 0.05)"),
    "steps_per_contact": (float, "MD: contact time over time step (default 35, at least 20)"),
    # vibrated gas (md-vibrated, dsmc-vibrated)
    "H": (float, "vibrated gas: distance between the walls"),
    "wall": (str, "vibrated gas: thermal | sawtooth | sine"),
    "T0": (float, "thermal wall temperature (default 1)"),
    "V": (float, "sawtooth wall speed"),
    "A": (float, "sine wall amplitude"),
    "omega": (float, "sine wall angular frequency"),
    "alpha_w": (float, "restitution of the moving wall (default 1)"),
    "dump_every": (float, "collisions per particle between dumps (profiles)"),
    "cell_width": (float, "DSMC cell width in mean free paths (default 0.1)"),
    "dsmc_step": (float, "DSMC step in mean free times (default 0.05)"),
    "enskog": (lambda v: {"yes": True, "no": False}[v] if v in ("yes", "no") else v,
               "DSMC of the vibrated gas: yes to multiply the collision rate by the contact "
               "value chi(n) (default no)"),
}


def _add_run_options(p: argparse.ArgumentParser) -> None:
    for name, (typ, help_) in RUN_OPTIONS.items():
        p.add_argument("--" + name.replace("_", "-"), dest=name, type=typ, help=help_)


def _run_params(args, method: str | None) -> dict:
    params = load_toml(args.config) if args.config else {}
    params = dict(params.get("run", params))
    if method is not None:
        params["method"] = method
    for name in RUN_OPTIONS:
        value = getattr(args, name)
        if value is not None:
            params[name] = value
    return params


def cmd_run(args) -> int:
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
    from .sweep import expand_grid, run_sweep

    cfg = load_toml(args.config)
    if "base" not in cfg or "grid" not in cfg:
        raise ParameterError(f"config={args.config!r} needs tables [base] and [grid]")
    runs = expand_grid(cfg["base"], cfg["grid"])
    print(f"{len(runs)} runs in {args.out}", file=sys.stderr)
    run_sweep(runs, Path(args.out), jobs=args.jobs)
    return 0


def cmd_study(args) -> int:
    from .studies import section2_size_scan, section3_runs
    from .sweep import is_root, run_sweep

    if args.name == "section2-scan":
        extra = {}
        if args.sizes:
            try:
                extra["sizes"] = tuple(int(v) for v in args.sizes.split(","))
            except ValueError:
                raise ParameterError(f"sizes={args.sizes!r} is invalid: valid is a comma-separated "
                                     "list of integers N >= 10") from None
        if args.relax_factor is not None:
            extra["relax_factor"] = args.relax_factor
        if args.method:
            extra["method"] = args.method
        if args.overlap is not None:
            extra["overlap"] = args.overlap
        runs = section2_size_scan(args.scan, seed=args.seed, **extra)
        print(f"section II, {args.scan} scan: {len(runs)} runs in {args.out}", file=sys.stderr)
        run_sweep(runs, Path(args.out), jobs=args.jobs)
        if not args.no_figures and is_root():
            from analysis.figures_vibrated import scan_figures

            for f in scan_figures(Path(args.out), Path(args.out) / "figures", args.scan):
                print(f)
        return 0
    runs = section3_runs(args.preset, seed=args.seed)
    print(f"section III, preset {args.preset}: {len(runs)} runs in {args.out}", file=sys.stderr)
    run_sweep(runs, Path(args.out), jobs=args.jobs)
    if not args.no_figures and is_root():
        from analysis.figures import homogeneous_figures

        for f in homogeneous_figures(Path(args.out), Path(args.out) / "figures"):
            print(f)
    return 0


def cmd_theory(args) -> int:
    from analysis import theory

    th, a, d = args.thermostat, args.alpha, args.d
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
            rows = [("T_g (stochastic, xi2 = %g)" % args.param,
                     theory.temperature_stochastic(args.param, a, d, args.density))]
        else:
            rows = [("T (eq. temperaturegauss, gamma = %g)" % args.param,
                     theory.temperature_gaussian(args.param, a, d, args.density))]
    for name, value in rows:
        print(f"{name:48s} {float(value):.6f}")
    return 0


def cmd_figures(args) -> int:
    """Section III figures from a tree of homogeneous runs, or section II figures of a
    vibrated run directory (one with a summary.json holding a profile fit)."""
    from analysis.figures import homogeneous_figures
    from analysis.figures_vibrated import vibrated_figures

    runs = Path(args.runs)
    summary = runs / "summary.json"
    if summary.is_file() and "fit" in json.loads(summary.read_text()):
        files = vibrated_figures(runs, Path(args.out))
    else:
        files = homogeneous_figures(runs, Path(args.out))
    for f in files:
        print(f)
    return 0


def cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    reproduce(args.preset, Path(args.out) if args.out else None, jobs=args.jobs)
    return 0


def cmd_status(args) -> int:
    from .status import format_states, run_states

    from .status import BAD_STATES

    root = Path(args.dir)
    states = run_states(root)
    print(format_states(states, root), end="")
    return 1 if any(s["state"] in BAD_STATES for s in states) else 0


def cmd_demo(args) -> int:
    from .demo import demo

    demo(Path(args.out), jobs=args.jobs)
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
    p.add_argument("--jobs", type=int, help="simultaneous runs (default: number of cores)")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("study", help="the runs behind the paper's section III, then its figures")
    p.add_argument("name", choices=["section3", "section2-scan"])
    p.add_argument("--preset", default="demo", help="section3: demo | full")
    p.add_argument("--scan", default="square", help="section2-scan: square | L | H")
    p.add_argument("--sizes", help="section2-scan: comma-separated N (default 100,300,1000,3000)")
    p.add_argument("--relax-factor", type=float,
                   help="section2-scan: production in heat-diffusion times (H/lambda)^2 (default 150)")
    p.add_argument("--method", choices=["dsmc-vibrated", "md-vibrated"],
                   help="section2-scan: simulation method (default dsmc-vibrated)")
    p.add_argument("--overlap", type=float, help="section2-scan, MD: contact overlap at 4 sqrt(T0)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", required=True)
    p.add_argument("--jobs", type=int)
    p.add_argument("--no-figures", action="store_true")
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("theory", help="print analytic values")
    p.add_argument("quantity", choices=["sigma2", "a2", "temperature"])
    p.add_argument("--thermostat", choices=["stochastic", "gaussian"], required=True)
    p.add_argument("--alpha", type=float, required=True)
    p.add_argument("--d", type=int, default=2)
    p.add_argument("--density", type=float, default=0.04)
    p.add_argument("--param", type=float, default=1.0, help="xi2 or gamma (temperature)")
    p.set_defaults(func=cmd_theory)

    p = sub.add_parser("figures", help="figures of paper sec. III (a tree of runs) or sec. II "
                                      "(one vibrated run directory)")
    p.add_argument("--runs", required=True)
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_figures)

    p = sub.add_parser("demo", help="short homogeneous-gas study: runs, figures, summary")
    p.add_argument("--out", default="results/demo")
    p.add_argument("--jobs", type=int)
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("reproduce", help="every run of the paper's figures and numbers (cached, "
                                         "resumable), the figures and an HTML report")
    p.add_argument("--preset", default="quick",
                   help="quick | paper (files in presets/) or the path of a preset TOML file")
    p.add_argument("--out", help="output directory (default results/<preset name>)")
    p.add_argument("--jobs", type=int, help="simultaneous runs (default: number of cores)")
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("status", help="the state of every run directory below DIR (finished, "
                                      "running, simulated, interrupted) and its progress")
    p.add_argument("dir", nargs="?", default="results", metavar="DIR")
    p.set_defaults(func=cmd_status)
    return parser


def main(argv=None) -> int:
    """Run the command; expected failures are one line and an exit code
    (:mod:`workflow.errors`), SIGTERM and SIGINT stop the runs cleanly (resumable)."""
    from .errors import exit_code
    from .launch import Interrupted, install_signal_handlers

    args = build_parser().parse_args(argv)
    install_signal_handlers()
    try:
        return args.func(args)
    except Interrupted as exc:
        print(f"granfluct: interrupted by {exc}: LAMMPS was stopped; the runs keep their restart "
              "files, and the same command resumes them", file=sys.stderr)
        return exit_code(exc)
    except ValueError as exc:  # domain errors of the theory functions (ParameterError too)
        print(f"granfluct: error: {exc}", file=sys.stderr)
        return exit_code(exc) or 2
    except Exception as exc:
        code = exit_code(exc)
        if code is not None:  # failed runs (raised on every rank alike): no traceback
            print(f"granfluct: error: {exc}", file=sys.stderr)
            return code
        # Under mpirun an unexpected exception on one rank would leave the others waiting
        # forever in a collective: print it and abort every rank.
        from .sweep import mpi_comm

        comm = mpi_comm()
        if comm is None:
            raise
        traceback.print_exc()
        sys.stderr.flush()
        comm.Abort(1)
        raise


if __name__ == "__main__":
    sys.exit(main())
