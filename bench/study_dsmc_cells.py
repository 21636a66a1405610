"""Study: what makes the vibrated DSMC's grid of cells warm, and the slabs' time step (issue 12).

    PYTHONPATH=. .venv/bin/python bench/study_dsmc_cells.py [--out results/cell_study]
        [--jobs 2] [--N 1000] [--extra-cells 9x1,179x4,36x1,36x4] [--steps 0.025,0.1,0.2,0.3]
        [--only NAME,...] [--json bench/results/dsmc_cells_issue12.json] [--markdown]

The run of the section II square scan (workflow.studies.section2_size_scan: N, H = L =
sqrt(N/0.04), alpha = 0.99, thermal wall T0 = 1, seed 1, production 150 (H/lambda)^2
collisions per particle, 48000 at N = 1000: the command of bench/results/dsmc_grid_issue12.md
section 5) by `granfluct run dsmc-vibrated`, with fix dsmc's cells (`cells NX` = NX slabs
along x spanning L, `cells NX NY` = a grid) and time step varied:

* cells at the default dsmc_step 0.05: slabs of 0.1, 1/3 and 1 mean free path lambda along x
  (NX = ceil(H/(w lambda)): 179, 54, 18 at N = 1000), each cut along y into 2 cells, the 1/3
  lambda slabs also into 4 and the 1 lambda slabs into NX (square cells); --extra-cells adds
  NXxNY grids.  Against each other they separate the cell size along the gradient (x, at one
  cell across L), the atoms per cell and the transverse cells (at a fixed x resolution);
* the time step: the default slabs at dsmc_step 0.05 and each of --steps (mean free times at
  the mean density and T_ref).

Each variant runs in its own directory OUT/<name> (kept; an interrupted study resumes where
it stopped, a finished one only prints).  A variant the run flags express (--cell-width of
slabs, --dsmc-step) is exactly the `granfluct run dsmc-vibrated` of those flags (the same
VibratedRun, workflow.runner.run_system).  Any other cells are the same run with the plan's
`cells` replaced, as bench/bench_dsmc_grid.py does: the plan (workflow.runplan.make_plan,
cells and the derived cells_x, cells_y, cell_dx, cell_dy, atoms_per_cell overridden, marked
``cells_override``) is written to the directory's run.json before the run starts, which
is where the runner reads every run's plan from (also on a resume).  Such a directory has
the cache key of its parameters (the scan's slabs or square grid): it is this study's, not
a run of those parameters.

Every number comes from the runs' summaries (analysis.vibrated, errors by the blocked
jackknife of blocks of 10 tau_int): T_g = <E>/N, T0 of the fit of the l-scale profile,
N_f/(N d) and T_E/T0 (the summary's measured_over_theory), with the difference of T_g and T0
to the default slabs and to the slabs of the same NX (cells) or to the smallest step (time
steps) in combined standard errors (z), and the LAMMPS wall seconds.  Printed and written to
--json; --markdown also prints the tables of the bench note (section 8).
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.study_kick_interval import z  # noqa: E402
from analysis.formatting import format_measurement  # noqa: E402
from analysis.results import Measurement, summary_from_dict  # noqa: E402
from workflow import provenance, rundir  # noqa: E402
from workflow.io import atomic_write_json, read_json  # noqa: E402
from workflow.plan import check_plan, check_runs  # noqa: E402
from workflow.runplan import make_plan  # noqa: E402
from workflow.schema import slab_count  # noqa: E402
from workflow.studies import section2_size_scan  # noqa: E402
from workflow.sweep import run_sweep  # noqa: E402

#: slab widths along x of the cell variants, in mean free paths at the mean density
WIDTHS = (0.1, 1.0 / 3.0, 1.0)
#: the run flags' widest slabs (schema: cell_width <= 1/3); wider ones are overrides
FLAG_WIDTH_MAX = 1.0 / 3.0
DEFAULT_STEP = 0.05


@dataclasses.dataclass(frozen=True)
class Variant:
    name: str
    group: str            # "cells" or "step"
    nx: int
    ny: int
    dsmc_step: float
    width: float | None   # the run flag --cell-width of slabs it expresses, else None

    @property
    def cells(self) -> str:
        """fix dsmc's cells argument: NX (slabs) or "NX NY"."""
        return f"{self.nx}" if self.ny == 1 else f"{self.nx} {self.ny}"


def variants(H: float, L: float, lam: float, extra: list[tuple[int, int]],
             steps: list[float]) -> list[Variant]:
    nx = [slab_count(H, w * lam) for w in WIDTHS]
    square = max(1, round(L / (H / nx[2])))  # the 1 lambda slabs cut into square cells
    out = [Variant(f"slab{n}", "cells", n, 1, DEFAULT_STEP,
                   w if w <= FLAG_WIDTH_MAX else None) for w, n in zip(WIDTHS, nx)]
    grids = [(nx[2], square), (nx[1], 4), (nx[0], 2), (nx[1], 2), (nx[2], 2)] + list(extra)
    have = {(v.nx, v.ny) for v in out}
    for gx, gy in grids:
        if (gx, gy) not in have:
            have.add((gx, gy))
            out.append(Variant(f"slab{gx}" if gy == 1 else f"grid{gx}x{gy}", "cells", gx, gy,
                               DEFAULT_STEP, None))
    for s in steps:
        if s != DEFAULT_STEP:
            out.append(Variant(f"slab{nx[0]}_dt{s:g}", "step", nx[0], 1, s, WIDTHS[0]))
    return out


#: the scan's production parameters, rounded to this many significant digits: those of the
#: command in dsmc_grid_issue12.md section 5 (48000, 1.2, 48 at N = 1000; the scan computes
#: 48000.00000000003 ..., the same plan but another cache key)
PRODUCTION_DIGITS = 12


def the_run(N: int, v: Variant):
    """The scan's VibratedRun of a variant: the flags' slabs or, for an override, the
    scan's slabs (NY = 1) or its default square grid, with v's dsmc_step."""
    shape = {"cell_shape": "slab", "cell_width": v.width if v.width is not None else 0.1} \
        if v.ny == 1 else {"cell_shape": "grid"}
    run = section2_size_scan("square", sizes=(N,), dsmc_step=v.dsmc_step, **shape)[0]
    params = run.as_dict()
    for name in ("collisions_per_particle", "sample_every", "dump_every"):
        params[name] = float(f"{params[name]:.{PRODUCTION_DIGITS}g}")
    return type(run).from_mapping(params)


def prepare_override(run, out: Path, v: Variant) -> None:
    """Write the plan of ``run`` with v's cells into ``out/run.json`` (once: an existing
    one must hold these cells, and is read back by the runner as every run's plan)."""
    key = run.key(provenance.code_version(run.template))
    meta = rundir.check_directory(out, key, run.as_dict())
    if meta is not None:
        have = str(meta["lammps_variables"]["cells"])
        if have != v.cells:
            raise SystemExit(f"{out}: run.json holds cells {have!r}, not {v.cells!r}")
        return
    the_plan = make_plan(run)
    var, der = the_plan.variables, the_plan.derived
    shape = "slab" if v.ny == 1 else "grid"
    var.update(cells=v.cells if v.ny > 1 else v.nx, cell_shape=shape)
    der.update(cells=var["cells"], cell_shape=shape, cells_x=v.nx, cells_y=v.ny,
               cell_dx=(run.H - var["xlo"]) / v.nx, cell_dy=run.L / v.ny,
               atoms_per_cell=run.N / (v.nx * v.ny),
               cells_override={"cells": v.cells, "by": "bench/study_dsmc_cells.py",
                               "params_cells": list(run.cells)})
    check_plan(run, var, der)
    meta = {"key": key, "params": run.as_dict(), "lammps_variables": var, "derived": der,
            "provenance": provenance.collect(run.np, run.template),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S"), "launches": []}
    out.mkdir(parents=True, exist_ok=True)
    with rundir.RunLock(out):
        rundir.write_meta(out, meta)


def pair(m: Measurement) -> list[float]:
    return [m.value, m.error]


def diff(a: Measurement, b: Measurement) -> list[float]:
    """a - b and its error (independent runs)."""
    return [a.value - b.value, math.hypot(a.error, b.error)]


def shown(m: Measurement) -> str:
    """value ± error without the unit (two significant digits of the error)."""
    return format_measurement(m.value, m.error)


def ratio(s, name: str) -> Measurement:
    mot = s.measured_over_theory
    return Measurement(mot[name], mot[name + "_err"], "1")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/cell_study")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--N", type=int, default=1000)
    ap.add_argument("--extra-cells", default="",
                    help="comma-separated NXxNY grids (NY = 1: slabs) beside the default ones")
    ap.add_argument("--steps", default="0.025,0.1,0.2",
                    help="comma-separated dsmc_step values (mean free times) of the slabs "
                    f"beside {DEFAULT_STEP}")
    ap.add_argument("--only", default="", help="comma-separated variant names (default: all)")
    ap.add_argument("--json", default="bench/results/dsmc_cells_issue12.json")
    ap.add_argument("--markdown", action="store_true",
                    help="also print the table as markdown (dsmc_grid_issue12.md section 8)")
    args = ap.parse_args()

    base = the_run(args.N, Variant("", "cells", 0, 1, DEFAULT_STEP, WIDTHS[0]))
    extra = [tuple(int(s) for s in g.lower().split("x")) for g in args.extra_cells.split(",") if g]
    steps = [float(s) for s in args.steps.split(",") if s]
    todo = variants(base.H, base.L, base.mean_free_path, extra, steps)
    if args.only:
        names = args.only.split(",")
        unknown = sorted(set(names) - {v.name for v in todo})
        if unknown:
            raise SystemExit(f"--only: no variant {', '.join(unknown)} "
                             f"(variants: {', '.join(v.name for v in todo)})")
        todo = [v for v in todo if v.name in names]
    runs = [the_run(args.N, v) for v in todo]
    dirs = [Path(args.out) / v.name for v in todo]
    check_runs(runs)
    for v, run, d in zip(todo, runs, dirs):
        if v.width is None:
            prepare_override(run, d, v)
        else:
            assert run.cells == (v.nx, v.ny), (v, run.cells)
    failed: dict = {}
    summaries = run_sweep(runs, Path(args.out), jobs=args.jobs, dirs=dirs, failed=failed,
                          name="cell study")
    for i, msg in sorted(failed.items()):
        print(f"{todo[i].name}: FAILED: {msg.splitlines()[0]}", file=sys.stderr)

    done = {v.name: (v, summary_from_dict(s), read_json(d / rundir.RUN_JSON))
            for v, s, d in zip(todo, summaries, dirs) if s is not None}
    lam = base.mean_free_path
    ref_name = f"slab{slab_count(base.H, WIDTHS[0] * lam)}"
    ref = done.get(ref_name)
    slabs = {v.nx: s for v, s, _ in done.values() if v.ny == 1 and v.dsmc_step == DEFAULT_STEP}
    step_runs = [(v, s) for v, s, _ in done.values() if v.nx == ref[0].nx and v.ny == 1] \
        if ref else []
    smallest = min(step_runs, key=lambda vs: vs[0].dsmc_step)[1] if step_runs else None
    rows = []
    head = (f"{'variant':16s} {'NXxNY':>7s} {'dx/lam':>6s} {'dy/lam':>6s} {'atoms':>5s} "
            f"{'step':>5s}  {'T_g':>17s} {'T0 (fit)':>17s} {'N_f/(Nd)':>13s} {'T_E/T0':>13s} "
            f"{'zTg ref':>7s} {'zT0 ref':>7s} {'zTg NX':>6s} {'zT0 NX':>6s} {'zTg dt':>6s} "
            f"{'zT0 dt':>6s} {'wall s':>6s}")
    print(f"N = {args.N}, H = L = {base.H:.6g}, lambda = {lam:.4g}, "
          f"{base.collisions_per_particle:g} collisions per particle; z: (x - y) in combined "
          f"standard errors against the default slabs ({ref_name}, dt {DEFAULT_STEP}), the "
          "slabs of the same NX (dt 0.05), the smallest step")
    print(head)
    for v, s, meta in sorted(done.values(), key=lambda t: (t[0].group, -t[0].nx, t[0].ny,
                                                             t[0].dsmc_step)):
        der = meta["derived"]
        T_g, T0 = s.T_g, s.fit.T0
        Nf, TE = ratio(s, "N_f_over_Nd"), ratio(s, "T_E_over_T0")
        same = slabs.get(v.nx) if v.dsmc_step == DEFAULT_STEP else None

        def zz(other, which):
            if other is None or other is s:
                return None
            return z(which(s), which(other))
        row = {"name": v.name, "group": v.group, "cells": v.cells, "NX": der["cells_x"],
               "NY": der["cells_y"], "dx_over_lambda": der["cell_dx"] / lam,
               "dy_over_lambda": der["cell_dy"] / lam, "atoms_per_cell": der["atoms_per_cell"],
               "dsmc_step": v.dsmc_step, "dt": der["dt"], "run_flags": v.width is not None,
               "nsteps": meta["lammps_variables"].get("nsteps_extended",
                                                      meta["lammps_variables"]["nsteps"]),
               "T_g": pair(T_g), "T0_fit": pair(T0), "N_f_over_Nd": pair(Nf),
               "T_E_over_T0": pair(TE), "wall_seconds": s.raw.get("wall_seconds"),
               "collisions_per_particle": base.collisions_per_particle,
               "production_extended_cpp": der.get("production_extended_cpp"),
               "tau_int_time": s.raw.get("tau_int_time"), "dir": str(Path(args.out) / v.name),
               "z_T_g_vs_default": zz(ref[1] if ref else None, lambda x: x.T_g),
               "z_T0_vs_default": zz(ref[1] if ref else None, lambda x: x.fit.T0),
               "z_T_g_vs_slabs_same_NX": zz(same, lambda x: x.T_g),
               "z_T0_vs_slabs_same_NX": zz(same, lambda x: x.fit.T0),
               "dT_g_vs_default": diff(s.T_g, ref[1].T_g) if ref else None,
               "dT_g_vs_slabs_same_NX": diff(s.T_g, same.T_g) if same else None,
               "dT0_vs_slabs_same_NX": diff(s.fit.T0, same.fit.T0) if same else None,
               "z_N_f_vs_slabs_same_NX": zz(same, lambda x: ratio(x, "N_f_over_Nd")),
               "z_T_E_vs_slabs_same_NX": zz(same, lambda x: ratio(x, "T_E_over_T0")),
               "z_N_f_vs_default": zz(ref[1] if ref else None,
                                      lambda x: ratio(x, "N_f_over_Nd")),
               "z_T_E_vs_default": zz(ref[1] if ref else None,
                                      lambda x: ratio(x, "T_E_over_T0")),
               "z_T_g_vs_smallest_step": zz(smallest, lambda x: x.T_g) if v.group == "step"
               or v.name == ref_name else None,
               "z_T0_vs_smallest_step": zz(smallest, lambda x: x.fit.T0) if v.group == "step"
               or v.name == ref_name else None,
               "z_N_f_vs_smallest_step": zz(smallest, lambda x: ratio(x, "N_f_over_Nd"))
               if v.group == "step" or v.name == ref_name else None,
               "z_T_E_vs_smallest_step": zz(smallest, lambda x: ratio(x, "T_E_over_T0"))
               if v.group == "step" or v.name == ref_name else None}
        rows.append(row)

        def f(x, w=6):
            return f"{'':>{w}s}" if x is None else f"{x:{w}.1f}"
        print(f"{v.name:16s} {v.nx:>3d}x{v.ny:<3d} {row['dx_over_lambda']:6.3f} "
              f"{row['dy_over_lambda']:6.3f} {row['atoms_per_cell']:5.2f} {v.dsmc_step:5.3g}  "
              f"{shown(T_g):>17s} {shown(T0):>17s} {shown(Nf):>13s} {shown(TE):>13s} "
              f"{f(row['z_T_g_vs_default'], 7)} {f(row['z_T0_vs_default'], 7)} "
              f"{f(row['z_T_g_vs_slabs_same_NX'])} {f(row['z_T0_vs_slabs_same_NX'])} "
              f"{f(row['z_T_g_vs_smallest_step'])} {f(row['z_T0_vs_smallest_step'])} "
              f"{row['wall_seconds']:6.0f}", flush=True)
    atomic_write_json(Path(args.json), {
        "N": args.N, "H": base.H, "L": base.L, "mean_free_path": lam,
        "collisions_per_particle": base.collisions_per_particle, "default": ref_name,
        "plugin_sha256": provenance.plugin_binary_hash(),
        "simulation_code_hash": provenance.simulation_code_hash(base.template),
        "analysis_code_hash": provenance.analysis_code_hash(),
        "failed": {todo[i].name: m for i, m in failed.items()}, "rows": rows})
    if args.markdown:
        print(markdown(rows))
    return 1 if failed else 0


def markdown(rows: list[dict]) -> str:
    """The rows as the two markdown tables of the bench note (values ``a +- b``): the cells
    at the default step (z of T_g / T0 against the default slabs and the slabs of the same
    NX), and the default slabs' time steps (z of the four against the smallest step)."""
    def pm(x):
        return format_measurement(*x).replace(" ± ", " +- ")

    def zs(*z):
        return " / ".join("" if x is None else f"{x:+.1f}" for x in z)

    def common(r):
        return (f"| {r['name']} | {r['NX']} x {r['NY']} | {r['dx_over_lambda']:.3g} | "
                f"{r['dy_over_lambda']:.3g} | {r['atoms_per_cell']:.3g} | {r['dsmc_step']:g} | "
                f"{pm(r['T_g'])} | {pm(r['T0_fit'])} | {pm(r['N_f_over_Nd'])} | "
                f"{pm(r['T_E_over_T0'])} | ")
    head = ("| variant | NX x NY | dx/lambda | dy/lambda | atoms/cell | dsmc_step | T_g | "
            "T0 (fit) | N_f/(Nd) | T_E/T0 | ")
    cells = [head + "z T_g / T0 vs default | z T_g / T0 vs same-NX slabs | wall s |",
             "|" + "---|" * 13]
    steps = [head + "z T_g / T0 / N_f / T_E vs smallest step | steps | wall s |",
             "|" + "---|" * 13]
    for r in rows:
        if r["group"] == "cells":
            cells.append(common(r) + f"{zs(r['z_T_g_vs_default'], r['z_T0_vs_default'])} | "
                         f"{zs(r['z_T_g_vs_slabs_same_NX'], r['z_T0_vs_slabs_same_NX'])} | "
                         f"{r['wall_seconds']:.0f} |")
    for r in sorted((r for r in rows if r["z_T_g_vs_smallest_step"] is not None
                     or r["group"] == "step"), key=lambda r: r["dsmc_step"]):
        steps.append(common(r) + zs(r["z_T_g_vs_smallest_step"], r["z_T0_vs_smallest_step"],
                                    r["z_N_f_vs_smallest_step"], r["z_T_E_vs_smallest_step"])
                     + f" | {r['nsteps']} | {r['wall_seconds']:.0f} |")
    return "\n".join(cells + [""] + steps)


if __name__ == "__main__":
    sys.exit(main())
