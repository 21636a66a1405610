"""Frame statistics of the far wall of a vibrated run, read from its dump (bench note
bench/results/dsmc_grid_issue12.md §10).

    .venv/bin/python bench/far_wall_frames.py RUN_DIR [--every 15] [--strips 196]

For every ``--every``-th frame of RUN_DIR/dump.lammpstrj.gz (the first dump part; N, H and
L from RUN_DIR/run.json): the most disks in one cell of a grid of ``--strips`` columns along
x by as many square-ish rows along y (4.42 sigma at N = 3e4, H = 866), its packing fraction,
the packing fraction of the last column (the strip at the elastic wall), the fraction of
disks with x > 0.95 H, and the coefficient of variation along y of the disks in the last 4
columns (0.1 for a uniform layer of this size, Poisson), beside Groemer's bound of the cell
(analysis.geometry.disk_centres_bound).  A frame cut short (a dump being written) ends it.
"""
from __future__ import annotations

import argparse
import gzip
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analysis.geometry import disk_centres_bound  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--every", type=int, default=15)
    ap.add_argument("--strips", type=int, default=196)
    a = ap.parse_args(argv)
    meta = json.loads((a.run / "run.json").read_text())
    N, H, L = meta["params"]["N"], meta["params"]["H"], meta["derived"]["L"]
    nx = a.strips
    dx = H / nx
    ny = max(1, int(round(L / dx)))
    dy = L / ny
    print(f"N = {N}, H = {H}, L = {L:.6g}: cells {dx:.3g} x {dy:.3g}, Groemer's bound "
          f"{disk_centres_bound(dx, dy)}")
    print("frame step max_cell phi_max_cell phi_last_strip frac_x>0.95H cv_far_layer")
    k = 0
    with gzip.open(a.run / "dump.lammpstrj.gz", "rt") as f:
        try:
            while True:
                line = f.readline()
                if not line:
                    break
                if not line.startswith("ITEM: TIMESTEP"):
                    continue
                step = int(f.readline())
                for _ in range(7):
                    f.readline()
                rows = [f.readline() for _ in range(N)]
                if k % a.every == 0:
                    if not rows[-1].strip():
                        break
                    xy = np.array([r.split()[2:4] for r in rows], float)
                    ix = np.clip((xy[:, 0] / dx).astype(int), 0, nx - 1)
                    iy = np.clip((np.mod(xy[:, 1], L) / dy).astype(int), 0, ny - 1)
                    c = np.bincount(ix * ny + iy, minlength=nx * ny).reshape(nx, ny)
                    far = c[-4:].sum(axis=0)
                    print(f"{k} {step} {c.max()} {c.max() * math.pi / 4 / (dx * dy):.2f} "
                          f"{c[-1].sum() * math.pi / 4 / (dx * L):.2f} "
                          f"{np.mean(xy[:, 0] > 0.95 * H):.3f} {far.std() / far.mean():.2f}")
                k += 1
        except (EOFError, OSError):
            pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
