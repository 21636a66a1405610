/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin, fix dsmc: one candidate pair and its collision.

   The pieces of a DSMC collision, named as in SPARTA's collide_vss.cpp:
   attempt (the partner of a candidate), test (thinning), perform (the
   post-collisional velocities) and scatter (the random direction s).
   Eq. (coll) of the paper (docs/theory.md §M2): with g = v_i - v_j,
     v_i' = v_i - (1+alpha)/2 (g.s) s,   v_j' = v_j + (1+alpha)/2 (g.s) s,
   s drawn on the hemisphere g.s > 0 with density proportional to g.s (the
   collision kernel, §H3); the energy lost per unit mass is
   (1-alpha^2)/4 (g.s)^2 and the momentum is kept (to round-off).
   Units: velocities (packed DIM per atom), energies per unit mass
   (velocity^2).  No LAMMPS header (tests/cpp/test_dsmc_parts.cpp).
   Force-inlined, so that the kernels (dsmc_kernels.h) keep the generator,
   the tallies and the bounds in registers.
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_DSMC_COLLISION_H
#define GRANFLUCT_DSMC_COLLISION_H

#include "granfluct_random.h"

#include <cmath>
#include <cstdint>

#ifndef GF_FORCE_INLINE
#define GF_FORCE_INLINE inline __attribute__((always_inline))
#endif

namespace GranFluct::DSMC {

// |v_i|^2 in the packed velocities v[DIM*n]
template <int DIM> GF_FORCE_INLINE double speed2(const double *v, int i)
{
  double s2 = 0.0;
  for (int a = 0; a < DIM; a++) s2 += v[DIM * i + a] * v[DIM * i + a];
  return s2;
}

// g = v_i - v_j; returns g^2
template <int DIM>
GF_FORCE_INLINE double relative_velocity(const double *vi, const double *vj, double *g)
{
  double g2 = 0.0;
  for (int a = 0; a < DIM; a++) {
    g[a] = vi[a] - vj[a];
    g2 += g[a] * g[a];
  }
  return g2;
}

// floor(h m 2^-32) for h < 2^32: an index uniform in [0, m)
GF_FORCE_INLINE int scale32(uint64_t h, uint64_t m)
{
  return (int) ((h * m) >> 32);
}

// attempt, second atom: uniform among the n-1 atoms other than i, from the low half of r
GF_FORCE_INLINE int partner(uint64_t r, int n, int i)
{
  const int j = scale32(r & 0xffffffffULL, (uint64_t) (n - 1));
  return j + (j >= i);
}

// test of a uniform-pair candidate drawn with majorant wcand (w uniform in [0, wcand)):
// accepted with probability |g|/wcand; one above its majorant is accepted and counted
GF_FORCE_INLINE bool test_uniform(double w, double wcand, double g2, double &nviol)
{
  if (g2 > wcand * wcand) {
    nviol += 1.0;
    return true;
  }
  return !(w * w >= g2);
}

// scatter: the random part of the direction s of a collision.
// 2D: u[0] = sin of the angle (g, s), uniform in [-1, 1) (the cosine law in the plane).
// 3D: u uniform on the unit sphere (Marsaglia 1972): s = (g_hat + u)/|g_hat + u| has the
// cosine law
template <int DIM> GF_FORCE_INLINE void scatter(Xoshiro256pp &rng, double *u)
{
  if constexpr (DIM == 2) {
    u[0] = 2.0 * rng.uniform() - 1.0;
  } else {
    double a, b, q;
    do {
      a = 2.0 * rng.uniform() - 1.0;
      b = 2.0 * rng.uniform() - 1.0;
      q = a * a + b * b;
    } while (q >= 1.0);
    const double f = 2.0 * std::sqrt(1.0 - q);
    u[0] = a * f;
    u[1] = b * f;
    u[2] = 1.0 - 2.0 * q;
  }
}

// restitution alpha: half1pa = (1+alpha)/2, loss = (1-alpha^2)/4
struct Restitution {
  double half1pa, loss;
  explicit Restitution(double alpha) :
      half1pa(0.5 * (1.0 + alpha)), loss(0.25 * (1.0 - alpha * alpha)) {}
};

// perform, given the scatter u: post-collisional velocities of the pair i, j (g = v_i -
// v_j, g2 = g^2), dv = (1+alpha)/2 (g.s) s; returns the energy lost per unit mass,
// (1-alpha^2)/4 (g.s)^2
template <int DIM>
GF_FORCE_INLINE double collide_pair(const double *u, const Restitution &e, double *vi,
                                    double *vj, const double *g, double g2)
{
  double dv[DIM], gs2;
  if constexpr (DIM == 2) {
    const double sn = u[0];
    const double c2 = 1.0 - sn * sn;
    const double cs = std::sqrt(c2) * sn;
    dv[0] = e.half1pa * (c2 * g[0] - cs * g[1]);
    dv[1] = e.half1pa * (c2 * g[1] + cs * g[0]);
    gs2 = c2 * g2;
  } else {
    // (g.s) s = (g + |g| u)/2 and (g.s)^2 = (g^2 + |g| g.u)/2
    const double gn = std::sqrt(g2);
    double gu = 0.0;
    for (int k = 0; k < DIM; k++) {
      dv[k] = 0.5 * e.half1pa * (g[k] + gn * u[k]);
      gu += g[k] * u[k];
    }
    gs2 = 0.5 * (g2 + gn * gu);
  }
  for (int a = 0; a < DIM; a++) {
    vi[a] -= dv[a];
    vj[a] += dv[a];
  }
  return e.loss * gs2;
}

// perform: scatter, then the collision of the pair i, j
template <int DIM>
GF_FORCE_INLINE double perform_collision(Xoshiro256pp &rng, const Restitution &e, double *vi,
                                         double *vj, const double *g, double g2)
{
  double u[3];
  scatter<DIM>(rng, u);
  return collide_pair<DIM>(u, e, vi, vj, g, g2);
}

}    // namespace GranFluct::DSMC

#endif
