"""The homogeneous DSMC as `granfluct run dsmc` runs it, against its engine, in instructions
(valgrind/callgrind): the deterministic companion of bench_dsmc_sampling.py.

    .venv/bin/python -m bench.bench_sampling_instructions --before ../old-checkout --after . \
        [--collisions 5e5] [--json out.json]

Wall-clock rates on these VMs scatter by 20-40 % between repeats, more than the gains to
be measured; the instructions of the LAMMPS loop (``Verlet::run``) per accepted collision
do not.  For N = 100 and 1000 (d = 2, alpha = 0.5, n sigma^2 = 0.04, T ~ 1), white noise
and Gaussian thermostat, and each tree (a checkout with its package and its
build/granfluctplugin.so):

- engine: fix dsmc alone (bench/run_benchmarks.py's gas, LAMMPS steps of 5 collisions per
  particle, no sampling), with the tree's plugin;
- run: the LAMMPS input of a `granfluct run dsmc` run directory made by the tree's own
  workflow (its template, its planned variables: sampling every 0.5 collisions per
  particle, restart files), run again under callgrind with the tree's plugin.

The run's share of the engine's rate is engine / run instructions per collision.  Needs
valgrind on PATH.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from bench.run_benchmarks import dsmc_script
from analysis import seriesfile
from workflow import paths

CASES = [(N, th) for N in (100, 1000) for th in ("stochastic", "gaussian")]
ENGINE_CPP_PER_STEP = 5.0
# the runner's own variables of a fresh launch (workflow.runner), beside the planned ones
LAUNCH = {"series": "series.dat", "restart": "restart", "np": 1, "resume": 0,
          "restart_in": "none", "series_mode": "file", "dumpfile": "dump.lammpstrj.gz"}

MAKE_RUN = """
import sys
from workflow.runner import run_system
from workflow.schema import HomogeneousParameters
N, th, cpp, out = int(sys.argv[1]), sys.argv[2], float(sys.argv[3]), sys.argv[4]
run_system(HomogeneousParameters(method="dsmc", N=N, alpha=0.5, thermostat=th, seed=1,
                                 production=cpp), out)
"""


def tree_env(tree: Path) -> dict:
    """The environment whose python imports ``tree``'s packages (the tree first on the path)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    env["GRANFLUCT_PLUGIN"] = str(tree / "build" / "granfluctplugin.so")
    return env


def loop_instructions(args: list[str], cwd: Path) -> int:
    """Instructions of LAMMPS's loop (Verlet::run) of the command ``args`` in ``cwd``."""
    proc = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=cg.out",
                           "--toggle-collect=LAMMPS_NS::Verlet::run(int)"] + args, cwd=cwd,
                          env=paths.lammps_environment(), capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(args[:3])}: {proc.stderr[-2000:]}")
    return int(re.findall(r"Collected : (\d+)", proc.stderr)[-1])


def engine(plugin: Path, N: int, thermostat: str, collisions: float) -> float:
    """Instructions per collision of fix dsmc alone."""
    steps = max(20, round(collisions / (N / 2 * ENGINE_CPP_PER_STEP)))
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "in.e").write_text(f"plugin load {plugin}\n" + dsmc_script(N, 2, thermostat)
                                        + f'run {steps}\nprint "NCOLL $(f_gas[2])"\n')
        ins = loop_instructions([str(paths.lmp_executable()), "-in", "in.e", "-log", "log",
                                 "-screen", "none", "-nocite"], Path(tmp))
        ncoll = float(re.findall(r"^NCOLL (\S+)", (Path(tmp) / "log").read_text(), re.M)[-1])
    return ins / ncoll


def run(tree: Path, N: int, thermostat: str, collisions: float) -> tuple[float, int]:
    """Instructions per collision of the tree's `granfluct run dsmc` input; its substeps."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        subprocess.run([sys.executable, "-c", MAKE_RUN, str(N), thermostat,
                        str(collisions / (N / 2)), str(out)], env=tree_env(tree), cwd=tree,
                       check=True, capture_output=True)
        v = json.loads((out / "run.json").read_text())["lammps_variables"]
        again = Path(tmp) / "again"
        again.mkdir()
        shutil.copy(out / "in.lammps", again)
        args = [str(paths.lmp_executable()), "-in", "in.lammps", "-log", "log.lammps",
                "-screen", "none", "-nocite"]
        for k, x in dict(v, plugin=tree / "build" / "granfluctplugin.so", **LAUNCH).items():
            args += ["-var", k, str(x)]
        ins = loop_instructions(args, again)
        ncoll = seriesfile.last_row(again / "series.dat")[6]  # collisions, cumulative
    return ins / ncoll, int(v.get("substeps", 1))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path)
    ap.add_argument("--after", type=Path, default=Path("."))
    ap.add_argument("--collisions", type=float, default=5e5)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    if shutil.which("valgrind") is None:
        print("valgrind is not on PATH: nothing measured")
        return 1
    trees = {"before": args.before, "after": args.after} if args.before else {"after": args.after}
    rows = []
    print("| tree | N | thermostat | engine (instructions / collision) | run | engine / run | K |")
    print("|---|---|---|---|---|---|---|")
    for name, tree in trees.items():
        tree = tree.resolve()
        for N, th in CASES:
            e = engine(tree / "build" / "granfluctplugin.so", N, th, args.collisions)
            r, K = run(tree, N, th, args.collisions)
            rows.append({"tree": name, "N": N, "thermostat": th, "engine": e, "run": r, "K": K})
            print(f"| {name} | {N} | {th} | {e:.0f} | {r:.0f} | {e / r:.0%} | {K} |", flush=True)
    if args.json:
        args.json.write_text(json.dumps({"collisions": args.collisions, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
