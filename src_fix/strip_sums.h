/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: the per-strip sums of a 2D gas between walls,
   without LAMMPS (the kernel of compute strip/sums; tests/cpp tests it).

   The gas between x = xlo and x = xhi is cut into S strips of width
   dx = (xhi - xlo)/S along x; an atom at x belongs to strip
   floor((x - xlo)/dx) (x = xhi: the last), an atom below xlo to the slot
   BELOW = 0 and one above xhi to the slot ABOVE = S + 1 (strip s is slot
   s + 1).  For every slot, K = 6 + 2M sums over its atoms, mass-free
   (granfluct's disks have m = 1):

     0 count   1 sum vx^2   2 sum vy^2   3 sum vx^4   4 sum vy^4
     5 sum e^2, e = (vx^2 + vy^2)/2
     6 .. 5+M      Re sum e exp(i k_m y),  k_m = 2 pi m/L, m = 1..M
     6+M .. 5+2M   Im sum e exp(i k_m y)    (y from the box's lower y)

   and, with cells NX x NY > 0, the most atoms in one cell of the NX x NY
   grid of [xlo, xhi) x [ylo, ylo + L) (atoms outside in x not counted).
   With outside = false the slots BELOW and ABOVE stay 0 (the atoms outside
   are skipped after their slot test: a narrow strip costs ~1 ns an atom).

   StripSums<ExactSum>: every sum is an exact sum (granfluct_exact_sum.h)
   of the atoms' own terms, reduced over the MPI ranks as integers (one MPI
   call): the same atoms give the same numbers bit for bit on any number of
   ranks.  StripSums<DoubleSum>: sums in double precision (the last bits
   depend on the order of the atoms), ~10x cheaper, for an engine on one
   rank (fix edmd) or one that is not reproducible across rank counts.  The modes take
   sin/cos of k_1 y once per atom and the higher m by the angle-addition
   recurrence (relative error ~m 1e-16).
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_STRIP_SUMS_H
#define GRANFLUCT_STRIP_SUMS_H

#include "granfluct_exact_sum.h"
#include "granfluct_moments.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace GranFluct {

struct StripLayout {
  double xlo = 0.0, xhi = 1.0;    // the strips' range along x
  double ylo = 0.0, L = 1.0;      // the periodic direction: origin and period
  int nbins = 1;                  // S >= 1
  int modes = 0;                  // M >= 0
  int nx = 0, ny = 0;             // cells of the occupation watch (0: none)
  bool outside = true;            // false: the atoms outside [xlo, xhi] are not summed

  static constexpr int BASE = 6;                      // sums before the modes
  int per_slot() const { return BASE + 2 * modes; }    // K
  int slots() const { return nbins + 2; }
  bool cells() const { return nx > 0 && ny > 0; }
  // the length of the output vector: the slots' sums, then the largest cell count
  int size() const { return slots() * per_slot() + (cells() ? 1 : 0); }
  int slot(double x) const
  {
    if (x < xlo) return 0;
    if (x > xhi) return nbins + 1;
    const int s = static_cast<int>((x - xlo) * (nbins / (xhi - xlo)));
    return 1 + std::min(std::max(s, 0), nbins - 1);
  }
  int cell(double x, double y) const    // -1: outside [xlo, xhi) in x
  {
    if (!(x >= xlo && x < xhi)) return -1;
    const int ix = std::min(static_cast<int>((x - xlo) * (nx / (xhi - xlo))), nx - 1);
    double u = std::fmod(y - ylo, L);
    if (u < 0.0) u += L;
    const int iy = std::min(static_cast<int>(u * (ny / L)), ny - 1);
    return ix * ny + iy;
  }
};

// the value of one accumulated sum, for each kind of sum
inline double value_of(const ExactSum &s) { return s.value(); }
inline double value_of(const DoubleSum &s) { return s.s; }

// the sums of every rank, summed (every rank gets the totals), in one MPI call
inline void allreduce_all(std::vector<ExactSum> &sums, MPI_Comm comm)
{
  int nranks = 1;
  MPI_Comm_size(comm, &nranks);
  if (nranks == 1) return;
  constexpr int W = ExactSum::NWORD;
  std::vector<int64_t> buf(sums.size() * W);
  for (size_t i = 0; i < sums.size(); i++) sums[i].pack(buf.data() + W * i);
  MPI_Allreduce(MPI_IN_PLACE, buf.data(), static_cast<int>(buf.size()), MPI_INT64_T, MPI_SUM,
                comm);
  for (size_t i = 0; i < sums.size(); i++) sums[i].unpack(buf.data() + W * i);
}

inline void allreduce_all(std::vector<DoubleSum> &sums, MPI_Comm comm)
{
  int nranks = 1;
  MPI_Comm_size(comm, &nranks);
  if (nranks == 1) return;
  std::vector<double> buf(sums.size());
  for (size_t i = 0; i < sums.size(); i++) buf[i] = sums[i].s;
  MPI_Allreduce(MPI_IN_PLACE, buf.data(), static_cast<int>(buf.size()), MPI_DOUBLE, MPI_SUM,
                comm);
  for (size_t i = 0; i < sums.size(); i++) sums[i].s = buf[i];
}

// the interface of the compute: one frame's sums, whatever the kind of sum
class StripSumsBase {
 public:
  virtual ~StripSumsBase() = default;
  virtual void clear() = 0;
  virtual void add(double x, double y, double vx, double vy) = 0;
  // the atoms k < n with mask[k] & groupbit, positions x[k][0..1], velocities v[k][0..1]
  virtual void add_atoms(const double *const *x, const double *const *v, const int *mask,
                         int groupbit, int n) = 0;
  virtual void allreduce(MPI_Comm comm) = 0;
  virtual void values(double *out) const = 0;
};

// Sum = ExactSum (the same numbers on any number of ranks) or DoubleSum (double precision:
// the last bits depend on the order of the atoms; ~10x cheaper, for an engine on one rank)
template <class Sum> class StripSums : public StripSumsBase {
 public:
  explicit StripSums(const StripLayout &lay) :
      lay_(lay), sums_(static_cast<size_t>(lay.slots()) * lay.per_slot()),
      counts_(lay.cells() ? static_cast<size_t>(lay.nx) * lay.ny : 0, 0)
  {
  }

  const StripLayout &layout() const { return lay_; }

  void clear() override
  {
    for (auto &s : sums_) s = Sum();
    std::fill(counts_.begin(), counts_.end(), 0);
  }

  // one atom's terms
  void add(double x, double y, double vx, double vy) override
  {
    const int K = lay_.per_slot(), M = lay_.modes;
    const int slot = lay_.slot(x);
    if (!lay_.outside && (slot == 0 || slot == lay_.nbins + 1)) return;
    Sum *s = &sums_[static_cast<size_t>(slot) * K];
    const double vx2 = vx * vx, vy2 = vy * vy, e = 0.5 * (vx2 + vy2);
    s[0].add(1.0);
    s[1].add(vx2);
    s[2].add(vy2);
    s[3].add(vx2 * vx2);
    s[4].add(vy2 * vy2);
    s[5].add(e * e);
    if (M > 0) add_modes(s + StripLayout::BASE, y, e);
    if (!counts_.empty()) {
      const int c = lay_.cell(x, y);
      if (c >= 0) counts_[c]++;
    }
  }

  void add_atoms(const double *const *x, const double *const *v, const int *mask, int groupbit,
                 int n) override
  {
    for (int k = 0; k < n; k++)
      if (mask[k] & groupbit) add(x[k][0], x[k][1], v[k][0], v[k][1]);
  }

  void allreduce(MPI_Comm comm) override
  {
    allreduce_all(sums_, comm);
    if (!counts_.empty())
      MPI_Allreduce(MPI_IN_PLACE, counts_.data(), static_cast<int>(counts_.size()), MPI_INT,
                    MPI_SUM, comm);
  }

  // the output vector (layout().size() values): each sum rounded once
  void values(double *out) const override
  {
    for (size_t k = 0; k < sums_.size(); k++) out[k] = value_of(sums_[k]);
    if (!counts_.empty())
      out[sums_.size()] = *std::max_element(counts_.begin(), counts_.end());
  }

 private:
  void add_modes(Sum *s, double y, double e)
  {
    const int M = lay_.modes;
    const double k1 = 2.0 * M_PI / lay_.L * (y - lay_.ylo);
    const double c1 = std::cos(k1), s1 = std::sin(k1);
    double c = c1, sn = s1;
    for (int m = 0; m < M; m++) {
      s[m].add(e * c);
      s[M + m].add(e * sn);
      const double cn = c * c1 - sn * s1;
      sn = sn * c1 + c * s1;
      c = cn;
    }
  }

  StripLayout lay_;
  std::vector<Sum> sums_;
  std::vector<int> counts_;
};

}    // namespace GranFluct

#endif
