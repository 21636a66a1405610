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
  // called before add_atoms with the same atoms (collective): the frame's scale, if any
  virtual void begin(const double *const *, const int *, int, int, MPI_Comm) {}
  virtual void add(double x, double y, double vx, double vy) = 0;
  // the atoms k < n with mask[k] & groupbit, positions x[k][0..1], velocities v[k][0..1]
  virtual void add_atoms(const double *const *x, const double *const *v, const int *mask,
                         int groupbit, int n) = 0;
  virtual void allreduce(MPI_Comm comm) = 0;
  virtual void values(double *out) const = 0;
};

// the loops over the atoms of a kind of sums Self (its add_one, inlined in them)
template <class Self> class StripSumsOf : public StripSumsBase {
 public:
  void add(double x, double y, double vx, double vy) override
  {
    static_cast<Self *>(this)->add_one(x, y, vx, vy);
  }
  void add_atoms(const double *const *x, const double *const *v, const int *mask, int groupbit,
                 int n) override
  {
    Self *self = static_cast<Self *>(this);
    for (int k = 0; k < n; k++)
      if (mask[k] & groupbit) self->add_one(x[k][0], x[k][1], v[k][0], v[k][1]);
  }
};

// the K terms of one atom in the order of a slot's sums: f(q, term), q = 0..K-1 (q = 0:
// the count; the modes by the angle-addition recurrence from sin and cos of k_1 y)
template <class F>
inline void strip_terms(const StripLayout &lay, double y, double vx, double vy, F &&f)
{
  const double vx2 = vx * vx, vy2 = vy * vy, e = 0.5 * (vx2 + vy2);
  f(0, 1.0);
  f(1, vx2);
  f(2, vy2);
  f(3, vx2 * vx2);
  f(4, vy2 * vy2);
  f(5, e * e);
  const int M = lay.modes;
  if (M == 0) return;
  const double k1 = 2.0 * M_PI / lay.L * (y - lay.ylo);
  const double c1 = std::cos(k1), s1 = std::sin(k1);
  double c = c1, sn = s1;
  for (int m = 0; m < M; m++) {
    f(StripLayout::BASE + m, e * c);
    f(StripLayout::BASE + M + m, e * sn);
    const double cn = c * c1 - sn * s1;
    sn = sn * c1 + c * s1;
    c = cn;
  }
}

// the occupation watch: atoms per cell of the layout's NX x NY grid (none without cells)
class CellWatch {
 public:
  explicit CellWatch(const StripLayout &lay) :
      lay_(lay), counts_(lay.cells() ? static_cast<size_t>(lay.nx) * lay.ny : 0, 0)
  {
  }
  void clear() { std::fill(counts_.begin(), counts_.end(), 0); }
  void add(double x, double y)
  {
    if (counts_.empty()) return;
    const int c = lay_.cell(x, y);
    if (c >= 0) counts_[c]++;
  }
  void allreduce(MPI_Comm comm)
  {
    if (!counts_.empty())
      MPI_Allreduce(MPI_IN_PLACE, counts_.data(), static_cast<int>(counts_.size()), MPI_INT,
                    MPI_SUM, comm);
  }
  // the largest count after the slots' sums (out[n]), if the layout watches cells
  void value(double *out, size_t n) const
  {
    if (!counts_.empty()) out[n] = *std::max_element(counts_.begin(), counts_.end());
  }

 private:
  StripLayout lay_;
  std::vector<int> counts_;
};

// Sum = ExactSum (the same numbers on any number of ranks) or DoubleSum (double precision:
// the last bits depend on the order of the atoms; ~10x cheaper, for an engine on one rank)
template <class Sum> class StripSums : public StripSumsOf<StripSums<Sum>> {
 public:
  explicit StripSums(const StripLayout &lay) :
      lay_(lay), sums_(static_cast<size_t>(lay.slots()) * lay.per_slot()), cells_(lay)
  {
  }

  const StripLayout &layout() const { return lay_; }

  void clear() override
  {
    for (auto &s : sums_) s = Sum();
    cells_.clear();
  }

  // one atom's terms
  void add_one(double x, double y, double vx, double vy)
  {
    const int slot = lay_.slot(x);
    if (!lay_.outside && (slot == 0 || slot == lay_.nbins + 1)) return;
    Sum *s = &sums_[static_cast<size_t>(slot) * lay_.per_slot()];
    strip_terms(lay_, y, vx, vy, [s](int q, double t) { s[q].add(t); });
    cells_.add(x, y);
  }

  void allreduce(MPI_Comm comm) override
  {
    allreduce_all(sums_, comm);
    cells_.allreduce(comm);
  }

  // the output vector (layout().size() values): each sum rounded once
  void values(double *out) const override
  {
    for (size_t k = 0; k < sums_.size(); k++) out[k] = value_of(sums_[k]);
    cells_.value(out, sums_.size());
  }

 private:
  StripLayout lay_;
  std::vector<Sum> sums_;
  CellWatch cells_;
};

// a 128-bit integer as four 32-bit limbs in int64 (the top one signed), and back: limbs of
// several ranks summed as int64 (no overflow below 2^31 ranks) are the limbs of the sum
inline void split_limbs(__int128 a, int64_t *limbs)
{
  for (int j = 0; j < 3; j++) {
    limbs[j] = static_cast<int64_t>(static_cast<uint64_t>(a) & 0xffffffffULL);
    a >>= 32;    // arithmetic: the sign stays in the top limb
  }
  limbs[3] = static_cast<int64_t>(a);
}

inline __int128 join_limbs(const int64_t *limbs)
{
  __int128 a = 0;
  for (int j = 3; j >= 0; j--) a = a * (static_cast<__int128>(1) << 32) + limbs[j];
  return a;
}

// The quantized sums: every term rounded to a multiple of a power of two, the quantum, and
// the multiples summed exactly as 128-bit integers (order- and partition-independent, one
// MPI call).  The quantum of a column is 2^-62 times the frame's bound of its terms (the
// largest |v|^2 over every rank's atoms, or its square, rounded up to a power of two; an
// MPI max), so that a term carries 62 bits and a sum is exact for up to 2^64 terms; the
// count's quantum is 1.  The result differs from the exact sum of the doubles by at most
// N quantum / 2 (relative to a sum of N terms: 2^-63 times the ratio of the largest term to
// the mean one), about 1 ns a term against the 3-6 ns of ExactSum: the frames of a
// multi-rank engine (fix dsmc).
class QuantizedStripSums : public StripSumsOf<QuantizedStripSums> {
 public:
  explicit QuantizedStripSums(const StripLayout &lay) :
      lay_(lay), acc_(static_cast<size_t>(lay.slots()) * lay.per_slot()), cells_(lay),
      scale_(lay.per_slot(), 1.0), quantum_(lay.per_slot(), 1.0)
  {
  }

  void clear() override
  {
    std::fill(acc_.begin(), acc_.end(), 0);
    cells_.clear();
  }

  void begin(const double *const *v, const int *mask, int groupbit, int n, MPI_Comm comm) override
  {
    double vmax2 = 0.0;
    for (int k = 0; k < n; k++)
      if (mask[k] & groupbit) vmax2 = std::max(vmax2, v[k][0] * v[k][0] + v[k][1] * v[k][1]);
    MPI_Allreduce(MPI_IN_PLACE, &vmax2, 1, MPI_DOUBLE, MPI_MAX, comm);
    finite_ = std::isfinite(vmax2);
    // bounds 2^b2 >= vmax^2 and 2^(2 b2) >= vmax^4 (e <= vmax^2/2, e^2 <= vmax^4/4)
    int b2 = 0;
    std::frexp(vmax2 > 0.0 && finite_ ? vmax2 : 1.0, &b2);
    for (int q = 1; q < lay_.per_slot(); q++) {
      const int bound = (q >= 3 && q <= 5) ? 2 * b2 : b2;    // vx^4, vy^4, e^2: 4th powers
      scale_[q] = std::ldexp(1.0, 62 - bound);
      quantum_[q] = std::ldexp(1.0, bound - 62);
    }
  }

  // one atom's terms
  void add_one(double x, double y, double vx, double vy)
  {
    const int slot = lay_.slot(x);
    if (!finite_ || (!lay_.outside && (slot == 0 || slot == lay_.nbins + 1))) return;
    __int128 *s = &acc_[static_cast<size_t>(slot) * lay_.per_slot()];
    const double *scale = scale_.data();
    strip_terms(lay_, y, vx, vy,
                [s, scale](int q, double t) { s[q] += std::llrint(t * scale[q]); });
    cells_.add(x, y);
  }

  // the 128-bit sums as four 32-bit limbs in int64 (summed without overflow), one MPI call
  void allreduce(MPI_Comm comm) override
  {
    int nranks = 1;
    MPI_Comm_size(comm, &nranks);
    if (nranks > 1) {
      std::vector<int64_t> limbs(4 * acc_.size());
      for (size_t i = 0; i < acc_.size(); i++) split_limbs(acc_[i], &limbs[4 * i]);
      MPI_Allreduce(MPI_IN_PLACE, limbs.data(), static_cast<int>(limbs.size()), MPI_INT64_T,
                    MPI_SUM, comm);
      for (size_t i = 0; i < acc_.size(); i++) acc_[i] = join_limbs(&limbs[4 * i]);
    }
    cells_.allreduce(comm);
  }

  void values(double *out) const override
  {
    const size_t K = quantum_.size();
    for (size_t k = 0; k < acc_.size(); k++)
      out[k] = finite_ ? static_cast<double>(acc_[k]) * quantum_[k % K] : std::nan("");
    cells_.value(out, acc_.size());
  }

 private:
  StripLayout lay_;
  std::vector<__int128> acc_;
  CellWatch cells_;
  std::vector<double> scale_, quantum_;    // per column of a slot (column 0, the count: 1)
  bool finite_ = true;                     // false: a velocity not finite (every sum NaN)
};

}    // namespace GranFluct

#endif
