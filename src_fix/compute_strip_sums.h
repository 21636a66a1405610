/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin

   compute ID group-ID strip/sums xlo xhi S keyword value ...

     xlo, xhi = the range along x cut into S strips (distance units), xlo < xhi
     S = number of strips, 1 <= S <= 100000
     keyword = modes or cells
       modes value = M       transverse Fourier modes m = 1..M of each strip's
                             energy density along y (default 0), 0 <= M <= 64
       cells values = NX NY  also the most atoms in one cell of an NX x NY grid
                             of [xlo, xhi) x the box in y (default 0 0: none)
       sum value = exact | quantized | double
         exact  = exact sums (default): the same numbers bit for bit on any
                  number of MPI ranks (granfluct_exact_sum.h)
         quantized = every term rounded to a multiple of 2^-62 times the
                  frame's bound (|v|^2 max over the ranks, a power of two),
                  the multiples summed exactly: the same numbers on any rank
                  count too, within 2^-63 (max term / mean term) of the exact
                  sums, ~1 ns a term instead of 3-6 (fix dsmc's frames)
         double = double sums, the last bits depend on the partition; ~10x
                  cheaper (22 sums an atom with 8 modes), for fix edmd (one
                  rank by construction) and soft MD (not rank-reproducible)
       outside value = yes | no   sum the atoms outside [xlo, xhi] into slots 0
                             and S + 1 (default yes); no: leave those slots 0
                             (one narrow strip then costs ~1 ns an atom)

   Global vector of the per-strip sums of a 2D gas between walls (the layout
   of strip_sums.h): for each of S + 2 slots (slot 0: the atoms below xlo,
   slots 1..S the strips, slot S + 1 the atoms above xhi) K = 6 + 2M
   mass-free sums over its atoms: count, sum vx^2, sum vy^2, sum vx^4,
   sum vy^4, sum e^2 (e = |v|^2/2), then Re and Im of sum e exp(i k_m y),
   k_m = 2 pi m/L_y, m = 1..M; element k*K + q + 1 (1-based) is sum q of
   slot k.  With cells, a last element: the largest cell count.  Length
   (S + 2) K (+ 1).  The profiles, strip energies, their covariances and
   transverse spectra of analysis/strips.py are functions of these sums,
   so a frame of them replaces a dump of every atom (fix sample/series
   c_ID[*] writes them, ~(S + 2) K doubles a frame whatever N).

   With sum exact every sum is exact: the same numbers bit for bit on any
   number of MPI ranks.  Cost: one pass over the atoms, about (6 + 2M)
   additions each (exact: ~3 ns each; double: ~0.3 ns), and one MPI
   reduction of (S + 2) K sums (exact: 56 bytes each) and of the NX NY cell
   counts.  2D, units lj only; y periodic.
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(strip/sums,ComputeStripSums);
// clang-format on
#else

#ifndef GRANFLUCT_COMPUTE_STRIP_SUMS_H
#define GRANFLUCT_COMPUTE_STRIP_SUMS_H

#include "compute.h"

#include "strip_sums.h"

#include <memory>

namespace LAMMPS_NS {

class ComputeStripSums : public Compute {
 public:
  static constexpr int MAX_STRIPS = 100000;
  static constexpr int MAX_MODES = 64;
  static constexpr long MAX_CELLS = 100000000;
  ComputeStripSums(class LAMMPS *, int, char **);
  ~ComputeStripSums() override;
  void init() override;
  void compute_vector() override;

 private:
  GranFluct::StripLayout layout;
  enum Kind { EXACT, QUANTIZED, DOUBLE } kind;    // the sums (see the keyword sum)
  std::unique_ptr<GranFluct::StripSumsBase> sums;
};

}    // namespace LAMMPS_NS

#endif
#endif
