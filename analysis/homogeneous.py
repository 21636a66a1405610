"""Analysis of one homogeneously driven gas: its energy time series -> summary.

The LAMMPS inputs (lammps_inputs/dsmc_homogeneous.in, md_homogeneous.in,
edmd_homogeneous.in) write a
``fix sample/series`` file (the rows of ``fix ave/time``) whose first four columns are

    step, E (centre-of-mass-frame kinetic energy), sum |c|^2, sum |c|^4

followed by method-specific columns (injected energy, ...).  Runs resumed from a
restart file append to it; :func:`load_series` keeps one consistent trajectory.
:func:`production_window` is the one definition of a run's production (the steps after the
equilibration, up to the planned last step) and :data:`MIN_PRODUCTION_SAMPLES` the fewest
production samples a summary is computed from; both serve the vibrated gas too
(analysis.vibrated), for its series and its frames.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import estimators, seriesfile, theory
from .io import DamagedFileError


#: The fewest production samples (series rows) a run's summary is computed from; below,
#: :func:`production` raises SeriesTooShortError and the runner extends the run.
MIN_PRODUCTION_SAMPLES = 200


def production_window(steps, equilibrate_steps: int | None = None,
                      last_step: int | None = None) -> np.ndarray:
    """Which of ``steps`` belong to the run's production (a boolean mask).

    The production is every step ``>= steps[0] + equilibrate_steps`` (the equilibration
    is discarded) and, when ``last_step`` is given, ``<= last_step`` (the run's planned
    end: rows or frames beyond it are not the run's).  ``steps`` are those of the series
    rows or of the frames (strips.dat), in increasing order; ``equilibrate_steps=None`` keeps the
    lower end open.
    """
    steps = np.asarray(steps)
    keep = np.ones(steps.shape, dtype=bool)
    if equilibrate_steps is not None and steps.size:
        keep &= steps >= steps[0] + equilibrate_steps
    if last_step is not None:
        keep &= steps <= last_step
    return keep


def production(data: np.ndarray, derived) -> np.ndarray:
    """The production rows of a series (:func:`production_window` of its steps, with
    ``derived.equilibrate_steps`` and, when set, ``derived.last_step``: an
    :class:`analysis.results.Derived`).

    Raises SeriesTooShortError (``n``, ``n_needed`` in samples) when they are fewer than
    :data:`MIN_PRODUCTION_SAMPLES`.
    """
    eq = derived.equilibrate_steps
    rows = data[production_window(data[:, 0], eq, derived.last_step)]
    if len(rows) < MIN_PRODUCTION_SAMPLES:
        raise estimators.SeriesTooShortError(
            f"only {len(rows)} samples after equilibration ({eq} steps); need >= "
            f"{MIN_PRODUCTION_SAMPLES}: raise production or lower sample_every",
            len(rows), MIN_PRODUCTION_SAMPLES)
    return rows


def load_series(path: Path, last_step: int | None = None) -> np.ndarray:
    """Read a time-series file; after a resume, rows superseded by the continuation are dropped.

    Either format of fix sample/series (:func:`analysis.seriesfile.read_rows`).  A resumed
    run restarts at the step of its restart file, which is not later than the last row
    already written: the earlier rows with step >= the first
    step of the continuation are removed, so the steps increase strictly.  Rows after
    ``last_step`` (the run's planned end, when given) are left out.  A file that is
    missing, empty, not rows of numbers, whose steps are then not equally spaced (rows
    were lost), whose rows are not launches of one run (:func:`check_launches`), or that
    holds a value that is not finite (no output of the plugin is NaN or infinite) is a
    DamagedFileError naming it.
    """
    data = seriesfile.read_rows(path)
    check_launches(path, data[:, 0])
    data = data[production_window(data[:, 0], last_step=last_step)]
    step = data[:, 0]
    keep = np.ones(len(step), dtype=bool)
    # walk backwards: a row is kept only if its step is below every later kept step
    lowest = np.inf
    for i in range(len(step) - 1, -1, -1):
        if step[i] < lowest:
            lowest = step[i]
        else:
            keep[i] = False
    data = data[keep]  # equally spaced: check_launches
    bad = ~np.isfinite(data)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise DamagedFileError(path, f"holds {int(bad.sum())} value(s) that are not finite (NaN "
                               f"or inf), the first in the row of step {data[row, 0]:.17g}, "
                               f"column {int(col) + 1}")
    return data


def check_launches(path: Path, step: np.ndarray) -> None:
    """The steps of a series file are those of one run's launches, or DamagedFileError.

    The first launch starts at step 0 (every input samples its first step; the production
    window counts the equilibration from it).  Within a launch the steps rise by the sampling interval (the first rise); a later
    launch resumes at a step after the first, on the sampling grid, where it drops back
    (its restart file is older than the last row).  A rise by several intervals is a gap
    (rows were lost); any other rise or drop is a damaged row: a binary series shifted by
    lost or added bytes reads a count column as its steps (0, 0, ... or the collisions).
    """
    if step[0] != 0:
        raise DamagedFileError(path, f"starts at step {step[0]:.17g}, not 0: its first rows "
                               f"are missing")
    d = np.diff(step)
    up = d > 0
    if not np.any(up):
        return
    stride = d[up][0]
    for i in np.flatnonzero((d != stride) & (up | (step[1:] <= step[0])
                                             | ((step[1:] - step[0]) % stride != 0))):
        if up[i] and d[i] % stride == 0:
            raise DamagedFileError(path, f"has a gap before step {int(step[i + 1])} (sampling "
                                   f"interval {int(stride)} steps): rows were lost")
        raise DamagedFileError(path, f"holds a damaged row (row {i + 2}: step "
                               f"{step[i + 1]:.17g} after {step[i]:.17g}, sampling interval "
                               f"{stride:.17g}: not a row of a launch of this run)")


def theory_values(run) -> dict:
    """Theory for the run's parameters (paper eqs. sigmauncorr, eq:sigmaegauss, temperatures)."""
    out = {
        "a2": float(theory.a2_stochastic(run.alpha, run.d) if run.thermostat == "stochastic"
                    else theory.a2_gaussian(run.alpha, run.d)),
        "sigma_E2_uncorrelated": float(theory.sigma_E2_uncorrelated(run.alpha, run.d,
                                                                  thermostat=run.thermostat)),
    }
    if run.thermostat == "gaussian":
        out["a2_printed"] = float(theory.a2_gaussian(run.alpha, run.d, variant="printed"))
        out["sigma_E2_brey"] = float(theory.sigma_E2_brey(run.alpha, run.d))
        out["sigma_E2_brey_printed"] = float(theory.sigma_E2_brey(run.alpha, run.d, variant="printed"))
        if run.d != 2:  # the printed expression is Var(E)/(N T^2), = sigma_E^2 only in 2D
            out["sigma_E2_brey_printed_normalisation"] = float(
                theory.sigma_E2_brey(run.alpha, run.d, normalisation="printed"))
    # the same at finite N in the centre-of-mass frame (theory.cm_frame_factor)
    factor = theory.cm_frame_factor(run.N)
    for k in [k for k in out if k.startswith("sigma_E2")]:
        out[k + "_finiteN"] = out[k] * factor
    return out


def summarize_series(data: np.ndarray, run, derived) -> dict:
    """Statistics of the production part of a series, with autocorrelation-aware errors.

    Parameters
    ----------
    data : array (n_rows, >= 4): step, E, sum|c|^2, sum|c|^4, ...
    run : workflow.schema.HomogeneousParameters
    derived : the run's derived values (dt, sample_dt, equilibrate_steps, collision_frequency,
        optionally last_step: :func:`production`)
    """
    prod = production(data, derived)
    E, m2, m4 = prod[:, 1], prod[:, 2], prod[:, 3]
    stats = estimators.energy_statistics(E, run.N, run.d, dof=run.dof, dt=derived.sample_dt)
    a2 = estimators.a2_from_moments(m2, m4, run.N, run.d)
    out = {k: stats[k] for k in ("sigma_E2", "sigma_E2_err", "N_f", "N_f_err", "T_E", "T_E_err",
                                 "mean_E", "mean_E_err", "var_E", "var_E_err", "T_g", "T_g_err",
                                 "skewness", "skewness_err", "excess_kurtosis",
                                 "excess_kurtosis_err", "tau_int", "tau_int_err", "tau_int_time",
                                 "tau_reliable", "n_samples", "n_eff", "block_len", "dof")}
    out["a2"], out["a2_err"] = a2.a2, a2.a2_err
    out["tau_int_mean_free_times"] = stats["tau_int_time"] * derived.collision_frequency
    out.update(realised_collisions(prod, seriesfile.columns(derived.template), run.N))
    out["units"] = {"mean_E": "energy (m = sigma = k_B = 1)", "T_g": "energy", "T_E": "energy",
                    "tau_int": "samples", "tau_int_time": "time",
                    "tau_int_mean_free_times": "mean free times (at the expected T)",
                    "sigma_E2": "dimensionless", "N_f": "dimensionless", "a2": "dimensionless"}
    return out


def realised_collisions(prod: np.ndarray, columns, N: int) -> dict:
    """``{"production_collisions_per_particle": 2 (C_last - C_first) / N}``: the pair
    collisions per particle the production counted (C the cumulative ``collisions`` column
    of its rows), for the engines that count them (DSMC, EDMD); empty for the others."""
    if "collisions" not in columns:
        return {}
    c = prod[:, list(columns).index("collisions")]
    return {"production_collisions_per_particle": 2.0 * float(c[-1] - c[0]) / N}


def counters(last_row, columns) -> dict:
    """The cumulative tallies of a series (:data:`analysis.seriesfile.COUNTERS` among its
    ``columns``) at its ``last_row``: counts as int, energies as float."""
    last = dict(zip(columns, last_row))
    return {key: (float if key.startswith("energy") else int)(last[key])
            for key in seriesfile.COUNTERS if key in last}


def summarize_run(data: np.ndarray, run, derived) -> dict:
    """Summary of a finished run from its series (:func:`load_series` of the run's
    series file, up to its last step), with theory beside measurement.

    ``derived`` as for :func:`summarize_series`, with the run's planned ``last_step`` when the
    workflow gives it.  The counters (collisions, ..., :func:`counters`) and the injected
    energy are those of the last row."""
    summary = {"params": run.as_dict(), "derived": derived.as_dict()}
    summary.update(summarize_series(data, run, derived))
    # DSMC: majorant_violations are the candidates above the majorant they were drawn with
    # (white noise only): the thinning lacked at most (|v_ij|/w - 1) of a collision for each
    columns = seriesfile.columns(derived.template)
    summary.update(counters(data[-1], columns))
    summary["theory"] = theory_values(run)
    summary["T_expected"] = derived.T_expected
    return summary
