"""Strip-energy covariances of the vibrated gas (analysis/covariance.py, eq. stripcov of
theory.py, docs/theory.md §V10) on synthetic gases whose answer is known; the exact
identities; a run directory without its H5MD copy.  Fast: no LAMMPS."""
from __future__ import annotations

import gzip
import json

import numpy as np
import pytest

from analysis import strips, theory
from analysis.covariance import (EnergyCovariance, covariance_of_run, covariance_row,
                                           saturation_separation, transverse_modes)
from analysis.io import DamagedFileError
from analysis.records import RunRecord
from analysis.results import summary_from_dict
from conftest import write_frames


def universe(pos, vel):
    """An in-memory 2D trajectory (frames, atoms, 3) with velocities."""
    import MDAnalysis as mda
    from MDAnalysis.coordinates.memory import MemoryReader

    u = mda.Universe.empty(pos.shape[1], trajectory=False, velocities=True)
    u.load_new(pos.astype(np.float32), format=MemoryReader, velocities=vel.astype(np.float32))
    return u


def maxwellian(rng, T, shape):
    """2D velocities (..., 3) Maxwellian at T (broadcast against ``shape``), v_z = 0."""
    v = np.zeros(shape + (3,))
    v[..., :2] = rng.standard_normal(shape + (2,)) * np.sqrt(np.asarray(T))[..., None]
    return v


def poisson_strips(frames=3000, S=8, lam=6.0, H=16.0, L=5.0, seed=3):
    """Independent strips: in every frame strip s holds Poisson(lam) disks, uniform in it,
    Maxwellian at T_s (a profile); the atoms left over wait outside the gas (x = 2H), where
    an updating selection leaves them out.  Returns (atomgroup, H, L, S, T_s)."""
    rng = np.random.default_rng(seed)
    T = np.linspace(1.0, 0.4, S)
    n_max = int(S * lam + 12 * np.sqrt(S * lam))
    pos = np.zeros((frames, n_max, 3))
    pos[:, :, 0] = 2 * H
    pos[:, :, 1] = rng.uniform(0, L, (frames, n_max))
    Ts = np.ones((frames, n_max))
    dx = H / S
    for f in range(frames):
        k = rng.poisson(lam, S)
        s = np.repeat(np.arange(S), k)
        pos[f, :s.size, 0] = (s + rng.uniform(0, 1, s.size)) * dx
        Ts[f, :s.size] = T[s]
    u = universe(pos, maxwellian(rng, Ts, (frames, n_max)))
    return u.select_atoms(f"prop x < {H}", updating=True), H, L, S, T


def test_independent_strips_have_no_off_diagonal_covariance():
    ag, H, L, S, T = poisson_strips()
    r = EnergyCovariance(ag, H, L, S, modes=3).run().results
    assert r.errors_problem is None and r.n_blocks >= 20
    assert abs(r.off_sum) < 4 * r.off_sum_err
    off = ~np.eye(S, dtype=bool)
    z = r.cov[off] / r.cov_err[off]
    assert np.all(np.abs(z) < 5) and abs(z.mean()) < 5 / np.sqrt(off.sum())
    # the diagonal is that of Poisson strips (eq. localcumulant), the spectrum flat
    assert abs(r.diag_over_poisson - 1) < 4 * r.diag_over_poisson_err
    assert np.all(np.abs(r.S_sum_over_self[1:] - 1) < 5 * r.S_sum_over_self_err[1:])
    assert np.allclose(r.T, T, rtol=0.05)


def test_built_in_correlations_are_recovered():
    """Each strip holds n disks (fixed occupations) at the temperature T_s theta_s, where
    theta_s = 1 + a (z_s + z_{s+1}) with z_0..z_S standard normal in every frame: then
    Cov(E_s, E_s') = n^2 T_s T_s' a^2 (2 delta + delta_{|s-s'|=1}) + delta n T_s^2 (1 + 2a^2)."""
    rng = np.random.default_rng(11)
    frames, S, n, H, L, a = 3000, 6, 5, 12.0, 4.0, 0.15
    T = np.linspace(1.2, 0.5, S)
    z = rng.standard_normal((frames, S + 1))
    theta = 1 + a * (z[:, :-1] + z[:, 1:])
    s = np.repeat(np.arange(S), n)
    pos = np.zeros((frames, S * n, 3))
    pos[:, :, 0] = (s + rng.uniform(0, 1, (frames, S * n))) * (H / S)
    pos[:, :, 1] = rng.uniform(0, L, (frames, S * n))
    vel = maxwellian(rng, T[s] * theta[:, s], (frames, S * n))
    r = EnergyCovariance(universe(pos, vel).atoms, H, L, S, modes=2).run().results
    i, j = np.indices((S, S))
    K = a * a * (2.0 * (i == j) + (np.abs(i - j) == 1))
    exact = n * n * np.outer(T, T) * K + np.diag(n * T**2 * (1 + 2 * a * a))
    zc = (r.cov - exact) / r.cov_err
    assert np.all(np.abs(zc) < 5) and abs(zc.mean()) < 5 / S
    # the occupations do not fluctuate: eq. stripcov with "fixed" occupations is the
    # uncorrelated part, and C(Delta) has all of the covariance by Delta = 1
    assert np.allclose(r.cov_N, 0) and r.var_fixed == pytest.approx(np.sum(n * r.T**2))
    assert saturation_separation(r.rest, r.rest_err, z=4.0) == 1  # C(1) = Var E


def test_exact_identities_and_the_m0_mode():
    ag, H, L, S, _ = poisson_strips(frames=400, S=5, seed=8)
    r = EnergyCovariance(ag, H, L, S, modes=4).run().results
    # sum of every covariance = Var E of the total energy, C(0) = sum of variances
    assert r.C[-1] == pytest.approx(r.var_E, rel=1e-11)
    assert abs(r.identity_residual) < 1e-11 * r.var_E
    assert r.C[0] == pytest.approx(r.diag_sum, rel=1e-12)
    assert r.diag_sum + r.off_sum == pytest.approx(r.var_E, rel=1e-11)
    assert r.diag_fraction + r.off_fraction == pytest.approx(1.0, rel=1e-11)
    assert r.S_total[0] == r.var_E and np.allclose(r.S_strip[:, 0], np.diag(r.cov))
    # the m = 0 mode is the strip energy, and E = sum_s E_s in every frame
    assert np.allclose(r.modes[..., 0].real, r.E_s, rtol=1e-12, atol=1e-12)
    assert np.all(r.modes[..., 0].imag == 0)
    assert np.allclose(r.E_s.sum(axis=1), r.E, rtol=1e-12)
    # a mode m != 0 against its definition, particle by particle
    y, e = np.array([0.3, 1.1, 4.9, 2.0]), np.array([0.5, 2.0, 1.5, 0.25])
    strip = np.array([0, 1, 0, 1])
    got = transverse_modes(strip, y, e, 5.0, 2, 3)
    k = 2 * np.pi * 3 / 5.0
    assert got[0, 3] == pytest.approx(0.5 * np.exp(1j * k * 0.3) + 1.5 * np.exp(1j * k * 4.9))
    assert got[1, 0] == pytest.approx(2.25)


def test_strip_energy_covariance_laws():
    """eq. stripcov: Poisson diagonal = eq. localcumulant; multinomial sum = N Var(e) of one
    particle of the mixture; fixed sum = the discrete eq. energymom (p = 2)."""
    from scipy import stats

    n, T, d = np.array([3.0, 5.0, 2.0]), np.array([1.0, 0.6, 0.3]), 2
    pois = theory.strip_energy_covariance(n, T, d, "poisson")
    assert np.allclose(np.diag(pois), theory.strip_energy_cumulant(2, n, T, d))
    assert np.allclose(pois - np.diag(np.diag(pois)), 0)
    N, p = n.sum(), n / n.sum()
    g = [stats.gamma(d / 2, scale=t) for t in T]
    e1 = sum(pi * gi.mean() for pi, gi in zip(p, g))
    e2 = sum(pi * gi.moment(2) for pi, gi in zip(p, g))
    multi = theory.strip_energy_covariance(n, T, d, "multinomial")
    assert multi.sum() == pytest.approx(N * (e2 - e1 * e1), rel=1e-12)
    assert np.all(multi[~np.eye(3, dtype=bool)] < 0)
    assert theory.strip_energy_covariance(n, T, d, "fixed").sum() == pytest.approx(
        np.sum(n * (d / 2) * T**2))
    K = np.array([[3.0, -1, -2], [-1, 5, -4], [-2, -4, 6]])
    assert np.allclose(theory.strip_energy_covariance(n, T, d, K) - np.diag(n * T**2),
                       np.outer(T, T) * K)
    for bad in (dict(occupation="grand"), dict(occupation=np.ones((2, 2))),
                dict(occupation="multinomial", N=-1.0)):
        with pytest.raises(ValueError):
            theory.strip_energy_covariance(n, T, d, **bad)
    with pytest.raises(ValueError):
        theory.strip_energy_covariance(n, -T, d)


def write_dump(path, pos, vel, H, L):
    """A LAMMPS ``dump custom`` text (gzip) of id type x y z vx vy vz, one frame per step."""
    with gzip.open(path, "wt") as f:
        for step, (p, v) in enumerate(zip(pos, vel)):
            f.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(p)}\n"
                    f"ITEM: BOX BOUNDS ff pp pp\n0 {H}\n0 {L}\n-0.5 0.5\n"
                    "ITEM: ATOMS id type x y z vx vy vz\n")
            f.writelines(f"{i + 1} 1 {a[0]!r} {a[1]!r} 0 {b[0]!r} {b[1]!r} 0\n"
                         for i, (a, b) in enumerate(zip(p.tolist(), v.tolist())))


@pytest.fixture
def vibrated_run(tmp_path, vibrated_summary):
    """A run directory (summary, one dump part, its H5MD copy) of 100 disks in the summary's
    80 x 80 box over 320 frames (20 of equilibration), and the arrays it holds."""
    from analysis.vibrated import ingest_h5md

    rng = np.random.default_rng(4)
    frames, n, H, L = 320, 100, 80.0, 80.0
    pos = np.zeros((frames, n, 3), dtype=np.float32)
    pos[:, :, 0] = rng.uniform(0, H, (frames, n))
    pos[:, :, 1] = rng.uniform(0, L, (frames, n))
    vel = maxwellian(rng, 1.0, (frames, n)).astype(np.float32)
    s = dict(vibrated_summary, kind="vibrated", params=dict(vibrated_summary["params"], N=n))
    s["derived"] = dict(s["derived"], equilibrate_steps=20, last_step=frames - 1)
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps(s))
    write_dump(run / "dump.lammpstrj.gz", pos, vel, H, L)
    ingest_h5md(run / "dump.lammpstrj.gz", run / "traj.h5md", {})
    layout = strips.nominal_layout(H, L, 20, 8)
    rows = [strips.reduce_particles(layout, p[:, 0], p[:, 1], v[:, 0], v[:, 1])
            for p, v in zip(pos.astype(float), vel.astype(float))]
    write_frames(run / "strips.dat", layout, rows, np.arange(frames))
    return run, pos, vel


def test_covariance_of_a_run_directory(vibrated_run):
    """The run's strips (its summary's), its production frames (its strips.dat)."""
    from workflow.rundir import runs_below

    run, pos, vel = vibrated_run
    [record], _ = runs_below(run)
    r = covariance_of_run(record, modes=2)
    S = len(record.summary.strips.x)
    assert r.n_frames == 300 and len(r.x) == S and r.dx == pytest.approx(80.0 / S)
    p, v = pos[20:].astype(float), vel[20:].astype(float)
    e = 0.5 * (v[..., 0] ** 2 + v[..., 1] ** 2)
    strip = np.clip((p[..., 0] / r.dx).astype(int), 0, S - 1)
    E_s = np.array([np.bincount(s, w, S) for s, w in zip(strip, e)])
    assert np.allclose(r.E_s, E_s, rtol=1e-5)
    assert r.var_E == pytest.approx(np.var(e.sum(axis=1)), rel=1e-5)
    row = covariance_row(r, record.summary)
    assert row["N"] == 100 and row["S"] == S and np.isfinite(row["var_over_ind_err"])
    json.dumps(row)  # JSON-ready


def test_covariance_table_reads_the_frames_once(vibrated_run, monkeypatch, capsys):
    """covariance_table keeps each run's row in its directory (covariance.json, only in a
    directory of ours: with run.json): a second table reads no frame and gives the same row;
    a changed summary, or a damaged file (named on stderr), computes it again."""
    import analysis.covariance as cov
    from workflow.rundir import MEMOS, runs_below, seal_summary, write_meta

    run, _, _ = vibrated_run
    calls = []
    cov.covariance_table(runs_below(run)[0])  # a summary alone is not ours: nothing written
    assert not (run / MEMOS["covariance"]).exists() and not (run / ".lock").exists()
    write_meta(run, {})  # ours now: a run.json, and a summary sealed with its data
    s = json.loads((run / "summary.json").read_text())
    (run / "summary.json").write_text(json.dumps(seal_summary(run, s)))
    real = cov.covariance_of_run
    monkeypatch.setattr(cov, "covariance_of_run",
                        lambda record, **kw: calls.append(record.name) or real(record, **kw))
    first, _ = cov.covariance_table(runs_below(run)[0])
    again, _ = cov.covariance_table(runs_below(run)[0])
    assert len(calls) == 1 and (run / MEMOS["covariance"]).exists()
    assert again == first and first[0]["N"] == 100
    s["derived"]["mean_free_path"] *= 2  # another summary: another row
    (run / "summary.json").write_text(json.dumps(seal_summary(run, s)))
    changed, _ = cov.covariance_table(runs_below(run)[0])
    assert len(calls) == 2 and changed[0]["mean_free_path"] == 2 * first[0]["mean_free_path"]
    (run / MEMOS["covariance"]).write_text("{not json")
    capsys.readouterr()
    cov.covariance_table(runs_below(run)[0])
    assert len(calls) == 3
    assert f"{run / MEMOS['covariance']} is not valid JSON" in capsys.readouterr().err
    memo = json.loads((run / MEMOS["covariance"]).read_text())
    memo["value"]["N"] = 7  # an edited value: its seal names it, and it is computed again
    (run / MEMOS["covariance"]).write_text(json.dumps(memo))
    assert cov.covariance_table(runs_below(run)[0])[0][0]["N"] == 100 and len(calls) == 4
    assert "covariance.json was changed after granfluct wrote it" in capsys.readouterr().err


def test_missing_frames_is_one_line_naming_them(vibrated_summary, tmp_path, capsys):
    """`granfluct figures` of a vibrated run without its frames (strips.dat): the summary's
    figures, then one error line naming the file (no traceback), exit 1."""
    from workflow.cli import main

    run = tmp_path / "run"
    run.mkdir()
    summary = dict(vibrated_summary, kind="vibrated")
    (run / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(DamagedFileError, match="strips.dat is missing"):
        covariance_of_run(RunRecord(name=str(run), summary=summary_from_dict(summary),
                                    frames=lambda: strips.summary_frames(run / "strips.dat",
                                                                         summary_from_dict(
                                                                             summary))))
    code = main(["figures", "--runs", str(run), "--out", str(tmp_path / "fig")])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 1 and "Traceback" not in err
    assert len(lines) == 1 and lines[0].startswith(f"granfluct: error: {run / 'strips.dat'} is "
                                                   "missing")
    assert (tmp_path / "fig" / "profiles.png").exists()
