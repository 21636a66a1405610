/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: the event loop of fix edmd's engine (interface in
   edmd_engine.h, physics in fix_edmd.h's doc block).

   EngineT<DIM, THERMO, TC> owns the atoms (Particle, one 64-byte line in 2D,
   96 bytes in 3D: position and velocity at its own time, its cell links,
   its velocity counter), their next events (Slot: earliest collision, next
   crossing or wall event), the cell lists (CellGrid), the calendar
   (EventCalendar: one entry per atom, the earlier of its two events), the
   walls (Walls) and the thermostats.  Events, in the order of advance():
   crossing or wall event, stale prediction (the partner's velocity counter
   changed: predict again), collision; white-noise kicks at their instants.
------------------------------------------------------------------------- */

#include "edmd_calendar.h"
#include "edmd_cells.h"
#include "edmd_engine.h"
#include "edmd_thermostats.h"
#include "edmd_walls.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

namespace LAMMPS_NS {
namespace EDMD {

static constexpr double NEVER = -1e300;    // "last collision" of an atom that never collided

namespace {

template <int DIM, int THERMO, bool TC> class EngineT final : public Engine {
 public:
  static constexpr bool WALLED = THERMO >= SINE;    // x bounded by walls

  explicit EngineT(const Params &p_) : p(p_), grid(p_), walls(p_)
  {
    half1pa = 0.5 * (1.0 + p.alpha);
  }

  void set_clock(double clock_, double events) override
  {
    clock = clock_;
    nimpact = (uint64_t) events;
    walls.set_clock(clock);
    if constexpr (THERMO == NOISE) tkick = (double) (nimpact + 1) * p.tau_k - clock;
  }
  void set_labels(const long *tags) override
  {
    if constexpr (THERMO == NOISE) label.assign(tags, tags + p.n);
  }
  void load(const double *x, const double *v, const int *img, const double *tl,
            int *order) override;
  void kick(int k, const double *v) override;
  int advance(Tally &) override;
  void finish_step(double *x, double *v, int *img, double *tl, Tally &) override;
  bool find_overlap(double tol, int &i, int &j, double &dist) const override
  {
    return grid.find_overlap(part.data(), p.n, p.sigma * (1.0 - tol), i, j, dist);
  }

 private:
  Params p;
  double half1pa;
  CellGrid<DIM, WALLED> grid;
  Walls<DIM, THERMO> walls;
  std::vector<Particle<DIM>> part;
  std::vector<Slot> slot;
  std::vector<int> image;
  std::vector<double> tlast;    // TC: physical time of the last collision (step origin)
  std::vector<double> kick_buffer;    // white noise: the kicks of one instant
  EventCalendar heap;
  GaussianFrame<DIM> frame;    // gaussian: centre-of-mass velocity, drift of the frame
  double kin0;              // kinetic energy (per unit mass) at the start of the step
  double clock = 0.0;       // walls, white noise: physical time at the start of the step
  uint64_t nimpact = 0;     // driving-wall impacts or kicks so far (the draws' counter)
  double tkick = INF;       // white noise: the next kick (time from the step's start)
  std::vector<long> label;  // white noise: the atoms' tags

  // kernels, in the order of an event
  GF_INLINE void move_to(Particle<DIM> &q, double t)
  {
    const double s = t - q.t;
    for (int a = 0; a < DIM; a++) q.x[a] += q.v[a] * s;
    q.t = t;
  }
  // physical time since the step began at internal time t (TC model)
  GF_INLINE double physical_time(double t) const
  {
    if constexpr (THERMO == GAUSSIAN)
      return GaussianTime{p.gamma}.physical(t);
    else
      return t;
  }
  GF_INLINE void predict_crossing(int i, double t);
  GF_INLINE void wall_event(int i, double t, Tally &tally);
  void kick_all(double t, Tally &tally);
  GF_INLINE void predict_collision(int i, double t);
  GF_INLINE void predict_all(int i, double t)
  {
    predict_crossing(i, t);
    predict_collision(i, t);
  }
  GF_INLINE void schedule(int i) { heap.update(i, std::min(slot[i].tcoll, slot[i].tcross)); }
  void build_calendar()
  {
    heap.build(p.n, [this](int i) { return std::min(slot[i].tcoll, slot[i].tcross); });
  }
  GF_INLINE void cross(int i, double t, Tally &tally);
  GF_INLINE void stale(int i, double t, Tally &tally);
  GF_INLINE void collide(int i, int j, double t, Tally &tally);
};

/* ----------------------------------------------------------------------
   next crossing of a face of atom i's cell (atom i is at time t); never in the past:
   an atom found beyond the face by round-off crosses now.
   Walls: the outer x faces of the first and last real cells are not crossed; the wall
   events take their place in the slot (Walls::predict, with their own xcode), and cross()
   hands them to wall_event()
------------------------------------------------------------------------- */

template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::predict_crossing(int i, double t)
{
  double best;
  int code;
  grid.next_crossing(part[i], best, code);
  if constexpr (WALLED) walls.predict(part[i], t, grid.size(0) - 2, best, code);
  slot[i].tcross = t + std::max(best, 0.0);
  slot[i].xcode = code;
}

// atom i's earliest collision, all neighbours scanned (its velocity changed, or its
// prediction went stale)
template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::predict_collision(int i, double t)
{
  Best best{INF, -1};
  grid.template scan_neighbours<true>(part.data(), i, t, 0, best);
  Slot &s = slot[i];
  s.tcoll = best.t;
  s.partner = best.j < 0 ? i : best.j;
  s.pcount = part[s.partner].count;
}

/* ----------------------------------------------------------------------
   events
------------------------------------------------------------------------- */

// atom i leaves its cell through the face xcode: its collision prediction stays (its
// velocity did not change), improved by the cells that became neighbours
template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::cross(int i, double t, Tally &tally)
{
  Slot &s = slot[i];
  if constexpr (WALLED)
    if (s.xcode >= WALL_LO) {
      wall_event(i, t, tally);
      return;
    }
  move_to(part[i], t);
  const int code = s.xcode;
  grid.cross(part.data(), i, code, &image[DIM * i]);
  predict_crossing(i, t);
  Best best{s.tcoll, s.partner};
  if (grid.template scan_neighbours<false>(part.data(), i, t, code, best)) {
    s.tcoll = best.t;
    s.partner = best.j;
    s.pcount = part[best.j].count;
  }
  schedule(i);
  tally.ncross += 1.0;
}

// a wall event of atom i at t (Walls::impact); a velocity change counts as a collision
// (partners' predictions stale)
template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::wall_event(int i, double t, Tally &tally)
{
  Particle<DIM> &q = part[i];
  move_to(q, t);
  if (walls.impact(q, t, slot[i].xcode, nimpact, tally)) {
    ++q.count;
    predict_all(i, t);
  } else
    predict_crossing(i, t);
  schedule(i);
}

// white noise: at t every atom gets its kick (NoiseKicks) and every prediction is made
// again (the calendar is rebuilt): the exact Wiener increment of tau_k, applied at once
template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::kick_all(double t, Tally &tally)
{
  const int n = p.n;
  std::vector<double> &dv = kick_buffer;
  double mean[DIM];
  NoiseKicks<DIM>::draw(p.key, label.data(), n, nimpact, p.kick_sd, dv, mean);
  double de = 0.0;
  for (int k = 0; k < n; k++) {
    Particle<DIM> &q = part[k];
    move_to(q, t);
    for (int a = 0; a < DIM; a++) {
      const double w = q.v[a] + (dv[DIM * k + a] - mean[a]);
      de += w * w - q.v[a] * q.v[a];
      q.v[a] = w;
    }
    ++q.count;
  }
  for (int k = 0; k < n; k++) predict_all(k, t);
  build_calendar();
  tally.injected += 0.5 * de;
  tally.kicks += 1.0;
  ++nimpact;
  tkick = (double) (nimpact + 1) * p.tau_k - clock;
}

// atom i's predicted partner changed velocity since: predict again
template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::stale(int i, double t, Tally &tally)
{
  move_to(part[i], t);
  predict_collision(i, t);
  schedule(i);
  tally.nstale += 1.0;
}

// the collision of i and j at t: v_i += dv, v_j -= dv, dv = (1+alpha)/2 (b/r^2) r with
// r = x_j - x_i (nearest image, the form of the scans), b = r.(v_j - v_i) < 0; a pair
// found receding is left alone.  A grazing pair, |b| < GRAZE |r||u|, gets the impulse of
// b = -GRAZE |r||u|, so that it recedes after the collision despite round-off (else it
// could collide again at once, forever); the energy tally is that of the impulse given.
// Both atoms predict again.
template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::collide(int i, int j, double t, Tally &tally)
{
  constexpr double GRAZE = 1e-10;
  Particle<DIM> &qi = part[i], &qj = part[j];
  move_to(qi, t);
  move_to(qj, t);
  double r[DIM], u[DIM], b = 0.0, r2 = 0.0, u2 = 0.0;
  for (int a = 0; a < DIM; a++) {
    r[a] = grid.nearest(qj.x[a] - qi.x[a], a);
    u[a] = qj.v[a] - qi.v[a];
    b += r[a] * u[a];
    r2 += r[a] * r[a];
    u2 += u[a] * u[a];
  }
  if (b < 0.0) {
    const double beff = (b * b < GRAZE * GRAZE * r2 * u2) ? -GRAZE * std::sqrt(r2 * u2) : b;
    double h = half1pa;
    if constexpr (TC) {
      const double tp = physical_time(t);
      if (tp - tlast[i] < p.tc || tp - tlast[j] < p.tc) {
        h = 1.0;
        tally.nelastic += 1.0;
      }
      tlast[i] = tlast[j] = tp;
    }
    const double f = h * beff / r2;
    for (int a = 0; a < DIM; a++) {
      qi.v[a] += f * r[a];
      qj.v[a] -= f * r[a];
    }
    // kinetic energy lost: h beff (b - h beff)/r^2 = (1 - alpha^2)/4 b^2/r^2 when beff = b
    double de = h * beff * (b - h * beff) / r2;
    if constexpr (THERMO == GAUSSIAN) {
      const double scale = GaussianTime{p.gamma}.scale(t);    // exp(gamma t_physical)
      de *= scale * scale;
    }
    tally.dissipated += de;
    tally.ncoll += 1.0;
    ++qi.count;
    ++qj.count;
  }
  predict_all(i, t);
  schedule(i);
  predict_all(j, t);
  schedule(j);
}

/* ----------------------------------------------------------------------
   every event up to the end of the step, in time order
------------------------------------------------------------------------- */

template <int DIM, int THERMO, bool TC> int EngineT<DIM, THERMO, TC>::advance(Tally &tally)
{
  const double tend = p.step_time;
  const double max_coll = tally.ncoll + p.max_collisions;
  const double max_wall = tally.wall + p.max_collisions;
  const long same_max = 100L * p.n + 10000;    // events without the clock moving
  long same = 0;
  double tprev = -INF;
  for (;;) {
    const int i = heap.top();
    const double t = heap.top_key();
    if constexpr (THERMO == NOISE)
      if (tkick <= t && tkick <= tend) {
        kick_all(tkick, tally);
        continue;
      }
    if (!(t <= tend)) break;
    tally.events += 1.0;
    if (t == tprev) {
      if (++same > same_max) return STUCK;
    } else {
      same = 0;
      tprev = t;
    }
    const Slot &s = slot[i];
    if (s.tcross <= s.tcoll) {
      cross(i, t, tally);
      if constexpr (WALLED)
        if (tally.wall > max_wall) return TOO_MANY_COLLISIONS;
    } else if (part[s.partner].count != s.pcount)
      stale(i, t, tally);
    else {
      collide(i, s.partner, t, tally);
      if (tally.ncoll > max_coll) return TOO_MANY_COLLISIONS;
    }
  }
  return OK;
}
/* ----------------------------------------------------------------------
   the end of the step: every atom moved to it, velocities scaled (gaussian), the
   state written out, the calendar's origin moved to it: t -> (t - step)/growth
------------------------------------------------------------------------- */

template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::finish_step(double *x, double *v, int *img, double *tl,
                                           Tally &tally)
{
  const int n = p.n;
  const double tend = p.step_time, g = p.growth;
  double mean[DIM] = {0.0};
  for (int k = 0; k < n; k++) {
    Particle<DIM> &q = part[k];
    move_to(q, tend);
    q.t = 0.0;
    if constexpr (THERMO == GAUSSIAN)
      for (int a = 0; a < DIM; a++) {
        q.v[a] *= g;
        mean[a] += q.v[a];
      }
  }
  if constexpr (THERMO == GAUSSIAN) frame.end_step(mean, n, p.dt);
  double kin = 0.0;
  for (int k = 0; k < n; k++) {
    Particle<DIM> &q = part[k];
    for (int a = 0; a < DIM; a++) {
      if constexpr (THERMO == GAUSSIAN) q.v[a] -= mean[a];
      kin += q.v[a] * q.v[a];
      // wrapped into [boxlo, boxhi), which Domain::pbc() leaves as it is
      const double lo = p.lo[a], hi = p.hi[a], len = p.len[a];
      double xa = q.x[a];
      if constexpr (THERMO == GAUSSIAN) xa += frame.D[a];
      int shift = 0;
      if (xa < lo || xa >= hi) {
        shift = (int) std::floor((xa - lo) / len);
        xa -= shift * len;
        if (xa >= hi) {
          xa -= len;
          ++shift;
        }
        if (xa < lo) xa = lo;
      }
      x[DIM * k + a] = xa;
      img[DIM * k + a] = image[DIM * k + a] + shift;
      v[DIM * k + a] = (THERMO == GAUSSIAN) ? frame.V[a] + q.v[a] : q.v[a];
    }
    if constexpr (TC) {
      tlast[k] -= p.dt;
      tl[k] = tlast[k];
    }
  }
  kin *= 0.5;
  if constexpr (THERMO == GAUSSIAN) {
    // energy balance of the step: injected = kin(end) - kin(start) + dissipated
    tally.injected += kin - kin0 + tally.dissipated;
  }
  kin0 = kin;
  if constexpr (WALLED || THERMO == NOISE) set_clock(clock + p.dt, (double) nimpact);
  if constexpr (THERMO == GAUSSIAN) {
    auto shift_time = [tend, g](double t) { return (t - tend) / g; };
    for (auto &s : slot) {
      s.tcoll = shift_time(s.tcoll);
      s.tcross = shift_time(s.tcross);
    }
    heap.transform(shift_time);
  } else {
    auto shift_time = [tend](double t) { return t - tend; };
    for (auto &s : slot) {
      s.tcoll = shift_time(s.tcoll);
      s.tcross = shift_time(s.tcross);
    }
    heap.transform(shift_time);
  }
}

/* ---------------------------------------------------------------------- */

template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::load(const double *x, const double *v, const int *img,
                                    const double *tl, int *order)
{
  const int n = p.n;
  // the cell of each input atom, then a stable counting sort by cell
  const int ncells = grid.cells();
  std::vector<int> cin(n), start(ncells + 1, 0), cc((size_t) DIM * n);
  for (int k = 0; k < n; k++) {
    grid.coordinates(&x[DIM * k], &cc[DIM * k]);
    cin[k] = grid.cell_index(&cc[DIM * k]);
    ++start[cin[k] + 1];
  }
  for (int c = 0; c < ncells; c++) start[c + 1] += start[c];
  for (int k = 0; k < n; k++) order[start[cin[k]]++] = k;

  part.assign(n + 1, Particle<DIM>());    // and the ghost that ends the cell lists
  CellGrid<DIM, WALLED>::make_ghost(part[n], n);
  slot.assign(n, Slot());
  image.assign((size_t) DIM * n, 0);
  grid.clear(n);
  tlast.assign(TC ? n : 0, NEVER);
  frame.reset();
  if constexpr (THERMO == GAUSSIAN) frame.centre(v, n);
  const double *V = frame.V;
  double kin = 0.0;
  for (int e = 0; e < n; e++) {
    const int k = order[e];
    Particle<DIM> &q = part[e];
    for (int a = 0; a < DIM; a++) {
      q.x[a] = x[DIM * k + a];
      q.v[a] = v[DIM * k + a] - V[a];
      kin += q.v[a] * q.v[a];
      q.c[a] = cc[DIM * k + a];
      image[DIM * e + a] = img[DIM * k + a];
    }
    q.t = 0.0;
    q.count = 0;
    if constexpr (TC) tlast[e] = tl[k];
  }
  // each cell's list in memory order
  for (int e = n - 1; e >= 0; e--) grid.insert(part.data(), e, grid.cell_index(part[e].c));
  kin0 = 0.5 * kin;
  for (int e = 0; e < n; e++) predict_all(e, 0.0);
  build_calendar();
}

// the kick hook (thermostat none): atom k (at the start of the step) has velocity v.
// White noise will use it inside the step: a kick changes the counter, so that the
// collisions predicted with the atom go stale, and the atom predicts again
template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::kick(int k, const double *v)
{
  Particle<DIM> &q = part[k];
  move_to(q, 0.0);
  for (int a = 0; a < DIM; a++) {
    const double va = v[a] - frame.V[a];
    kin0 += 0.5 * (va * va - q.v[a] * q.v[a]);
    q.v[a] = va;
  }
  ++q.count;
  predict_all(k, 0.0);
  schedule(k);
}

template <int DIM, int THERMO>
std::unique_ptr<Engine> new_engine_tc(const Params &p, bool tc)
{
  if (tc) return std::unique_ptr<Engine>(new EngineT<DIM, THERMO, true>(p));
  return std::unique_ptr<Engine>(new EngineT<DIM, THERMO, false>(p));
}

template <int DIM> std::unique_ptr<Engine> new_engine_dim(const Params &p, int drive, bool tc)
{
  switch (drive) {
    case GAUSSIAN: return new_engine_tc<DIM, GAUSSIAN>(p, tc);
    case NOISE: return new_engine_tc<DIM, NOISE>(p, tc);
    case SINE: return new_engine_tc<DIM, SINE>(p, tc);
    case SAWTOOTH: return new_engine_tc<DIM, SAWTOOTH>(p, tc);
    case THERMAL: return new_engine_tc<DIM, THERMAL>(p, tc);
    default: return new_engine_tc<DIM, NONE>(p, tc);
  }
}

}    // namespace

std::unique_ptr<Engine> new_engine(const Params &p, int dim, int drive, bool tc)
{
  return dim == 2 ? new_engine_dim<2>(p, drive, tc) : new_engine_dim<3>(p, drive, tc);
}

}    // namespace EDMD
}    // namespace LAMMPS_NS
