"""``make demo``: a short homogeneous-gas study, its figures and a summary table.

DSMC of both thermostats at N = 100 for alpha = 0.5 and 0.9 (and two noise
strengths at alpha = 0.5), one small MD run, the section III figures, and
``summary.md`` / ``summary.json`` with every measured number beside theory.
About two minutes on 2 cores; rerunning reuses the finished runs.
"""
from __future__ import annotations

from pathlib import Path

from analysis.results import summary_from_dict

from . import rundir
from .checks import check_runs
from .io import atomic_write_json, atomic_write_text, make_directory
from .schema import HomogeneousParameters
from .studies import section3_runs
from .sweep import is_root, run_sweep


def demo_runs() -> list[HomogeneousParameters]:
    return section3_runs("demo") + [
        HomogeneousParameters(method="md-homogeneous", N=100, alpha=0.5, thermostat="stochastic", seed=1,
                              production=600, equilibrate=20, sample_every=0.25)]


def table(summaries: list) -> str:
    """Markdown table: measured sigma_E^2 (+- error) beside the theory values, from the runs'
    typed summaries (:class:`analysis.results.HomogeneousSummary`)."""
    lines = ["| method | thermostat | N | alpha | sigma_E^2 | theory (N/(N-1) x) | "
             "(meas - th)/err | N_f | T_E | a2 (theory) | tau_int [mean free times] | wall [s] |",
             "|" + "---|" * 12]
    for s in summaries:
        p, th = s.params, s.theory
        brey = th.sigma_E2_brey_finiteN
        ref, name = (th.sigma_E2_uncorrelated_finiteN, "uncorr.") if brey is None else (brey,
                                                                                      "Brey")
        m, nf, te, a2 = s.sigma_E2, s.N_f, s.T_E, s.a2
        z = (m.value - ref) / m.error
        lines.append(
            f"| {p['method']} | {p['thermostat']} | {p['N']} | {p['alpha']:g} | "
            f"{m.value:.4f} +- {m.error:.4f} | {ref:.4f} ({name}) | {z:+.1f} | "
            f"{nf.value:.1f} +- {nf.error:.1f} | {te.value:.4f} +- {te.error:.4f} | "
            f"{a2.value:.4f} +- {a2.error:.4f} ({th.a2:.4f}) | "
            f"{s.tau_int_mean_free_times:.2f} | {s.wall_seconds:.1f} |")
    return "\n".join(lines) + "\n"


def demo(out: Path, jobs: int | None = None, plans: list | None = None) -> None:
    from analysis.figures import homogeneous_figures

    out = Path(out)
    runs = demo_runs()
    plans = check_runs(runs) if plans is None else plans
    if is_root():
        make_directory(out)
    summaries = run_sweep(runs, out / "runs", jobs=jobs, plans=plans)
    if not is_root():
        return
    figures = homogeneous_figures(rundir.runs_below(out / "runs")[0], out / "figures")
    text = ("# granfluct demo: homogeneously driven granular gas (paper sec. III)\n\n"
            "Short runs (reduced statistics). Theory: eq. sigmauncorr (stochastic, uncorrelated "
            "velocities; the paper shows the simulations lie above it) and Brey et al. "
            "eq. sigmaegauss with the corrected a2 (gaussian), both times N/(N-1) for the "
            "centre-of-mass frame.\n\n" + table([summary_from_dict(s) for s in summaries]) +
            "\nFigures:\n" +
            "".join(f"- {f}\n" for f in figures))
    atomic_write_text(out / "summary.md", text)
    atomic_write_json(out / "summary.json", {"runs": summaries})
    print(text)
