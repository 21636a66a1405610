"""The summary numbers of a vibrated run whose production is still too short for the
project's error bars (blocks of 10 tau_int, at least 20 of them): a run stopped during its
extension, analysed now with blocks of ``--tau-factor`` tau_int instead.

    .venv/bin/python bench/provisional_vibrated.py --run DIR [--tau-factor 5]

DIR is a run directory (run.json, series.dat, dump parts) of a stopped run (SIGTERM: it
resumes later by its own command).  Its series and dump frames so far are analysed by
analysis.vibrated.summarize_run, the runner's own analysis, with the block-length rule's
factor lowered (analysis.estimators.block_length, default_block_len): provisional error
bars, biased low by about tau_int / block length on the variance.  The H5MD copy of the
dumps goes to a scratch directory: nothing is written in DIR.  Prints the fitted T0 (the
l-scale fit), N_f/(Nd), T_E/T0 and T_g with the theory at the fitted T0, and T_x/T_y in
the first profile bin at the driving wall.
"""
from __future__ import annotations

import argparse
import contextlib
import inspect
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from analysis import estimators, vibrated
from analysis.homogeneous import load_series
from workflow import rundir
from workflow.schema import run_from_mapping


@contextlib.contextmanager
def tau_factor_default(value: float):
    """Every function of analysis.estimators with a ``tau_factor`` parameter defaults to
    ``value`` inside the block (the rule's factor, JACKKNIFE_TAU_FACTOR, outside it)."""
    saved = []
    for f in vars(estimators).values():
        if not inspect.isfunction(f) or "tau_factor" not in inspect.signature(f).parameters:
            continue
        saved.append((f, f.__defaults__, dict(f.__kwdefaults__ or {})))
        names = f.__code__.co_varnames[:f.__code__.co_argcount]
        if f.__kwdefaults__ and "tau_factor" in f.__kwdefaults__:
            f.__kwdefaults__["tau_factor"] = value
        else:
            d = list(f.__defaults__)
            d[names.index("tau_factor") - (len(names) - len(d))] = value
            f.__defaults__ = tuple(d)
    try:
        yield
    finally:
        for f, d, kw in saved:
            f.__defaults__ = d
            if kw:
                f.__kwdefaults__.update(kw)


def provisional_summary(out: Path, tau_factor: float) -> dict:
    """summarize_run of the data so far with blocks of ``tau_factor`` tau_int."""
    meta = json.loads((out / rundir.RUN_JSON).read_text())
    run = run_from_mapping(meta["params"])
    parts = rundir.dump_parts(out)
    data = load_series(out / rundir.SERIES, None)
    der = dict(meta["derived"], last_step=int(data[-1, 0]))
    with tau_factor_default(tau_factor), tempfile.TemporaryDirectory() as tmp:
        s = vibrated.summarize_run(data, run, der, parts=parts, h5md=Path(tmp) / "traj.h5md")
    s["production_cpp"] = ((der["last_step"] - der["equilibrate_steps"])
                           / der["steps_per_collision_per_particle"])
    return s


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", required=True, type=Path)
    ap.add_argument("--tau-factor", type=float, default=5.0)
    args = ap.parse_args()
    s = provisional_summary(args.run, args.tau_factor)
    m, t, fit, p = s["measured_over_theory"], s["theory"], s["fit"], s["profile"]
    N, d = s["params"]["N"], 2
    txy = np.asarray(p["T_x"]) / np.asarray(p["T_y"])
    txy_err = txy * np.hypot(np.asarray(p["T_x_err"]) / p["T_x"], np.asarray(p["T_y_err"]) / p["T_y"])
    print(f"{args.run}: {s['production_cpp']:.0f} collisions per particle of production, "
          f"blocks of {args.tau_factor:g} tau_int (provisional), tau_int = {s['tau_int']:.3g} "
          f"samples, profile {p['n_blocks']} blocks")
    print(f"T0 (fit) = {fit['T0']:.5g} +- {fit['T0_err']:.2g}")
    print(f"N_f/(Nd) = {m['N_f_over_Nd']:.4g} +- {m['N_f_over_Nd_err']:.2g}  "
          f"(N_f = {s['N_f']:.4g} +- {s['N_f_err']:.2g}; theory {t['N_f_over_Nd']:.4g}, N = {N}, d = {d})")
    print(f"T_E/T0 = {m['T_E_over_T0']:.4g} +- {m['T_E_over_T0_err']:.2g}  (theory "
          f"{t['T_E_over_T0']:.4g})")
    print(f"T_g = {s['T_g']:.5g} +- {s['T_g_err']:.2g}")
    print(f"T_x/T_y at the wall (first bin, x = {p['x'][0]:.3g}) = {txy[0]:.4g} +- {txy_err[0]:.2g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
