"""Benchmark: instructions per accepted collision of fix dsmc (valgrind/callgrind).

    .venv/bin/python -m bench.bench_dsmc_instructions [--out bench/results]

Wall-clock rates on a shared or virtual machine vary by 20-40 % from run to run; the
instruction count of FixDSMC::end_of_step per accepted collision does not, so it is the
number to compare versions by.  Same system as run_benchmarks.py (N = 1000, d = 2,
alpha = 0.5, T ~ 1, 5 collisions per particle per step), 200 steps, both thermostats.
Needs valgrind on PATH (skipped with a message otherwise).
"""
from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from bench.common import dsmc_script
from workflow import paths
from workflow.io import atomic_write_json


def instructions_per_collision(thermostat: str, N: int = 1000, steps: int = 200) -> dict:
    script = (f"plugin load {paths.plugin_path()}\n" + dsmc_script(N, 2, thermostat) +
              f'run {steps}\nprint "NCOLL $(f_gas[2]) NCAND $(f_gas[3])"\n')
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "in.bench").write_text(script)
        subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=cg.out",
                        "--toggle-collect=LAMMPS_NS::FixDSMC::end_of_step()",
                        str(paths.lmp_executable()), "-in", "in.bench", "-log", "log",
                        "-screen", "none", "-nocite"], cwd=tmp, check=True, capture_output=True,
                       env=paths.lammps_environment())
        log = (Path(tmp) / "log").read_text()
        ncoll, ncand = map(float, re.findall(r"^NCOLL (\S+) NCAND (\S+)", log, re.M)[-1])
        ann = subprocess.run(["callgrind_annotate", "cg.out"], cwd=tmp, capture_output=True,
                             text=True, check=True).stdout
        ir = float(re.search(r"([\d,]+)\s+\(100\.0%\)\s+PROGRAM TOTALS|([\d,]+)\s+PROGRAM TOTALS",
                             ann).group(0).split()[0].replace(",", ""))
    return {"thermostat": thermostat, "N": N, "instructions_per_collision": ir / ncoll,
            "candidates_per_collision": ncand / ncoll, "collisions": ncoll}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="bench/results")
    args = ap.parse_args()
    if shutil.which("valgrind") is None:
        print("valgrind not found: instruction counts skipped")
        return 0
    res = [instructions_per_collision(th) for th in ("gaussian", "stochastic")]
    for r in res:
        print(f"DSMC N={r['N']} {r['thermostat']:10s}: {r['instructions_per_collision']:.0f} "
              f"instructions per collision, {r['candidates_per_collision']:.2f} candidates per "
              "collision", flush=True)
    atomic_write_json(Path(args.out) / "bench_dsmc_instructions.json", {"dsmc": res})
    return 0


if __name__ == "__main__":
    sys.exit(main())
