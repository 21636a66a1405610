/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin, fix dsmc: the two thermostats of the
   homogeneous gas, applied exactly between collisions (docs/theory.md §H1).

   - White noise (stochastic xi2): each atom's pending Wiener increment
     N(0, xi2 (t - t_i)) per component, applied lazily when the atom is
     next a candidate (kick) and at the end of the step; then the mean kick
     is removed (remove_mean_kick: momentum-conserving kicks, equal in law
     to independent kicks measured in the centre-of-mass frame, §M3).
   - Gaussian (gamma): the global scale exp(gamma t) of the peculiar
     velocities; the collisions happen in the internal time
     tau = (exp(gamma t) - 1)/gamma (internal_time), in which the rate is
     constant, at the velocity scale 1 + gamma tau = exp(gamma t)
     (gaussian_scale); the step's end scales v = V + (v - V) exp(gamma dt)
     (scale_about).  GaussianClock: the step's internal time and growth,
     and the internal times of the samples inside a step (samples M).
   Units: velocities, times, xi2 in velocity^2/time, gamma in 1/time.  No
   LAMMPS header (tests/cpp/test_dsmc_parts.cpp).
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_DSMC_THERMOSTAT_H
#define GRANFLUCT_DSMC_THERMOSTAT_H

#include "dsmc_collision.h"

#include <cmath>
#include <limits>
#include <vector>

namespace GranFluct::DSMC {

enum Thermostat { NONE = 0, STOCHASTIC = 1, GAUSSIAN = 2 };

constexpr double INF_TIME = std::numeric_limits<double>::infinity();

// stochastic thermostat: apply the pending Wiener increment N(0, xi2 (tk - tl_i)) of
// atom i up to time tk; returns its new speed^2
template <int DIM>
GF_FORCE_INLINE double kick(Xoshiro256pp &rng, double xi2, double *v, double *tl, int i,
                            double tk)
{
  const double amp = std::sqrt(xi2 * (tk - tl[i]));
  double *vi = v + DIM * i;
  double s2 = 0.0;
  for (int a = 0; a < DIM; a++) {
    vi[a] += amp * rng.normal();
    s2 += vi[a] * vi[a];
  }
  tl[i] = tk;
  return s2;
}

// stochastic thermostat, end of a step: the mean kick (the mean of v[DIM*n] less V, the
// mean at the step's start) removed from every atom; returns sum |v - V|^2 / 2 after it
template <int DIM> GF_FORCE_INLINE double remove_mean_kick(double *v, int n, const double *V)
{
  double shift[DIM] = {0.0};
  for (int i = 0; i < n; i++)
    for (int a = 0; a < DIM; a++) shift[a] += v[DIM * i + a];
  for (int a = 0; a < DIM; a++) shift[a] = shift[a] / n - V[a];    // the mean kick
  double eu1 = 0.0;
  for (int i = 0; i < n; i++) {
    double c2 = 0.0;
    for (int a = 0; a < DIM; a++) {
      v[DIM * i + a] -= shift[a];
      const double c = v[DIM * i + a] - V[a];
      c2 += c * c;
    }
    eu1 += 0.5 * c2;
  }
  return eu1;
}

// Gaussian thermostat: the internal time of time t, (exp(gamma t) - 1)/gamma
inline double internal_time(double gamma, double t)
{
  return std::expm1(gamma * t) / gamma;
}

// the velocity scale exp(gamma t) = 1 + gamma tau at internal time tau
GF_FORCE_INLINE double gaussian_scale(double gamma, double tau)
{
  return 1.0 + gamma * tau;
}

// Gaussian thermostat, end of a step: v[DIM*n] <- V + (v - V) growth
template <int DIM> inline void scale_about(double *v, int n, const double *V, double growth)
{
  for (int i = 0; i < n; i++)
    for (int a = 0; a < DIM; a++) v[DIM * i + a] = V[a] + (v[DIM * i + a] - V[a]) * growth;
}

// the clock of a DSMC step of length dt: the time the candidates are drawn in
// (step_time: dt, or the internal time for the Gaussian thermostat), the Gaussian
// scale of the step's end (growth) and the internal times of the samples 1..M-1
// inside the step (at dt m/M; then inf; samples M, Gaussian only)
struct GaussianClock {
  double step_time = 0.0;
  double growth = 1.0;
  std::vector<double> sample_tau;
  void set(bool gaussian, double gamma, double dt, int nsamp)
  {
    if (gaussian) {
      growth = std::exp(gamma * dt);
      step_time = internal_time(gamma, dt);
      sample_tau.assign(nsamp, INF_TIME);
      for (int m = 1; m < nsamp; m++) sample_tau[m - 1] = internal_time(gamma, dt * m / nsamp);
    } else {
      growth = 1.0;
      step_time = dt;
    }
  }
};

}    // namespace GranFluct::DSMC

#endif
