/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin, fix dsmc: the majorants of the relative speed
   |v_ij| of the candidate pairs of one cell (thinning is exact whenever the
   majorant bounds the current |v_ij| of every pair; ARCHITECTURE.md, "Key
   decisions", docs/methods.md "DSMC").

   - UniformBound: w = 2 f max|v| over the (up-to-date) speeds, candidates
     uniform among the n(n-1)/2 pairs (stochastic thermostat, f = 1.1; a
     cell of fewer than 64 atoms without thermostat, f = 1: exact).
   - SpeedClasses (no thermostat, Gaussian): class k holds the atoms with
     |v|^2 in (top2 2^-(k+1), top2 2^-k], the last class every slower atom,
     with the bound b_k = B_k unit >= sqrt(top2 2^-k), unit = sqrt(top2)
     2^-BITS and the integer B_k = ceil(2^(BITS - k/2)) (ClassTables), so
     that the weights count_k B_k and their prefix sums are exact integers;
     w_ij = b_i + b_j >= |v_i| + |v_j| >= |v_ij|.  A candidate is a lead atom
     drawn with probability b_i/W (W = sum_i b_i; its class by 15
     comparisons, no data-dependent branch) and a uniform partner: the pair
     has probability w_ij/((n-1) W), the candidate rate is (n-1) W times the
     pair rate per unit speed (dsmc_rate.h).
   Units: velocities; the bounds in units of unit (integers).  No LAMMPS
   header (tests/cpp/test_dsmc_parts.cpp).
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_DSMC_MAJORANT_H
#define GRANFLUCT_DSMC_MAJORANT_H

#include "dsmc_collision.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace GranFluct::DSMC {

constexpr int NCLASS = 16;    // speed classes: bounds top * 2^(-k/2), k = 0..15

// uniform pairs: majorant wmax = 2 factor sqrt(max(vmax2, vfloor2)) of |v_ij| and the
// candidate rate npairs_rate wmax, raised with the largest speed^2 vmax2
struct UniformBound {
  double vmax2, vfloor2, factor, npairs_rate, wmax, rate;
  GF_FORCE_INLINE UniformBound(double vmax2_, double vfloor2_, double factor_,
                               double npairs_rate_) :
      vmax2(vmax2_), vfloor2(vfloor2_), factor(factor_), npairs_rate(npairs_rate_)
  {
    set();
  }
  GF_FORCE_INLINE void set()
  {
    wmax = 2.0 * factor * std::sqrt(std::max(vmax2, vfloor2));
    rate = npairs_rate * wmax;
  }
  GF_FORCE_INLINE void raise(double s2)
  {
    if (s2 > vmax2) {
      vmax2 = s2;
      set();
    }
  }
};

// the bound of class k in units of sqrt(top2) 2^-BITS: the integer
//   B_k = ceil(2^(BITS - k/2)) >= 2^(BITS - k/2)
struct ClassTables {
  static constexpr int BITS = 20;
  uint64_t bound[NCLASS];
  double boundf[NCLASS];    // the same, as doubles
  ClassTables()
  {
    for (int k = 0; k < NCLASS; k++) {
      // B_k = ceil(sqrt(2^(2 BITS - k))) in integers
      const uint64_t sq = 1ULL << (2 * BITS - k);
      uint64_t b = (uint64_t) std::sqrt((double) sq);
      while (b * b < sq) ++b;
      while (b > 0 && (b - 1) * (b - 1) >= sq) --b;
      bound[k] = b;
      boundf[k] = (double) b;
    }
  }
};

inline const ClassTables &class_tables()
{
  static const ClassTables tables;
  return tables;
}

// speed classes of one cell: cls, pos = each atom's class and slot in it, members = the
// classes' member lists (n slots each), s2buf = speeds^2 for setup
template <int DIM> struct SpeedClasses {
  static constexpr int NC = NCLASS;
  const ClassTables &tab;
  const double *v;
  double *s2buf;
  int *cls, *pos, *members;
  const int n;
  double top2 = 0.0, unit = 0.0;    // unit = sqrt(top2) 2^-BITS, bounds b_k = B_k unit
  uint64_t top_bits = 0;            // the bits of top2
  int count[NC];
  uint64_t cum[NC];    // cum[m] = sum_{l <= m} count_l B_l <= n 2^20 (exact integers)

  GF_FORCE_INLINE SpeedClasses(const double *v_, double *s2buf_, int *cls_, int *pos_,
                               int *members_, int n_) :
      tab(class_tables()), v(v_), s2buf(s2buf_), cls(cls_), pos(pos_), members(members_), n(n_)
  {
  }

  // W / unit, W = sum_i b_i
  GF_FORCE_INLINE uint64_t weight() const { return cum[NC - 1]; }

  GF_FORCE_INLINE void sum_weights()
  {
    uint64_t c = 0;
    for (int m = 0; m < NC; m++) cum[m] = (c += (uint64_t) count[m] * tab.bound[m]);
  }

  // class of a speed^2: floor(log2(top2/s2)), exactly, from the exponents and mantissas
  // (x = m 2^E, 1 <= m < 2: log2(top2/s2) = E_t - E_s + log2(m_t/m_s), |log2(m_t/m_s)| < 1)
  GF_FORCE_INLINE int class_of(double s2) const
  {
    if (!(s2 > 0.0)) return NC - 1;
    uint64_t b;
    std::memcpy(&b, &s2, sizeof(b));
    const int e = (int) (top_bits >> 52) - (int) (b >> 52) -
        ((top_bits & 0xfffffffffffffULL) < (b & 0xfffffffffffffULL) ? 1 : 0);
    return std::min(NC - 1, std::max(0, e));
  }

  // setup: classes of the speeds^2 s2buf, top2 = 2 m2 (m2 = their maximum).  Called
  // once a step and at rebuilds, and not inlined: then cum stays an array in memory,
  // which lead() compares with directly (inlined, GCC 12 splits it into spilled scalars,
  // +7 % instructions per collision)
  __attribute__((noinline)) void setup(double m2)
  {
    top2 = 2.0 * m2;
    unit = std::ldexp(std::sqrt(top2), -ClassTables::BITS);
    std::memcpy(&top_bits, &top2, sizeof(top_bits));
    for (int k = 0; k < NC; k++) count[k] = 0;
    for (int i = 0; i < n; i++) {
      const int k = class_of(s2buf[i]);
      cls[i] = k;
      pos[i] = count[k];
      members[k * n + count[k]++] = i;
    }
    sum_weights();
  }

  // setup from the current speeds
  GF_FORCE_INLINE void rebuild()
  {
    double m2 = 0.0;
    for (int i = 0; i < n; i++) {
      s2buf[i] = speed2<DIM>(v, i);
      m2 = std::max(m2, s2buf[i]);
    }
    setup(m2);
  }

  // move atom i to the class of its new speed (also when it is the same one: no
  // branch); false if it left the top class; the caller updates the weights
  GF_FORCE_INLINE bool reclass(int i)
  {
    const double s2 = speed2<DIM>(v, i);
    if (s2 > top2) return false;
    const int k = class_of(s2), k0 = cls[i];
    const int last = members[k0 * n + --count[k0]];    // swap-remove from k0
    members[k0 * n + pos[i]] = last;
    pos[last] = pos[i];
    cls[i] = k;
    pos[i] = count[k];
    members[k * n + count[k]++] = i;
    return true;
  }

  // after a collision of i and j: reclass both, or set up again when one outgrew the top
  // class or dissipation (and, for the Gaussian thermostat, the internal time) has
  // shrunk so many speeds that 1/16 of the atoms sit in the lowest class
  GF_FORCE_INLINE void update(int i, int j)
  {
    if (!reclass(i) || !reclass(j) || 16 * count[NC - 1] > n)
      rebuild();
    else
      sum_weights();
  }

  // attempt, lead atom: class k with probability count_k B_k / W (u uniform in
  // [0, W) from the high half of ru falls in [cum[k-1], cum[k]), so class k is not
  // empty), then a member uniformly from the high half of r
  GF_FORCE_INLINE int lead(uint64_t ru, uint64_t r) const
  {
    const uint64_t u = ((ru >> 32) * (unsigned __int128) cum[NC - 1]) >> 32;
    int k = 0;
    for (int m = 0; m < NC - 1; m++) k += (u >= cum[m]);
    return members[k * n + scale32(r >> 32, (uint64_t) count[k])];
  }

  // test: accept the candidate (i, j) with probability |g|/w_ij, w_ij = b_i + b_j, from
  // the low half of ru
  GF_FORCE_INLINE bool test(uint64_t ru, int i, int j, double g2) const
  {
    const double w =
        GranFluct::to_unit32((uint32_t) ru) * unit * (tab.boundf[cls[i]] + tab.boundf[cls[j]]);
    return !(w * w >= g2);
  }
};

}    // namespace GranFluct::DSMC

#endif
