"""Benchmark: fix dsmc with slabs along x against a grid of cells, on 1 and 2 MPI ranks;
strong scaling and memory per atom.

    .venv/bin/python -m bench.bench_dsmc_grid [--N 10000] [--steps 2000] [--repeat 3]
        [--grids 70x70,100x100] [--slab-ranks] [--out bench/results]

The workflow's own input (lammps_inputs/dsmc_vibrated.in) of the square scan (thermal wall,
rho = 0.04, alpha = 0.99, the plan's time step and its slabs, ceil(H/(0.1 lambda))) from the
workflow's rank-independent initial state, without dumps or restart files, with `cells`
replaced by each variant's and the processor grid of the workflow (`processors 1 np 1` for a
grid, `np 1 1` for slabs; slabs on 2 ranks only with --slab-ranks, which needs an even NX).
Variants, interleaved in each repeat: the slabs; the slabs with LAMMPS reneighbouring at every
step (neigh_modify every 1: what fix dsmc avoids by wrapping the periodic positions itself,
the cost of the input before that); each grid on 1 and 2 ranks.
Figures: LAMMPS loop time, accepted collisions per second of loop time, the time in LAMMPS's
Neigh and Comm sections, the memory per rank LAMMPS reports after the run (its own arrays and
fix dsmc's, `memory_usage`) per atom, and the speed-up of 2 ranks over 1.
Best of `repeat` (the machine may be loaded; see DEVELOPERS.md "Measuring speed").
"""
from __future__ import annotations

import argparse
import math
import re
import sys
import tempfile
from pathlib import Path

from workflow import paths
from workflow.io import atomic_write_json
from workflow.runner import run_lammps
from workflow.plan import lammps_variables
from workflow.studies import section2_size_scan

NEIGH_NEVER = "neigh_modify    every 1000000000 delay 0 check no"


def section_time(log: str, name: str) -> float:
    """Seconds in a section of LAMMPS's timing breakdown (``Neigh | min | avg | max ...``)."""
    m = re.findall(rf"^{name}\s*\|\s*\S+\s*\|\s*(\S+)", log, re.M)
    return float(m[-1]) if m else float("nan")


def memory_mbytes(log: str) -> float:
    """The largest per-rank memory LAMMPS reported (Mbytes, the max of min/avg/max)."""
    m = re.findall(r"Per MPI rank memory allocation \(min/avg/max\) = \S+ \| \S+ \| (\S+) Mbytes",
                   log)
    return float(m[-1]) if m else float("nan")


def run_variant(variables: dict, cells: str, np_ranks: int, every_step: bool = False) -> dict:
    """One run of the workflow's input with ``cells`` on ``np_ranks`` ranks; a `run 0` after
    the run makes LAMMPS report the memory with fix dsmc's arrays allocated."""
    template = (paths.INPUTS_DIR / "dsmc_vibrated.in").read_text()
    assert NEIGH_NEVER in template, "dsmc_vibrated.in's neigh_modify line changed"
    if every_step:
        template = template.replace(NEIGH_NEVER, "neigh_modify    every 1 delay 0 check no")
    template = template.replace("write_restart   ${restart}.final", "run 0")
    v = dict(variables, cells=cells, cell_shape="grid" if " " in cells else "slab")
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "in.lammps").write_text(template)
        run_lammps(Path(tmp), np_ranks, v)
        log = (Path(tmp) / "log.lammps").read_text()
    first = log.split("Loop time of ")[1]    # the timed run (then the run 0)
    t = float(first.split()[0])
    ncoll = float(re.findall(r"^\s*\d+\s+\S+\s+\S+\s+\S+\s+(\S+)\s*$", log, re.M)[-1])
    return {"loop_seconds": t, "collisions": ncoll, "collisions_per_second": ncoll / t,
            "neigh_seconds": section_time(first, "Neigh"),
            "comm_seconds": section_time(first, "Comm"),
            "memory_mbytes_per_rank": memory_mbytes(log)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, default=10000)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--grids", default="70x70,100x100",
                    help="comma-separated NXxNY grids (each on 1 and 2 ranks)")
    ap.add_argument("--slab-ranks", action="store_true",
                    help="also the slabs on 2 ranks (processors 2 1 1: NX must be even)")
    ap.add_argument("--out", default="bench/results")
    args = ap.parse_args()

    run = section2_size_scan("square", sizes=(args.N,), relax_factor=30.0)[0]
    v, derived = lammps_variables(run)
    v.update(nsteps=args.steps, ndump=0, nrestart=0, nthermo=args.steps)
    slabs = f"{derived['cells']}"
    variants = [("slabs", slabs, 1, False), ("slabs, reneigh. every step", slabs, 1, True)]
    if args.slab_ranks:
        variants.append(("slabs, 2 ranks", slabs, 2, False))
    for g in args.grids.split(","):
        nx, ny = (int(s) for s in g.lower().split("x"))
        variants.append((f"grid {nx}x{ny}", f"{nx} {ny}", 1, False))
        variants.append((f"grid {nx}x{ny}, 2 ranks", f"{nx} {ny}", 2, False))
    best: dict[str, dict] = {}
    for rep in range(args.repeat):
        for name, cells, np_ranks, every_step in variants:
            r = run_variant(v, cells, np_ranks, every_step)
            r.update(name=name, cells=cells, ranks=np_ranks)
            if name not in best or r["loop_seconds"] < best[name]["loop_seconds"]:
                best[name] = r
            print(f"[{rep + 1}/{args.repeat}] {name:32s} {r['loop_seconds']:7.2f} s  "
                  f"{r['collisions_per_second']:.3g} coll/s  Neigh {r['neigh_seconds']:.2f} s  "
                  f"Comm {r['comm_seconds']:.2f} s", flush=True)
    print(f"N = {args.N}, H = L = {run.H:.4g}, {args.steps} steps of dt = {v['dt']:.4g}, "
          f"slabs = {slabs} (best of {args.repeat}):")
    for name, r in best.items():
        n_cells = math.prod(int(c) for c in r["cells"].split())
        print(f"  {name:32s} {r['loop_seconds']:7.2f} s  {r['collisions_per_second']:.3g} "
              f"collisions/s  {args.N / n_cells:.3g} atoms/cell  Neigh {r['neigh_seconds']:.2f} s"
              f"  Comm {r['comm_seconds']:.2f} s  "
              f"{r['memory_mbytes_per_rank'] * 2**20 * r['ranks'] / args.N:.0f} bytes/atom")
        one = best.get(name.replace(", 2 ranks", ""))
        if r["ranks"] == 2 and one:
            print(f"  {'':32s} speed-up on 2 ranks: {one['loop_seconds'] / r['loop_seconds']:.2f}x")
    atomic_write_json(Path(args.out) / "bench_dsmc_grid.json",
                      {"N": args.N, "steps": args.steps, "H": run.H, "dt": v["dt"],
                       "slabs": slabs, "best": list(best.values())})
    return 0


if __name__ == "__main__":
    sys.exit(main())
