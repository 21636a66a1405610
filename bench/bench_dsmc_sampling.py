"""The homogeneous DSMC as `granfluct run dsmc` runs it, against its engine
(docs/validation/performance.md).

    .venv/bin/python -m bench.bench_dsmc_sampling \
        --before ../old-checkout --after . [--repeat 3] [--quick] [--json out.json]

For N = 100 and 1000 (d = 2, alpha = 0.5, n sigma^2 = 0.04, T ~ 1), white noise
(stochastic) and Gaussian thermostat, and each tree (`--before`, `--after`: a checkout with
its package and its build/granfluctplugin.so):

- engine: fix dsmc alone (bench/run_benchmarks.py's gas), LAMMPS steps of 5 collisions per
  particle, no sampling: accepted collisions per second of LAMMPS loop time;
- run: `granfluct run dsmc` (the tree's own workflow: run_system in a scratch directory,
  default sampling every 0.5 collisions per particle, restart files, analysis), 2e6
  collisions of production: its collisions per second of LAMMPS loop time (summed over its
  launches), of LAMMPS wall time (the launches, start-up included) and of the whole call;
- both also per second of loop CPU time (loop time x LAMMPS's "% CPU use"), which a
  loaded machine disturbs less than the wall clock.

Each tree is measured in its own worker process (its package first on sys.path, its plugin
through GRANFLUCT_PLUGIN); the cases are interleaved (for each repeat: every case, before
then after) and each figure is that of the repeat with the best loop CPU rate, so that a
machine loaded by other jobs slows both trees alike.  The load average is printed before
and after.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CASES = [(N, th) for N in (100, 1000) for th in ("stochastic", "gaussian")]
ENGINE_CPP_PER_STEP = 5.0
PRODUCTION_COLLISIONS = 2e6


def loop_seconds(log: str) -> float:
    """Sum of the "Loop time" of a LAMMPS log's runs."""
    return sum(float(x) for x in re.findall(r"Loop time of ([0-9.eE+-]+) on", log))


def loop_cpu_seconds(log: str) -> float:
    """Sum of the CPU time of a LAMMPS log's runs: each loop time times its "% CPU use" (on a
    loaded machine less noisy than the loop time)."""
    runs = re.findall(r"Loop time of ([0-9.eE+-]+) on.*?\n([0-9.]+)% CPU use", log, re.S)
    return sum(float(t) * float(c) / 100.0 for t, c in runs)


def engine(N: int, thermostat: str, collisions: float) -> dict:
    """Collisions per second of loop time of fix dsmc alone (no sampling)."""
    from bench import run_benchmarks as rb  # the tree's own gas (5 collisions/particle a step)

    steps = max(20, round(collisions / (N / 2 * ENGINE_CPP_PER_STEP)))
    log = rb.lmp(rb.dsmc_script(N, 2, thermostat) + f"""run 20
variable c0 equal f_gas[2]
print "START $(v_c0)"
run {steps}
print "END $(f_gas[2])"
""")
    c0 = float(re.findall(r"^START (\S+)", log, re.M)[-1])
    c1 = float(re.findall(r"^END (\S+)", log, re.M)[-1])
    cpu = loop_cpu_seconds(log[log.rindex("START"):])
    return {"collisions": c1 - c0, "loop_seconds": rb.loop_time(log),
            "loop_rate": (c1 - c0) / rb.loop_time(log), "cpu_rate": (c1 - c0) / cpu}


def workflow_run(N: int, thermostat: str, collisions: float) -> dict:
    """`granfluct run dsmc` of the tree in a scratch directory: its rates."""
    from workflow.runner import run_system
    from workflow.schema import HomogeneousParameters

    run = HomogeneousParameters(method="dsmc", N=N, alpha=0.5, thermostat=thermostat, seed=1,
                                production=collisions / (N / 2))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        t0 = time.perf_counter()
        s = run_system(run, out)
        call = time.perf_counter() - t0
        meta = json.loads((out / "run.json").read_text())
        loop = sum(loop_seconds(p.read_text()) for p in out.glob("log*.lammps"))
        cpu = sum(loop_cpu_seconds(p.read_text()) for p in out.glob("log*.lammps"))
    lammps_wall = sum(rec.get("seconds", 0.0) for rec in meta["launches"])
    c = float(s["collisions"])
    return {"collisions": c, "loop_seconds": loop, "lammps_seconds": lammps_wall,
            "call_seconds": call, "loop_rate": c / loop, "lammps_rate": c / lammps_wall,
            "call_rate": c / call, "cpu_rate": c / cpu, "launches": len(meta["launches"]),
            "substeps": int(meta["lammps_variables"].get("substeps", 1))}


def worker(args) -> int:
    """One measurement in this process (the tree chosen by the parent's environment)."""
    import granfluct
    from workflow import paths

    f = engine if args.worker == "engine" else workflow_run
    r = f(args.N, args.thermostat, args.collisions)
    r.update(package=str(Path(granfluct.__file__).resolve()), plugin=str(paths.plugin_path()))
    print(json.dumps(r))
    return 0


def measure(tree: Path, kind: str, N: int, thermostat: str, collisions: float) -> dict:
    """Run one worker with ``tree``'s package and plugin."""
    env = dict(os.environ)
    tree = tree.resolve()
    env["PYTHONPATH"] = str(tree)  # the tree's own packages, first on the path
    env["GRANFLUCT_PLUGIN"] = str(tree / "build" / "granfluctplugin.so")
    proc = subprocess.run([sys.executable, str(tree / "bench" / "bench_dsmc_sampling.py")
                           if (tree / "bench" / "bench_dsmc_sampling.py").exists()
                           else str(Path(__file__).resolve()),
                           "--worker", kind, "--N", str(N), "--thermostat", thermostat,
                           "--collisions", str(collisions)],
                          capture_output=True, text=True, env=env, cwd=tree)
    if proc.returncode != 0:
        raise RuntimeError(f"{tree} {kind} N={N} {thermostat}: {proc.stderr[-2000:]}")
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    if not (got["package"].startswith(str(tree)) and got["plugin"].startswith(str(tree))):
        raise RuntimeError(f"the worker for {tree} ran {got['package']} with {got['plugin']}")
    return got


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, help="tree of the reference (a checkout with its own plugin build, e.g. ../old-checkout)")
    ap.add_argument("--after", type=Path, default=Path("."), help="tree measured against it")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="2e5 collisions instead of 2e6")
    ap.add_argument("--json", type=Path, help="write the best figures here")
    ap.add_argument("--worker", choices=("engine", "run"), help=argparse.SUPPRESS)
    ap.add_argument("--N", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--thermostat", help=argparse.SUPPRESS)
    ap.add_argument("--collisions", type=float, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        return worker(args)
    trees = {"before": args.before, "after": args.after} if args.before else {"after": args.after}
    collisions = PRODUCTION_COLLISIONS * (0.1 if args.quick else 1.0)
    print("load:", os.getloadavg(), flush=True)
    best: dict = {}
    for rep in range(args.repeat):
        for N, th in CASES:
            for name, tree in trees.items():
                for kind in ("engine", "run"):
                    r = measure(tree, kind, N, th, collisions)
                    key = (name, kind, N, th)
                    old = best.get(key)
                    if old is None or r["cpu_rate"] > old["cpu_rate"]:
                        best[key] = r
                    print(f"[{rep + 1}/{args.repeat}] {name:6s} {kind:6s} N={N:5d} {th:10s} "
                          f"loop {r['loop_rate']:.3g}/s" + (
                              f"  lammps wall {r['lammps_rate']:.3g}/s  call {r['call_rate']:.3g}/s"
                              f"  K={r['substeps']}" if kind == "run" else ""), flush=True)
    print("load:", os.getloadavg(), flush=True)
    print("\n| tree | N | thermostat | engine (coll/s) | run: loop (coll/s) | % of engine | "
          "run: LAMMPS wall | % | run: whole call | % | engine, CPU | run, CPU | % | K |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for name in trees:
        for N, th in CASES:
            e, r = best[(name, "engine", N, th)], best[(name, "run", N, th)]
            er = e["loop_rate"]
            rows.append({"tree": name, "N": N, "thermostat": th, "engine": e, "run": r})
            print(f"| {name} | {N} | {th} | {er:.3g} | {r['loop_rate']:.3g} | "
                  f"{100 * r['loop_rate'] / er:.0f} % | {r['lammps_rate']:.3g} | "
                  f"{100 * r['lammps_rate'] / er:.0f} % | {r['call_rate']:.3g} | "
                  f"{100 * r['call_rate'] / er:.0f} % | {e['cpu_rate']:.3g} | {r['cpu_rate']:.3g} | "
                  f"{100 * r['cpu_rate'] / e['cpu_rate']:.0f} % | {r['substeps']} |")
    if args.json:
        args.json.write_text(json.dumps({"load": os.getloadavg(), "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
