"""Benchmark: the vibrated-gas DSMC at N = 1e4, one tree against another
(docs/validation/performance.md).

    .venv/bin/python -m bench.bench_dsmc_speed --before ../old-checkout [--after .] [--N 10000]
        [--time 705] [--repeat 3] [--out bench/results]

The square scan's system of N atoms (rho = 0.04, alpha = 0.99, thermal wall, slabs of the
plan), from the workflow's rank-independent initial state, for ``--time`` time units from the
uniform gas, no output but thermo, on one rank.  Each tree (a checkout with its own build of
the plugin, e.g. `git worktree add ../old <commit>` and `make plugin` there) writes its own
input, plan and initial state (its workflow, run with its own package); three variants:
``before`` (that tree, its default step), ``engine`` (the --after tree at the --before tree's
step: the engine's gain alone) and ``after`` (the --after tree, its default step).
Interleaved, best of ``repeat`` by LAMMPS loop time; accepted collisions from the last thermo
row (fix dsmc's vector 2).  Writes ``bench_dsmc_speed.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

from workflow.io import atomic_write_json

# run in a tree's own interpreter, with its package: write the run directory, print the
# command and the plan's step
PREPARE = r"""
import dataclasses, json, shlex, sys
from pathlib import Path
from workflow import initial_state, paths
from workflow.runner import lammps_command
from workflow.plan import lammps_variables
from workflow.studies import section2_size_scan
N, total, out, dt_mft = int(sys.argv[1]), float(sys.argv[2]), Path(sys.argv[3]), sys.argv[4]
run = section2_size_scan("square", sizes=(N,), relax_factor=30.0)[0]
if dt_mft != "default":
    run = dataclasses.replace(run, dsmc_step=float(dt_mft))
v, d = lammps_variables(run)
steps = round(total / v["dt"])
v.update(nsteps=steps, ndump=0, nrestart=0, nthermo=steps, plugin=str(paths.plugin_path()),
         series="series.dat", restart="restart", np=1, resume=0, restart_in="none",
         series_mode="file", dumpfile="dump.gz")
(out / "in.lammps").write_text((paths.INPUTS_DIR / run.template).read_text())
initial_state.write(out / v["initial_state"], v)
print(json.dumps({"cmd": lammps_command(1, Path("in.lammps"), v, Path("log.lammps")),
                  "dsmc_step": run.dsmc_step, "steps": steps, "cells": v["cells"]}))
"""


def prepare(tree: Path, N: int, total: float, out: Path, dsmc_step="default") -> dict:
    """The run directory of ``tree``'s workflow in ``out``: its command and plan."""
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, PYTHONPATH=str(tree))  # tree's own packages, first
    env.pop("GRANFLUCT_PLUGIN", None)
    res = subprocess.run([str(tree / ".venv" / "bin" / "python"), "-c", PREPARE, str(N),
                          str(total), str(out), str(dsmc_step)],
                         cwd=tree, env=env, capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def timed(run_dir: Path, cmd: list[str], env: dict) -> tuple[float, float]:
    """LAMMPS loop time and accepted collisions of one run."""
    subprocess.run(cmd, cwd=run_dir, env=env, check=True, capture_output=True)
    log = (run_dir / "log.lammps").read_text()
    loop = float(log.split("Loop time of ")[1].split()[0])
    rows = log.split("Loop time of ")[0].strip().splitlines()
    return loop, float(rows[-1].split()[4])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, required=True, help="the tree before (a checkout)")
    ap.add_argument("--after", type=Path, default=Path("."), help="the tree after (default .)")
    ap.add_argument("--N", type=int, default=10000)
    ap.add_argument("--time", type=float, default=705.0, help="simulated time (time units)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("bench/results"))
    args = ap.parse_args()
    from workflow import paths

    env = paths.lammps_environment()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        before = prepare(args.before.resolve(), args.N, args.time, tmp / "before")
        variants = {"before": before,
                    "engine": prepare(args.after.resolve(), args.N, args.time, tmp / "engine",
                                      before["dsmc_step"]),
                    "after": prepare(args.after.resolve(), args.N, args.time, tmp / "after")}
        best: dict[str, dict] = {}
        for rep in range(args.repeat):
            for name, plan in variants.items():
                loop, ncoll = timed(tmp / name, plan["cmd"], env)
                print(f"[{rep + 1}/{args.repeat}] {name:7s} {loop:7.3f} s  {ncoll / loop:.3g} "
                      f"collisions/s  ({plan['steps']} steps of {plan['dsmc_step']} mft)", flush=True)
                if name not in best or loop < best[name]["loop_seconds"]:
                    best[name] = dict(plan, loop_seconds=loop, collisions=ncoll,
                                      collisions_per_second=ncoll / loop)
    base = best["before"]["collisions_per_second"]
    print(f"N = {args.N}, {args.time} time units, best of {args.repeat}:")
    for name, r in best.items():
        print(f"  {name:7s} {r['loop_seconds']:7.3f} s  {r['collisions']:.0f} collisions  "
              f"{r['collisions_per_second']:.3g}/s  {r['collisions_per_second'] / base:.2f}x  "
              f"(dsmc_step {r['dsmc_step']}, cells {r['cells']})")
    for r in best.values():
        r["cmd"] = shlex.join(r["cmd"])
    atomic_write_json(args.out / "bench_dsmc_speed.json", {"N": args.N, "time": args.time,
                                                             "best": best})
    return 0


if __name__ == "__main__":
    sys.exit(main())
