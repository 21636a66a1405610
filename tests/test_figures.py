"""Tests of analysis/figures.py on synthetic run directories (fast, no LAMMPS).

Each fake run has a summary.json and a series.dat whose production energies are
i.i.d. gamma variables with shape k = N/sigma_E^2 (so N Var E/<E>^2 = sigma_E^2),
preceded by equilibration rows at an absurd energy that must be dropped.
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from granfluct.analysis.figures import FIGURES, homogeneous_figures

N_PROD = 400  # production samples per run
N_EQ = 25     # equilibration rows (steps 0 .. N_EQ-1)
E_EQUIL = 1.0e6


def make_run(root: Path, name: str, *, method="dsmc", N=100, alpha=0.5, thermostat="stochastic",
             strength=0.03, seed=1, sigma2=1.2, sigma2_err=None, rng=None) -> dict:
    """Write one fake run directory; return its summary."""
    rng = rng or np.random.default_rng(seed)
    run = root / name
    run.mkdir(parents=True)
    k = N / sigma2
    E = rng.gamma(k, 1.0 / k * N, size=N_PROD)  # mean N (T = 1 per particle, roughly)
    E_all = np.concatenate([np.full(N_EQ, E_EQUIL), E])
    step = np.arange(E_all.size)
    cols = np.column_stack([step, E_all, 2 * E_all, 3 * E_all ** 2 / N, np.zeros_like(E_all),
                            np.zeros_like(E_all), step])
    with open(run / "series.dat", "w") as fh:
        fh.write("# Time-averaged data for fix series\n# TimeStep c_mom[1] ...\n")
        np.savetxt(fh, cols)
    s2 = N * E.var() / E.mean() ** 2
    summary = {
        "params": {"method": method, "N": N, "alpha": alpha, "thermostat": thermostat,
                   "xi2": strength if thermostat == "stochastic" else None,
                   "gamma": strength if thermostat == "gaussian" else None,
                   "d": 2, "density": 0.04, "seed": seed},
        "derived": {"equilibrate_steps": N_EQ, "sample_dt": 1.0, "thermostat_parameter": strength,
                    "T_expected": 1.0},
        "sigma_E2": s2, "sigma_E2_err": sigma2_err if sigma2_err else s2 * math.sqrt(2 / N_PROD),
        "N_f": 2 * N / s2, "N_f_err": 1.0, "mean_E": float(E.mean()), "a2": 0.0, "a2_err": 0.01,
        "n_samples": N_PROD, "tau_int": 0.5, "theory": {},
    }
    (run / "summary.json").write_text(json.dumps(summary))
    return summary


@pytest.fixture
def runs_root(tmp_path):
    root = tmp_path / "runs"
    i = 0

    def add(sub, **kw):
        nonlocal i
        i += 1
        return make_run(root / sub, f"run{i:02d}", seed=kw.pop("seed", i), **kw)

    for N in (100, 1000):
        for alpha, s2 in ((0.5, 1.14), (0.7, 1.0), (0.9, 0.95)):
            add("stochastic/deep", N=N, alpha=alpha, sigma2=s2)
        for alpha, s2 in ((0.5, 1.5), (0.8, 0.9)):
            if not (N == 100 and alpha == 0.5):
                add("gaussian", N=N, alpha=alpha, thermostat="gaussian", strength=0.2, sigma2=s2)
    add("stochastic", N=100, alpha=0.5, strength=0.3, sigma2=1.14)       # second noise strength
    add("stochastic", N=1000, alpha=0.5, strength=0.3, sigma2=1.14)
    add("md", method="md-homogeneous", N=100, alpha=0.5, sigma2=1.2)    # MD, open markers
    # two seeds of one parameter set, with different error bars
    two = [add("gaussian", N=100, alpha=0.5, thermostat="gaussian", strength=0.2, sigma2=1.5,
               seed=seed, sigma2_err=err) for seed, err in ((11, 0.05), (12, 0.1))]
    return root, two


def test_homogeneous_figures(runs_root, tmp_path):
    root, two = runs_root
    out = tmp_path / "figs"
    written = homogeneous_figures(root, out)

    for name in FIGURES:
        for ext in ("png", "pdf"):
            f = out / f"{name}.{ext}"
            assert f in written and f.stat().st_size > 0
    index = json.loads((out / "figures.json").read_text())
    assert set(index) == set(FIGURES)
    for name, entry in index.items():
        assert (out / entry["png"]).is_file() and (out / entry["pdf"]).is_file()
        assert len(entry["caption"]) > 50
    assert not list(out.glob("*.tmp"))

    # pooled sigma_E^2 of ealphacooling = inverse-variance weighted mean, computed independently
    s = np.array([r["sigma_E2"] for r in two])
    w = 1 / np.array([r["sigma_E2_err"] for r in two]) ** 2
    expected, expected_err = (w * s).sum() / w.sum(), w.sum() ** -0.5
    [pt] = [p for p in index["ealphacooling"]["data"]["points"]
            if p["method"] == "dsmc" and p["N"] == 100 and p["alpha"] == 0.5]
    assert pt["n_runs"] == 2 and pt["n_samples"] == 2 * N_PROD
    assert pt["sigma_E2"] == pytest.approx(expected, rel=1e-12)
    assert pt["sigma_E2_err"] == pytest.approx(expected_err, rel=1e-12)
    assert pt["sigma_E2"] != pytest.approx(s.mean(), rel=1e-6)  # weights matter

    # pdfs pool only the production samples (the equilibration rows at E = 1e6 are dropped)
    cool = index["figenpdfcool"]["data"]["sets"]
    assert sorted((c["N"], c["n_runs"], c["n_samples"]) for c in cool) == [
        (100, 2, 2 * N_PROD), (1000, 1, N_PROD)]
    # allrescaled: two DSMC noise strengths and one MD set, each its own marker
    sets = index["allrescaled"]["data"]["sets"]
    assert sorted((c["method"], c["strength"]) for c in sets) == [
        ("dsmc", 0.03), ("dsmc", 0.3), ("md-homogeneous", 0.03)]


def test_missing_figure_is_skipped(tmp_path):
    root = tmp_path / "runs"
    make_run(root, "only", thermostat="gaussian", strength=0.2, sigma2=1.5)
    out = tmp_path / "figs"
    written = homogeneous_figures(root, out)
    index = json.loads((out / "figures.json").read_text())
    assert set(index) == {"ealphacooling", "figenpdfcool"}
    assert sorted(p.name for p in written) == sorted(
        ["ealphacooling.png", "ealphacooling.pdf", "figenpdfcool.png", "figenpdfcool.pdf",
         "figures.json"])


def test_no_runs(tmp_path):
    (tmp_path / "empty").mkdir()
    assert homogeneous_figures(tmp_path / "empty", tmp_path / "out") == []
    assert homogeneous_figures(tmp_path / "does-not-exist", tmp_path / "out") == []
    assert not (tmp_path / "out").exists()


def test_vibrated_figures_from_a_summary(tmp_path):
    """profiles and figenpdf are drawn from a vibrated run's summary.json."""
    import json

    from granfluct.analysis.figures_vibrated import vibrated_figures

    x = np.linspace(1, 79, 20)
    prof = {k: list(np.full(20, 0.5)) for k in ("n", "n_err", "T", "T_err", "T_x", "T_x_err",
                                              "T_y", "T_y_err", "kappa_x", "kappa_x_err",
                                              "kappa_y", "kappa_y_err")}
    prof.update(x=list(x), ell=list(np.linspace(0.1, 11, 20)), n_frames=10)
    E = list(np.linspace(150, 250, 30))
    s = {"params": {"N": 400, "H": 80.0, "alpha": 0.95, "method": "dsmc-vibrated"},
         "profile": prof, "fit": {"T0": 0.65, "T0_err": 0.01, "ell_min": 1.0, "chi2_dof": 1.0,
                                  "rms_relative_deviation": 0.01},
         "theory": {"ell_m": 11.3, "a": 0.0103},
         "pdf_E_y": {k: list(np.full(30, 0.01)) for k in ("density_T0", "err_T0", "charfun_T0",
                                                         "gamma_same_moments_T0", "gamma_Tg_T0")}}
    s["pdf_E_y"]["E_over_T0"] = E
    s["strips"] = {"x": list(x), "n_f_over_n": list(np.full(20, 0.95)),
                   "n_f_over_n_err": list(np.full(20, 0.03)), "mean_N": list(np.full(20, 20.0)),
                   "dx": 4.0, "pdf_mid": {"eps": list(np.linspace(1, 40, 30)),
                                          "density": list(np.full(30, 0.02)),
                                          "err": list(np.full(30, 0.002)),
                                          "theory": list(np.full(30, 0.02)), "mean_N": 16.0,
                                          "empty_fraction": 0.0, "empty_theory": 1e-7}}
    (tmp_path / "summary.json").write_text(json.dumps(s))
    files = vibrated_figures(tmp_path, tmp_path / "fig")
    names = {f.name for f in files}
    assert {"profiles.png", "profiles.pdf", "figenpdf.png", "figenpdf.pdf", "effectivedensity.png",
            "localenergypdf.pdf"} <= names
    assert all(f.stat().st_size > 0 for f in files)
    index = json.loads((tmp_path / "fig" / "figures_vibrated.json").read_text())
    assert "T0 = 0.6500" in index["profiles"]["caption"]


def test_scan_figure_from_summaries(tmp_path):
    import json

    from granfluct.analysis.figures_vibrated import scan_figures

    for i, N in enumerate((100, 300, 1000)):
        d = tmp_path / f"run{i}"
        d.mkdir()
        d.joinpath("summary.json").write_text(json.dumps({
            "params": {"N": N, "H": 50.0}, "derived": {"L": 50.0}, "N_f": 2 * N * 0.9,
            "N_f_err": 0.05 * N, "fit": {"T0": 0.8},
            "measured_over_theory": {"N_f_over_Nd": 0.9, "N_f_over_Nd_err": 0.05,
                                     "T_E_over_T0": 0.6, "T_E_over_T0_err": 0.03},
            "theory": {"N_f_over_Nd": 0.95, "T_E_over_T0": 0.58, "X": 0.5}}))
    files = scan_figures(tmp_path, tmp_path / "fig", "square")
    assert {f.name for f in files} == {"scan_square.png", "scan_square.pdf", "scan_square.json"}
    rec = json.loads((tmp_path / "fig" / "scan_square.json").read_text())
    assert rec["power_law"]["beta"] == pytest.approx(1.0, abs=1e-9)
    assert scan_figures(tmp_path / "empty", tmp_path / "fig2", "square") == []
