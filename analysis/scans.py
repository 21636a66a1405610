"""Size scans of the vibrated gas (paper sec. II.C) as tables: one row per run, from the
runs' summaries (computing only; :func:`analysis.figures_vibrated.scan_figures` draws them,
:mod:`analysis.report` lists them)."""
from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np

from .records import RunRecord

__all__ = ["scan_rows", "scan_exponent"]


def scan_rows(runs: Iterable[RunRecord]) -> list[dict]:
    """One row per vibrated run of ``runs`` (those with a profile fit), sorted by N.

    Keys: N, H, L, N_f, N_f_err, Nf_Nd, Nf_Nd_err (N_f/(N d)), TE_T0, TE_T0_err (T_E/T0),
    theory_Nf_Nd, theory_TE_T0 (docs/theory.md §V5), X (sqrt(a) l_m), T0 (fitted) and a_fit
    (the free-a fit, or None).  Runs without a ``fit`` (homogeneous ones) are left out.
    """
    rows = []
    for run in runs:
        s = run.summary
        if "fit" not in s:
            continue
        p, mt, th = s["params"], s["measured_over_theory"], s["theory"]
        rows.append({"N": p["N"], "H": p["H"], "L": s["derived"]["L"], "N_f": s["N_f"],
                     "N_f_err": s["N_f_err"], "Nf_Nd": mt["N_f_over_Nd"],
                     "Nf_Nd_err": mt["N_f_over_Nd_err"], "TE_T0": mt["T_E_over_T0"],
                     "TE_T0_err": mt["T_E_over_T0_err"], "theory_Nf_Nd": th["N_f_over_Nd"],
                     "theory_TE_T0": th["T_E_over_T0"], "X": th["X"], "T0": s["fit"]["T0"],
                     "a_fit": s.get("fit_T0_and_a", {}).get("a")})
    return sorted(rows, key=lambda r: r["N"])


def scan_exponent(rows: Sequence[dict]) -> dict:
    """The exponent of N_f ~ N^beta over ``rows`` (:func:`scan_rows`, at least two).

    The weighted log-log fit of :func:`analysis.vibrated.fit_power_law` (beta, beta_err,
    prefactor, chi2_dof), with ``theory_beta``: the least-squares log-log slope of the
    uncorrelated theory's N_f (docs/theory.md §V5) at the same N, the comparison
    docs/theory.md §V6 asks for at finite X, and ``N``: the sizes fitted.
    """
    from .vibrated import fit_power_law

    N = np.array([r["N"] for r in rows], dtype=float)
    fit = fit_power_law(N, [r["N_f"] for r in rows], [r["N_f_err"] for r in rows])
    theory_Nf = [r["theory_Nf_Nd"] * 2 * r["N"] for r in rows]    # d = 2
    fit["theory_beta"] = float(np.polyfit(np.log(N), np.log(theory_Nf), 1)[0])
    fit["N"] = [int(n) for n in N]
    return fit
