/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: the laws of the driving wall, shared by
   fix wall/vibrating (time-stepped MD and DSMC) and fix edmd (event-driven)

   Normal coordinates: z = side x, with side = +1 for a wall at the low x face
   (the gas at larger x) and -1 at the high face; the wall's normal position is
   z_w(t) = side x0 + A sin(omega t) (sine; A = 0 for the others), a point of
   the atom of radius r touches it when the gap
     g = z - r - z_w(t)
   vanishes.  Laws at an impact (v_n = side v_x, u = the wall's normal velocity):
     sine, sawtooth:  v_n' = (1 + alpha_w) u - alpha_w v_n   (sawtooth: u = V);
     thermal:         a fresh velocity from the flux-weighted Maxwellian at T0,
                      v_n' = s sqrt(-2 ln u1), tangential components normal with
                      variance s^2, s = sqrt(T0/m).
   All in units lj; every function is pure (no state), so that both fixes
   apply the same law to the same numbers.
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_WALL_LAWS_H
#define GRANFLUCT_WALL_LAWS_H

#include "granfluct_random.h"

#include <cmath>
#include <cstdint>
#include <limits>

namespace GranFluct {
namespace Wall {

// outgoing normal velocity at a wall of normal velocity u (sine, sawtooth)
inline double reflect(double vn, double u, double alpha_w)
{
  return (1.0 + alpha_w) * u - alpha_w * vn;
}

// the thermal wall's outgoing velocity v[0..dim) (v[0] along x) from two keyed 64-bit
// words (three uniforms: the high half of h1 is spare); s = sqrt(T0/m)
inline void thermal_velocity(uint64_t h0, uint64_t h1, double s, int dim, int side, double *v)
{
  const double u1 = 1.0 - to_unit32((uint32_t) h0);    // (0, 1]
  const double u3 = 1.0 - to_unit32((uint32_t) h1);
  const double u4 = to_unit32((uint32_t) (h0 >> 32));
  v[0] = side * s * std::sqrt(-2.0 * std::log(u1));    // flux-weighted: v exp(-v^2/2T)
  const double rho = s * std::sqrt(-2.0 * std::log(u3));
  v[1] = rho * std::cos(2.0 * M_PI * u4);
  if (dim == 3) v[2] = rho * std::sin(2.0 * M_PI * u4);
}

/* ----------------------------------------------------------------------
   first contact with the sine wall: the gap along a straight path,
     g(s) = c + vn s - A sin(phi + omega s),   s >= 0,
   with c = the gap at s = 0 plus A sin(phi) (i.e. c = z - r - side x0),
   phi = omega t (the wall's phase now).  Returns the first s in [0, horizon]
   at which the atom touches the wall while approaching it, or +inf.
   g is monotone between the zeros of g'(s) = vn - A omega cos(phi + omega s),
   known in closed form; the pieces are taken in order, and on a decreasing
   piece [s_a, s_b]:
     g(s_a) <= 0  -> s_a (in contact, or behind by round-off, and approaching:
                     collide now; an overlap never grows);
     g(s_b) <= 0  -> the single root inside, bracketed (Newton steps kept
                     inside the bracket, bisection otherwise) to the last bit;
                     the returned time is the bracket's end with g > 0 (or the
                     exact zero), never behind the wall;
   increasing pieces hold no approaching contact.  So no impact is missed and
   none is invented, whatever the number of oscillations in the horizon.
------------------------------------------------------------------------- */

inline double sine_gap(double c, double vn, double A, double omega, double phi, double s)
{
  return c + vn * s - A * std::sin(phi + omega * s);
}

inline double sine_root(double c, double vn, double A, double omega, double phi, double lo,
                        double hi)
{
  // invariant: g(lo) > 0 >= g(hi), g decreasing on [lo, hi]
  double s = lo;
  for (int it = 0; it < 200; it++) {
    const double g = sine_gap(c, vn, A, omega, phi, s);
    if (g == 0.0) return s;
    if (g > 0.0)
      lo = s;
    else
      hi = s;
    if (!(hi - lo > 4.0 * std::numeric_limits<double>::epsilon() * std::fabs(hi))) break;
    const double dg = vn - A * omega * std::cos(phi + omega * s);
    double next = (dg < 0.0) ? s - g / dg : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (next == s) break;
    s = next;
  }
  return lo;
}

inline double sine_first_contact(double c, double vn, double A, double omega, double phi,
                                 double horizon)
{
  constexpr double INF = std::numeric_limits<double>::infinity();
  const double aw = A * omega;
  auto gap = [&](double s) { return sine_gap(c, vn, A, omega, phi, s); };
  // on [sa, sb], monotone, decreasing if dec
  auto piece = [&](double sa, double sb, bool dec, double &out) {
    if (!(sb > sa) || !dec) return false;
    const double ga = gap(sa);
    if (ga <= 0.0) {
      out = sa;
      return true;
    }
    if (gap(sb) > 0.0) return false;
    out = sine_root(c, vn, A, omega, phi, sa, sb);
    return true;
  };
  // between two critical phases, the sign of g' is that at the middle
  auto decreasing_on = [&](double sa, double sb) {
    return vn - aw * std::cos(phi + omega * 0.5 * (sa + sb)) < 0.0;
  };
  double out = INF;
  if (!(aw > std::fabs(vn)))    // monotone everywhere (g' has the sign of vn, or vanishes)
    return piece(0.0, horizon, vn < 0.0, out) ? out : INF;
  // the critical phases theta = +-theta_c + 2 pi k, theta_c = acos(vn / (A omega))
  const double thc = std::acos(vn / aw);
  const double twopi = 2.0 * M_PI;
  const double th_end = phi + omega * horizon;
  // the first critical phase after phi: candidates in the period containing phi
  const double k0 = std::floor((phi + thc) / twopi);
  double sa = 0.0;
  for (double k = k0; ; k += 1.0) {
    const double cands[2] = {twopi * k - thc, twopi * k + thc};
    for (double th : cands) {
      if (!(th > phi)) continue;
      if (th >= th_end) return piece(sa, horizon, decreasing_on(sa, horizon), out) ? out : INF;
      const double sb = (th - phi) / omega;
      if (piece(sa, sb, decreasing_on(sa, sb), out)) return out;
      sa = sb;
    }
  }
}

}    // namespace Wall
}    // namespace GranFluct

#endif
