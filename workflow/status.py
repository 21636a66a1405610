"""``granfluct status [DIR]``: what every run directory below DIR is doing.

A run directory (one with a ``run.json``) is in one of these states
(:meth:`workflow.rundir.RunDirectory.state`):

``finished``     its ``summary.json`` belongs to its parameters (``key``) and to the current
                 analysis code, and its data cover the plan
                 (:meth:`workflow.rundir.RunDirectory.current_summary`);
``running``      a process holds its lock (``.lock``, :class:`workflow.rundir.RunLock`):
                 a granfluct command or the LAMMPS it started; the holder is shown;
``simulated``    LAMMPS reached the last step (``lammps.done.json``) but the summary is
                 missing or from older analysis code: the next ``run``/``sweep``/``reproduce``
                 analyses it without LAMMPS;
``incomplete``   LAMMPS finished but data are missing (rows of ``series.dat`` or of
                 ``strips.dat``, a dump part):
                 the detail names the file and the steps; ``--force`` reruns it;
``damaged``      a file of the run cannot be read (named in the detail);
``modified``     the summary or the data it was computed from (series, frames, dump parts,
                 the H5MD copy, ``lammps.done.json``) changed after it was written: the next
                 command checks the data and analyses them again (or names the damage);
``interrupted``  none of these: the next command resumes it from its newest restart file;
``not started``  listed in a sweep's ``sweep.json`` (a sweep, a study, ``reproduce``) but
                 without a directory yet.

Progress is the last step of ``series.dat`` over the run's last step.  Nothing is written;
each lock is tested for an instant (:func:`workflow.rundir.lock_holder`).  A damaged
directory does not stop the listing: it is reported and ``granfluct status`` exits 1.
"""
from __future__ import annotations

import os
from pathlib import Path

from . import rundir
from .io import DamagedFileError, read_json
from .schema import ParameterError, fail, run_from_mapping
from .sweep import SWEEP_PLAN

#: states that make ``granfluct status`` exit non-zero
BAD_STATES = ("damaged", "incomplete", "modified")


def _label(params: dict) -> str:
    return run_from_mapping(params).label()


def run_states(root: Path) -> list[dict]:
    """One entry per run directory below ``root`` (links, e.g. ``view/``, are not followed).

    Returns dicts with ``dir``, ``label``, ``state`` (see the module docstring), ``progress``
    (0..1 or None), ``detail`` (headline numbers, the lock holder, the restart to resume or
    what is missing or damaged).  Raises ParameterError if ``root`` is not a directory.
    """
    root = Path(root)
    if not root.is_dir():
        fail("DIR", str(root), "a directory of run directories (e.g. results/ or "
             "results/paper/runs)")
    out, planned = [], []
    for here, dirs, files in os.walk(root):
        dirs.sort()
        if rundir.RUN_JSON in files:
            out.append(rundir.RunDirectory(here).state(label=_label))
        elif orphans := sorted(rundir.SIMULATION_RECORDS & set(files)):  # no run.json
            out.append({"dir": here, "label": "?", "state": "damaged", "progress": None,
                        "detail": f"{Path(here) / rundir.RUN_JSON} is missing: the directory "
                                  f"holds a run's files ({', '.join(orphans)}) but not its "
                                  "record; delete the directory to simulate the run again"})
        if SWEEP_PLAN in files:
            planned.append(Path(here) / SWEEP_PLAN)
    for plan in planned:  # runs of an interrupted sweep or reproduce that never started
        try:
            runs = read_json(plan, required=("runs",), sealed=True)["runs"]
        except DamagedFileError as exc:
            out.append({"dir": str(plan.parent), "label": "?", "state": "damaged",
                        "progress": None, "detail": str(exc)})
            continue
        for r in runs:
            d = plan.parent / r["dir"]
            if not (d / rundir.RUN_JSON).exists():
                try:
                    label = run_from_mapping(r["params"]).label()
                except (ParameterError, KeyError, TypeError):
                    label = "?"
                out.append({"dir": str(d), "label": label, "state": "not started",
                            "progress": 0.0, "detail": f"in {plan}"})
    return out


def format_states(states: list[dict], root: Path) -> str:
    """The table ``granfluct status`` prints, with a count per state at the end."""
    lines = []
    for s in states:
        prog = "" if s["progress"] is None else f"{100 * s['progress']:5.1f} %"
        lines.append(f"{s['state']:11s} {prog:>7s}  {s['label']}  [{os.path.relpath(s['dir'], root)}]"
                     + (f"  {s['detail']}" if s["detail"] else ""))
    counts = {}
    for s in states:
        counts[s["state"]] = counts.get(s["state"], 0) + 1
    lines.append(f"{len(states)} run(s) under {root}: "
                 + (", ".join(f"{n} {k}" for k, n in sorted(counts.items())) or "none"))
    return "\n".join(lines) + "\n"
