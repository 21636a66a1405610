"""What the whole-file seals cost, measured as a user meets them.

Runs (or reuses) one vibrated-gas run, then times, best of ``--repeat``:

* ``seal``: sealing every file the results rely on (``rundir.sealed_files``: series, dump
  parts, restart.final, the H5MD copy, the records), as ``lammps.done.json`` and
  ``summary.json`` do, in a fresh process (nothing cached);
* ``status``: ``granfluct status DIR`` (which reads every sealed byte), as a command;
* the run's own LAMMPS wall time and the command's (``run`` of a finished run: reuse).

    .venv/bin/python -m bench.bench_seals --out bench/results [--N 1000 --cpp 20000]

Writes ``seals.json`` into ``--out`` and prints the table of docs/validation/seals.md.
"""
from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def best_of(repeat: int, argv: list[str]) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(argv, check=False, capture_output=True)
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="bench/results")
    ap.add_argument("--run-dir", default="results/bench_seals")
    ap.add_argument("--N", type=int, default=1000)
    ap.add_argument("--cpp", type=float, default=20000.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    gf = [sys.executable, "-m", "granfluct"]
    run = Path(args.run_dir)
    cmd = gf + ["run", "dsmc-vibrated", "--N", str(args.N), "--H", "200", "--density", "0.05",
                "--alpha", "0.99", "--wall", "thermal", "--T0", "1", "--seed", "1",
                "--production", str(args.cpp), "--out", str(run), "--quiet"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    first = time.perf_counter() - t0
    if proc.returncode != 0:
        print(proc.stderr, file=sys.stderr)
        return 1
    summary = json.loads((run / "summary.json").read_text())
    seal = ("import sys, time; from workflow import rundir; "
            "from analysis.io import file_seal; t = time.perf_counter(); "
            f"files = rundir.sealed_files({str(run)!r}); [file_seal(p) for p in files]; "
            "print(time.perf_counter() - t, sum(p.stat().st_size for p in files))")
    seal_times, nbytes = [], 0
    for _ in range(args.repeat):
        out = subprocess.run([sys.executable, "-c", seal], check=True, capture_output=True,
                             text=True).stdout.split()
        seal_times.append(float(out[0]))
        nbytes = int(out[1])
    row = {
        "N": args.N, "production": args.cpp, "sealed_bytes": nbytes,
        "seal_seconds": min(seal_times), "seal_GB_per_s": nbytes / min(seal_times) / 1e9,
        "status_seconds": best_of(args.repeat, gf + ["status", str(run)]),
        "rerun_seconds": best_of(args.repeat, cmd),
        "first_run_seconds": first, "lammps_seconds": summary["wall_seconds"],
        "machine": platform.node(), "date": time.strftime("%Y-%m-%d"),
        "command": f"bench/bench_seals.py --out docs/validation --N {args.N} --cpp {args.cpp:g}",
    }
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "seals.json").write_text(json.dumps(row, indent=2) + "\n")
    print("| sealed data | seal (one pass) | rate | `granfluct status` | `run` of the finished "
          "run | the run (first) | its LAMMPS |")
    print("|---|---|---|---|---|---|---|")
    print(f"| {nbytes / 1e6:.0f} MB | {row['seal_seconds']:.2f} s | "
          f"{row['seal_GB_per_s']:.2f} GB/s | {row['status_seconds']:.2f} s | "
          f"{row['rerun_seconds']:.2f} s | {first:.1f} s | {row['lammps_seconds']:.1f} s |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
