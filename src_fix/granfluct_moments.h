/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: the velocity moments of a group of atoms, the
   arithmetic of compute peculiar/moments, shared with fix dsmc (which
   samples them at its sub-steps, fix_dsmc.h).

   Atoms is an accessor of the atoms, in their order:
     int size()                 number of slots
     bool in(int k)             slot k belongs to the group
     double mass(int k)         its mass
     const double *v(int k)     its velocity (DIM components)
   Sum is an accumulator with add(double): ExactSum (granfluct_exact_sum.h,
   rank-independent) or DoubleSum (the sum in the order of the atoms).

   With c = v - vcm (DIM components), moment_sums adds, atom by atom,
     s[0] = sum m |c|^2, s[1 + a] = sum m c_a^2, s[1 + DIM + a] = sum c_a^4,
     s[2 DIM + 1] = sum |c|^2, s[2 DIM + 2] = sum |c|^4
   and double_moments turns double sums into the 9 moments of the compute
   (E, E_x, E_y, E_z, sum|c|^2, sum|c|^4, sum c_x^4, sum c_y^4, sum c_z^4),
   E = E_x + E_y + E_z.
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_MOMENTS_H
#define GRANFLUCT_MOMENTS_H

namespace GranFluct {

constexpr int NMOMENTS = 9;

// the accumulator of sum double: a plain double sum (ExactSum has the same add)
struct DoubleSum {
  double s = 0.0;
  void add(double x) { s += x; }
};

// p[a] = sum m v_a over the group's atoms
template <int DIM, class Sum, class Atoms> inline void momentum_sums(const Atoms &atoms, Sum *p)
{
  const int n = atoms.size();
  for (int k = 0; k < n; k++)
    if (atoms.in(k)) {
      const double m = atoms.mass(k);
      const double *v = atoms.v(k);
      for (int a = 0; a < DIM; a++) p[a].add(m * v[a]);
    }
}

// the 2 DIM + 3 sums of the header, c = v - vcm; with ALL = false only the DIM sums
// s[1 + a] = sum m c_a^2 (the energies; the others are left as they are)
template <int DIM, class Sum, class Atoms, bool ALL = true>
inline void moment_sums(const Atoms &atoms, const double *vcm, Sum *s)
{
  const int n = atoms.size();
  for (int k = 0; k < n; k++) {
    if (!atoms.in(k)) continue;
    const double m = atoms.mass(k);
    const double *v = atoms.v(k);
    double c2 = 0.0;
    for (int a = 0; a < DIM; a++) {
      const double c = v[a] - vcm[a];
      const double ca2 = c * c;
      c2 += ca2;
      s[1 + a].add(m * ca2);
      if (ALL) s[1 + DIM + a].add(ca2 * ca2);
    }
    if (ALL) {
      s[0].add(m * c2);
      s[2 * DIM + 1].add(c2);
      s[2 * DIM + 2].add(c2 * c2);
    }
  }
}

// the 9 moments (this rank's, before an MPI sum) of double sums s
template <int DIM> inline void double_moments(const DoubleSum *s, double *out)
{
  for (int k = 0; k < NMOMENTS; k++) out[k] = 0.0;
  for (int a = 0; a < DIM; a++) {
    out[1 + a] = 0.5 * s[1 + a].s;
    out[6 + a] = s[1 + DIM + a].s;
  }
  out[0] = out[1] + out[2] + out[3];
  out[4] = s[2 * DIM + 1].s;
  out[5] = s[2 * DIM + 2].s;
}

}    // namespace GranFluct

#endif
