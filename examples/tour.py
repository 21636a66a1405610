# %% [markdown]
# # A tour of granfluct
#
# Runs as a script (`.venv/bin/python examples/tour.py [DIR]`, figures written to DIR) and
# as a notebook (Jupyter or VS Code read the `# %%` cells).  It takes about a minute on one
# core: three small DSMC runs of the homogeneously driven gas (paper sec. III) and one of
# the gas between a thermal and an elastic wall (sec. II).  Runs are cached: running the
# tour again reuses them.  Units: lj, m = sigma = k_B = 1.

# %%
import sys
from pathlib import Path

import matplotlib
import numpy as np

if "ipykernel" not in sys.modules:
    matplotlib.use("Agg")  # a script writes PNG files; a notebook shows the figures inline
import matplotlib.pyplot as plt

import granfluct
from analysis import theory

OUT = Path(sys.argv[1] if len(sys.argv) > 1 and "ipykernel" not in sys.modules
           else "tour_runs")

# %% [markdown]
# ## The homogeneously driven gas: sigma_E^2 against alpha
#
# `granfluct.run` validates the parameters, runs LAMMPS with the DSMC fix (or reuses a
# finished run) and returns a `Run`.  Its `summary` is typed: values with errors and units.

# %%
alphas = [0.5, 0.7, 0.9]
runs = [granfluct.run("dsmc", out=OUT / f"gauss_{a}", N=100, alpha=a, thermostat="gaussian",
                      seed=1, production=3000) for a in alphas]
for r in runs:
    s = r.summary
    print(f"alpha = {r.params.alpha}: sigma_E^2 = {s.sigma_E2}, a2 = {s.a2}, "
          f"tau_int = {s.tau_int:.3g} samples")

# %% [markdown]
# The theory (Brey et al., docs/theory.md §H6) is for N -> infinity in the laboratory frame;
# the centre-of-mass frame of a finite system multiplies it by N/(N - 1) (§M3).

# %%
grid = np.linspace(0.3, 0.99, 100)
fig, ax = plt.subplots(figsize=(5, 3.5))
ax.plot(grid, theory.sigma_E2_brey(grid, 2) * theory.cm_frame_factor(100), "k-",
        label="theory (Gaussian thermostat), N = 100")
ax.errorbar(alphas, [r.summary.sigma_E2.value for r in runs],
            [r.summary.sigma_E2.error for r in runs], fmt="o", label="DSMC, N = 100")
ax.set(xlabel=r"$\alpha$", ylabel=r"$\sigma_E^2$")
ax.legend(frameon=False)
fig.tight_layout()
fig.savefig(OUT / "tour_sigma2.png", dpi=120)

# %% [markdown]
# The series behind a summary, as named numpy columns; `production` marks the rows the
# statistics use.

# %%
series = runs[-1].series()
E = series["E"][series.production]
print(series, f"<E> = {E.mean():.4g} from {E.size} samples")

# %% [markdown]
# ## The gas between a thermal wall and an elastic wall: a profile
#
# `open_run` reopens any run directory (here the run just made); `profiles()` gives the
# temperature across the gap, `strips()` the strip statistics.

# %%
granfluct.run("dsmc-vibrated", out=OUT / "vibrated", N=200, H=30, density=0.05, alpha=0.9,
              wall="thermal", seed=1, production=800, dump_every=4)
vib = granfluct.open_run(OUT / "vibrated")
prof, s = vib.profiles(), vib.summary
print(vib, f"T0 fitted = {s.fit.T0}, N_f/(N d) = "
      f"{s.measured_over_theory.N_f_over_Nd} (theory {s.theory.N_f_over_Nd:.3f})")
ell_m = s.theory.ell_m
fig, ax = plt.subplots(figsize=(5, 3.5))
ax.errorbar(prof.ell, prof.T, prof.T_err, fmt="o", ms=3, label="DSMC")
ell = np.linspace(0.0, ell_m, 100)
ax.plot(ell, theory.temperature_profile(ell, s.fit.T0.value, vib.params.alpha, ell_m, 2),
        "k-", label="theory, eq. (tempprofile), fitted T0")
ax.set(xlabel=r"$\ell$", ylabel="T")
ax.legend(frameon=False)
fig.tight_layout()
fig.savefig(OUT / "tour_profile.png", dpi=120)
print(f"figures in {OUT}")
