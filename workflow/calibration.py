"""Calibration of the MD contact model: the realised restitution coefficient.

The spring-dashpot of ``pair_style granular ... damping coeff_restitution`` is
built to give restitution ``alpha`` in continuous time; velocity Verlet with a
finite ``dt`` realises a slightly different value (about 1 % at t_c/dt = 35).
"""
from __future__ import annotations

import functools
import subprocess
import tempfile
from pathlib import Path

from . import paths


@functools.lru_cache(maxsize=256)  # a pure function of its arguments (one LAMMPS run)
def measure_restitution(alpha: float, kn: float, dt: float, v: float = 1.0) -> float:
    """Realised restitution of a head-on two-disk collision at relative speed 2 v.

    Runs lammps_inputs/two_disk_collision.in and returns -(v2' - v1')/(v2 - v1).
    """
    with tempfile.TemporaryDirectory(prefix="granfluct-e-") as tmp:
        cmd = [str(paths.lmp_executable()), "-in", str(paths.INPUTS_DIR / "two_disk_collision.in"),
               "-log", "none", "-screen", "none", "-nocite"]
        for k, val in {"kn": kn, "alpha": alpha, "dt": dt, "v": v, "out": "v.txt"}.items():
            cmd += ["-var", k, repr(float(val)) if k != "out" else val]
        proc = subprocess.run(cmd, cwd=tmp, env=paths.lammps_environment(), capture_output=True,
                              text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"two-disk collision failed: {proc.stdout[-1500:]}{proc.stderr[-1500:]}")
        v1, v2 = map(float, (Path(tmp) / "v.txt").read_text().split())
    return -(v2 - v1) / (-2.0 * v)
