"""``granfluct status [DIR]``: what every run directory below DIR is doing.

A run directory (one with a ``run.json``, see :mod:`workflow.runner`) is in one of four states:

``finished``     its ``summary.json`` belongs to its parameters (``key``) and to the current
                 analysis code (:func:`workflow.runner.current_summary`);
``running``      another process holds its lock (``.lock``, :func:`workflow.runner.run_lock`);
                 the holder (pid, host, start time) is shown;
``simulated``    LAMMPS has finished (``lammps.done.json``) but the summary is missing or
                 from older analysis code: the next ``run``/``sweep``/``reproduce`` analyses
                 it without LAMMPS;
``interrupted``  none of these: the next command resumes it from its newest restart file.

Progress is the last step of ``series.dat`` over the run's last step.  Nothing is written;
each lock is tested for an instant (:func:`workflow.runner.lock_holder`).
"""
from __future__ import annotations

import os
from pathlib import Path

from .io import read_json
from .runner import current_summary, lock_holder
from .schema import ParameterError, run_from_mapping


def _last_step(series: Path) -> int | None:
    """The step of the last complete row of a time-series file (None: no row yet)."""
    if not series.exists():
        return None
    with open(series, "rb") as fh:
        fh.seek(0, os.SEEK_END)
        size = fh.tell()
        fh.seek(max(0, size - 65536))
        tail = fh.read().decode(errors="replace")
    rows = [r for r in tail.split("\n")[:-1] if r.strip() and not r.startswith("#")]
    return int(float(rows[-1].split()[0])) if rows else None


def run_states(root: Path) -> list[dict]:
    """One entry per run directory below ``root`` (links, e.g. ``view/``, are not followed).

    Returns dicts with ``dir``, ``label``, ``state`` (see the module docstring), ``progress``
    (0..1 or None), ``detail`` (headline numbers, the lock holder or the restart to resume).
    Raises ParameterError if ``root`` is not a directory, or names a run directory whose
    ``run.json`` this version cannot read.
    """
    root = Path(root)
    if not root.is_dir():
        raise ParameterError(f"DIR={str(root)!r} is not a directory: valid is a directory of "
                             "run directories (e.g. results/ or results/paper/runs)")
    out = []
    for here, dirs, files in os.walk(root):
        dirs.sort()
        if "run.json" not in files:
            continue
        d = Path(here)
        meta = read_json(d / "run.json")
        try:
            label = run_from_mapping(meta["params"]).label()
        except ParameterError as exc:
            raise ParameterError(f"{d / 'run.json'}: {exc}") from None
        v = meta.get("lammps_variables", {})
        target = int(v.get("nsteps_extended", v.get("nsteps", 0))) or None
        last = _last_step(d / "series.dat")
        entry = {"dir": str(d), "label": label, "state": "interrupted",
                 "progress": (min(1.0, last / target) if last is not None and target else None),
                 "detail": ""}
        summary = current_summary(d, meta["key"])
        holder = lock_holder(d)
        if summary is not None:
            entry.update(state="finished", progress=1.0,
                         detail=f"sigma_E2 = {summary['sigma_E2']:.4g} +- "
                                f"{summary['sigma_E2_err']:.2g}, N_f = {summary['N_f']:.4g} +- "
                                f"{summary['N_f_err']:.2g}")
        elif holder is not None:
            entry.update(state="running", detail=holder)
        elif (d / "lammps.done.json").exists():
            entry.update(state="simulated", progress=1.0, detail="analysis pending")
        else:
            restarts = sorted(d.glob("restart.*"), key=lambda f: f.stat().st_mtime)
            entry["detail"] = (f"resumes from {restarts[-1].name}" if restarts
                               else "no restart file: starts again")
        out.append(entry)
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
