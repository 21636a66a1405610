"""Benchmark: fix wall/vibrating (sine) against LAMMPS's fix wall/gran ... wiggle.

    .venv/bin/python -m bench.bench_wall [--steps 20000] [--repeat 3]

Same system (2D, N = 1000 disks, H = 200, rho = 0.05, alpha = 0.99, pair_style granular
as md_vibrated.in), same wall motion x_w = A sin(omega t) with A = 0.5, omega = 2 pi/5,
restitution alpha_w = 1 (wall/gran: a hooke wall contact of the disks' stiffness and
coeff_restitution damping). Reports atom-steps per second of the whole run, and, as the
ceiling that no driving wall can beat, the same run with a static fix wall/reflect at x = 0
(no energy input: the cost of the MD without any wall work).
"""
from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

from bench.common import lmp, loop_time, md_disks
from workflow.io import atomic_write_json


def script(wall: str, steps: int, pair: bool = True) -> str:
    """The benchmark run; pair=False removes the disk-disk interactions (an ideal gas between
    the walls), so that the step is the integration and the walls only: the walls' own cost."""
    N, H, L = 1000, 200.0, 100.0
    A, period = 0.5, 5.0
    head, kn = md_disks(N, f"-{A} {H} 0 {L}", "f p p", 0.99,
                        place=f"region inner block 1.2 {H - 1} 0 {L} -0.5 0.5")
    if not pair:
        head = "".join(line + "\n" for line in head.splitlines()
                       if not line.startswith(("pair_style", "pair_coeff")))
        head = head.replace("neighbor 0.5 bin", "neighbor 0.5 bin\ncomm_modify cutoff 2.0")
    walls = {
        "vibrating": f"fix wall all wall/vibrating xlo sine {A} {2 * math.pi / period} position 0.0",
        "wallgran": (f"fix wall all wall/gran granular hooke {kn} 1.0 tangential linear_nohistory "
                     f"0.0 0.0 damping coeff_restitution xplane 0.0 NULL wiggle x {A} {period}"),
        "ceiling": "fix wall all wall/reflect xlo EDGE",
    }
    return head + f"""{walls[wall]}
fix top all wall/reflect xhi EDGE
fix twod all enforce2d
thermo {steps}
run 1000
run {steps}
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default="bench/results")
    args = ap.parse_args()
    res, modify = {}, {}
    # the walls' own cost per atom-step, in an ideal gas between them (no pair style)
    for wall in ("vibrating", "wallgran", "ceiling"):
        logs = [lmp(script(wall, args.steps, pair=False)) for _ in range(args.repeat)]
        res[f"{wall}_ideal_gas_ns_per_atom_step"] = 1e9 * min(loop_time(g) for g in logs) / (
            1000 * args.steps)
    # each driving wall's cost beyond the static reflecting wall (ours can be below it: then
    # the ratio is not defined and only the differences are reported)
    extra = {w: res[f"{w}_ideal_gas_ns_per_atom_step"] - res["ceiling_ideal_gas_ns_per_atom_step"]
             for w in ("vibrating", "wallgran")}
    res["ideal_gas_extra_ns_per_atom_step"] = extra
    res["wall_cost_ratio_ideal_gas"] = (extra["wallgran"] / extra["vibrating"]
                                        if extra["vibrating"] > 0 else None)
    print("ideal gas between the walls, ns per atom-step: " + ", ".join(
        f"{w} {res[f'{w}_ideal_gas_ns_per_atom_step']:.2f}" for w in ("vibrating", "wallgran",
                                                                    "ceiling")), flush=True)
    for wall in ("vibrating", "wallgran", "ceiling"):
        logs = [lmp(script(wall, args.steps)) for _ in range(args.repeat)]
        res[wall] = max(1000 * args.steps / loop_time(log) for log in logs)
        # "Modify" row of the timing breakdown (the fixes), least over repeats, per atom-step
        modify[wall] = min(float(re.findall(r"^Modify\s*\|\s*\S+\s*\|\s*(\S+)", log, re.M)[-1])
                           for log in logs) / (1000 * args.steps)
        print(f"{wall:10s}: {res[wall]:.3g} atom-steps/s, fixes {1e9 * modify[wall]:.2f} ns "
              "per atom-step", flush=True)
    # the driving wall's own cost: the fixes' time beyond the run with a static reflecting wall
    for wall in ("vibrating", "wallgran"):
        res[f"{wall}_wall_ns_per_atom_step"] = 1e9 * (modify[wall] - modify["ceiling"])
    res["fix_cost_ratio"] = (res["wallgran_wall_ns_per_atom_step"] / res["vibrating_wall_ns_per_atom_step"]
                             if res["vibrating_wall_ns_per_atom_step"] > 0 else None)
    print(f"wall fix cost beyond a static reflecting wall: wall/vibrating "
          f"{res['vibrating_wall_ns_per_atom_step']:.2f} ns, wall/gran wiggle "
          f"{res['wallgran_wall_ns_per_atom_step']:.2f} ns per atom-step")
    res["speedup"] = res["vibrating"] / res["wallgran"]
    res["speedup_ceiling"] = res["ceiling"] / res["wallgran"]
    print(f"speed-up of fix wall/vibrating: {res['speedup']:.2f}x (a wall costing nothing: "
          f"{res['speedup_ceiling']:.2f}x)")
    atomic_write_json(Path(args.out) / "bench_wall.json", res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
