"""Benchmark of fix edmd (event-driven MD of hard disks): collisions per second.

    .venv/bin/python -m bench.bench_edmd [--out bench/results] [--quick] [--repeat 3]

The homogeneous gas of the performance target (>= 1e6 collisions/s on one core at
N = 1e4): 2D, n sigma^2 = 0.04, T ~ 1, N = 1e3, 1e4, 1e5 (square lattices of 32^2, 100^2,
316^2 disks, melted at alpha = 1 for 5 mean free times first), one LAMMPS step = 0.5 mean
free time (Enskog), then a timed window of 10 mean free times of one of two gases:
  - gaussian: alpha = 0.5, anti-drag rate gamma = zeta(T=1)/2 (Enskog), T ~ 1.  At alpha =
    0.5 the homogeneous state is unstable (clusters form within tens of collisions per disk,
    and collapse inside them), hence the short window;
  - none:     alpha = 1, free flight between elastic collisions (T = 1 exactly).
For each: pair collisions per second of LAMMPS loop time, and per collision the cell
crossings and stale predictions (the other events; ~5.5 crossings per collision is the
homogeneous gas at the default cell size, far fewer means clusters).  Also (N = 1e4, none) the cost of
`rebuild every` (the calendar rebuilt at every step: the alternative to rebuilding it only at
restart steps) and of a LAMMPS step of 0.1 mean free time (per-step work: the O(N) sync).
Each figure is the best of `repeat` runs (the machine may be loaded); results go to
OUT/edmd.json.
"""
from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

from bench.common import lmp, loop_time
from analysis import theory
from workflow import provenance
from workflow.io import atomic_write_json

DENSITY = 0.04
SIDES = {1000: 32, 10000: 100, 100000: 316, 1000000: 1000}


def mean_free_time(n: float = DENSITY, T: float = 1.0) -> float:
    """1/nu, nu = 2 n chi(n) sqrt(pi T): Enskog's collision frequency per disk."""
    return 1.0 / (theory.contact_value(n, 2) * theory.collision_frequency(T, n, 2))


def script(N: int, gas: str, steps: int, step_mft: float = 0.5, extra: str = "") -> str:
    """The benchmark input: lattice, melt (alpha = 1, 5 mean free times), the timed run."""
    side = SIDES[N]
    dt = step_mft * mean_free_time()
    if gas == "gaussian":
        alpha = 0.5
        gamma = 0.5 * theory.contact_value(DENSITY, 2) * theory.cooling_rate(1.0, alpha, 2, DENSITY)
        fix = f"fix md all edmd alpha {alpha} thermostat gaussian {gamma} {extra}"
    else:
        fix = f"fix md all edmd alpha 1 {extra}"
    melt = max(1, int(round(5.0 / step_mft)))
    return f"""units lj
dimension 2
atom_style atomic
atom_modify map array
boundary p p p
lattice sq {DENSITY}
region box block 0 {side} 0 {side} -0.5 0.5
create_box 1 box
create_atoms 1 box
mass 1 1.0
velocity all create 1.0 9 dist gaussian mom yes
timestep {dt}
fix md all edmd alpha 1 {extra}
thermo 0
run {melt}
unfix md
{fix}
run 0
print "START $(f_md[2]) $(f_md[3]) $(f_md[6])"
run {steps}
print "END $(f_md[2]) $(f_md[3]) $(f_md[6])"
"""


def measure(N: int, gas: str, steps: int, repeat: int, step_mft: float = 0.5,
            extra: str = "") -> dict:
    best = None
    for _ in range(repeat):
        log = lmp(script(N, gas, steps, step_mft, extra))
        c0, x0, s0 = map(float, re.findall(r"^START (\S+) (\S+) (\S+)", log, re.M)[-1])
        c1, x1, s1 = map(float, re.findall(r"^END (\S+) (\S+) (\S+)", log, re.M)[-1])
        loop = loop_time(log)
        rate = (c1 - c0) / loop
        if best is None or rate > best["collisions_per_second"]:
            best = {"N": N, "d": 2, "density": DENSITY, "gas": gas, "step_mft": step_mft,
                    "options": extra, "collisions_per_second": rate, "collisions": c1 - c0,
                    "crossings_per_collision": (x1 - x0) / (c1 - c0),
                    "stale_per_collision": (s1 - s0) / (c1 - c0), "loop_seconds": loop}
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="bench/results")
    ap.add_argument("--quick", action="store_true", help="shorter runs")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    f = 0.2 if args.quick else 1.0
    # the inputs are generated here, not a template of lammps_inputs/
    prov = provenance.collect(1, "dsmc_homogeneous.in")
    prov.pop("simulation_code_hash")
    prov["input"] = "bench/bench_edmd.py script()"
    results = {"provenance": prov, "edmd": []}

    def report(r):
        results["edmd"].append(r)
        print(f"EDMD N={r['N']:6d} {r['gas']:8s} step={r['step_mft']} mft {r['options']:14s}: "
              f"{r['collisions_per_second']:.3g} collisions/s, "
              f"{r['crossings_per_collision']:.2f} crossings and "
              f"{r['stale_per_collision']:.2f} stale per collision", flush=True)

    # windows of 10 mean free times: 5e3 (N = 1e3, best of 5 repeats), 5e4, 5e5 collisions
    steps = max(2, int(f * 10.0 / 0.5))
    for N in (1000, 10000, 100000):
        for gas in ("gaussian", "none"):
            report(measure(N, gas, steps, args.repeat + (2 if N == 1000 else 0)))
    for N in (10000, 100000):
        report(measure(N, "none", steps, args.repeat, extra="rebuild every"))
    report(measure(10000, "none", 5 * steps, args.repeat, step_mft=0.1))
    out = Path(args.out)
    atomic_write_json(out / "edmd.json", results)
    print(f"written {out / 'edmd.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
