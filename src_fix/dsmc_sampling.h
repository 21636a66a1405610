/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin, fix dsmc: the moments of the peculiar
   velocities that the homogeneous gas samples (fix dsmc vector 6-8:
   E = sum m |c|^2/2, sum |c|^2, sum |c|^4, c = v - V, V the centre-of-mass
   velocity; docs/theory.md §M3: energies in the centre-of-mass frame).

   - peculiar_moments: the arithmetic of compute peculiar/moments frame com
     sum double (granfluct_moments.h: the same doubles in the same order),
     of the packed velocities during a step (PackedAtoms) or of atom->v
     (GroupAtoms);
   - scaled_moments: at a sample inside a Gaussian step (samples M) the
     peculiar velocities are c = scale (v - V), v the internal velocities,
     V the frame's centre (the centre-of-mass velocity of the step's start,
     which the collisions keep to round-off), scale = 1 + gamma tau_m
     (dsmc_thermostat.h): one pass of the internal velocities, the physical
     ones never formed.
   Units: velocities, energies (mass m per atom).  No LAMMPS header (the
   LAMMPS side is dsmc_sampling.cpp; tests/cpp/test_dsmc_parts.cpp).
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_DSMC_SAMPLING_H
#define GRANFLUCT_DSMC_SAMPLING_H

#include "granfluct_moments.h"

namespace GranFluct::DSMC {

// the accessors of granfluct_moments.h: velocities packed DIM per atom, all in the group
template <int DIM> struct PackedAtoms {
  const double *vel;
  int n;
  double m;
  int size() const { return n; }
  bool in(int) const { return true; }
  double mass(int) const { return m; }
  const double *v(int k) const { return vel + DIM * k; }
};

// LAMMPS's per-atom velocities (3 per atom), the atoms of the group
struct GroupAtoms {
  const double *vel;
  const int *mask;
  int n, groupbit;
  double m;
  int size() const { return n; }
  bool in(int k) const { return mask[k] & groupbit; }
  double mass(int) const { return m; }
  const double *v(int k) const { return vel + 3 * k; }
};

// out = E, sum|c|^2, sum|c|^4 of the atoms, V = sum m v / mass_total
template <int DIM, class Atoms>
inline void peculiar_moments(const Atoms &atoms, double mass_total, double *out)
{
  DoubleSum p[DIM], sums[2 * DIM + 3];
  double vcm[3] = {0.0, 0.0, 0.0}, m[NMOMENTS];
  momentum_sums<DIM>(atoms, p);
  for (int a = 0; a < DIM; a++) vcm[a] = p[a].s / mass_total;
  moment_sums<DIM>(atoms, vcm, sums);
  double_moments<DIM>(sums, m);
  out[0] = m[0];
  out[1] = m[4];
  out[2] = m[5];
}

// out = E, sum|c|^2, sum|c|^4 of c = scale (v - V), v[DIM*n] packed, mass per atom
template <int DIM>
inline void scaled_moments(const double *v, int n, const double *V, double scale, double mass,
                           double *out)
{
  double s2 = 0.0, s4 = 0.0;
  for (int k = 0; k < n; k++) {
    double c2 = 0.0;
    for (int a = 0; a < DIM; a++) {
      const double c = v[DIM * k + a] - V[a];
      c2 += c * c;
    }
    s2 += c2;
    s4 += c2 * c2;
  }
  const double f2 = scale * scale;
  out[0] = 0.5 * mass * f2 * s2;
  out[1] = f2 * s2;
  out[2] = f2 * f2 * s4;
}

}    // namespace GranFluct::DSMC

#endif
