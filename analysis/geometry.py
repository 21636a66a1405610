"""Packing geometry of hard disks and spheres (docs/theory.md §V6), without numpy, so that
the parameter schema (workflow.schema) can bound the input density with the same numbers
the analysis checks runs against."""
from __future__ import annotations

import math

__all__ = ["close_packing_density", "disk_centres_bound"]


def close_packing_density(d: int) -> float:
    """Number density (sigma = 1) of close-packed disks (d = 2: the triangular lattice,
    2/sqrt 3, packing fraction n pi/4 = pi/(2 sqrt 3) = 0.9069) or spheres (d = 3: fcc,
    sqrt 2, n pi/6 = pi/(3 sqrt 2) = 0.7405).  ValueError for another d."""
    if d not in (2, 3):
        raise ValueError(f"d={d!r} is invalid: valid are 2 and 3")
    return 2.0 / math.sqrt(3.0) if d == 2 else math.sqrt(2.0)


def disk_centres_bound(width: float, height: float) -> int:
    """Most centres of non-overlapping disks of diameter 1 in a width x height rectangle.

    Groemer's inequality (H. Groemer, Math. Z. 73, 285 (1960)): n points of mutual
    distances >= 1 in a convex domain of area A and perimeter P number at most
    (2/sqrt 3) A + P/2 + 1.  A cell holding more disk centres than this is denser than
    hard disks can be: a gas without excluded volume (the Boltzmann DSMC) beyond its domain.

    Parameters
    ----------
    width, height : the rectangle's sides (sigma), > 0 (ValueError otherwise).

    Returns
    -------
    n_max : int, the floor of the bound.
    """
    for name, value in (("width", width), ("height", height)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name}={value!r} is invalid: valid range is {name} > 0")
    return int(math.floor(2.0 / math.sqrt(3.0) * width * height + (width + height) + 1.0))
