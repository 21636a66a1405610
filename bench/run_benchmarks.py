"""Benchmarks of the plugin (not timed tests): DSMC collisions per second, MD atom-steps per second.

    .venv/bin/python -m bench.run_benchmarks [--out bench/results] [--quick]

1. DSMC (fix dsmc), N = 100 and 1000, d = 2 (and 3 at N = 1000), alpha = 0.5,
   both thermostats at T ~ 1, 5 collisions per particle per step: accepted
   collisions per second of LAMMPS loop time, candidates per collision (the engine).
   And as `granfluct run dsmc` runs it (N = 1000, d = 2: one step and one sample of
   the time series per 0.5 collisions per particle, restart files): collisions per
   second of loop time, where the per-step work (series, restarts) counts too.
2. MD (pair_style granular, 2D, n sigma^2 = 0.04, N = 1000): atom-steps per second
   with fix nve/sphere only, and with each thermostat fix (every 200 steps as the
   workflow uses them, and every step); the fix's overhead.
Each figure is the best of `repeat` runs (the machine may be loaded).
"""
from __future__ import annotations

import argparse
import math
import re
import sys
import tempfile
from pathlib import Path

# dsmc_script, lmp and loop_time are also read from here by bench_dsmc_sampling.py and
# bench_sampling_instructions.py
from bench.common import dsmc_script, lmp, loop_time, md_disks, workflow_log  # noqa: F401
from workflow import provenance
from workflow.io import atomic_write_json
from workflow.runner import run_system
from workflow.schema import HomogeneousParameters


def dsmc(N: int, d: int, thermostat: str, steps: int, repeat: int) -> dict:
    best = None
    for r in range(repeat):
        log = lmp(dsmc_script(N, d, thermostat, seed=r + 1) + f"""run 20
variable c0 equal f_gas[2]
variable k0 equal f_gas[3]
print "START $(v_c0) $(v_k0)"
run {steps}
print "END $(f_gas[2]) $(f_gas[3])"
""")
        c0, k0 = map(float, re.findall(r"^START (\S+) (\S+)", log, re.M)[-1])
        c1, k1 = map(float, re.findall(r"^END (\S+) (\S+)", log, re.M)[-1])
        rate = (c1 - c0) / loop_time(log)
        if best is None or rate > best["collisions_per_second"]:
            best = {"N": N, "d": d, "thermostat": thermostat, "collisions_per_second": rate,
                    "candidates_per_collision": (k1 - k0) / (c1 - c0), "collisions": c1 - c0,
                    "loop_seconds": loop_time(log)}
    return best


def dsmc_workflow(N: int, thermostat: str, production: float, repeat: int) -> dict:
    """Collisions per second of LAMMPS loop time of a `granfluct run dsmc` run (defaults:
    alpha = 0.5, d = 2, a sample every 0.5 collisions per particle)."""
    best = None
    for r in range(repeat):
        run = HomogeneousParameters(method="dsmc", N=N, alpha=0.5, thermostat=thermostat, seed=r + 1,
                                    production=production)
        with tempfile.TemporaryDirectory() as tmp:
            s = run_system(run, Path(tmp) / "run")
            loop = loop_time((Path(tmp) / "run" / "log.lammps").read_text())
        rate = s["collisions"] / loop
        if best is None or rate > best["collisions_per_second"]:
            best = {"N": N, "d": 2, "thermostat": thermostat, "collisions_per_second": rate,
                    "collisions": s["collisions"], "loop_seconds": loop,
                    "sample_every": run.sample_every, "workflow": True}
    return best


def md(N: int, fix: str, steps: int, repeat: int) -> dict:
    L = math.sqrt(N / 0.04)
    head, _ = md_disks(N, f"0 {L} 0 {L}", "p p p", 0.5)
    best = None
    for _ in range(repeat):
        log = lmp(head + f"""{fix}
fix twod all enforce2d
thermo {steps}
run 1000
run {steps}
""")
        rate = N * steps / loop_time(log)
        if best is None or rate > best["atom_steps_per_second"]:
            best = {"N": N, "fix": fix or "none", "atom_steps_per_second": rate,
                    "loop_seconds": loop_time(log)}
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="bench/results")
    ap.add_argument("--quick", action="store_true", help="shorter runs")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    f = 0.2 if args.quick else 1.0
    results = {"provenance": provenance.collect(1, "dsmc_homogeneous.in"), "dsmc": [], "md": []}
    for N, d in ((1000, 2), (100, 2), (1000, 3)):
        for th in ("stochastic", "gaussian"):
            steps = int(f * (2000 if N == 1000 else 20000))
            r = dsmc(N, d, th, steps, args.repeat)
            results["dsmc"].append(r)
            print(f"DSMC N={N} d={d} {th:10s}: {r['collisions_per_second']:.3g} collisions/s, "
                  f"{r['candidates_per_collision']:.2f} candidates/collision", flush=True)
    for N in (1000, 100):
        for th in ("stochastic", "gaussian"):
            r = dsmc_workflow(N, th, f * 4000 * 1000 / N, args.repeat)  # 2e6 collisions
            results["dsmc"].append(r)
            print(f"DSMC N={N} d=2 {th:10s} as granfluct run: {r['collisions_per_second']:.3g} "
                  "collisions/s", flush=True)
    base = None
    # the thermostats as the workflow runs them (every M steps, M dt = 1 % of the mean free
    # time: M = 200 here) and every step
    for fix in ("", "fix heat all thermostat/stochastic 0.05 7 every 200",
                "fix heat all thermostat/gaussian 0.01 every 200",
                "fix heat all thermostat/stochastic 0.05 7", "fix heat all thermostat/gaussian 0.01"):
        r = md(1000, fix, int(f * 20000), args.repeat)
        base = base or r["atom_steps_per_second"]
        r["overhead_vs_nve"] = base / r["atom_steps_per_second"] - 1.0
        results["md"].append(r)
        print(f"MD N=1000 {r['fix']:45s}: {r['atom_steps_per_second']:.3g} atom-steps/s, "
              f"overhead {100 * r['overhead_vs_nve']:+.1f} %", flush=True)
    out = Path(args.out)
    atomic_write_json(out / "benchmarks.json", results)
    print(f"written {out / 'benchmarks.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
