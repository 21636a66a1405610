"""Benchmark: a vibrated run as a user runs it, output and analysis included.

    .venv/bin/python -m bench.bench_vibrated_output [--methods edmd-vibrated dsmc-vibrated]
        [--N 1000] [--production 4000] [--repeat 2] [--tree DIR ...]
        [--out docs/validation/vibrated_output.json]

`granfluct run METHOD` of the square box of the size scan (rho sigma^2 = 0.04, H = L =
sqrt(N/rho), alpha = 0.99, thermal wall T0 = 1, seed 3) at the default output settings, in a
fresh directory, as a subprocess: the whole command's wall time, and from the run directory
what LAMMPS spent (the loop time of every launch's log, and its ``Output`` and ``Modify``
rows) and what the rest of the command spent (command time minus the launches' wall time:
planning, the analysis, the seals).  The files: the bytes LAMMPS wrote for the frames and
snapshots (strips.dat, dump parts, the H5MD copy) per disk and per independent frame (a
frame every tau_int of the energy: production time / tau_int).

``--tree DIR`` runs the command of another checkout (its own built plugin; this venv), so
that two versions are timed side by side, interleaved, in one run: the comparison the
timings of these machines need (20-40 % between runs).  Best of ``repeat`` per tree and
method.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from workflow import provenance
from workflow.io import atomic_write_json

REPO = Path(__file__).resolve().parents[1]
_ROW = re.compile(r"^(Output|Modify|Comm|Neigh|Pair|Other)\s*\|\s*([0-9.eE+-]+)\s*\|"
                  r"\s*([0-9.eE+-]*)\s*\|", re.M)
OUTPUT_FILES = ("strips.dat", "traj.h5md")


def _commit(tree: Path) -> str:
    """The tree's git commit (a "+" when it has changes): what the JSON records of a tree,
    not its path."""
    def git(*args):
        return subprocess.run(["git", "-C", str(tree), *args], capture_output=True,
                              text=True).stdout.strip()
    head = git("rev-parse", "--short", "HEAD") or "unknown"
    return head + ("+" if git("status", "--porcelain", "--untracked-files=no") else "")


def log_breakdown(log: str) -> dict:
    """Loop time and the MPI task timing rows (average seconds) of a LAMMPS log."""
    loop = sum(float(t) for t in re.findall(r"Loop time of ([0-9.eE+-]+) on", log))
    rows: dict = {}
    for name, mn, avg in _ROW.findall(log):
        rows[name] = rows.get(name, 0.0) + float(avg or mn)
    return {"loop": loop, **rows}


def output_share(tree: Path, out: Path, window_fraction: float = 0.25) -> dict:
    """What the run's outputs cost inside LAMMPS: its own input and variables (run.json),
    from a fresh start over the first ``window_fraction`` of its steps, as planned and with
    every output off (a sample, a frame and a restart only at the window's end, no
    snapshot, no thermo), in ``tree``'s code; fix sample/series (the series and the frames)
    counts in LAMMPS's Modify row, not in Output, hence the difference of loop times."""
    meta = json.loads((out / "run.json").read_text())
    v = {k: val for k, val in meta["lammps_variables"].items() if k != "nsteps_extended"}
    unit = int(v["ndump"])
    window = max(unit, int(v["nsteps"] * window_fraction) // unit * unit)
    code = (f"import json, sys\nfrom pathlib import Path\nfrom bench.common import loop_time, "
            f"workflow_log\nfrom workflow.schema import VibratedParameters\n"
            f"run = VibratedParameters.from_mapping(json.loads(sys.argv[1]))\n"
            f"v = json.loads(sys.argv[2])\nprint(loop_time(workflow_log(run, v)))\n")
    times = {}
    for name, extra in (("default", {}), ("off", {"nsample": window, "ndump": window,
                                                 "nsnapshot": 0, "nrestart": 0,
                                                 "nthermo": window})):
        w = dict(v, nsteps=window, **extra)
        proc = subprocess.run([sys.executable, "-c", code, json.dumps(meta["params"]),
                               json.dumps(w)], cwd=tree, env=dict(os.environ,
                                                                   PYTHONPATH=str(tree)),
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(proc.stderr[-2000:])
        times[name] = float(proc.stdout.split()[-1])
    return {"window_steps": window, "loop_default_s": times["default"],
            "loop_outputs_off_s": times["off"],
            "output_share": 1.0 - times["off"] / times["default"]}


def event_counts(out: Path, method: str) -> dict:
    """The pair collisions, cell crossings (0 for the DSMC) and wall impacts of the whole run:
    the last row of its series (the fixes' cumulative counts, analysis.seriesfile.COLUMNS)."""
    from analysis import seriesfile

    names = seriesfile.columns(method.replace("-", "_") + ".in")
    last = dict(zip(names, seriesfile.read_rows(out / "series.dat")[-1]))
    coll = float(last["collisions"])
    return {"pair_collisions": coll,
            "crossings_per_collision": float(last.get("cell_crossings", 0.0)) / coll,
            "wall_impacts_per_collision": float(last["wall_collisions"]) / coll}


def measure(tree: Path, method: str, N: int, production: float, share: bool = True) -> dict:
    """One `granfluct run` of ``tree``'s code in a fresh directory (``share``: and the
    output's share of the loop, :func:`output_share`, a second LAMMPS run)."""
    H = math.sqrt(N / 0.04)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        cmd = [sys.executable, "-m", "granfluct", "run", method, "--N", str(N), "--H", repr(H),
               "--density", "0.04", "--alpha", "0.99", "--wall", "thermal", "--T0", "1",
               "--seed", "3", "--production", repr(production), "--out", str(out)]
        if method == "dsmc-vibrated":
            cmd += ["--cell-shape", "grid"]
        env = dict(os.environ, PYTHONPATH=str(tree))
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)}: {proc.stderr[-2000:]}")
        meta = json.loads((out / "run.json").read_text())
        summary = json.loads((out / "summary.json").read_text())
        launch_s = sum(rec.get("seconds", 0.0) for rec in meta.get("launches", []))
        logs = "".join(p.read_text() for p in sorted(out.glob("log*.lammps")))
        files = {p.name: p.stat().st_size for p in out.iterdir()
                 if p.name in OUTPUT_FILES or p.name.startswith("dump")}
        der = summary["derived"]
        prod_time = (summary["n_samples"] - 1) * der["sample_dt"]
        independent = prod_time / summary["tau_int_time"]
        frames_bytes = sum(v for k, v in files.items() if k != "traj.h5md")
        share = output_share(tree, out) if share else {}
        counts = event_counts(out, method)
    b = log_breakdown(logs)
    return {"tree": _commit(tree), "method": method, "N": N, "production": production,
            "command_s": wall, "lammps_launches_s": launch_s, "rest_s": wall - launch_s,
            "loop_s": b["loop"], "output_s": b.get("Output", 0.0),
            "modify_s": b.get("Modify", 0.0),
            "output_fraction": b.get("Output", 0.0) / b["loop"],
            "rest_over_loop": (wall - launch_s) / b["loop"],
            **share, "files": files, "independent_frames": independent,
            "bytes_per_disk_per_independent_frame": frames_bytes / N / independent,
            "collisions_per_particle": summary.get("production_collisions_per_particle"),
            **counts, "command_rate": counts["pair_collisions"] / wall,
            "collisions_per_second": counts["pair_collisions"] / b["loop"],
            "N_f_over_Nd": summary["measured_over_theory"]["N_f_over_Nd"],
            "N_f_over_Nd_err": summary["measured_over_theory"]["N_f_over_Nd_err"],
            "T0_fit": summary["fit"]["T0"], "T0_fit_err": summary["fit"]["T0_err"]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--methods", nargs="+", default=["edmd-vibrated", "dsmc-vibrated"])
    ap.add_argument("--N", type=int, default=1000)
    ap.add_argument("--production", type=float, default=4000.0)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--tree", action="append", default=[],
                    help="another checkout to time beside this one (its plugin built)")
    ap.add_argument("--out", default="docs/validation/vibrated_output.json")
    args = ap.parse_args()
    trees = [REPO] + [Path(t).resolve() for t in args.tree]
    best: dict = {}
    for _ in range(args.repeat):
        for method in args.methods:
            for tree in trees:  # interleaved: the machine's drift hits every tree alike
                r = measure(tree, method, args.N, args.production)
                key = (str(tree), method)
                if key not in best or r["command_s"] < best[key]["command_s"]:
                    best[key] = r
                print(f"{r['tree']:>12s} {method:14s} command {r['command_s']:7.1f} s, loop "
                      f"{r['loop_s']:7.1f} s (Output {100 * r['output_fraction']:4.1f} %, all "
                      f"outputs {100 * r['output_share']:4.1f} %), rest "
                      f"{r['rest_s']:6.1f} s = {100 * r['rest_over_loop']:5.1f} % of the loop, "
                      f"{r['bytes_per_disk_per_independent_frame']:8.0f} B/disk/independent "
                      "frame", flush=True)
    atomic_write_json(Path(args.out), {"machine": platform.node(), "cores": os.cpu_count(),
                                       "lammps": provenance.lammps_version(),
                                       "date": time.strftime("%Y-%m-%d"),
                                       "command": "python -m bench.bench_vibrated_output "
                                       + " ".join(a if a not in args.tree else "CHECKOUT"
                                                  for a in sys.argv[1:]),
                                       "best": list(best.values())})
    return 0


if __name__ == "__main__":
    sys.exit(main())
