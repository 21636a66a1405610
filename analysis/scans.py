"""Size scans of the vibrated gas (paper sec. II.C) as tables: one row per run, from the
runs' summaries (computing only; :func:`analysis.figures_vibrated.scan_figures` draws them,
:mod:`analysis.report` lists them)."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Iterable, Optional, Sequence

import numpy as np

from .records import RunRecord
from .results import Measurement, VibratedSummary

__all__ = ["ScanRow", "scan_rows", "scan_exponent"]


@dataclass(frozen=True)
class ScanRow:
    """One run of a size scan: its size, N_f and T_E beside the uncorrelated theory.

    The names are those of the summary (:class:`analysis.results.VibratedSummary`).

    Attributes
    ----------
    N : int
        Number of disks.
    H, L : float
        Wall distance and box width (sigma).
    N_f : Measurement
        Fluctuating degrees of freedom of the total energy, 2 <E>^2 / Var E.
    N_f_over_Nd : Measurement
        N_f/(N d) (``measured_over_theory.N_f_over_Nd``).
    T_E_over_T0 : Measurement
        T_E over the fitted T0 (``measured_over_theory.T_E_over_T0``).
    theory_N_f_over_Nd, theory_T_E_over_T0 : float
        The uncorrelated theory's N_f/(N d) and T_E/T0 at the run's X (docs/theory.md §V5;
        ``theory.N_f_over_Nd``, ``theory.T_E_over_T0``).
    X : float
        sqrt(a) l_m of the run (``theory.X``).
    T0 : Measurement
        The fitted wall temperature (``fit.T0``).
    a_fit : Measurement or None
        a of the free-a fit (``fit_free_a.a``), None without that fit.
    """

    N: int
    H: float
    L: float
    N_f: Measurement
    N_f_over_Nd: Measurement
    T_E_over_T0: Measurement
    theory_N_f_over_Nd: float
    theory_T_E_over_T0: float
    X: float
    T0: Measurement
    a_fit: Optional[Measurement] = None

    def to_dict(self) -> dict:
        """The row as flat JSON (a Measurement ``x`` as ``x`` and ``x_err``, as in
        summary.json; an error that is not a number as None)."""
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, Measurement):
                err = value.error
                out[f.name], out[f.name + "_err"] = value.value, err if math.isfinite(err) else None
            elif f.type in ("Measurement", "Optional[Measurement]"):  # a_fit None
                out[f.name], out[f.name + "_err"] = None, None
            else:
                out[f.name] = value
        return out


def scan_rows(runs: Iterable[RunRecord]) -> list[ScanRow]:
    """One :class:`ScanRow` per vibrated run of ``runs`` (those with a profile fit), sorted
    by N.  Runs without a ``fit`` (homogeneous ones) are left out."""
    rows = []
    for run in runs:
        s = run.summary
        if not isinstance(s, VibratedSummary) or s.fit is None:
            continue
        p, mt, th = s.params, s.measured_over_theory, s.theory
        rows.append(ScanRow(
            N=int(p["N"]), H=float(p["H"]), L=s.derived.L, N_f=s.N_f,
            N_f_over_Nd=mt.N_f_over_Nd, T_E_over_T0=mt.T_E_over_T0,
            theory_N_f_over_Nd=th.N_f_over_Nd, theory_T_E_over_T0=th.T_E_over_T0, X=th.X,
            T0=s.fit.T0, a_fit=None if s.fit_free_a is None else s.fit_free_a.a))
    return sorted(rows, key=lambda r: r.N)


def scan_exponent(rows: Sequence[ScanRow]) -> dict:
    """The exponent of N_f ~ N^beta over ``rows`` (:func:`scan_rows`, at least two).

    The weighted log-log fit of :func:`analysis.vibrated.fit_power_law` (beta, beta_err,
    prefactor, chi2_dof), with ``theory_beta``: the least-squares log-log slope of the
    uncorrelated theory's N_f (docs/theory.md §V5) at the same N, the comparison
    docs/theory.md §V6 asks for at finite X, and ``N``: the sizes fitted.
    """
    from .vibrated import fit_power_law

    N = np.array([r.N for r in rows], dtype=float)
    fit = fit_power_law(N, [r.N_f.value for r in rows], [r.N_f.error for r in rows])
    theory_Nf = [r.theory_N_f_over_Nd * 2 * r.N for r in rows]    # d = 2
    fit["theory_beta"] = float(np.polyfit(np.log(N), np.log(theory_Nf), 1)[0])
    fit["N"] = [int(n) for n in N]
    return fit
