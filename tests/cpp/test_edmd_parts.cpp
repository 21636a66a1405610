// Checks of fix edmd's engine without LAMMPS (src_fix/edmd_*): the calendar against a brute-force
// minimum under random updates and origin shifts; the pair prediction against the quadratic's
// root, its receding, overlapping and bounded cases; the cell lists' scan against a brute-force
// scan of the neighbour cells' atoms, and a periodic crossing; the walls' laws (elastic, thermal,
// sawtooth) and impact times; the white-noise kicks' mean and variance and the Gaussian time map;
// whole engines: an elastic periodic gas conserves its energy to round-off and never overlaps, a
// gas between a thermal and an elastic wall balances injected - dissipated = its energy change.
// Exact identities to round-off; statistical ones within 5 standard errors.  Exit status 0 when
// every check passes.
#include "edmd_calendar.h"
#include "edmd_cells.h"
#include "edmd_engine.h"
#include "edmd_thermostats.h"
#include "edmd_walls.h"
#include "granfluct_random.h"
#include "checks.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

using namespace LAMMPS_NS::EDMD;
using GranFluct::Xoshiro256pp;

/* ---------------------------------------------------------------------- */
// the calendar: top() is the least (key, atom) after any sequence of updates and shifts

static void test_calendar()
{
  const int n = 1000;
  Xoshiro256pp rng(11);
  std::vector<double> key(n);
  for (auto &k : key) k = rng.uniform() < 0.05 ? INF : 10.0 * rng.uniform();
  EventCalendar cal;
  cal.build(n, [&](int i) { return key[i]; });
  auto least = [&]() {
    int best = 0;
    for (int i = 1; i < n; i++)
      if (key[i] < key[best] || (key[i] == key[best] && i < best)) best = i;
    return best;
  };
  int wrong = 0;
  for (int step = 0; step < 200000; step++) {
    const int top = cal.top();
    if (top != least() || cal.top_key() != key[top]) ++wrong;
    // the earliest moves later (an event processed), a random atom changes (a prediction);
    // ties and INF keys included
    const double now = key[top];
    key[top] = rng.uniform() < 0.02 ? INF : now + 20.0 * rng.uniform() * rng.uniform();
    cal.update(top, key[top]);
    const int other = (int) (rng.uniform() * n);
    const double u = rng.uniform();
    key[other] = u < 0.01 ? INF : (u < 0.05 ? now : now + 5.0 * rng.uniform());
    if (now < INF) {
      cal.update(other, key[other]);
    } else {
      key[other] = INF;    // everything at INF: the calendar must say so
      cal.update(other, INF);
    }
    if (step % 5000 == 4999 && cal.top_key() < INF) {
      const double origin = cal.top_key();    // a step's end: keys from the new origin
      auto shift = [origin](double t) { return t - origin; };
      for (auto &k : key) k = shift(k);
      cal.transform(shift);
    }
  }
  check_true("calendar: top is the least (key, atom) over 2e5 updates", wrong == 0);
}

/* ---------------------------------------------------------------------- */
// the pair prediction

static void test_pair_time()
{
  const double r1[2] = {3.0, 0.0}, u1[2] = {-1.0, 0.0};
  check_close("pair_time: head-on at distance 3, speed 1", pair_time<2>(r1, u1, 1.0, 0.5, INF),
              2.5, 1e-15);
  const double u2[2] = {1.0, 0.0};
  check_true("pair_time: receding pair never collides", pair_time<2>(r1, u2, 1.0, 0.0, INF) == INF);
  const double r3[2] = {0.9, 0.0};
  check_true("pair_time: overlapping approaching pair collides now",
             pair_time<2>(r3, u1, 1.0, 4.0, INF) == 4.0);
  check_true("pair_time: a time well beyond the bound is rejected",
             pair_time<2>(r1, u1, 1.0, 0.0, 1.0) == INF);
  const double u4[2] = {-1.0, 1.2};    // misses: impact parameter > sigma
  check_true("pair_time: a miss", pair_time<2>(r1, u4, 1.0, 0.0, INF) == INF);
  // random pairs: |r + u s| = sigma at the predicted s, approaching there
  Xoshiro256pp rng(5);
  double worst = 0.0;
  int hits = 0;
  for (int k = 0; k < 100000; k++) {
    double r[3], u[3];
    for (int a = 0; a < 3; a++) {
      r[a] = 6.0 * rng.uniform() - 3.0;
      u[a] = 2.0 * rng.uniform() - 1.0;
    }
    if (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] <= 1.0) continue;
    const double t = pair_time<3>(r, u, 1.0, 0.0, INF);
    if (t == INF) continue;
    ++hits;
    double d2 = 0.0;
    for (int a = 0; a < 3; a++) d2 += (r[a] + u[a] * t) * (r[a] + u[a] * t);
    worst = std::max(worst, std::fabs(std::sqrt(d2) - 1.0));
  }
  check_true("pair_time: random 3D pairs hit (> 1 %)", hits > 1000);
  check_close("pair_time: contact distance at the predicted time", worst, 0.0, 1e-12);
}

/* ---------------------------------------------------------------------- */
// the cell lists

template <int DIM> static Params box_params(int n, double L, int ncell)
{
  Params p;
  p.n = n;
  for (int a = 0; a < DIM; a++) {
    p.lo[a] = 0.0;
    p.hi[a] = L;
    p.len[a] = L;
    p.ncell[a] = ncell;
  }
  return p;
}

template <int DIM> static void test_cells()
{
  const int n = 300, ncell = 8;
  const double L = 40.0, w = L / ncell;
  Params p = box_params<DIM>(n, L, ncell);
  CellGrid<DIM, false> grid(p);
  std::vector<Particle<DIM>> part(n + 1);    // and the ghost that ends the lists
  CellGrid<DIM, false>::make_ghost(part[n], n);
  Xoshiro256pp rng(3 + DIM);
  grid.clear(n);
  // random positions without overlaps (ties of collisions "now" would make the earliest
  // partner ambiguous), random velocities
  auto place = [&](int i, int upto) {
    for (bool free = false; !free;) {
      for (int a = 0; a < DIM; a++) part[i].x[a] = L * rng.uniform();
      free = true;
      for (int j = 0; j < upto; j++) {
        if (j == i) continue;
        double r2 = 0.0;
        for (int a = 0; a < DIM; a++) {
          const double d = grid.nearest(part[j].x[a] - part[i].x[a], a);
          r2 += d * d;
        }
        free = free && r2 > 1.0;
      }
    }
  };
  for (int i = 0; i < n; i++) {
    place(i, i);
    for (int a = 0; a < DIM; a++) part[i].v[a] = 2.0 * rng.uniform() - 1.0;
    part[i].t = 0.0;
    grid.coordinates(part[i].x, part[i].c);
    grid.insert(part.data(), i, grid.cell_index(part[i].c));
  }
  // the brute-force earliest collision of every atom against the scans'
  auto count_wrong = [&]() {
    int wrong = 0;
    for (int i = 0; i < n; i++) {
      Best best{INF, -1};
      grid.template scan_neighbours<true>(part.data(), i, 0.0, 0, best);
      // brute force over the atoms of the 3^d cells around i's, nearest image
      Best brute{INF, -1};
      for (int j = 0; j < n; j++) {
        if (j == i) continue;
        bool near = true;
        for (int a = 0; a < DIM; a++) {
          const int dc = ((part[j].c[a] - part[i].c[a]) % ncell + ncell) % ncell;
          near = near && (dc <= 1 || dc == ncell - 1);
        }
        if (!near) continue;
        double r[DIM], u[DIM];
        for (int a = 0; a < DIM; a++) {
          r[a] = grid.nearest(part[j].x[a] - part[i].x[a], a);
          u[a] = part[j].v[a] - part[i].v[a];
        }
        const double t = pair_time<DIM>(r, u, 1.0, 0.0, brute.t);
        if (t < brute.t) brute = Best{t, j};
      }
      if (best.j != brute.j || std::fabs(best.t - brute.t) > 1e-12 * (1.0 + brute.t)) ++wrong;
    }
    return wrong;
  };
  char what[80];
  std::snprintf(what, sizeof what, "cells %dD: the scan finds the brute-force earliest", DIM);
  check_true(what, count_wrong() == 0);
  // atoms moved at random between cells, each move a remove and an insert: the cells hold
  // exactly their atoms, the scans still agree
  for (int m = 0; m < 20000; m++) {
    const int i = (int) (rng.uniform() * n);
    grid.remove(part.data(), i);
    place(i, n);
    grid.coordinates(part[i].x, part[i].c);
    grid.insert(part.data(), i, grid.cell_index(part[i].c));
  }
  int misplaced = 0, total = 0;
  for (int c = 0; c < grid.cells(); c++)
    for (int i : grid.atoms(part.data(), c)) {
      ++total;
      misplaced += part[i].cell != c;
    }
  std::snprintf(what, sizeof what, "cells %dD: after 2e4 moves each atom in its one cell", DIM);
  check_true(what, misplaced == 0 && total == n);
  std::snprintf(what, sizeof what, "cells %dD: ... and the scans agree with brute force", DIM);
  check_true(what, count_wrong() == 0);
  // a crossing through the periodic face: coordinates wrap, position and image move by L
  Particle<DIM> &q = part[0];
  q.x[0] = L - 1e-3;
  q.v[0] = 1.0;
  grid.remove(part.data(), 0);
  grid.coordinates(q.x, q.c);
  grid.insert(part.data(), 0, grid.cell_index(q.c));
  double s;
  int code;
  grid.next_crossing(q, s, code);
  std::snprintf(what, sizeof what, "cells %dD: next crossing through the x+ face", DIM);
  check_true(what, code == 1 && std::fabs(s - 1e-3) < 1e-12 && q.c[0] == ncell - 1);
  int img[3] = {0, 0, 0};
  for (int a = 0; a < DIM; a++) q.x[a] += q.v[a] * s;
  grid.cross(part.data(), 0, code, img);
  std::snprintf(what, sizeof what, "cells %dD: the crossing wraps the position and image", DIM);
  check_true(what, q.c[0] == 0 && img[0] == 1 && std::fabs(q.x[0]) < 1e-12 && w > 1.0);
  int io, jo;
  double dist;
  part[1].x[0] = part[0].x[0] + 0.5;    // an overlap is found
  for (int a = 1; a < DIM; a++) part[1].x[a] = part[0].x[a];
  grid.remove(part.data(), 1);
  grid.coordinates(part[1].x, part[1].c);
  grid.insert(part.data(), 1, grid.cell_index(part[1].c));
  // (atom 0 was put at the face without a look at its neighbours: the first overlapping
  // pair found may be another one of atom 0's)
  const bool found = grid.find_overlap(part.data(), n, 1.0 - 1e-10, io, jo, dist);
  double d2 = 0.0;
  for (int a = 0; a < DIM; a++) {
    const double d = found ? grid.nearest(part[jo].x[a] - part[io].x[a], a) : 0.0;
    d2 += d * d;
  }
  std::snprintf(what, sizeof what, "cells %dD: find_overlap finds an overlapping pair", DIM);
  check_true(what, found && io == 0 && dist < 1.0 && std::fabs(dist - std::sqrt(d2)) < 1e-12);
}

/* ---------------------------------------------------------------------- */
// the walls

static void test_walls()
{
  Params p;
  p.x0 = 0.0;
  p.radius = 0.5;
  p.xhi_wall = 20.0;
  p.reach = 2;
  p.thermal_speed = std::sqrt(1.5);
  p.key = 99;
  p.vwall = 0.7;
  Walls<2, THERMAL> thermal(p);
  Walls<2, SAWTOOTH> saw(p);
  Particle<2> q{};
  q.x[0] = 2.5;
  q.x[1] = 3.0;
  q.v[0] = -2.0;
  q.v[1] = 0.3;
  q.c[0] = 1;
  check_close("walls: time to the driving wall (gap 2, speed 2)",
              thermal.driving_wall_time(q, 0.0, INF), 1.0, 1e-15);
  double best = INF;
  int code = -1;
  thermal.predict(q, 0.0, 9, best, code);
  check_true("walls: the driving wall is predicted for a near atom",
             code == WALL_LO && best == 1.0);
  Tally tally;
  uint64_t draw = 0;
  // sawtooth: v_n' = (1 + alpha_w) V - alpha_w v_n with alpha_w = 1
  Particle<2> qs = q;
  saw.impact(qs, 0.0, WALL_LO, draw, tally);
  check_close("walls: sawtooth law 2 V - v_x", qs.v[0], 2 * 0.7 + 2.0, 1e-15);
  check_close("walls: sawtooth tally = kinetic energy gained", tally.injected,
              0.5 * (qs.v[0] * qs.v[0] - 4.0), 1e-14);
  // elastic top wall
  Particle<2> qh = q;
  qh.v[0] = 1.0;
  saw.impact(qh, 0.0, WALL_HI, draw, tally);
  check_true("walls: the elastic wall reverses v_x", qh.v[0] == -1.0 && tally.wall_hi == 1.0);
  // thermal wall: flux-weighted Maxwellian, <v_x^2> = 2 T0, <v_y^2> = T0; the counter advances
  const int m = 200000;
  double sx = 0.0, sy = 0.0, sx2 = 0.0, sy2 = 0.0;
  Tally tt;
  draw = 0;
  for (int k = 0; k < m; k++) {
    Particle<2> qt = q;
    thermal.impact(qt, 0.0, WALL_LO, draw, tt);
    sx += qt.v[0] * qt.v[0];
    sy += qt.v[1] * qt.v[1];
    sx2 += std::pow(qt.v[0], 4);
    sy2 += std::pow(qt.v[1], 4);
  }
  const double mx = sx / m, my = sy / m;
  check_close("walls: thermal <v_x^2> = 2 T0", mx, 3.0, 5.0 * std::sqrt((sx2 / m - mx * mx) / m));
  check_close("walls: thermal <v_y^2> = T0", my, 1.5, 5.0 * std::sqrt((sy2 / m - my * my) / m));
  check_true("walls: one draw per impact", draw == (uint64_t) m && tt.wall == m);
}

/* ---------------------------------------------------------------------- */
// the thermostats

static void test_thermostats()
{
  const int n = 100000;
  std::vector<long> label(n);
  for (int k = 0; k < n; k++) label[k] = k + 1;
  std::vector<double> dv;
  double mean[2];
  const double sd = 0.3;
  NoiseKicks<2>::draw(17, label.data(), n, 4, sd, dv, mean);
  double s2 = 0.0, s4 = 0.0, m0 = 0.0;
  for (int k = 0; k < n; k++) {
    const double x = dv[2 * k] - mean[0];
    m0 += x;
    s2 += x * x;
    s4 += x * x * x * x;
  }
  const double var = s2 / n, err = std::sqrt((s4 / n - var * var) / n);
  check_close("noise: kicks less their mean sum to zero", m0, 0.0, 1e-10);
  check_close("noise: kick variance = xi2 tau_k", var, sd * sd, 5.0 * err);
  std::vector<double> dv2;
  double mean2[2];
  NoiseKicks<2>::draw(17, label.data(), n, 5, sd, dv2, mean2);
  check_true("noise: the next kick draws anew", dv2[0] != dv[0] && dv2[1] != dv[1]);
  const GaussianTime g{0.7};
  const double tau = 1.3;
  check_close("gaussian: exp(gamma t(tau)) = scale(tau)", std::exp(0.7 * g.physical(tau)),
              g.scale(tau), 1e-14);
}

/* ---------------------------------------------------------------------- */
// whole engines

// an elastic periodic gas (d = 2, n = 0.3 lattice): energy to round-off, no overlap
static void test_engine_elastic()
{
  const int side = 20, n = side * side;
  const double L = side / std::sqrt(0.3);
  Params p = box_params<2>(n, L, 10);
  p.alpha = 1.0;
  p.dt = p.step_time = 0.1;
  p.max_collisions = 1000.0 * n;
  auto engine = new_engine(p, 2, NONE, false);
  std::vector<double> x(2 * n), v(2 * n), tl(n, 0.0);
  std::vector<int> img(2 * n, 0), order(n);
  Xoshiro256pp rng(8);
  double e0 = 0.0;
  for (int k = 0; k < n; k++) {
    x[2 * k] = (k % side + 0.5) * L / side;
    x[2 * k + 1] = (k / side + 0.5) * L / side;
    v[2 * k] = rng.normal();
    v[2 * k + 1] = rng.normal();
  }
  double vm[2] = {0.0, 0.0};
  for (int k = 0; k < n; k++)
    for (int a = 0; a < 2; a++) vm[a] += v[2 * k + a] / n;
  for (int k = 0; k < n; k++)
    for (int a = 0; a < 2; a++) {
      v[2 * k + a] -= vm[a];
      e0 += 0.5 * v[2 * k + a] * v[2 * k + a];
    }
  engine->set_clock(0.0, 0.0);
  engine->load(x.data(), v.data(), img.data(), tl.data(), order.data());
  // the outputs are in the engine's order (atom k is input atom order[k]): from there on
  // each atom must move continuously
  {
    std::vector<double> x0(x);
    for (int k = 0; k < n; k++)
      for (int a = 0; a < 2; a++) x[2 * k + a] = x0[2 * order[k] + a];
  }
  Tally tally;
  bool overlap = false, ok = true, continuous = true;
  const double vmax = std::sqrt(2.0 * e0);    // no atom is faster in an elastic gas
  for (int step = 0; step < 200; step++) {
    const std::vector<double> before(x);
    ok = ok && engine->advance(tally) == OK;
    engine->finish_step(x.data(), v.data(), img.data(), tl.data(), tally);
    int i, j;
    double dist;
    overlap = overlap || engine->find_overlap(1e-10, i, j, dist);
    for (int k = 0; k < 2 * n; k++) {    // each atom of the fix's order moved at most vmax dt
      double d = x[k] - before[k];
      d -= L * std::round(d / L);
      continuous = continuous && std::fabs(d) <= vmax * p.dt;
    }
  }
  check_true("engine: each atom (order of load) moves continuously", continuous);
  double e1 = 0.0;
  for (int k = 0; k < 2 * n; k++) e1 += 0.5 * v[k] * v[k];
  check_true("engine: elastic gas ran (> 20 collisions per atom)", ok && tally.ncoll > 10.0 * n);
  check_close("engine: elastic gas conserves the energy (relative)", e1 / e0 - 1.0, 0.0, 1e-12);
  check_true("engine: elastic gas never overlaps", !overlap);
  check_true("engine: no energy booked", tally.dissipated == 0.0 && tally.injected == 0.0);
}

// a gas between a thermal wall and an elastic wall: injected - dissipated = the energy change
static void test_engine_walls()
{
  const int n = 300;
  const double H = 30.0, L = 40.0;
  Params p;
  p.n = n;
  p.alpha = 0.9;
  p.dt = p.step_time = 0.2;
  p.max_collisions = 1000.0 * n;
  // x cells padded by an empty layer beyond each wall
  const int ncx = 12;
  const double wx = H / (ncx - 2);
  p.lo[0] = -wx;
  p.hi[0] = H + wx;
  p.len[0] = H + 2 * wx;
  p.ncell[0] = ncx;
  p.lo[1] = 0.0;
  p.hi[1] = L;
  p.len[1] = L;
  p.ncell[1] = 8;
  p.x0 = 0.0;
  p.radius = 0.5;
  p.xhi_wall = H - 1e-9;
  p.reach = 2;
  p.thermal_speed = 1.0;
  p.key = 12345;
  auto engine = new_engine(p, 2, THERMAL, false);
  std::vector<double> x(2 * n), v(2 * n), tl(n, 0.0);
  std::vector<int> img(2 * n, 0), order(n);
  Xoshiro256pp rng(9);
  const int nx = 15;
  for (int k = 0; k < n; k++) {
    x[2 * k] = 1.0 + (k % nx) * (H - 2.0) / nx;
    x[2 * k + 1] = (k / nx + 0.5) * L / (n / nx);
    v[2 * k] = rng.normal();
    v[2 * k + 1] = rng.normal();
  }
  auto energy = [&]() {
    double e = 0.0;
    for (double c : v) e += 0.5 * c * c;
    return e;
  };
  const double e0 = energy();
  engine->set_clock(0.0, 0.0);
  engine->load(x.data(), v.data(), img.data(), tl.data(), order.data());
  Tally tally;
  bool ok = true, inside = true, overlap = false;
  for (int step = 0; step < 500; step++) {
    ok = ok && engine->advance(tally) == OK;
    engine->finish_step(x.data(), v.data(), img.data(), tl.data(), tally);
    for (int k = 0; k < n; k++) {
      if (inside && !(x[2 * k] >= 0.5 - 1e-9 && x[2 * k] <= H))
        std::printf("atom %d at x = %.17g after step %d\n", k, x[2 * k], step);
      inside = inside && x[2 * k] >= 0.5 - 1e-9 && x[2 * k] <= H;
    }
    int i, j;
    double dist;
    overlap = overlap || engine->find_overlap(1e-10, i, j, dist);
  }
  const double de = energy() - e0, scale = tally.injected + tally.dissipated;
  std::printf("walled gas: %g collisions, %g + %g wall impacts, status %d\n", tally.ncoll,
              tally.wall, tally.wall_hi, (int) ok);
  check_true("engine: walled gas ran (impacts on both walls)",
             ok && tally.ncoll > 5.0 * n && tally.wall > 100 && tally.wall_hi > 100);
  check_close("engine: injected - dissipated = energy change (relative)",
              (tally.injected - tally.dissipated - de) / scale, 0.0, 1e-12);
  check_true("engine: atoms stay between the walls, never overlap", inside && !overlap);
}

int main()
{
  test_calendar();
  test_pair_time();
  test_cells<2>();
  test_cells<3>();
  test_walls();
  test_thermostats();
  test_engine_elastic();
  test_engine_walls();
  if (failures) std::printf("%d FAILED\n", failures);
  return failures ? 1 : 0;
}
