/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: fix edmd (doc in the header)

   The dynamics runs on the fix's own arrays (the Engine, templated on the
   dimension, the thermostat and the TC model, so that the event loop has
   no option branch); the fix maps them to LAMMPS's atoms once a step:
   - rebuild(): atoms -> engine (positions, velocities, image flags, the
     TC clocks), the cell lists and a fresh calendar; at setup, at restart
     steps (the next step's start) and after changes made by others;
   - initial_integrate(): the events up to t + dt, then the engine's state
     at t + dt written back into the atom arrays.
   Engine layout: a Particle of one 64-byte line in 2D (96 bytes in 3D:
   position and velocity at its own time t, the next atom of its cell, its
   velocity counter, its cell and the previous atom of the cell), a Slot of
   32 bytes (earliest collision, next crossing), cells as linked lists, and
   Paul's O(1) calendar of (key, atom) entries.
------------------------------------------------------------------------- */

#include "fix_edmd.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "group.h"
#include "modify.h"
#include "output.h"
#include "update.h"
#include "utils.h"

#include "granfluct_checks.h"
#include "granfluct_random.h"
#include "granfluct_wall_laws.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mpi.h>
#include <utility>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr int NRESTART = 12;
static constexpr double NEVER = -1e300;    // "last collision" of an atom that never collided
static constexpr double INF = std::numeric_limits<double>::infinity();
static constexpr double XHI_MARGIN = 1e-10;    // the elastic wall's offset inside the xhi face

#define GF_INLINE inline __attribute__((always_inline))

/* ======================================================================
   the engine: interface seen by the fix
   ====================================================================== */

namespace LAMMPS_NS {
namespace EDMD {

struct Params {
  int n = 0;                      // atoms
  double sigma = 1.0, alpha = 1.0, gamma = 0.0, tc = 0.0;
  double dt = 0.0;                // LAMMPS step (physical time)
  double step_time = 0.0;         // the step in internal time (dt, or expm1(gamma dt)/gamma)
  double growth = 1.0;            // velocity scale over a step, exp(gamma dt)
  double lo[3] = {0.0, 0.0, 0.0}, hi[3] = {1.0, 1.0, 1.0}, len[3] = {1.0, 1.0, 1.0};
  int ncell[3] = {1, 1, 1};
  double max_collisions = 0.0;    // per step
  // walls (a driving THERMO): the x cells are padded by an empty layer on each side
  // (real cells 1 .. ncell[0] - 2); the driving wall at xlo (normal position x0 +
  // A sin(omega t); contact at a distance radius from the atom's centre), the elastic
  // wall at xhi acting on atom centres (as fix wall/reflect EDGE)
  double x0 = 0.0, amplitude = 0.0, omega = 0.0, vwall = 0.0, thermal_speed = 0.0;
  double alpha_w = 1.0, radius = 0.5, xhi_wall = 0.0;
  int reach = 0;                  // atoms in x cells below reach can touch the driving wall
  uint64_t key = 0;               // thermal wall, white noise: counter-hash key
  // white noise: a kick of every atom at the times m tau_k (m = 1, 2, ...), of variance
  // xi2 tau_k per component
  double tau_k = 0.0, kick_sd = 0.0;
};

// what one step adds (per unit mass for energies)
struct Tally {
  double injected = 0.0, dissipated = 0.0;
  double ncoll = 0.0, ncross = 0.0, nstale = 0.0, nelastic = 0.0, events = 0.0;
  double wall = 0.0, wall_hi = 0.0, rechecks = 0.0;    // impacts on the walls; sine re-searches
  double kicks = 0.0;                                  // white-noise kicks of all atoms
};

enum Status { OK = 0, TOO_MANY_COLLISIONS = 1, STUCK = 2 };

class Engine {
 public:
  virtual ~Engine() = default;
  // the clock (physical time at the start of the step) and the number of driving events so
  // far (wall impacts or white-noise kicks: the random-number counter); before load
  virtual void set_clock(double clock, double events) = 0;
  // white noise: the atoms' tags in the engine's order (the keys of their draws); after load
  virtual void set_labels(const long *tags) = 0;
  // positions, physical velocities, image flags (n x DIM), TC clocks (n) of the atoms in
  // ascending tag order; the engine stores them sorted by cell (memory locality of the
  // cell scans; canonical: ties in tag order) and returns its order: engine atom k is
  // input atom order[k].  Every other call uses the engine's order.
  virtual void load(const double *x, const double *v, const int *img, const double *tlast,
                    int *order) = 0;
  // the kick hook: atom k's velocity became v at the start of the step (thermostat none)
  virtual void kick(int k, const double *v) = 0;
  // every event up to the end of the step
  virtual int advance(Tally &) = 0;
  // the state at the end of the step (same layout as load); the calendar's origin moves there
  virtual void finish_step(double *x, double *v, int *img, double *tlast, Tally &) = 0;
  // a pair closer than sigma (1 - tol), if any (engine indices, distance)
  virtual bool find_overlap(double tol, int &i, int &j, double &dist) const = 0;
};

}    // namespace EDMD
}    // namespace LAMMPS_NS

using namespace LAMMPS_NS::EDMD;

/* ======================================================================
   the engine's pieces
   ====================================================================== */

namespace {

// an atom: position x at its own time t (internal time of the current step), velocity
// v (internal units: physical = scale(t) v), the next atom of its cell, and a counter
// of its velocity changes (a collision predicted with it is valid while unchanged);
// then its cell (index, previous atom of the list, coordinates), which a crossing
// reads and writes.  One 64-byte line per atom in 2D: the 48-byte particle with the
// cell in separate arrays straddled two lines for half the atoms of a scan, and a
// crossing touched four arrays (cachegrind: D1 misses per collision)
template <int DIM> struct alignas(DIM == 2 ? 64 : 32) Particle {
  double x[DIM];
  double v[DIM];
  double t;
  int next;
  uint32_t count;
  int cell, prev;
  int c[DIM];
};
static_assert(sizeof(Particle<2>) == 64 && sizeof(Particle<3>) == 96, "particle layout");

// an atom's next events: its earliest predicted collision (with partner, whose counter
// was pcount) and its next cell crossing (xcode = 2 dim + (direction > 0)) or wall event
// (xcode >= WALL_LO); its calendar key is the earlier of the two
enum WallEvent { WALL_LO = 6, WALL_HI = 7, WALL_RECHECK = 8 };

struct Slot {
  double tcoll, tcross;
  int partner;
  uint32_t pcount;
  int xcode, pad;
};

// the calendar: Paul's (2007) O(1) event queue over one entry per atom (its key, the
// earlier of its two events), in place of the indexed 4-ary heap, whose sift-down (a
// random path of log4 N levels, each an unpredictable choice among 4 children, at every
// event) was ~30 % of the run at N = 1e4 and the main cache misser at 1e5 (perf).  Time
// from the calendar's origin is cut into buckets of width W, bucket b = floor(key / W):
// the entries of the current bucket (b <= cur) are in a small binary heap, those of the
// rest of the current lap of NB buckets in the lists of a ring, later ones in an overflow
// list redistributed once per lap, INF keys in a list never looked at.  W = 2 m / N
// (m = the mean key at build: about 2 entries per bucket, the lap about 4 m).  The small
// heap orders by (key, atom), and floor is monotone, so the earliest entry is the least
// (key, atom) whatever W: events at equal times come in atom order, canonically
class EventCalendar {
 public:
  void build(const Slot *slot, int n_)
  {
    n = n_;
    e.resize(n);
    for (int i = 0; i < n; i++) e[i].key = std::min(slot[i].tcoll, slot[i].tcross);
    rebuild();
  }
  GF_INLINE int top() const { return hp.empty() ? 0 : hp[0]; }
  GF_INLINE double top_key() const { return hp.empty() ? INF : e[hp[0]].key; }
  GF_INLINE void update(int id, double key)
  {
    remove(id);
    live += (long) (key < INF) - (long) (e[id].key < INF);
    e[id].key = key;
    insert(id);
    settle();
  }
  // every key through a non-decreasing map that keeps them >= 0 (the new origin)
  template <class F> void transform(F f)
  {
    for (auto &x : e) x.key = f(x.key);
    rebuild();
  }

 private:
  struct Entry {
    double key;
    int next, prev;
    int loc;    // >= 0: list (ring slot < NB, OVERFLOW, NEVER); < 0: heap position -loc-1
    int pad;
  };
  std::vector<Entry> e;
  std::vector<int> head;    // the lists: NB ring slots, overflow, never
  std::vector<int> hp;      // the current bucket's heap of atoms
  int n = 0, NB = 1, OVERFLOW = 1, NEVER = 2;
  long live = 0;            // entries with a finite key
  double inv_w = 1.0;
  long long cur = 0, lap = 0;    // the current bucket, the first bucket of the lap

  void rebuild()
  {
    NB = 1;
    while (NB < 2 * n) NB <<= 1;
    OVERFLOW = NB;
    NEVER = NB + 1;
    head.assign(NB + 2, -1);
    hp.clear();
    double sum = 0.0;
    live = 0;
    for (const auto &x : e)
      if (x.key < INF) {
        sum += std::max(x.key, 0.0);
        ++live;
      }
    const double mean = live ? sum / live : 0.0;
    inv_w = mean > 0.0 ? 0.5 * n / mean : 1.0;
    cur = lap = 0;
    for (int i = n - 1; i >= 0; i--) insert(i);
    settle();
  }
  GF_INLINE long long bucket(double key) const
  {
    const double b = key * inv_w;
    return b < 4e18 ? (b > 0.0 ? (long long) b : 0) : (1LL << 62);
  }
  GF_INLINE bool less(int a, int b) const
  {
    return e[a].key < e[b].key || (e[a].key == e[b].key && a < b);
  }
  GF_INLINE void push_list(int l, int id)
  {
    Entry &x = e[id];
    const int h = head[l];
    x.next = h;
    x.prev = -1;
    x.loc = l;
    if (h >= 0) e[h].prev = id;
    head[l] = id;
  }
  GF_INLINE void unlink(int id)
  {
    const Entry &x = e[id];
    if (x.prev >= 0)
      e[x.prev].next = x.next;
    else
      head[x.loc] = x.next;
    if (x.next >= 0) e[x.next].prev = x.prev;
  }
  GF_INLINE void insert(int id)
  {
    const double key = e[id].key;
    if (!(key < INF)) {
      push_list(NEVER, id);
      return;
    }
    const long long b = bucket(key);
    if (b <= cur)
      heap_push(id);
    else if (b < lap + NB)
      push_list((int) (b - lap), id);
    else
      push_list(OVERFLOW, id);
  }
  GF_INLINE void remove(int id)
  {
    const int l = e[id].loc;
    if (l >= 0)
      unlink(id);
    else
      heap_remove(-l - 1);
  }
  // the next non-empty bucket into the heap (nothing to do while the heap holds one)
  GF_INLINE void settle()
  {
    while (hp.empty() && live > 0) next_bucket();
  }
  void next_bucket()
  {
    if (++cur >= lap + NB) next_lap();
    const int slot = (int) (cur - lap);
    for (int id = head[slot]; id >= 0;) {
      const int nx = e[id].next;
      heap_push(id);
      id = nx;
    }
    head[slot] = -1;
  }
  // the overflow into the ring of the next lap; if none falls in it, the lap of the
  // earliest overflow entry (finite keys: live > 0 and the ring is empty here)
  void next_lap()
  {
    lap += NB;
    long long bmin = 1LL << 62;
    for (int id = head[OVERFLOW]; id >= 0; id = e[id].next)
      bmin = std::min(bmin, bucket(e[id].key));
    if (bmin >= lap + NB) lap = bmin - bmin % NB;
    cur = std::max(cur, lap);
    for (int id = head[OVERFLOW]; id >= 0;) {
      const int nx = e[id].next;
      const long long b = bucket(e[id].key);
      if (b < lap + NB) {
        unlink(id);
        if (b <= cur)
          heap_push(id);
        else
          push_list((int) (b - lap), id);
      }
      id = nx;
    }
  }
  GF_INLINE void heap_set(int k, int id)
  {
    hp[k] = id;
    e[id].loc = -k - 1;
  }
  GF_INLINE void heap_push(int id)
  {
    hp.push_back(id);
    heap_up((int) hp.size() - 1, id);
  }
  GF_INLINE void heap_remove(int k)
  {
    const int last = hp.back();
    hp.pop_back();
    if (k == (int) hp.size()) return;
    heap_up(k, last);
    heap_down(-e[last].loc - 1, last);
  }
  GF_INLINE void heap_up(int k, int id)
  {
    while (k > 0) {
      const int parent = (k - 1) >> 1;
      if (!less(id, hp[parent])) break;
      heap_set(k, hp[parent]);
      k = parent;
    }
    heap_set(k, id);
  }
  GF_INLINE void heap_down(int k, int id)
  {
    const int m = (int) hp.size();
    for (;;) {
      int c = 2 * k + 1;
      if (c >= m) break;
      if (c + 1 < m && less(hp[c + 1], hp[c])) ++c;
      if (!less(hp[c], id)) break;
      heap_set(k, hp[c]);
      k = c;
    }
    heap_set(k, id);
  }
};

// the best collision found so far by a scan
struct Best {
  double t;
  int j;
};

/* ----------------------------------------------------------------------
   pair prediction (Bannerman, Lue & Woodcock 2014): r = x_j - x_i, u = v_j - v_i at the
   current time t.  Receding (r.u >= 0): none.  Overlapping and approaching: now.  Else
   the smaller root of |r + u s| = sigma, in the cancellation-free form
     s = (r^2 - sigma^2) / (-b + sqrt(b^2 - u^2 (r^2 - sigma^2))),  b = r.u < 0,
   which is >= 0.  A candidate that cannot beat bound (s >= c/(-2b) > bound - t) is
   rejected before the square root.
------------------------------------------------------------------------- */

template <int DIM>
GF_INLINE double pair_time(const double *r, const double *u, double sigma2, double t, double bound)
{
  double b = 0.0, r2 = 0.0, u2 = 0.0;
  for (int a = 0; a < DIM; a++) b += r[a] * u[a];
  if (b >= 0.0) return INF;
  for (int a = 0; a < DIM; a++) {
    r2 += r[a] * r[a];
    u2 += u[a] * u[a];
  }
  const double c = r2 - sigma2;
  if (c <= 0.0) return t;    // overlapping and approaching: collide now
  if (c >= -2.0 * b * (bound - t)) return INF;
  const double disc = b * b - u2 * c;
  if (disc < 0.0) return INF;
  return t + c / (-b + std::sqrt(disc));
}

}    // namespace

/* ======================================================================
   the engine
   ====================================================================== */

namespace {

template <int DIM, int THERMO, bool TC> class EngineT final : public Engine {
 public:
  static constexpr bool WALLED = THERMO >= FixEDMD::SINE;    // x bounded by walls

  explicit EngineT(const Params &p_) : p(p_)
  {
    sigma2 = p.sigma * p.sigma;
    half1pa = 0.5 * (1.0 + p.alpha);
    ncells = 1;
    for (int a = 0; a < DIM; a++) {
      w[a] = p.len[a] / p.ncell[a];
      halflen[a] = 0.5 * p.len[a];
      ncells *= p.ncell[a];
    }
    int stride = 1;
    for (int a = 0; a < DIM; a++) {
      nb_cell[a].resize(3 * p.ncell[a]);
      nb_shift[a].resize(3 * p.ncell[a]);
      for (int c = 0; c < p.ncell[a]; c++)
        for (int o = -1; o <= 1; o++) {
          int idx;
          double shift;
          neighbour_cells(&c, 0, a, o, idx, shift);
          nb_cell[a][3 * c + o + 1] = idx * stride;
          nb_shift[a][3 * c + o + 1] = shift;
        }
      stride *= p.ncell[a];
    }
  }

  void set_clock(double clock_, double events) override
  {
    clock = clock_;
    nimpact = (uint64_t) events;
    phase0 = std::fmod(p.omega * clock, 2.0 * M_PI);
    if constexpr (THERMO == FixEDMD::NOISE) tkick = (double) (nimpact + 1) * p.tau_k - clock;
  }
  void set_labels(const long *tags) override
  {
    if constexpr (THERMO == FixEDMD::NOISE) label.assign(tags, tags + p.n);
  }
  void load(const double *x, const double *v, const int *img, const double *tl,
            int *order) override;
  void kick(int k, const double *v) override;
  int advance(Tally &) override;
  void finish_step(double *x, double *v, int *img, double *tl, Tally &) override;
  bool find_overlap(double tol, int &i, int &j, double &dist) const override;

 private:
  Params p;
  double sigma2, half1pa;
  double w[DIM], halflen[DIM];
  int ncells;
  std::vector<Particle<DIM>> part;
  std::vector<Slot> slot;
  std::vector<int> image, head;
  // neighbour cells along each dimension: for coordinate c and offset o in {-1,0,1},
  // [3c + o + 1] = the neighbour's coordinate times the dimension's stride in the linear
  // cell index, and the shift of its atoms' periodic image
  std::vector<int> nb_cell[3];
  std::vector<double> nb_shift[3];
  std::vector<double> tlast;    // TC: physical time of the last collision (step origin)
  std::vector<double> kick_buffer;    // white noise: the kicks of one instant
  EventCalendar heap;
  double V[DIM], D[DIM];    // gaussian: centre-of-mass velocity, drift of the frame
  double kin0;              // kinetic energy (per unit mass) at the start of the step
  double clock = 0.0;       // walls: physical time at the start of the step
  double phase0 = 0.0;      // sine wall: its phase then, omega clock mod 2 pi
  uint64_t nimpact = 0;     // driving-wall impacts or kicks so far (the draws' counter)
  double tkick = INF;       // white noise: the next kick (time from the step's start)
  std::vector<long> label;  // white noise: the atoms' tags

  // kernels, in the order of an event
  GF_INLINE void move_to(Particle<DIM> &q, double t);
  GF_INLINE double physical_time(double t) const;
  GF_INLINE int cell_index(const int *c) const;
  GF_INLINE void cell_insert(int i, int c);
  GF_INLINE void cell_remove(int i);
  GF_INLINE void predict_crossing(int i, double t);
  GF_INLINE void predict_walls(int i, double t, double &best, int &code) const;
  GF_INLINE double driving_wall_time(const Particle<DIM> &q, double t, double horizon) const;
  GF_INLINE void wall_event(int i, double t, Tally &tally);
  void kick_all(double t, Tally &tally);
  GF_INLINE bool scan_cell(int i, int cell, const double *shift, double t, Best &best) const;
  template <bool ALL> GF_INLINE bool scan_neighbours(int i, double t, int dim, Best &best) const;
  GF_INLINE void predict_collision(int i, double t);
  GF_INLINE void predict_all(int i, double t);
  GF_INLINE void schedule(int i);
  GF_INLINE void cross(int i, double t, Tally &tally);
  GF_INLINE void stale(int i, double t, Tally &tally);
  GF_INLINE void collide(int i, int j, double t, Tally &tally);
  void neighbour_cells(const int *c, int k, int a, int o, int &idx, double &shift) const;
};

/* ---------------------------------------------------------------------- */

template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::move_to(Particle<DIM> &q, double t)
{
  const double s = t - q.t;
  for (int a = 0; a < DIM; a++) q.x[a] += q.v[a] * s;
  q.t = t;
}

// physical time since the step began at internal time t (TC model)
template <int DIM, int THERMO, bool TC>
double EngineT<DIM, THERMO, TC>::physical_time(double t) const
{
  if constexpr (THERMO == FixEDMD::GAUSSIAN)
    return std::log1p(p.gamma * t) / p.gamma;
  else
    return t;
}

template <int DIM, int THERMO, bool TC>
int EngineT<DIM, THERMO, TC>::cell_index(const int *c) const
{
  int k = c[DIM - 1];
  for (int a = DIM - 2; a >= 0; a--) k = k * p.ncell[a] + c[a];
  return k;
}

template <int DIM, int THERMO, bool TC> void EngineT<DIM, THERMO, TC>::cell_insert(int i, int c)
{
  const int h = head[c];
  part[i].next = h;
  part[i].prev = -1;
  if (h >= 0) part[h].prev = i;
  head[c] = i;
  part[i].cell = c;
}

template <int DIM, int THERMO, bool TC> void EngineT<DIM, THERMO, TC>::cell_remove(int i)
{
  const int nx = part[i].next, pv = part[i].prev;
  if (pv >= 0)
    part[pv].next = nx;
  else
    head[part[i].cell] = nx;
  if (nx >= 0) part[nx].prev = pv;
}

// the coordinate of the cell at offset o in {-1, 0, 1} along dimension a from coordinate
// c[k], and the shift of the periodic image of its atoms as seen from there
template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::neighbour_cells(const int *c, int k, int a, int o, int &idx,
                                               double &shift) const
{
  const int r = c[k] + o;
  if (r < 0) {
    idx = r + p.ncell[a];
    shift = -p.len[a];
  } else if (r >= p.ncell[a]) {
    idx = r - p.ncell[a];
    shift = p.len[a];
  } else {
    idx = r;
    shift = 0.0;
  }
}

/* ----------------------------------------------------------------------
   next crossing of a face of atom i's cell (atom i is at time t); never in the past:
   an atom found beyond the face by round-off crosses now.
   Walls: the outer x faces of the first and last real cells are not crossed; the wall
   events take their place in the slot (predict_walls, with their own xcode), and cross()
   hands them to wall_event()
------------------------------------------------------------------------- */

template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::predict_crossing(int i, double t)
{
  const Particle<DIM> &q = part[i];
  const int *c = part[i].c;
  double best = INF;
  int code = 0;
  for (int a = 0; a < DIM; a++) {
    const double va = q.v[a];
    if constexpr (WALLED)
      if (a == 0 && (va > 0.0 ? c[0] == p.ncell[0] - 2 : c[0] == 1)) continue;
    if (va > 0.0) {
      const double s = (p.lo[a] + (c[a] + 1) * w[a] - q.x[a]) / va;
      if (s < best) {
        best = s;
        code = 2 * a + 1;
      }
    } else if (va < 0.0) {
      const double s = (p.lo[a] + c[a] * w[a] - q.x[a]) / va;
      if (s < best) {
        best = s;
        code = 2 * a;
      }
    }
  }
  if constexpr (WALLED) predict_walls(i, t, best, code);
  slot[i].tcross = t + std::max(best, 0.0);
  slot[i].xcode = code;
}

/* ----------------------------------------------------------------------
   walls: the elastic wall at xhi for atoms of the last real x cell moving up; the
   driving wall for atoms of the cells it can reach.  best (time from t) and code are
   improved.  The sine wall is searched up to the atom's next crossing or one period,
   whichever comes first; no contact by then schedules a new search (WALL_RECHECK)
------------------------------------------------------------------------- */

template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::predict_walls(int i, double t, double &best, int &code) const
{
  const Particle<DIM> &q = part[i];
  const int cx = q.c[0];
  if (cx == p.ncell[0] - 2 && q.v[0] > 0.0) {
    const double s = (p.xhi_wall - q.x[0]) / q.v[0];
    if (s < best) {
      best = s;
      code = WALL_HI;
    }
  }
  if (cx >= p.reach) return;
  if constexpr (THERMO == FixEDMD::SINE) {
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
template <int DIM, int THERMO, bool TC>
double EngineT<DIM, THERMO, TC>::driving_wall_time(const Particle<DIM> &q, double t,
                                                   double horizon) const
{
  const double c = q.x[0] - p.radius - p.x0;    // the gap to the wall's mean position
  if constexpr (THERMO == FixEDMD::SINE) {
    return GranFluct::Wall::sine_first_contact(c, q.v[0], p.amplitude, p.omega,
                                               phase0 + p.omega * t, horizon);
  } else {
    if (!(q.v[0] < 0.0)) return INF;
    return c <= 0.0 ? 0.0 : c / -q.v[0];
  }
}

/* ----------------------------------------------------------------------
   collisions of atom i (at time t) with the atoms of one cell whose periodic image is
   shifted by shift; best improves if one comes earlier (returns whether it did).
   The pair vector is r = (x_j(t) - x_i(t)) + shift, the form collide() uses too, so that
   the prediction and the collision agree on the sign of r.u to the last bit, and the
   prediction of (j, i) is that of (i, j) (r and u change sign exactly)
------------------------------------------------------------------------- */

template <int DIM, int THERMO, bool TC>
bool EngineT<DIM, THERMO, TC>::scan_cell(int i, int cell, const double *shift, double t,
                                         Best &best) const
{
  const Particle<DIM> &qi = part[i];
  bool found = false;
  for (int j = head[cell]; j >= 0; j = part[j].next) {
    const Particle<DIM> &qj = part[j];
    if (j == i) continue;
    const double s = t - qj.t;
    double r[DIM], u[DIM];
    for (int a = 0; a < DIM; a++) {
      r[a] = ((qj.x[a] + qj.v[a] * s) - qi.x[a]) + shift[a];
      u[a] = qj.v[a] - qi.v[a];
    }
    const double tc = pair_time<DIM>(r, u, sigma2, t, best.t);
    if (tc < best.t) {
      best.t = tc;
      best.j = j;
      found = true;
    }
  }
  return found;
}

// ALL: the 3^DIM cells around atom i's; else the 3^(DIM-1) cells that became neighbours
// when it crossed the face xcode (the layer beyond its new cell on that side)
template <int DIM, int THERMO, bool TC>
template <bool ALL>
bool EngineT<DIM, THERMO, TC>::scan_neighbours(int i, double t, int code, Best &best) const
{
  const int *c = part[i].c;
  int lo[3] = {0, 0, 0}, hi[3] = {2, 2, 2};
  if (!ALL) {
    const int a = code >> 1, o = (code & 1) ? 2 : 0;
    lo[a] = hi[a] = o;
  }
  const int *cell0 = &nb_cell[0][3 * c[0]], *cell1 = &nb_cell[1][3 * c[1]];
  const double *sh0 = &nb_shift[0][3 * c[0]], *sh1 = &nb_shift[1][3 * c[1]];
  bool found = false;
  double shift[3];
  if constexpr (DIM == 2) {
    for (int o1 = lo[1]; o1 <= hi[1]; o1++) {
      shift[1] = sh1[o1];
      for (int o0 = lo[0]; o0 <= hi[0]; o0++) {
        shift[0] = sh0[o0];
        found |= scan_cell(i, cell0[o0] + cell1[o1], shift, t, best);
      }
    }
  } else {
    const int *cell2 = &nb_cell[2][3 * c[2]];
    const double *sh2 = &nb_shift[2][3 * c[2]];
    for (int o2 = lo[2]; o2 <= hi[2]; o2++) {
      shift[2] = sh2[o2];
      for (int o1 = lo[1]; o1 <= hi[1]; o1++) {
        shift[1] = sh1[o1];
        for (int o0 = lo[0]; o0 <= hi[0]; o0++) {
          shift[0] = sh0[o0];
          found |= scan_cell(i, cell0[o0] + cell1[o1] + cell2[o2], shift, t, best);
        }
      }
    }
  }
  return found;
}

// atom i's earliest collision, all neighbours scanned (its velocity changed, or its
// prediction went stale)
template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::predict_collision(int i, double t)
{
  Best best{INF, -1};
  scan_neighbours<true>(i, t, 0, best);
  Slot &s = slot[i];
  s.tcoll = best.t;
  s.partner = best.j < 0 ? i : best.j;
  s.pcount = part[s.partner].count;
}

template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::predict_all(int i, double t)
{
  predict_crossing(i, t);
  predict_collision(i, t);
}

template <int DIM, int THERMO, bool TC> void EngineT<DIM, THERMO, TC>::schedule(int i)
{
  heap.update(i, std::min(slot[i].tcoll, slot[i].tcross));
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
  Particle<DIM> &q = part[i];
  move_to(q, t);
  const int code = s.xcode, a = code >> 1, dir = (code & 1) ? 1 : -1;
  int *c = q.c;
  c[a] += dir;
  if (c[a] == p.ncell[a]) {
    c[a] = 0;
    q.x[a] -= p.len[a];
    image[DIM * i + a] += 1;
  } else if (c[a] < 0) {
    c[a] = p.ncell[a] - 1;
    q.x[a] += p.len[a];
    image[DIM * i + a] -= 1;
  }
  cell_remove(i);
  cell_insert(i, cell_index(c));
  predict_crossing(i, t);
  Best best{s.tcoll, s.partner};
  if (scan_neighbours<false>(i, t, code, best)) {
    s.tcoll = best.t;
    s.partner = best.j;
    s.pcount = part[best.j].count;
  }
  schedule(i);
  tally.ncross += 1.0;
}

/* ----------------------------------------------------------------------
   a wall event of atom i at t: the elastic wall (v_x -> -v_x), the driving wall (its
   law, granfluct_wall_laws.h; the energy it gives to the injected tally), or a new
   search for the sine wall.  A velocity change counts as a collision (partners' stale)
------------------------------------------------------------------------- */

template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::wall_event(int i, double t, Tally &tally)
{
  Particle<DIM> &q = part[i];
  move_to(q, t);
  const int code = slot[i].xcode;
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
    if constexpr (THERMO == FixEDMD::THERMAL) {
      const uint64_t h0 = GranFluct::counter_hash(p.key, nimpact, 0);
      const uint64_t h1 = GranFluct::counter_hash(p.key, nimpact, 1);
      double vn[3];
      GranFluct::Wall::thermal_velocity(h0, h1, p.thermal_speed, DIM, 1, vn);
      for (int a = 0; a < DIM; a++) q.v[a] = vn[a];
      changed = true;
    } else {
      const double u = (THERMO == FixEDMD::SINE)
          ? p.amplitude * p.omega * std::cos(phase0 + p.omega * t)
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
      ++nimpact;
    }
  } else
    tally.rechecks += 1.0;
  if (changed) {
    ++q.count;
    predict_all(i, t);
  } else
    predict_crossing(i, t);
  schedule(i);
}

/* ----------------------------------------------------------------------
   white noise: at t every atom gets the velocity kick dv = sqrt(xi2 tau_k) g - <..>,
   g standard normal per component (Box-Muller from counter hashes of (key, tag, kick)),
   less the mean of the kicks (total momentum conserved), and every prediction is made
   again (the calendar is rebuilt): the exact Wiener increment of tau_k, applied at once
------------------------------------------------------------------------- */

template <int DIM, int THERMO, bool TC>
void EngineT<DIM, THERMO, TC>::kick_all(double t, Tally &tally)
{
  const int n = p.n;
  std::vector<double> &dv = kick_buffer;
  dv.resize((size_t) DIM * n);
  double mean[DIM] = {0.0};
  for (int k = 0; k < n; k++) {
    double g[4];
    for (int h = 0; h < (DIM + 1) / 2; h++) {
      const uint64_t r = GranFluct::counter_hash(p.key, (uint64_t) label[k], 2 * nimpact + h);
      const double u1 = 1.0 - GranFluct::to_unit32((uint32_t) r);    // (0, 1]
      const double u2 = GranFluct::to_unit32((uint32_t) (r >> 32));
      const double rho = std::sqrt(-2.0 * std::log(u1));
      g[2 * h] = rho * std::cos(2.0 * M_PI * u2);
      g[2 * h + 1] = rho * std::sin(2.0 * M_PI * u2);
    }
    for (int a = 0; a < DIM; a++) {
      dv[DIM * k + a] = p.kick_sd * g[a];
      mean[a] += dv[DIM * k + a];
    }
  }
  for (int a = 0; a < DIM; a++) mean[a] /= n;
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
  heap.build(slot.data(), n);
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
// r = x_j - x_i (nearest image, the form of scan_cell), b = r.(v_j - v_i) < 0; a pair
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
    const double d = qj.x[a] - qi.x[a];
    const double shift = d > halflen[a] ? -p.len[a] : (d < -halflen[a] ? p.len[a] : 0.0);
    r[a] = d + shift;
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
    if constexpr (THERMO == FixEDMD::GAUSSIAN) {
      const double scale = 1.0 + p.gamma * t;    // exp(gamma t_physical)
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
    if constexpr (THERMO == FixEDMD::NOISE)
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
    if constexpr (THERMO == FixEDMD::GAUSSIAN)
      for (int a = 0; a < DIM; a++) {
        q.v[a] *= g;
        mean[a] += q.v[a];
      }
  }
  if constexpr (THERMO == FixEDMD::GAUSSIAN) {
    // the centre-of-mass velocity of the internal velocities (round-off, amplified by
    // the thermostat if left) goes into V; the frame drifts with V
    for (int a = 0; a < DIM; a++) {
      mean[a] /= n;
      D[a] += V[a] * p.dt;
      V[a] += mean[a];
    }
  }
  double kin = 0.0;
  for (int k = 0; k < n; k++) {
    Particle<DIM> &q = part[k];
    for (int a = 0; a < DIM; a++) {
      if constexpr (THERMO == FixEDMD::GAUSSIAN) q.v[a] -= mean[a];
      kin += q.v[a] * q.v[a];
      // wrapped into [boxlo, boxhi), which Domain::pbc() leaves as it is
      const double lo = p.lo[a], hi = p.hi[a], len = p.len[a];
      double xa = q.x[a];
      if constexpr (THERMO == FixEDMD::GAUSSIAN) xa += D[a];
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
      v[DIM * k + a] = (THERMO == FixEDMD::GAUSSIAN) ? V[a] + q.v[a] : q.v[a];
    }
    if constexpr (TC) {
      tlast[k] -= p.dt;
      tl[k] = tlast[k];
    }
  }
  kin *= 0.5;
  if constexpr (THERMO == FixEDMD::GAUSSIAN) {
    // energy balance of the step: injected = kin(end) - kin(start) + dissipated
    tally.injected += kin - kin0 + tally.dissipated;
  }
  kin0 = kin;
  if constexpr (WALLED || THERMO == FixEDMD::NOISE) set_clock(clock + p.dt, (double) nimpact);
  if constexpr (THERMO == FixEDMD::GAUSSIAN) {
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
  std::vector<int> cin(n), start(ncells + 1, 0), cc((size_t) DIM * n);
  for (int k = 0; k < n; k++) {
    for (int a = 0; a < DIM; a++) {
      const int ca = (int) std::floor((x[DIM * k + a] - p.lo[a]) / w[a]);
      const int pad = (WALLED && a == 0) ? 1 : 0;    // the empty layers beyond the walls
      cc[DIM * k + a] = std::min(p.ncell[a] - 1 - pad, std::max(pad, ca));
    }
    cin[k] = cell_index(&cc[DIM * k]);
    ++start[cin[k] + 1];
  }
  for (int c = 0; c < ncells; c++) start[c + 1] += start[c];
  for (int k = 0; k < n; k++) order[start[cin[k]]++] = k;

  part.assign(n, Particle<DIM>());
  slot.assign(n, Slot());
  image.assign((size_t) DIM * n, 0);
  head.assign(ncells, -1);
  tlast.assign(TC ? n : 0, NEVER);
  for (int a = 0; a < DIM; a++) {
    V[a] = 0.0;
    D[a] = 0.0;
  }
  if constexpr (THERMO == FixEDMD::GAUSSIAN) {
    for (int k = 0; k < n; k++)
      for (int a = 0; a < DIM; a++) V[a] += v[DIM * k + a];
    for (int a = 0; a < DIM; a++) V[a] /= n;
  }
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
  for (int e = n - 1; e >= 0; e--) cell_insert(e, cell_index(part[e].c));
  kin0 = 0.5 * kin;
  for (int e = 0; e < n; e++) predict_all(e, 0.0);
  heap.build(slot.data(), n);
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
    const double va = v[a] - V[a];
    kin0 += 0.5 * (va * va - q.v[a] * q.v[a]);
    q.v[a] = va;
  }
  ++q.count;
  predict_all(k, 0.0);
  schedule(k);
}

// all atoms at time 0 (after load or finish_step)
template <int DIM, int THERMO, bool TC>
bool EngineT<DIM, THERMO, TC>::find_overlap(double tol, int &io, int &jo, double &dist) const
{
  const double lim = p.sigma * (1.0 - tol), lim2 = lim * lim;
  for (int i = 0; i < p.n; i++) {
    const int *c = part[i].c;
    int idx[DIM][3];
    double sh[DIM][3];
    for (int a = 0; a < DIM; a++)
      for (int o = -1; o <= 1; o++) neighbour_cells(c, a, a, o, idx[a][o + 1], sh[a][o + 1]);
    const int ncomb = (DIM == 2) ? 9 : 27;
    for (int m = 0; m < ncomb; m++) {
      int o[3] = {m % 3, (m / 3) % 3, m / 9}, cell = 0;
      double shift[3];
      for (int a = DIM - 1; a >= 0; a--) {
        cell = cell * p.ncell[a] + idx[a][o[a]];
        shift[a] = sh[a][o[a]];
      }
      for (int j = head[cell]; j >= 0; j = part[j].next) {
        if (j <= i) continue;
        double r2 = 0.0;
        for (int a = 0; a < DIM; a++) {
          const double d = part[j].x[a] + shift[a] - part[i].x[a];
          r2 += d * d;
        }
        if (r2 < lim2) {
          io = i;
          jo = j;
          dist = std::sqrt(r2);
          return true;
        }
      }
    }
  }
  return false;
}

template <int DIM, int THERMO>
std::unique_ptr<Engine> new_engine_tc(const Params &p, bool tc)
{
  if (tc) return std::unique_ptr<Engine>(new EngineT<DIM, THERMO, true>(p));
  return std::unique_ptr<Engine>(new EngineT<DIM, THERMO, false>(p));
}

template <int DIM>
std::unique_ptr<Engine> new_engine_dim(const Params &p, int drive, bool tc)
{
  switch (drive) {
    case FixEDMD::GAUSSIAN: return new_engine_tc<DIM, FixEDMD::GAUSSIAN>(p, tc);
    case FixEDMD::NOISE: return new_engine_tc<DIM, FixEDMD::NOISE>(p, tc);
    case FixEDMD::SINE: return new_engine_tc<DIM, FixEDMD::SINE>(p, tc);
    case FixEDMD::SAWTOOTH: return new_engine_tc<DIM, FixEDMD::SAWTOOTH>(p, tc);
    case FixEDMD::THERMAL: return new_engine_tc<DIM, FixEDMD::THERMAL>(p, tc);
    default: return new_engine_tc<DIM, FixEDMD::NONE>(p, tc);
  }
}

std::unique_ptr<Engine> new_engine(const Params &p, int dim, int drive, bool tc)
{
  return dim == 2 ? new_engine_dim<2>(p, drive, tc) : new_engine_dim<3>(p, drive, tc);
}

}    // namespace

/* ======================================================================
   the fix
   ====================================================================== */

FixEDMD::FixEDMD(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), alpha(-1.0), sigma(1.0), gamma(0.0), xi2(0.0), tau_k(0.0), tc(0.0),
    cell_request(0.0),
    drive(NONE), check(0), rebuild_every(0), amplitude(0.0), omega(0.0), vwall(0.0), twall(0.0),
    alpha_w(1.0), x0(0.0), x0_set(0), seed(0), xhi_elastic(0), injected(0.0), dissipated(0.0),
    ncoll(0.0), ncross(0.0), nstale(0.0), nelastic(0.0), events_last(0.0), clock(0.0),
    nwall(0.0), nwall_hi(0.0), nkicks(0.0), power_last(0.0),
    rebuild_pending(true), engine_stale(true), n(0), mass_atom(1.0), box{0, 0, 0, 0, 0, 0},
    tlast_atom(nullptr), nmax_atom(0)
{
  const char *usage = "fix ID group edmd alpha A [diameter sigma] [thermostat none|gaussian "
                      "gamma|noise xi2 S] [kick tau_k] [xlo sine A omega|sawtooth V|thermal T0] "
                      "[xhi elastic] [alpha_w a] [position x0] [seed S] [tc t_c] [check yes|no] "
                      "[cell s] [rebuild restart|every]";
  int iarg = 3;
  auto value = [&](const char *kw) -> const char * {
    if (iarg + 1 >= narg)
      error->all(FLERR, "Fix edmd: keyword {} needs a value; usage: {}", kw, usage);
    return arg[iarg + 1];
  };
  bool cell_set = false;
  // a positive number after keyword kw (iarg: the keyword's position + offset - 1)
  auto positive = [&](const char *name, int offset) {
    if (iarg + offset >= narg)
      error->all(FLERR, "Fix edmd: {} needs a value; usage: {}", name, usage);
    const char *v = arg[iarg + offset];
    const double x = utils::numeric(FLERR, v, false, lmp);
    if (!(x > 0.0))
      error->all(FLERR, "Fix edmd: {} = {} is invalid, valid range is {} > 0", name, v, name);
    return x;
  };
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    if (kw == "alpha") {
      const char *s = value("alpha");
      alpha = utils::numeric(FLERR, s, false, lmp);
      if (!(alpha > 0.0 && alpha <= 1.0))
        error->all(FLERR, "Fix edmd: alpha = {} is invalid, valid range is 0 < alpha <= 1", s);
      iarg += 2;
    } else if (kw == "diameter") {
      const char *s = value("diameter");
      sigma = utils::numeric(FLERR, s, false, lmp);
      if (!(sigma > 0.0))
        error->all(FLERR, "Fix edmd: diameter = {} is invalid, valid range is diameter > 0", s);
      iarg += 2;
    } else if (kw == "thermostat") {
      const std::string kind = value("thermostat");
      if (kind == "none") {
        iarg += 2;
      } else if (kind == "gaussian") {
        iarg += 1;
        const char *s = value("thermostat gaussian");
        if (drive != NONE)
          error->all(FLERR, "Fix edmd: thermostat gaussian and the wall xlo exclude each other");
        drive = GAUSSIAN;
        gamma = utils::numeric(FLERR, s, false, lmp);
        if (!(gamma > 0.0))
          error->all(FLERR, "Fix edmd: thermostat gaussian gamma = {} is invalid, valid range "
                            "is gamma > 0", s);
        iarg += 2;
      } else if (kind == "noise") {
        if (drive >= SINE)
          error->all(FLERR, "Fix edmd: thermostat noise and the wall xlo exclude each other");
        drive = NOISE;
        xi2 = positive("thermostat noise xi2", 2);
        if (iarg + 3 >= narg)
          error->all(FLERR, "Fix edmd: thermostat noise needs a seed S; usage: {}", usage);
        seed = utils::inumeric(FLERR, arg[iarg + 3], false, lmp);
        if (seed <= 0)
          error->all(FLERR, "Fix edmd: thermostat noise seed = {} is invalid, valid range is "
                            "seed > 0", arg[iarg + 3]);
        iarg += 4;
      } else
        error->all(FLERR, "Fix edmd: thermostat '{}' is unknown (valid: none, gaussian, noise)",
                   kind);
    } else if (kw == "kick") {
      tau_k = positive("kick", 1);
      iarg += 2;
    } else if (kw == "xlo") {
      const std::string mode = value("xlo");
      if (drive == GAUSSIAN || drive == NOISE)
        error->all(FLERR, "Fix edmd: the wall xlo and thermostat {} exclude each other",
                   drive == GAUSSIAN ? "gaussian" : "noise");
      if (mode == "sine") {
        drive = SINE;
        if (iarg + 2 >= narg) error->all(FLERR, "Fix edmd: xlo sine needs A; usage: {}", usage);
        amplitude = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
        if (!(amplitude >= 0.0))
          error->all(FLERR, "Fix edmd: xlo sine A = {} is invalid, valid range is A >= 0",
                     arg[iarg + 2]);
        omega = positive("xlo sine omega", 3);
        iarg += 4;
      } else if (mode == "sawtooth") {
        drive = SAWTOOTH;
        vwall = positive("xlo sawtooth V", 2);
        iarg += 3;
      } else if (mode == "thermal") {
        drive = THERMAL;
        twall = positive("xlo thermal T0", 2);
        iarg += 3;
      } else
        error->all(FLERR, "Fix edmd: xlo mode = {} is invalid (valid: sine, sawtooth, thermal)",
                   mode);
    } else if (kw == "xhi") {
      const std::string mode = value("xhi");
      if (mode != "elastic")
        error->all(FLERR, "Fix edmd: xhi = {} is invalid (valid: elastic)", mode);
      xhi_elastic = 1;
      iarg += 2;
    } else if (kw == "alpha_w") {
      const char *s = value("alpha_w");
      alpha_w = utils::numeric(FLERR, s, false, lmp);
      if (!(alpha_w > 0.0 && alpha_w <= 1.0))
        error->all(FLERR, "Fix edmd: alpha_w = {} is invalid, valid range is 0 < alpha_w <= 1", s);
      iarg += 2;
    } else if (kw == "position") {
      x0 = utils::numeric(FLERR, value("position"), false, lmp);
      x0_set = 1;
      iarg += 2;
    } else if (kw == "seed") {
      const char *s = value("seed");
      seed = utils::inumeric(FLERR, s, false, lmp);
      if (seed <= 0)
        error->all(FLERR, "Fix edmd: seed = {} is invalid, valid range is seed > 0", s);
      iarg += 2;
    } else if (kw == "tc") {
      const char *s = value("tc");
      tc = utils::numeric(FLERR, s, false, lmp);
      if (!(tc > 0.0))
        error->all(FLERR, "Fix edmd: tc = {} is invalid, valid range is tc > 0", s);
      iarg += 2;
    } else if (kw == "check") {
      const std::string s = value("check");
      if (s == "yes")
        check = 1;
      else if (s == "no")
        check = 0;
      else
        error->all(FLERR, "Fix edmd: check = {} is invalid (valid: yes, no)", s);
      iarg += 2;
    } else if (kw == "cell") {
      const char *s = value("cell");
      cell_request = utils::numeric(FLERR, s, false, lmp);
      cell_set = true;
      iarg += 2;
    } else if (kw == "rebuild") {
      const std::string s = value("rebuild");
      if (s == "restart")
        rebuild_every = 0;
      else if (s == "every")
        rebuild_every = 1;
      else
        error->all(FLERR, "Fix edmd: rebuild = {} is invalid (valid: restart, every)", s);
      iarg += 2;
    } else
      error->all(FLERR, "Fix edmd: unknown keyword '{}'; usage: {}", kw, usage);
  }
  if (alpha < 0.0) error->all(FLERR, "Fix edmd: missing required keyword alpha; usage: {}", usage);
  const bool walls = drive >= SINE;
  if (walls && !xhi_elastic)
    error->all(FLERR, "Fix edmd: the wall xlo needs the wall xhi elastic opposite it");
  if (xhi_elastic && !walls)
    error->all(FLERR, "Fix edmd: the wall xhi elastic needs a driving wall xlo (sine, sawtooth "
                      "or thermal)");
  if (drive == THERMAL && seed <= 0)
    error->all(FLERR, "Fix edmd: xlo thermal needs keyword seed S (S > 0)");
  if (!walls && (x0_set || (seed > 0 && drive != NOISE) || alpha_w != 1.0))
    error->all(FLERR, "Fix edmd: keywords position, seed and alpha_w belong to the wall xlo, "
                      "which is not given");
  if (tau_k > 0.0 && drive != NOISE)
    error->all(FLERR, "Fix edmd: keyword kick belongs to thermostat noise, which is not given");
  if (cell_set && !(cell_request >= sigma))
    error->all(FLERR, "Fix edmd: cell = {} is invalid, valid range is cell >= diameter = {}",
               cell_request, sigma);

  scalar_flag = 1;
  extscalar = 1;
  vector_flag = 1;
  size_vector = 12;
  extvector = -1;
  extlist = new int[12]{1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 1, 1};
  global_freq = 1;
  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;
  time_integrate = 1;
  nevery = 1;
  dynamic_group_allow = 0;

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) tlast_atom[i] = NEVER;
}

FixEDMD::~FixEDMD()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  delete[] extlist;
  free(tlast_atom);
}

int FixEDMD::setmask()
{
  return INITIAL_INTEGRATE;
}

/* ---------------------------------------------------------------------- */

void FixEDMD::init()
{
  GranFluct::require_units_lj(lmp, "Fix", style);
  GranFluct::require_one_rank(lmp, style);
  if (domain->triclinic)
    error->all(FLERR, "Fix edmd needs an orthogonal box, found a triclinic one");
  const char *axes = "xyz";
  const bool walls = drive >= SINE;
  if (walls && domain->xperiodic)
    error->all(FLERR, "Fix edmd: the walls xlo/xhi need a non-periodic x (boundary f p p)");
  for (int a = walls ? 1 : 0; a < domain->dimension; a++)
    if (!domain->periodicity[a])
      error->all(FLERR, "Fix edmd needs a box periodic along {} (boundary {}){}", axes[a],
                 walls ? "f p p" : "p p p", walls ? "" : ", or the walls xlo and xhi along x");
  if (walls) {
    const double face = domain->boxlo[0];
    if (!x0_set) x0 = face + amplitude;
    if (x0 - amplitude < face - 1e-12 * (1.0 + std::fabs(face)))
      error->all(FLERR, "Fix edmd: the wall xlo (position {} amplitude {}) leaves the box face "
                        "at {}", x0, amplitude, face);
    if (x0 + amplitude + 0.5 * sigma >= domain->boxhi[0])
      error->all(FLERR, "Fix edmd: the wall xlo (position {} amplitude {}) leaves no room below "
                        "the wall xhi at {}", x0, amplitude, domain->boxhi[0]);
  }
  // refuse a second integrator of the same atoms: fix edmd moves them itself
  const int *mask = atom->mask;
  for (Fix *f : modify->get_fix_list()) {
    if (f == this) continue;
    const bool integrates = f->time_integrate != 0;
    const bool collides = strcmp(f->style, "dsmc") == 0 || strcmp(f->style, "edmd") == 0;
    if (!integrates && !collides) continue;
    int shared = 0;
    for (int i = 0; i < atom->nlocal && !shared; i++)
      shared = (mask[i] & groupbit) && (mask[i] & f->groupbit);
    if (shared)
      error->all(FLERR, "Fix edmd moves the atoms of group {} itself, but fix {} (style {}) also "
                        "{} some of them: remove it (do not use fix nve with fix edmd)",
                 group->names[igroup], f->id, f->style, integrates ? "integrates" : "collides");
  }
  reset_dt();
}

void FixEDMD::reset_dt()
{
  engine_stale = true;    // the calendar's internal time depends on dt
}

/* ----------------------------------------------------------------------
   the group's atoms, their masses and radii, the box and the cells
------------------------------------------------------------------------- */

void FixEDMD::check_setup()
{
  const bigint count = group->count(igroup);
  const bigint least = drive == GAUSSIAN ? 2 : 1;    // a centre-of-mass frame needs two
  if (count < least)
    error->all(FLERR, "Fix edmd{} needs at least {} atoms in the group, found {}",
               drive == GAUSSIAN ? " with thermostat gaussian" : "", least, count);
  n = (int) count;
  const double *rmass = atom->rmass, *mass = atom->mass, *radius = atom->radius;
  const int *type = atom->type, *mask = atom->mask;
  const tagint *tag = atom->tag;
  double mmin = 1e300, mmax = -1e300;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double m = rmass ? rmass[i] : mass[type[i]];
    mmin = std::min(mmin, m);
    mmax = std::max(mmax, m);
    if (radius && std::fabs(2.0 * radius[i] - sigma) > 1e-12 * sigma)
      error->all(FLERR, "Fix edmd: atom {} has diameter {}, fix edmd uses diameter {} for all "
                        "atoms (keyword diameter, default 1)", tag[i], 2.0 * radius[i], sigma);
  }
  if (mmax > mmin * (1.0 + 1e-12))
    error->all(FLERR, "Fix edmd needs equal masses in the group, found {} to {}", mmin, mmax);
  mass_atom = mmin;
  if (!atom->tag_enable) error->all(FLERR, "Fix edmd needs atom IDs");
}

/* ---------------------------------------------------------------------- */

void FixEDMD::map_atoms()
{
  const int *mask = atom->mask;
  const tagint *tag = atom->tag;
  std::vector<std::pair<long, int>> order;
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit) order.emplace_back((long) tag[i], i);
  if ((int) order.size() != n)
    error->all(FLERR, "Fix edmd: the group had {} atoms, now {}: atoms may not be added or lost "
                      "during a run", n, order.size());
  std::sort(order.begin(), order.end());
  if ((int) tags.size() != n) {    // the first time: ascending tags
    tags.resize(n);
    for (int k = 0; k < n; k++) tags[k] = order[k].first;
  }
  local.resize(n);
  for (int k = 0; k < n; k++) {
    auto it = std::lower_bound(order.begin(), order.end(), std::make_pair(tags[k], -1));
    if (it == order.end() || it->first != tags[k])
      error->all(FLERR, "Fix edmd: atom {} left the group during a run", tags[k]);
    local[k] = it->second;
  }
}

// the engine's atoms are still at these local indices (LAMMPS sorts atoms now and then)
bool FixEDMD::mapping_valid() const
{
  const tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  for (int k = 0; k < n; k++)
    if (local[k] >= nlocal || (long) tag[local[k]] != tags[k]) return false;
  return true;
}

// a[k] <- a[order[k]] (blocks of width values)
template <class T>
static void permute(const std::vector<int> &order, std::vector<T> &a, int width = 1)
{
  std::vector<T> b(a.size());
  for (size_t k = 0; k < order.size(); k++)
    for (int m = 0; m < width; m++) b[width * k + m] = a[width * (size_t) order[k] + m];
  a.swap(b);
}

/* ----------------------------------------------------------------------
   atoms -> engine: a fresh calendar from the atoms' state alone (canonical: a run
   resumed from a restart file does the same)
------------------------------------------------------------------------- */

void FixEDMD::rebuild()
{
  const int dim = domain->dimension;
  // the atoms in ascending tag order (the engine's order is its own business)
  std::vector<std::pair<long, int>> byTag(n);
  for (int k = 0; k < n; k++) byTag[k] = {tags[k], local[k]};
  std::sort(byTag.begin(), byTag.end());
  for (int k = 0; k < n; k++) {
    tags[k] = byTag[k].first;
    local[k] = byTag[k].second;
  }
  double **x = atom->x, **v = atom->v;
  const imageint *image = atom->image;
  xw.resize((size_t) dim * n);
  vw.resize((size_t) dim * n);
  imgw.resize((size_t) dim * n);
  tw.assign(n, NEVER);
  for (int k = 0; k < n; k++) {
    const int i = local[k];
    const int img[3] = {(int) (image[i] & IMGMASK) - IMGMAX,
                        (int) (image[i] >> IMGBITS & IMGMASK) - IMGMAX,
                        (int) (image[i] >> IMG2BITS) - IMGMAX};
    for (int a = 0; a < dim; a++) {
      xw[dim * k + a] = x[i][a];
      vw[dim * k + a] = v[i][a];
      imgw[dim * k + a] = img[a];
    }
    tw[k] = tlast_atom[i];
  }
  std::vector<int> order(n);
  engine->set_clock(clock, drive == NOISE ? nkicks : nwall);
  engine->load(xw.data(), vw.data(), imgw.data(), tw.data(), order.data());
  // everything in the engine's order from now on
  permute(order, tags);
  permute(order, local);
  permute(order, tw);
  permute(order, xw, dim);
  permute(order, vw, dim);
  permute(order, imgw, dim);
  engine->set_labels(tags.data());
  rebuild_pending = false;
}

/* ----------------------------------------------------------------------
   changes made by others since the last step: a moved atom (or, with the Gaussian
   thermostat, whose centre-of-mass frame a kick changes, any change) rebuilds the
   calendar; a changed velocity goes through the engine's kick hook
------------------------------------------------------------------------- */

void FixEDMD::pick_up_changes()
{
  const int dim = domain->dimension;
  double **x = atom->x, **v = atom->v;
  bool moved = false, kicked = false;
  for (int k = 0; k < n && !moved; k++) {
    const int i = local[k];
    for (int a = 0; a < dim; a++) {
      moved |= x[i][a] != xw[dim * k + a];
      kicked |= v[i][a] != vw[dim * k + a];
    }
  }
  if (moved || (kicked && drive == GAUSSIAN)) {
    rebuild();
    return;
  }
  if (!kicked) return;
  for (int k = 0; k < n; k++) {
    const int i = local[k];
    bool changed = false;
    for (int a = 0; a < dim; a++) changed |= v[i][a] != vw[dim * k + a];
    if (!changed) continue;
    for (int a = 0; a < dim; a++) vw[dim * k + a] = v[i][a];
    engine->kick(k, &vw[dim * k]);
  }
}

/* ----------------------------------------------------------------------
   engine -> atoms (xw, vw, imgw, tw were written by the engine)
------------------------------------------------------------------------- */

void FixEDMD::write_atoms()
{
  const int dim = domain->dimension;
  double **x = atom->x, **v = atom->v;
  imageint *image = atom->image;
  for (int k = 0; k < n; k++) {
    const int i = local[k];
    int img[3] = {(int) (image[i] & IMGMASK) - IMGMAX,
                  (int) (image[i] >> IMGBITS & IMGMASK) - IMGMAX,
                  (int) (image[i] >> IMG2BITS) - IMGMAX};
    for (int a = 0; a < dim; a++) {
      x[i][a] = xw[dim * k + a];
      v[i][a] = vw[dim * k + a];
      img[a] = imgw[dim * k + a];
    }
    image[i] = ((imageint) (img[2] + IMGMAX) & IMGMASK) << IMG2BITS |
        ((imageint) (img[1] + IMGMAX) & IMGMASK) << IMGBITS |
        ((imageint) (img[0] + IMGMAX) & IMGMASK);
    if (tc > 0.0) tlast_atom[i] = tw[k];
  }
}

/* ---------------------------------------------------------------------- */

void FixEDMD::check_overlaps(const char *when)
{
  const double tol = 1e-10;
  int i, j;
  double dist;
  if (!engine->find_overlap(tol, i, j, dist)) return;
  error->one(FLERR, "Fix edmd: atoms {} and {} overlap {}: distance {:.17g} < diameter {} "
                    "(1 - {}){}", tags[i], tags[j], when, dist, sigma, tol,
             update->ntimestep == 0 || strstr(when, "setup")
                 ? "; start from positions without overlaps (a lattice, or create_atoms ... "
                   "overlap)"
                 : "");
}

// the white-noise kick interval by default: the time in which the noise injects
// KICK_HEATING of the kinetic energy, KICK_HEATING T/(m xi2) (the injection per atom is
// m d xi2/2, its kinetic energy d T/2), at most KICK_MAX_MFT Enskog mean free times 1/nu,
// nu = 2 n sigma chi sqrt(pi T/m) (2D, Henderson's chi) or 4 n sigma^2 chi sqrt(pi T/m)
// (3D, Carnahan-Starling), at the atoms' kinetic temperature now
double FixEDMD::default_kick_interval() const
{
  const int dim = domain->dimension;
  double volume = 1.0;
  for (int a = 0; a < dim; a++) volume *= domain->prd[a];
  double sum = 0.0;
  double **v = atom->v;
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit)
      for (int a = 0; a < dim; a++) sum += v[i][a] * v[i][a];
  const double T = mass_atom * sum / (dim * std::max(n - 1, 1));
  if (!(T > 0.0))
    error->all(FLERR, "Fix edmd: the atoms are at rest, so the default kick interval (from the "
                      "mean free time) is undefined: give keyword kick tau_k");
  const double nd = n / volume;
  double nu;
  if (dim == 2) {
    const double eta = M_PI * nd * sigma * sigma / 4.0;
    const double chi = (1.0 - 7.0 * eta / 16.0) / ((1.0 - eta) * (1.0 - eta));
    nu = 2.0 * nd * sigma * chi * std::sqrt(M_PI * T / mass_atom);
  } else {
    const double eta = M_PI * nd * sigma * sigma * sigma / 6.0;
    const double chi = (1.0 - 0.5 * eta) / std::pow(1.0 - eta, 3);
    nu = 4.0 * nd * sigma * sigma * chi * std::sqrt(M_PI * T / mass_atom);
  }
  return std::min(KICK_HEATING * T / (mass_atom * xi2), KICK_MAX_MFT / nu);
}

// the driving wall's position at time t (distance units; the xlo face without walls)
double FixEDMD::wall_position(double t) const
{
  if (drive < SINE) return domain->boxlo[0];
  return drive == SINE ? x0 + amplitude * std::sin(omega * t) : x0;
}

// every atom in front of both walls (at setup: the input's positions)
void FixEDMD::check_walls()
{
  if (drive < SINE) return;
  const int dim = domain->dimension;
  const double wall = wall_position(clock), r = 0.5 * sigma;
  const double hi = domain->boxhi[0] - XHI_MARGIN * (1.0 + std::fabs(domain->boxhi[0]));
  const double tol = 1e-10 * sigma;
  for (int k = 0; k < n; k++) {
    const double xa = xw[dim * k];
    if (xa - r < wall - tol || xa > hi)
      error->one(FLERR, "Fix edmd: atom {} at x = {:.17g} is not between the walls (contact "
                        "with the wall xlo at x = {} + {}, the wall xhi at {}): start the atoms "
                        "in front of the walls", tags[k], xa, wall, r, hi);
  }
}

void FixEDMD::setup(int)
{
  check_setup();
  tags.clear();
  map_atoms();
  make_engine();
  rebuild();
  check_overlaps("at setup");
  check_walls();
  events_last = 0.0;
}

/* ----------------------------------------------------------------------
   the engine for this box, timestep and group
------------------------------------------------------------------------- */

void FixEDMD::make_engine()
{
  const int dim = domain->dimension;
  Params p;
  p.n = n;
  p.sigma = sigma;
  p.alpha = alpha;
  p.gamma = gamma;
  p.tc = tc;
  p.dt = update->dt;
  if (drive == GAUSSIAN) {
    p.growth = std::exp(gamma * p.dt);
    p.step_time = std::expm1(gamma * p.dt) / gamma;
  } else {
    p.growth = 1.0;
    p.step_time = p.dt;
  }
  p.max_collisions = (double) COLLISIONS_PER_ATOM_MAX * n;
  // cells: side >= sigma (1 + 1e-10), about 0.6 (2D) or 0.2 (3D) atoms each (the fastest
  // at n = 0.04-0.6, bench/bench_edmd.py), >= 3 per side
  double volume = 1.0;
  for (int a = 0; a < dim; a++) volume *= domain->prd[a];
  const double side_min = sigma * (1.0 + 1e-10);
  const double side_auto = std::pow((dim == 2 ? 0.6 : 0.2) * volume / n, 1.0 / dim);
  const double side = std::max(side_min, cell_request > 0.0 ? cell_request : side_auto);
  double ncells = 1.0;
  const char *axes = "xyz";
  for (int a = 0; a < dim; a++) {
    const double len = domain->prd[a];
    p.lo[a] = box[a] = domain->boxlo[a];
    p.hi[a] = box[3 + a] = domain->boxhi[a];
    p.len[a] = len;
    int nmax = (int) std::min(1e9, std::floor(len / side_min));
    while (nmax > 0 && len / nmax < side_min) --nmax;
    // periodic: >= 3 cells, so that the 3 neighbours along a side are distinct images;
    // between walls one cell will do (the padding layers are the neighbours)
    const int least = (a == 0 && drive >= SINE) ? 1 : 3;
    if (nmax < least)
      error->all(FLERR, "Fix edmd: the box side along {} ({}) holds fewer than {} cells of side "
                        "diameter = {}: make the box at least {} diameters wide", axes[a], len,
                 least, sigma, least);
    p.ncell[a] = std::max(least, std::min(nmax, (int) std::min(1e9, std::floor(len / side))));
    ncells *= p.ncell[a];
  }
  if (ncells > 64.0 * n + 4096.0)
    error->all(FLERR, "Fix edmd: cell = {} gives {} cells for {} atoms (more than 64 per atom): "
                      "use a larger cell", cell_request, ncells, n);
  if (drive >= SINE) {
    // walls: the x cells end at the walls, with an empty layer beyond each (so that the
    // neighbour scans need no test); the driving wall's laws and reach
    const double wx = p.len[0] / p.ncell[0];
    p.lo[0] -= wx;
    p.hi[0] += wx;
    p.len[0] += 2.0 * wx;
    p.ncell[0] += 2;
    p.x0 = x0;
    p.amplitude = amplitude;
    p.omega = omega;
    p.vwall = vwall;
    p.thermal_speed = std::sqrt(twall / mass_atom);
    p.alpha_w = alpha_w;
    p.radius = 0.5 * sigma;
    // just inside the face: LAMMPS loses an atom at x >= xhi of a non-periodic box
    p.xhi_wall = domain->boxhi[0] - XHI_MARGIN * (1.0 + std::fabs(domain->boxhi[0]));
    p.reach = std::min(p.ncell[0] - 1,
                       (int) std::floor((x0 + amplitude + p.radius - p.lo[0]) / wx) + 2);
    p.key = GranFluct::mix64((uint64_t) seed + 0x5bd1e995ULL);
  }
  if (drive == NOISE) {
    if (!(tau_k > 0.0)) tau_k = default_kick_interval();
    p.tau_k = tau_k;
    p.kick_sd = std::sqrt(xi2 * tau_k);
    p.key = GranFluct::mix64((uint64_t) seed + 0x27d4eb2fULL);
  }
  engine = new_engine(p, dim, drive, tc > 0.0);
  engine_stale = false;
}

/* ---------------------------------------------------------------------- */

void FixEDMD::raise_step_error(int status)
{
  if (status == TOO_MANY_COLLISIONS) {
    if (tc > 0.0)
      error->one(FLERR, "Fix edmd: more than {} collisions per atom in step {}: use a shorter "
                        "timestep or a larger tc", COLLISIONS_PER_ATOM_MAX, update->ntimestep);
    error->one(FLERR, "Fix edmd: more than {} collisions per atom in step {}: inelastic "
                      "collapse? use the TC model (keyword tc t_c) or a shorter timestep",
               COLLISIONS_PER_ATOM_MAX, update->ntimestep);
  }
  error->one(FLERR, "Fix edmd: more than {} events at one instant in step {}: the dynamics is "
                    "stuck (inelastic collapse? use the TC model, keyword tc t_c)",
             100L * n + 10000, update->ntimestep);
}

void FixEDMD::initial_integrate(int)
{
  for (int a = 0; a < domain->dimension; a++)
    if (domain->boxlo[a] != box[a] || domain->boxhi[a] != box[3 + a])
      error->all(FLERR, "Fix edmd: the box changed during a run; fix edmd needs a fixed box");
  if (!mapping_valid()) map_atoms();
  if (engine_stale) {
    make_engine();
    rebuild();
  } else if (rebuild_pending || rebuild_every)
    rebuild();
  else
    pick_up_changes();

  Tally tally;
  const int status = engine->advance(tally);
  if (status != OK) raise_step_error(status);
  engine->finish_step(xw.data(), vw.data(), imgw.data(), tw.data(), tally);
  write_atoms();

  injected += mass_atom * tally.injected;
  dissipated += mass_atom * tally.dissipated;
  ncoll += tally.ncoll;
  ncross += tally.ncross;
  nstale += tally.nstale;
  nelastic += tally.nelastic;
  nwall += tally.wall;
  nwall_hi += tally.wall_hi;
  nkicks += tally.kicks;
  power_last = mass_atom * tally.injected / update->dt;
  events_last = tally.events;
  clock += update->dt;
  if (check) {
    check_overlaps(fmt::format("at step {}", update->ntimestep).c_str());
    check_walls();
  }
  // a restart file written at this step holds the atoms' state only: the next step
  // starts from a calendar rebuilt from it, as a run resumed from that file does
  if (output->restart_flag && output->next_restart == update->ntimestep) rebuild_pending = true;
}

/* ---------------------------------------------------------------------- */

double FixEDMD::compute_scalar()
{
  return injected;
}

double FixEDMD::compute_vector(int i)
{
  switch (i) {
    case 0: return dissipated;
    case 1: return ncoll;
    case 2: return ncross;
    case 3: return injected;
    case 4: return events_last;
    case 5: return nstale;
    case 6: return nelastic;
    case 7: return nwall;
    case 8: return power_last;
    case 9: return wall_position(clock);
    case 10: return nkicks;
    case 11: return nwall_hi;
    default: return 0.0;
  }
}

/* ---------------------------------------------------------------------- */

void FixEDMD::write_restart(FILE *fp)
{
  const double list[NRESTART] = {injected, dissipated, ncoll, ncross,    events_last, nstale,
                                 nelastic, nwall,      nwall_hi, nkicks, clock,       tau_k};
  GranFluct::write_record(lmp, fp, RESTART_LAYOUT, list, NRESTART);
}

void FixEDMD::restart(char *buf)
{
  double list[NRESTART];
  GranFluct::read_record(lmp, buf, style, RESTART_LAYOUT, list, NRESTART);
  injected = list[0];
  dissipated = list[1];
  ncoll = list[2];
  ncross = list[3];
  events_last = list[4];
  nstale = list[5];
  nelastic = list[6];
  nwall = list[7];
  nwall_hi = list[8];
  nkicks = list[9];
  clock = list[10];
  if (drive == NOISE && !(tau_k > 0.0)) tau_k = list[11];    // the run's default interval
}

/* ----------------------------------------------------------------------
   per-atom state: the time of the atom's last collision (relative to the end of the
   last step), for the TC model
------------------------------------------------------------------------- */

void FixEDMD::grow_arrays(int nmax)
{
  auto *p = (double *) realloc(tlast_atom, sizeof(double) * std::max(nmax, 1));
  if (!p) error->one(FLERR, "Fix edmd: out of memory for {} atoms", nmax);
  tlast_atom = p;
  for (int i = nmax_atom; i < nmax; i++) tlast_atom[i] = NEVER;
  nmax_atom = nmax;
}

void FixEDMD::copy_arrays(int i, int j, int)
{
  tlast_atom[j] = tlast_atom[i];
}

void FixEDMD::set_arrays(int i)
{
  tlast_atom[i] = NEVER;
}

int FixEDMD::pack_restart(int i, double *buf)
{
  buf[0] = 2;    // the count, itself included (the convention of the per-atom records)
  buf[1] = tlast_atom[i];
  return 2;
}

void FixEDMD::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += (int) extra[nlocal][m];
  tlast_atom[nlocal] = extra[nlocal][m + 1];
}

int FixEDMD::size_restart(int)
{
  return 2;
}

int FixEDMD::maxsize_restart()
{
  return 2;
}

double FixEDMD::memory_usage()
{
  // particle, slot, calendar entry and ring heads (<= 4 per atom), images, the fix's copies
  const double per_atom = domain->dimension == 2 ? 64 + 32 + 24 + 16 + 4 * 2 + 8 * 5 : 96 + 32 +
      24 + 16 + 4 * 3 + 8 * 7;
  return sizeof(double) * nmax_atom + per_atom * n;
}
