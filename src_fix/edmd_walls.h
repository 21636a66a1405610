/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: the walls of fix edmd's engine.

   The driving wall at xlo (sine, sawtooth, thermal: the laws of
   granfluct_wall_laws.h, shared with fix wall/vibrating; contact at a
   distance radius from the atom's centre) and the elastic wall at xhi on
   the atoms' centres.  predict() improves an atom's next move event by its
   wall events; impact() applies the law.  Times are from the step's start
   (physical: walls exclude the Gaussian thermostat).  Tested alone in
   tests/cpp/test_edmd_parts.cpp.
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_EDMD_WALLS_H
#define GRANFLUCT_EDMD_WALLS_H

#include "edmd_cells.h"
#include "granfluct_random.h"
#include "granfluct_wall_laws.h"

#include <cmath>
#include <cstdint>

namespace LAMMPS_NS {
namespace EDMD {

template <int DIM, int THERMO> class Walls {
 public:
  explicit Walls(const Params &p_) : p(p_) {}

  // the clock: physical time at the start of the step (the sine wall's phase)
  void set_clock(double clock) { phase0 = std::fmod(p.omega * clock, 2.0 * M_PI); }

  /* ----------------------------------------------------------------------
     the elastic wall at xhi for atoms of the last real x cell (last_cell) moving up; the
     driving wall for atoms of the cells it can reach.  best (time from t) and code are
     improved.  The sine wall is searched up to the atom's next crossing or one period,
     whichever comes first; no contact by then schedules a new search (WALL_RECHECK)
  ------------------------------------------------------------------------- */
  GF_INLINE void predict(const Particle<DIM> &q, double t, int last_cell, double &best,
                         int &code) const
  {
    const int cx = q.c[0];
    if (cx == last_cell && q.v[0] > 0.0) {
      const double s = (p.xhi_wall - q.x[0]) / q.v[0];
      if (s < best) {
        best = s;
        code = WALL_HI;
      }
    }
    if (cx >= p.reach) return;
    if constexpr (THERMO == SINE) {
      const double period = 2.0 * M_PI / p.omega;
      const double horizon = std::min(best, period);
      const double s = driving_wall_time(q, t, horizon);
      if (s < best) {
        best = s;
        code = WALL_LO;
      } else if (horizon < best) {
        best = horizon;
        code = WALL_RECHECK;
      }
    } else {
      const double s = driving_wall_time(q, t, best);
      if (s < best) {
        best = s;
        code = WALL_LO;
      }
    }
  }

  // time from t to the atom's first approaching contact with the driving wall (inf: none
  // within horizon); in contact (or behind it by round-off) and approaching: 0
  GF_INLINE double driving_wall_time(const Particle<DIM> &q, double t, double horizon) const
  {
    const double c = q.x[0] - p.radius - p.x0;    // the gap to the wall's mean position
    if constexpr (THERMO == SINE) {
      return GranFluct::Wall::sine_first_contact(c, q.v[0], p.amplitude, p.omega,
                                                 phase0 + p.omega * t, horizon);
    } else {
      if (!(q.v[0] < 0.0)) return INF;
      return c <= 0.0 ? 0.0 : c / -q.v[0];
    }
  }

  /* ----------------------------------------------------------------------
     the wall event code of atom q (at t): the elastic wall (v_x -> -v_x), the driving wall
     (its law; the energy it gives to the injected tally; draw = the thermal wall's
     counter, advanced at each impact), or a new search for the sine wall.  Returns whether
     the velocity changed
  ------------------------------------------------------------------------- */
  GF_INLINE bool impact(Particle<DIM> &q, double t, int code, uint64_t &draw, Tally &tally) const
  {
    bool changed = false;
    if (code == WALL_HI) {
      if (q.v[0] > 0.0) {
        q.v[0] = -q.v[0];
        changed = true;
      }
      tally.wall_hi += 1.0;
    } else if (code == WALL_LO) {
      double e0 = 0.0, e1 = 0.0;
      for (int a = 0; a < DIM; a++) e0 += q.v[a] * q.v[a];
      if constexpr (THERMO == THERMAL) {
        const uint64_t h0 = GranFluct::counter_hash(p.key, draw, 0);
        const uint64_t h1 = GranFluct::counter_hash(p.key, draw, 1);
        double vn[3];
        GranFluct::Wall::thermal_velocity(h0, h1, p.thermal_speed, DIM, 1, vn);
        for (int a = 0; a < DIM; a++) q.v[a] = vn[a];
        changed = true;
      } else {
        const double u = (THERMO == SINE) ? p.amplitude * p.omega * std::cos(phase0 + p.omega * t)
                                          : p.vwall;
        if (q.v[0] < u) {    // approaching (a pair found receding by round-off is left)
          q.v[0] = GranFluct::Wall::reflect(q.v[0], u, p.alpha_w);
          changed = true;
        }
      }
      if (changed) {
        for (int a = 0; a < DIM; a++) e1 += q.v[a] * q.v[a];
        tally.injected += 0.5 * (e1 - e0);
        tally.wall += 1.0;
        ++draw;
      }
    } else
      tally.rechecks += 1.0;
    return changed;
  }

 private:
  Params p;
  double phase0 = 0.0;    // sine wall: its phase at the step's start, omega clock mod 2 pi
};

}    // namespace EDMD
}    // namespace LAMMPS_NS

#endif
