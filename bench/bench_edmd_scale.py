"""Benchmark: fix edmd at scale, the rate per collision at N = 1e6 beside N = 1e4.

    .venv/bin/python -m bench.bench_edmd_scale [--steps 4]

The elastic periodic gas of bench/bench_edmd.py (``none``, n sigma^2 = 0.04, a melt of 5
mean free times), N = 1e4 then N = 1e6 (a square lattice of 1000^2 disks), ``steps`` LAMMPS
steps of 0.5 mean free times timed: collisions per second of LAMMPS's loop, their ratio,
and the largest resident set of the N = 1e6 run per disk (LAMMPS's arrays included).
"""
from __future__ import annotations

import argparse
import re
import resource
import sys

from bench.bench_edmd import script
from bench.common import lmp, loop_time


def rate(N: int, steps: int) -> float:
    log = lmp(script(N, "none", steps))
    return float(re.findall(r"^END (\S+)", log, re.M)[-1]) / loop_time(log)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4)
    args = ap.parse_args()
    small = rate(10000, 5 * args.steps)
    large = rate(1000000, args.steps)
    # the largest child so far: the N = 1e6 run (kB on Linux)
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
    print(f"N = 1e4: {small:.3g} collisions/s; N = 1e6: {large:.3g} collisions/s "
          f"({large / small:.2f} of N = 1e4); N = 1e6 largest resident set "
          f"{rss / 2**20:.0f} MiB = {rss / 1e6:.0f} B per disk")
    return 0


if __name__ == "__main__":
    sys.exit(main())
