"""Benchmark: fix edmd side by side with a straightforward single-file event-driven code.

    .venv/bin/python -m bench.bench_edmd_baseline [--repeat 3] [--tree CHECKOUT ...]
        [--production 30000] [--no-vibrated] [--out docs/validation/edmd_speed.json]

The baseline is bench/edmd_baseline.c (cells of >= 5 sigma, one event per disk in an indexed
4-ary heap, lazy invalidation by collision counters, partial rescans after a crossing),
built here with the plugin's optimisation (-O3).  Two systems of N = 1e4 disks at
n sigma^2 = 0.04:

- homogeneous: the elastic periodic gas of bench/bench_edmd.py (``none``), 20 mean free
  times timed after a melt; collisions per second of LAMMPS's loop.  The baseline: the same
  gas (square lattice, Gaussian velocities), 100 collisions per disk after a melt of 5.
- vibrated: the square box (H = L = 500, alpha = 0.99, thermal wall T0 = 1, seed 3) by
  ``granfluct run edmd-vibrated`` as a user runs it (default output, the analysis
  included, ``--production`` mean free times): pair collisions per second of the whole
  command and of LAMMPS's loop.  The baseline: the same box relaxed for 300 collisions per
  disk, then 200 timed, no output.

Per collision: the events (collisions, crossings or wall impacts, stale predictions) and
the crossings.  Instructions per event: valgrind's cachegrind on the homogeneous gas, the
difference of two run lengths (the set-up cancels), when valgrind is on PATH.

``--tree DIR`` times another checkout's plugin and command beside this one (its plugin
built; this venv), interleaved: the comparison these machines need (20-40 % between runs).
Best of ``repeat`` per tree and system.
"""
from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.bench_edmd import script as homogeneous_script
from bench.bench_vibrated_output import _commit, measure as vibrated_run
from bench.common import lmp, loop_time
from workflow import provenance
from workflow.io import atomic_write_json

REPO = Path(__file__).resolve().parents[1]
BASELINE_SRC = REPO / "bench" / "edmd_baseline.c"
N = 10000
_END = re.compile(r"^END (\S+) (\S+) (\S+)", re.M)


def build_baseline(workdir: Path) -> Path:
    exe = workdir / "edmd_baseline"
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise SystemExit("bench_edmd_baseline: no C compiler (cc or gcc) on PATH")
    subprocess.run([cc, "-O3", "-std=c99", "-o", str(exe), str(BASELINE_SRC), "-lm"], check=True)
    return exe


def run_baseline(exe: Path, system: str, per_disk: float, prefix: list | None = None) -> dict:
    args = (["homogeneous", str(N), "0.04", "1.0", repr(per_disk), "1"] if system == "homogeneous"
            else ["vibrated", str(N), "0.04", "0.99", repr(per_disk), "1", "1.0", "300"])
    proc = subprocess.run([*(prefix or []), str(exe), *args], capture_output=True, text=True,
                          check=True)
    vals = dict(kv.split("=") for kv in proc.stdout.split())
    coll = float(vals["collisions"])
    return {"collisions": coll, "events": float(vals["events"]),
            "collisions_per_second": coll / float(vals["seconds"]),
            "events_per_collision": float(vals["events"]) / coll,
            "crossings_per_collision": float(vals["crossings"]) / coll}


def homogeneous_log(tree: Path, steps: int, prefix: list | None = None) -> tuple:
    """The homogeneous gas by ``tree``'s plugin: its log and the collisions, crossings and
    stale predictions of the timed window."""
    log = lmp(homogeneous_script(N, "none", steps), tree / "build" / "granfluctplugin.so",
              prefix)
    return (log, *map(float, _END.findall(log)[-1]))


def run_homogeneous(tree: Path, steps: int = 40) -> dict:
    log, coll, cross, stale = homogeneous_log(tree, steps)
    return {"collisions": coll, "collisions_per_second": coll / loop_time(log),
            "events_per_collision": (coll + cross + stale) / coll,
            "crossings_per_collision": cross / coll}


def cachegrind_ir(run_behind) -> tuple:
    """(instructions, result) of ``run_behind(prefix)`` under cachegrind: its total count
    and what the run returned."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg.out"
        result = run_behind(["valgrind", "--tool=cachegrind", "--cache-sim=no",
                             f"--cachegrind-out-file={out}"])
        text = subprocess.run(["cg_annotate", str(out)], capture_output=True, text=True).stdout
        ir = float(re.search(r"^\s*([0-9,]+)\s.*PROGRAM TOTALS", text, re.M).group(1)
                   .replace(",", ""))
        return ir, result


def instructions_per_event(tree: Path | None, exe: Path) -> float:
    """Instructions per event of the homogeneous gas: two lengths under cachegrind."""
    if tree is None:
        def run(steps):
            return cachegrind_ir(lambda pre: run_baseline(exe, "homogeneous", steps, pre))
        (ir1, r1), (ir2, r2) = run(20.0), run(40.0)
        return (ir2 - ir1) / (r2["events"] - r1["events"])

    def run(steps):
        return cachegrind_ir(lambda pre: sum(homogeneous_log(tree, steps, pre)[1:]))
    (ir1, e1), (ir2, e2) = run(10), run(20)
    return (ir2 - ir1) / (e2 - e1)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--tree", action="append", default=[],
                    help="another checkout to time beside this one (its plugin built)")
    ap.add_argument("--production", type=float, default=30000.0,
                    help="of the vibrated run, mean free times (its analysis needs ~3e4)")
    ap.add_argument("--no-vibrated", action="store_true", help="the homogeneous gas only")
    ap.add_argument("--out", default="docs/validation/edmd_speed.json")
    args = ap.parse_args()
    trees = [REPO] + [Path(t).resolve() for t in args.tree]
    with tempfile.TemporaryDirectory() as tmp:
        exe = build_baseline(Path(tmp))
        best: dict = {}

        def keep(key, r, rate="collisions_per_second"):
            if key not in best or r[rate] > best[key][rate]:
                best[key] = r

        for rep in range(args.repeat):
            keep(("baseline", "homogeneous"), run_baseline(exe, "homogeneous", 100.0))
            for tree in trees:
                keep((_commit(tree), "homogeneous"), run_homogeneous(tree))
            if not args.no_vibrated and rep < 2:  # minutes each: best of 2
                keep(("baseline", "vibrated"), run_baseline(exe, "vibrated", 200.0))
                for tree in trees:
                    r = vibrated_run(tree, "edmd-vibrated", N, args.production, share=False)
                    keep((_commit(tree), "vibrated"), r, rate="command_rate")
            for (who, system), r in sorted(best.items()):
                rate = r.get("command_rate", r["collisions_per_second"])
                print(f"round {rep + 1}: {who:>12s} {system:12s} {rate:.3g} collisions/s"
                      + (f" (loop {r['collisions_per_second']:.3g})" if "command_rate" in r
                         else ""), flush=True)
        ipe = {}
        if shutil.which("valgrind") and shutil.which("cg_annotate"):
            ipe["baseline"] = instructions_per_event(None, exe)
            for tree in trees:
                ipe[_commit(tree)] = instructions_per_event(tree, exe)
            for who, v in ipe.items():
                print(f"instructions per event, homogeneous N = 1e4: {who:>12s} {v:.0f}")
        else:
            print("valgrind not on PATH: instructions per event not measured")
    rows = [{"code": who, "system": system, **r} for (who, system), r in sorted(best.items())]
    atomic_write_json(Path(args.out), {
        "machine": platform.node(), "cores": os.cpu_count(),
        "lammps": provenance.lammps_version(), "date": time.strftime("%Y-%m-%d"),
        "command": "python -m bench.bench_edmd_baseline "
                   + " ".join(a if a not in args.tree else "CHECKOUT" for a in sys.argv[1:]),
        "best": rows, "instructions_per_event": ipe})
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
