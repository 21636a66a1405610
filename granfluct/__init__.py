"""granfluct: energy fluctuations of driven granular gases (LAMMPS MD, event-driven MD, DSMC,
theory).

The Python API (see README, "Python API")::

    import granfluct
    run = granfluct.run("dsmc", out="runs/a", N=100, alpha=0.9, thermostat="gaussian",
                        seed=1, production=2000)
    run.summary.sigma_E2.value, run.summary.sigma_E2.error
    series = run.series()
    t, E = series.time, series["E"]
    again = granfluct.open_run("runs/a")

This package is the facade; the code lives in two packages beside it, each its folder of the
source tree: :mod:`workflow` (parameters, plan, run directories, LAMMPS; imports analysis) and
:mod:`analysis` (estimators, theory, figures, report; imports neither).  Names are imported on
first use, so ``import granfluct`` is cheap.
"""
from __future__ import annotations

import importlib
import importlib.metadata

__all__ = ["run", "open_run", "sweep", "Run", "__version__"]

_API = {"run": "workflow.api", "open_run": "workflow.api", "sweep": "workflow.api",
        "Run": "workflow.api"}


def __getattr__(name: str):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    if name == "__version__":  # pyproject.toml's, as installed
        return importlib.metadata.version("granfluct")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
