"""Benchmark: the DSMC of the vibrated gas (fix dsmc with cells, streamed by the fix itself).

    .venv/bin/python -m bench.bench_dsmc_vibrated [--steps 20000] [--repeat 3] [--out bench/results]

The workflow's own input (lammps_inputs/dsmc_vibrated.in) for square boxes at rho = 0.04,
alpha = 0.99, thermal wall, N = 1000 and 3000, without dumps: LAMMPS loop time per step and
per atom-step, accepted collisions per second.  Most of a step is per-atom work (streaming,
the wall, sorting into cells): about 0.05 N collisions happen per step of 0.1 mean free
times, so atom-steps per second is the figure of merit.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from bench.common import loop_time, workflow_log
from workflow.io import atomic_write_json
from workflow.plan import lammps_variables
from workflow.studies import section2_size_scan


def bench(N: int, steps: int, repeat: int) -> dict:
    run = section2_size_scan("square", sizes=(N,), relax_factor=30.0)[0]
    v, derived = lammps_variables(run)
    v.update(nsteps=steps, ndump=0, nrestart=0, nthermo=steps)
    best = None
    for _ in range(repeat):
        log = workflow_log(run, v)
        t = loop_time(log)
        ncoll = float(re.findall(r"^\s*\d+\s+\S+\s+\S+\s+\S+\s+(\S+)\s*$", log, re.M)[-1])
        r = {"N": N, "steps": steps, "seconds_per_step": t / steps,
             "atom_steps_per_second": N * steps / t, "collisions_per_second": ncoll / t}
        if best is None or r["atom_steps_per_second"] > best["atom_steps_per_second"]:
            best = r
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default="bench/results")
    args = ap.parse_args()
    res = []
    for N in (1000, 3000):
        r = bench(N, args.steps, args.repeat)
        res.append(r)
        print(f"DSMC vibrated N={N}: {r['atom_steps_per_second']:.3g} atom-steps/s, "
              f"{1e6 * r['seconds_per_step']:.1f} us per step, {r['collisions_per_second']:.3g} "
              "collisions/s", flush=True)
    atomic_write_json(Path(args.out) / "bench_dsmc_vibrated.json", {"dsmc_vibrated": res})
    return 0


if __name__ == "__main__":
    sys.exit(main())
