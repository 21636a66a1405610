"""What the benchmarks share: LAMMPS on a scratch input, the loop time of its log, the
benchmark gases (fix dsmc's and the soft-contact MD's).  A module, not a script: the scripts
of bench/ import it (run them from the repository root as ``.venv/bin/python -m bench.NAME``).
"""
from __future__ import annotations

import math
import re
import subprocess
import tempfile
from pathlib import Path

from analysis import theory
from workflow import paths

__all__ = ["dsmc_script", "lmp", "loop_time", "md_disks", "workflow_log"]


def lmp(script: str, plugin: Path | None = None, prefix: list | None = None) -> str:
    """The log of LAMMPS on ``script`` in a scratch directory, with this tree's plugin or
    ``plugin`` (another checkout's), the command behind ``prefix`` (e.g. valgrind)."""
    plugin = paths.plugin_path() if plugin is None else plugin
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "in.bench").write_text(f"plugin load {plugin}\n" + script)
        proc = subprocess.run([*(prefix or []), str(paths.lmp_executable()), "-in", "in.bench",
                               "-log", "log", "-screen", "none", "-nocite"], cwd=tmp,
                              capture_output=True, text=True, env=paths.lammps_environment())
        log = (Path(tmp) / "log").read_text()
        if proc.returncode != 0:
            raise RuntimeError(log[-2000:])
        return log


def workflow_log(run, variables: dict) -> str:
    """The LAMMPS log of a run's own input (its template) with these -var values, run on
    one rank in a scratch directory (no run directory, no analysis)."""
    import shutil

    from workflow.runner import run_lammps

    with tempfile.TemporaryDirectory() as tmp:
        shutil.copyfile(paths.INPUTS_DIR / run.template, Path(tmp) / "in.lammps")
        run_lammps(Path(tmp), 1, variables)
        return (Path(tmp) / "log.lammps").read_text()


def loop_time(log: str) -> float:
    return float(re.findall(r"Loop time of ([0-9.eE+-]+) on", log)[-1])


def dsmc_script(N: int, d: int, thermostat: str, seed: int = 1) -> str:
    """LAMMPS set-up of the benchmark gas (alpha = 0.5, n = 0.04, T ~ 1, 5 collisions per
    particle per step), up to and including fix dsmc; the caller adds the runs."""
    alpha, n = 0.5, 0.04
    if thermostat == "stochastic":
        p = theory.temperature_stochastic(1.0, alpha, d, n) ** -1.5
    elif thermostat == "gaussian":
        p = theory.temperature_gaussian(1.0, alpha, d, n) ** -0.5
    nu = theory.collision_frequency(1.0, n, d)
    dt = 5.0 / nu  # 5 collisions per particle per step
    z = "-0.5 0.5" if d == 2 else "0 1"
    th = "none" if thermostat == "none" else f"{thermostat} {p}"
    # free cooling ("none") slows down: keep it short and start hot
    T0 = 1.0 if thermostat != "none" else 100.0
    return f"""units lj
dimension {d}
atom_style atomic
atom_modify map array sort 0 0.0
region box block 0 1 0 1 {z}
create_box 1 box
create_atoms 1 random {N} 5 box
mass 1 1.0
velocity all create {T0} 9 dist gaussian mom yes
neighbor 0.0 nsq
neigh_modify every 1000000000 delay 0 check no
comm_modify cutoff 0.0
timestep {dt}
fix gas all dsmc alpha {alpha} density {n} seed {seed} thermostat {th}
"""


def md_disks(N: int, box: str, boundary: str, alpha: float, place: str = "box") -> tuple[str, float]:
    """The MD gas of the workflow (diameter 1, mass 1, hooke + coeff_restitution contact of
    1.5 % overlap at 4 sqrt(T), t_c/dt = 35, T = 1), up to fix nve/sphere; and dt.

    box : "xlo xhi ylo yhi" of the region; place : region where the disks are created.
    """
    kn = 0.5 * (4 / 0.015) ** 2
    dt = math.pi * math.sqrt(0.5 / kn) / 35
    return f"""units lj
dimension 2
atom_style sphere
boundary {boundary}
comm_modify vel yes
newton off
region box block {box} -0.5 0.5
create_box 1 box
{"" if place == "box" else place}
create_atoms 1 random {N} 5 {"box" if place == "box" else "inner"} overlap 1.0 maxtry 1000
set group all diameter 1.0
set group all mass 1.0
velocity all create 1.0 9 dist gaussian mom yes
pair_style granular
pair_coeff * * hooke {kn} {alpha} tangential linear_nohistory 0.0 0.0 damping coeff_restitution
neighbor 0.5 bin
neigh_modify delay 0 every 1 check yes
timestep {dt}
fix integrate all nve/sphere disc
""", kn
