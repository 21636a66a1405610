/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin

   compute ID group-ID peculiar/moments keyword value ...

     keyword = frame | sum | moments
       frame value = com | lab
         com = velocities relative to the group's centre-of-mass velocity V
               (default; the homogeneous gases conserve momentum)
         lab = velocities as they are (walls: momentum is not conserved)
       sum value = exact | double
         exact  = exact sums of the atoms' terms (default): the same numbers
                  bit for bit on any number of MPI ranks
         double = each rank's sums in double precision, then an MPI sum of
                  doubles, whose last bits depend on the partition (on one
                  rank: the sums in the order of the atoms); about 10x
                  cheaper, for a system that runs on one rank by construction
                  (fix dsmc density, fix edmd) and is sampled every step
       moments value = all | second
         all    = the 9 sums below (default)
         second = the energies 1-4 only (one sum a component, 3x cheaper in
                  2D); elements 5-9 are NaN, and E is E_x + E_y + E_z of
                  the rounded components (not one exact sum rounded once)

   Global vector of 9 sums over the group's atoms of the velocity
   c = v - V (frame com) or c = v (frame lab):
     1 = E   = sum m |c|^2 / 2     kinetic energy (energy units)
     2 = E_x = sum m c_x^2 / 2, 3 = E_y, 4 = E_z
     5 = sum |c|^2, 6 = sum |c|^4  (for a2 = d/(d+2) N sum|c|^4/(sum|c|^2)^2 - 1)
     7 = sum c_x^4, 8 = sum c_y^4, 9 = sum c_z^4  (per-component kurtosis)
   Moments 5-9 carry no mass (velocity units).  Two passes over the atoms
   (one for frame lab) and as many MPI reductions, so a time series can be
   sampled often at O(N) cost.  With sum exact every sum (and V, and the
   group's mass) is an exact sum of the atoms' terms (granfluct_exact_sum.h)
   rounded once: the same atoms give the same numbers bit for bit on any
   number of MPI ranks (E is then the rounded sum, E_x + E_y + E_z to
   round-off).  Units lj only.
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(peculiar/moments,ComputePeculiarMoments);
// clang-format on
#else

#ifndef GRANFLUCT_COMPUTE_PECULIAR_MOMENTS_H
#define GRANFLUCT_COMPUTE_PECULIAR_MOMENTS_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputePeculiarMoments : public Compute {
 public:
  static constexpr int NMOMENTS = 9;
  ComputePeculiarMoments(class LAMMPS *, int, char **);
  ~ComputePeculiarMoments() override;
  void init() override;
  void compute_vector() override;

 private:
  int com;             // 1 = subtract the centre-of-mass velocity
  int exact;           // 1 = exact sums (rank-independent), 0 = double sums
  int all;             // 1 = the 9 moments, 0 = the energies 1-4 only
  double masstotal;    // group mass, set in init()
  template <int DIM, int RMASS, bool ALL = true> void moments();
};

}    // namespace LAMMPS_NS

#endif
#endif
