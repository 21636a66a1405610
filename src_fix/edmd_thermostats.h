/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: the thermostats of fix edmd's engine.

   Gaussian (anti-drag dv/dt = gamma (v - V)): the peculiar velocities grow
   as exp(gamma t) between collisions, so the flights are straight in the
   internal time tau = expm1(gamma t)/gamma; GaussianTime maps tau to the
   physical time and to the velocity scale, GaussianFrame keeps the
   centre-of-mass velocity V and the drift of the frame.
   White noise: NoiseKicks draws the kicks of one instant, the exact Wiener
   increment of tau_k: dv = sqrt(xi2 tau_k) g per component, g standard
   normal (Box-Muller from counter hashes of (key, tag, kick)), less the
   mean of the kicks (total momentum conserved).  Tested alone in
   tests/cpp/test_edmd_parts.cpp.
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_EDMD_THERMOSTATS_H
#define GRANFLUCT_EDMD_THERMOSTATS_H

#include "granfluct_random.h"

#include <cmath>
#include <cstdint>
#include <vector>

namespace LAMMPS_NS {
namespace EDMD {

// internal time tau of the Gaussian thermostat (gamma > 0, 1/time)
struct GaussianTime {
  double gamma;
  // physical time at internal time tau: log1p(gamma tau) / gamma
  double physical(double tau) const { return std::log1p(gamma * tau) / gamma; }
  // the velocity scale at internal time tau: exp(gamma t) = 1 + gamma tau
  double scale(double tau) const { return 1.0 + gamma * tau; }
};

// the centre-of-mass velocity V of the lab frame and the drift D of the frame since the
// engine's load (the engine moves the atoms in the centre-of-mass frame)
template <int DIM> struct GaussianFrame {
  double V[DIM], D[DIM];
  void reset()
  {
    for (int a = 0; a < DIM; a++) {
      V[a] = 0.0;
      D[a] = 0.0;
    }
  }
  // V of n lab velocities (n x DIM)
  void centre(const double *v, int n)
  {
    for (int k = 0; k < n; k++)
      for (int a = 0; a < DIM; a++) V[a] += v[DIM * k + a];
    for (int a = 0; a < DIM; a++) V[a] /= n;
  }
  // the end of a step of dt: the frame drifts with V, and the centre-of-mass velocity of
  // the internal velocities (round-off, amplified by the thermostat if left; mean: their
  // sum on input, their mean on output) goes into V
  void end_step(double *mean, int n, double dt)
  {
    for (int a = 0; a < DIM; a++) {
      mean[a] /= n;
      D[a] += V[a] * dt;
      V[a] += mean[a];
    }
  }
};

// the white-noise kicks of one instant: kick number counter of the n atoms labelled label
template <int DIM> struct NoiseKicks {
  // dv (n x DIM) = kick_sd g, and their mean (the caller subtracts it)
  static void draw(uint64_t key, const long *label, int n, uint64_t counter, double kick_sd,
                   std::vector<double> &dv, double *mean)
  {
    dv.resize((size_t) DIM * n);
    for (int a = 0; a < DIM; a++) mean[a] = 0.0;
    for (int k = 0; k < n; k++) {
      double g[4];
      for (int h = 0; h < (DIM + 1) / 2; h++) {
        const uint64_t r = GranFluct::counter_hash(key, (uint64_t) label[k], 2 * counter + h);
        const double u1 = 1.0 - GranFluct::to_unit32((uint32_t) r);    // (0, 1]
        const double u2 = GranFluct::to_unit32((uint32_t) (r >> 32));
        const double rho = std::sqrt(-2.0 * std::log(u1));
        g[2 * h] = rho * std::cos(2.0 * M_PI * u2);
        g[2 * h + 1] = rho * std::sin(2.0 * M_PI * u2);
      }
      for (int a = 0; a < DIM; a++) {
        dv[DIM * k + a] = kick_sd * g[a];
        mean[a] += dv[DIM * k + a];
      }
    }
    for (int a = 0; a < DIM; a++) mean[a] /= n;
  }
};

}    // namespace EDMD
}    // namespace LAMMPS_NS

#endif
