// Checks of fix dsmc's parts that need no LAMMPS (src_fix/dsmc_*.h): the collision of one pair
// (momentum, the energy loss (1-alpha^2)/4 (g.s)^2, the reflected normal velocity, the cosine
// law of s), the speed classes (integer bounds, exact prefix sums, classes and majorants, the
// lead's law), the kernels of one cell (momentum, energy balance, the collision rate of the
// thinning), the white-noise kick's variance, the Gaussian internal time, the pair rate and
// Enskog's chi, the cell coordinate at the edges, the sort by tag, the moments.
// Exact identities to round-off; statistical ones within 5 standard errors.  Exit status 0
// when every check passes.
#include "dsmc_cells.h"
#include "dsmc_collision.h"
#include "dsmc_kernels.h"
#include "dsmc_majorant.h"
#include "dsmc_rate.h"
#include "dsmc_sampling.h"
#include "dsmc_thermostat.h"
#include "checks.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <vector>

using namespace GranFluct::DSMC;
using GranFluct::Xoshiro256pp;

/* ---------------------------------------------------------------------- */
// one collision: momentum, energy loss, normal and tangential parts, the cosine law

template <int DIM> static void test_collision(double alpha)
{
  Xoshiro256pp rng(7 + DIM + (uint64_t) (100 * alpha));
  const Restitution e(alpha);
  const int n = 400000;
  double worst_p = 0.0, worst_e = 0.0, worst_loss = 0.0, worst_normal = 0.0, worst_tan = 0.0;
  double sum_c2 = 0.0, sum_c4 = 0.0;
  bool hemisphere = true;
  for (int k = 0; k < n; k++) {
    double vi[DIM], vj[DIM], g[DIM];
    for (int a = 0; a < DIM; a++) {
      vi[a] = rng.normal();
      vj[a] = rng.normal() + 0.5;
    }
    double p0[DIM], e0 = 0.0, vi0[DIM];
    for (int a = 0; a < DIM; a++) {
      p0[a] = vi[a] + vj[a];
      vi0[a] = vi[a];
      e0 += 0.5 * (vi[a] * vi[a] + vj[a] * vj[a]);
    }
    const double g2 = relative_velocity<DIM>(vi, vj, g);
    const double loss = perform_collision<DIM>(rng, e, vi, vj, g, g2);
    // s from the change of v_i: dv = (1+alpha)/2 (g.s) s with g.s > 0
    double dv[DIM], dv2 = 0.0, e1 = 0.0, dp = 0.0;
    for (int a = 0; a < DIM; a++) {
      dv[a] = vi0[a] - vi[a];
      dv2 += dv[a] * dv[a];
      e1 += 0.5 * (vi[a] * vi[a] + vj[a] * vj[a]);
      dp = std::fmax(dp, std::fabs(vi[a] + vj[a] - p0[a]));
    }
    const double dvn = std::sqrt(dv2);
    double gs = 0.0, gps = 0.0;    // g.s before, g'.s after
    for (int a = 0; a < DIM; a++) {
      gs += g[a] * dv[a] / dvn;
      gps += (vi[a] - vj[a]) * dv[a] / dvn;
    }
    hemisphere &= gs >= -1e-12 * std::sqrt(g2);
    double tan = 0.0;    // the tangential part is kept
    for (int a = 0; a < DIM; a++) {
      const double s = dv[a] / dvn;
      tan = std::fmax(tan, std::fabs((g[a] - gs * s) - ((vi[a] - vj[a]) - gps * s)));
    }
    const double scale = g2 + 1.0;
    worst_p = std::fmax(worst_p, dp / std::sqrt(scale));
    worst_e = std::fmax(worst_e, std::fabs((e0 - e1) - loss) / scale);
    const double want_loss = 0.25 * (1 - alpha * alpha) * gs * gs;
    worst_loss = std::fmax(worst_loss, std::fabs(loss - want_loss) / scale);
    worst_normal = std::fmax(worst_normal, std::fabs(gps + alpha * gs) / std::sqrt(scale));
    worst_tan = std::fmax(worst_tan, tan / std::sqrt(scale));
    const double c2 = gs * gs / g2;    // cos^2 of the angle (g, s)
    sum_c2 += c2;
    sum_c4 += c2 * c2;
  }
  char what[96];
  std::snprintf(what, sizeof what, "collision %dD alpha %.2f: momentum kept", DIM, alpha);
  check_close(what, worst_p, 0.0, 1e-14);
  std::snprintf(what, sizeof what, "collision %dD alpha %.2f: loss = E before - after", DIM, alpha);
  check_close(what, worst_e, 0.0, 1e-14);
  std::snprintf(what, sizeof what, "collision %dD alpha %.2f: loss = (1-a^2)/4 (g.s)^2", DIM,
                alpha);
  check_close(what, worst_loss, 0.0, 1e-13);
  std::snprintf(what, sizeof what, "collision %dD alpha %.2f: g'.s = -alpha g.s", DIM, alpha);
  check_close(what, worst_normal, 0.0, 1e-11);
  std::snprintf(what, sizeof what, "collision %dD alpha %.2f: tangential g kept", DIM, alpha);
  check_close(what, worst_tan, 0.0, 1e-11);
  std::snprintf(what, sizeof what, "collision %dD: s on the hemisphere g.s > 0", DIM);
  check_true(what, hemisphere);
  // the cosine law: <cos^2> = 2/3 (2D), 1/2 (3D); <cos^4> = 8/15, 1/3
  const double m2 = DIM == 2 ? 2.0 / 3.0 : 0.5, m4 = DIM == 2 ? 8.0 / 15.0 : 1.0 / 3.0;
  std::snprintf(what, sizeof what, "scatter %dD: <cos^2 (g,s)> of the cosine law", DIM);
  check_stat(what, sum_c2 / n, m2, std::sqrt((m4 - m2 * m2) / n));
}

/* ---------------------------------------------------------------------- */
// attempt: the partner of atom i is uniform among the n-1 others; scale32 is uniform in [0, m)

static void test_attempt()
{
  Xoshiro256pp rng(21);
  bool range = true;
  double worst = 0.0;
  const int draws = 400000;
  for (int n : {2, 3, 7, 20}) {
    for (int i = 0; i < n; i++) {
      std::vector<double> hits(n, 0.0);
      for (int d = 0; d < draws / n; d++) {
        const int j = partner(rng.next(), n, i);
        range &= j >= 0 && j < n && j != i;
        if (j >= 0 && j < n) hits[j] += 1.0;
      }
      const double m = (double) (draws / n), p = 1.0 / (n - 1);
      for (int j = 0; j < n; j++)
        if (j != i)
          worst = std::fmax(worst, std::fabs(hits[j] / m - p) / std::sqrt(p * (1 - p) / m));
    }
  }
  check_true("attempt: partner j != i, 0 <= j < n", range);
  check_close("attempt: partner uniform (largest |z| of the others)", worst, 0.0, 5.0);
  // scale32 at the ends: floor(h m 2^-32)
  const uint64_t top = 0xffffffffULL;
  check_true("attempt: scale32(0, m) = 0, scale32(2^32 - 1, m) = m - 1",
             scale32(0, 7) == 0 && scale32(top, 7) == 6 && scale32(top, 1) == 0 &&
             scale32(top / 2 + 1, 2) == 1 && scale32(top / 2, 2) == 0);
}

/* ---------------------------------------------------------------------- */
// speed classes: integer bounds, exact prefix sums, the classes, the majorant, the lead's law

static void test_class_tables()
{
  const ClassTables &t = class_tables();
  bool ceil_ok = true, even_ok = true, double_ok = true;
  for (int k = 0; k < NCLASS; k++) {
    const unsigned __int128 b = t.bound[k], sq = (unsigned __int128) 1 << (40 - k);
    ceil_ok &= b * b >= sq && (b - 1) * (b - 1) < sq;    // B_k = ceil(2^(20 - k/2))
    if (k % 2 == 0) even_ok &= t.bound[k] == (1ULL << (20 - k / 2));
    double_ok &= t.boundf[k] == (double) t.bound[k];
  }
  check_true("class tables: B_k = ceil(2^(20 - k/2)), integers", ceil_ok);
  check_true("class tables: B_k = 2^(20 - k/2) for even k", even_ok);
  check_true("class tables: the doubles are the integers", double_ok);
}

// the invariants of a set-up SpeedClasses of the velocities v
template <int DIM> static bool classes_consistent(const SpeedClasses<DIM> &sc, const double *v)
{
  const int n = sc.n;
  bool ok = true;
  int total = 0;
  unsigned __int128 cum = 0;
  for (int k = 0; k < NCLASS; k++) {
    total += sc.count[k];
    cum += (unsigned __int128) sc.count[k] * sc.tab.bound[k];
    ok &= sc.cum[k] == (uint64_t) cum;             // exact integer prefix sums
    ok &= (double) sc.cum[k] == (double) cum;      // exact as doubles too (< 2^53)
    for (int p = 0; p < sc.count[k]; p++) ok &= sc.cls[sc.members[k * n + p]] == k;
  }
  ok &= total == n;
  for (int i = 0; i < n; i++) {
    const double s2 = speed2<DIM>(v, i);
    const int k = sc.cls[i];
    ok &= sc.members[k * n + sc.pos[i]] == i;
    // class k: top2 2^-(k+1) < s2 <= top2 2^-k (the last class: every slower atom)
    ok &= s2 <= std::ldexp(sc.top2, -k);
    if (k < NCLASS - 1) ok &= s2 > std::ldexp(sc.top2, -(k + 1));
    // the bound b_k = B_k unit >= |v|
    ok &= sc.tab.boundf[k] * sc.unit * (1.0 + 1e-15) >= std::sqrt(s2);
  }
  return ok;
}

template <int DIM> static void test_speed_classes()
{
  Xoshiro256pp rng(99);
  const int n = 500;
  std::vector<double> v(DIM * n), s2(n);
  std::vector<int> cls(n), pos(n), members(NCLASS * n);
  // a wide spread of speeds: every class populated, some atoms at rest
  double m2 = 0.0;
  for (int i = 0; i < n; i++) {
    const double f = (i % 50 == 0) ? 0.0 : std::exp(-6.0 * rng.uniform());
    for (int a = 0; a < DIM; a++) v[DIM * i + a] = f * rng.normal();
    s2[i] = speed2<DIM>(v.data(), i);
    m2 = std::fmax(m2, s2[i]);
  }
  SpeedClasses<DIM> sc(v.data(), s2.data(), cls.data(), pos.data(), members.data(), n);
  sc.setup(m2);
  char what[96];
  std::snprintf(what, sizeof what, "speed classes %dD: classes, slots, exact prefix sums", DIM);
  check_true(what, classes_consistent(sc, v.data()));
  // w_ij = b_i + b_j >= |v_ij| for every pair
  bool major = true;
  for (int i = 0; i < n; i++)
    for (int j = i + 1; j < n; j++) {
      double g[DIM];
      const double g2 = relative_velocity<DIM>(&v[DIM * i], &v[DIM * j], g);
      const double w = sc.unit * (sc.tab.boundf[cls[i]] + sc.tab.boundf[cls[j]]);
      major &= w * (1.0 + 1e-15) >= std::sqrt(g2);
    }
  std::snprintf(what, sizeof what, "speed classes %dD: w_ij = b_i + b_j >= |v_ij|", DIM);
  check_true(what, major);
  // after changes of speed (reclass or rebuild), the same invariants
  bool still = true;
  for (int step = 0; step < 2000; step++) {
    const int i = (int) (rng.next() % n), j = (int) (rng.next() % n);
    if (i == j) continue;
    const double f = (step % 97 == 0) ? 3.0 : 0.9;    // now and then one outgrows the top
    for (int a = 0; a < DIM; a++) {
      v[DIM * i + a] *= f;
      v[DIM * j + a] *= 1.0 / f;
    }
    sc.update(i, j);
    still &= classes_consistent(sc, v.data());
  }
  std::snprintf(what, sizeof what, "speed classes %dD: invariants kept by update()", DIM);
  check_true(what, still);
  // the lead's law: class k with probability count_k B_k / W
  const int draws = 2000000;
  std::vector<double> hits(NCLASS, 0.0);
  for (int d = 0; d < draws; d++) hits[cls[sc.lead(rng.next(), rng.next())]] += 1.0;
  const double W = (double) sc.weight();
  double worst = 0.0;
  for (int k = 0; k < NCLASS; k++) {
    const double p = sc.count[k] * sc.tab.boundf[k] / W;
    const double err = std::sqrt(p * (1.0 - p) / draws) + 1e-300;
    worst = std::fmax(worst, std::fabs(hits[k] / draws - p) / err);
  }
  std::snprintf(what, sizeof what, "speed classes %dD: lead's class ~ count_k B_k / W", DIM);
  check_close(what, worst, 0.0, 5.0);
}

/* ---------------------------------------------------------------------- */
// one cell's step: momentum, energy balance, no violation of an exact majorant, and the
// collision rate of the thinning: E[ncoll] = tau pair_rate sum_{i<j} |v_ij| for a step tau
// short enough that the velocities barely change

template <int DIM, int THERMO>
static void test_kernel(int n, const char *name, double xi2 = 0.0, double gamma = 0.0)
{
  Xoshiro256pp rng(1234 + n + 10 * THERMO + DIM);
  std::vector<double> v0(DIM * n);
  for (double &x : v0) x = rng.normal() + 0.3;
  const double rate = 0.01;
  double sum_g = 0.0;
  for (int i = 0; i < n; i++)
    for (int j = i + 1; j < n; j++) {
      double g[DIM];
      sum_g += std::sqrt(relative_velocity<DIM>(&v0[DIM * i], &v0[DIM * j], g));
    }
  Kernel kernel;
  kernel.alpha = 0.6;
  kernel.xi2 = xi2;
  kernel.gamma = gamma;
  kernel.wmax_factor = THERMO == STOCHASTIC ? 1.1 : 1.0;
  // the step: ~0.02 collisions per atom in the rate test
  const double tau = 0.04 / (rate * sum_g / n);
  kernel.clock.set(THERMO == GAUSSIAN, gamma, tau, 1);
  const int repeats = 20000;
  double ncoll = 0.0, nviol = 0.0, worst_p = 0.0, worst_e = 0.0;
  std::vector<double> v(DIM * n), tl(n);
  for (int r = 0; r < repeats; r++) {
    v = v0;
    std::fill(tl.begin(), tl.end(), 0.0);
    Tally tally;
    kernel.collide_cell<DIM, THERMO>(v.data(), tl.data(), n, rate, rng, tally);
    ncoll += tally.ncoll;
    nviol += tally.nviol;
    double p0[DIM] = {0.0}, p1[DIM] = {0.0};
    for (int i = 0; i < n; i++)
      for (int a = 0; a < DIM; a++) {
        p0[a] += v0[DIM * i + a];
        p1[a] += v[DIM * i + a];
      }
    double e0 = 0.0, e1 = 0.0;    // energies in the frame of the (kept) mean velocity
    for (int i = 0; i < n; i++)
      for (int a = 0; a < DIM; a++) {
        const double c0 = v0[DIM * i + a] - p0[a] / n, c1 = v[DIM * i + a] - p0[a] / n;
        e0 += 0.5 * c0 * c0;
        e1 += 0.5 * c1 * c1;
      }
    for (int a = 0; a < DIM; a++) worst_p = std::fmax(worst_p, std::fabs(p1[a] - p0[a]) / n);
    worst_e = std::fmax(worst_e, std::fabs((e1 - e0) - (tally.injected - tally.dissipated)) / e0);
  }
  char what[112];
  std::snprintf(what, sizeof what, "kernel %s %dD n=%d: momentum kept", name, DIM, n);
  check_close(what, worst_p, 0.0, 1e-13);
  std::snprintf(what, sizeof what, "kernel %s %dD n=%d: dE = injected - dissipated", name, DIM,
                n);
  check_close(what, worst_e, 0.0, 1e-12);
  if (THERMO != STOCHASTIC) {
    std::snprintf(what, sizeof what, "kernel %s %dD n=%d: no candidate above its majorant", name,
                  DIM, n);
    check_close(what, nviol, 0.0, 0.0);
    // in the internal time the rate is that of the velocities at the step's start
    const double want = kernel.clock.step_time * rate * sum_g;
    std::snprintf(what, sizeof what, "kernel %s %dD n=%d: collisions per step", name, DIM, n);
    // the few collisions of a step change the speeds: a bias of O(collisions/n) per
    // collision, below 2 % here, allowed for
    check_stat(what, ncoll / repeats, want, std::sqrt(want / repeats) + 0.02 * want / 5.0);
  }
}

/* ---------------------------------------------------------------------- */
// the thermostats: the kick's variance, the mean kick removed, the Gaussian clock

template <int DIM> static void test_kick()
{
  Xoshiro256pp rng(5);
  const int n = 200000;
  const double xi2 = 0.3, t1 = 0.7, t2 = 2.5;
  std::vector<double> v(DIM * n, 0.0), tl(n, 0.0);
  double s1 = 0.0, s2 = 0.0, sq = 0.0;
  bool clock_ok = true, s2_ok = true;
  for (int i = 0; i < n; i++) {
    kick<DIM>(rng, xi2, v.data(), tl.data(), i, t1);
    clock_ok &= tl[i] == t1;
    const double r = kick<DIM>(rng, xi2, v.data(), tl.data(), i, t2);    // the rest up to t2
    clock_ok &= tl[i] == t2;
    s2_ok &= r == speed2<DIM>(v.data(), i);
    for (int a = 0; a < DIM; a++) {
      s1 += v[DIM * i + a];
      s2 += v[DIM * i + a] * v[DIM * i + a];
      sq += v[DIM * i + a] * v[DIM * i + a] * v[DIM * i + a] * v[DIM * i + a];
    }
  }
  const double m = (double) n * DIM, var = xi2 * t2;
  char what[96];
  std::snprintf(what, sizeof what, "kick %dD: mean of the Wiener increments", DIM);
  check_stat(what, s1 / m, 0.0, std::sqrt(var / m));
  std::snprintf(what, sizeof what, "kick %dD: variance xi2 (t2 - 0) of two increments", DIM);
  check_stat(what, s2 / m, var, std::sqrt(2.0 / m) * var);
  std::snprintf(what, sizeof what, "kick %dD: <dv^4> = 3 (xi2 t)^2 (Gaussian)", DIM);
  check_stat(what, sq / m, 3.0 * var * var, std::sqrt(96.0 / m) * var * var);
  std::snprintf(what, sizeof what, "kick %dD: clocks set, speed^2 returned", DIM);
  check_true(what, clock_ok && s2_ok);
  // the mean kick removed: the mean back to V, the energy returned in the frame of V
  const int k = 1000;
  std::vector<double> w(v.begin(), v.begin() + DIM * k);
  const double V[3] = {0.25, -1.5, 0.125};
  const double eu1 = remove_mean_kick<DIM>(w.data(), k, V);
  double mean_err = 0.0, e = 0.0;
  for (int a = 0; a < DIM; a++) {
    double s = 0.0;
    for (int i = 0; i < k; i++) s += w[DIM * i + a];
    mean_err = std::fmax(mean_err, std::fabs(s / k - V[a]));
  }
  for (int i = 0; i < k; i++)
    for (int a = 0; a < DIM; a++) e += 0.5 * (w[DIM * i + a] - V[a]) * (w[DIM * i + a] - V[a]);
  std::snprintf(what, sizeof what, "remove_mean_kick %dD: the mean is V", DIM);
  check_close(what, mean_err, 0.0, 1e-14);
  std::snprintf(what, sizeof what, "remove_mean_kick %dD: energy in the frame of V", DIM);
  check_close(what, eu1, e, 1e-12 * e);
}

static void test_gaussian_clock()
{
  const double gamma = 0.37, dt = 1.9;
  const int M = 5;
  GaussianClock c;
  c.set(true, gamma, dt, M);
  // tau(t) = int_0^t exp(gamma s) ds (Simpson), the rate's clock in which w = exp(-gamma t) v
  auto tau_quad = [&](double t) {
    const int K = 2000;
    double s = 1.0 + std::exp(gamma * t);
    for (int k = 1; k < K; k++) s += (k % 2 ? 4.0 : 2.0) * std::exp(gamma * t * k / K);
    return s * t / (3.0 * K);
  };
  check_close("gaussian clock: step_time = int_0^dt e^{gamma s} ds", c.step_time, tau_quad(dt),
              1e-12);
  check_close("gaussian clock: step_time = (e^{gamma dt} - 1)/gamma", c.step_time,
              (std::exp(gamma * dt) - 1.0) / gamma, 1e-14);
  check_close("gaussian clock: growth = e^{gamma dt}", c.growth, std::exp(gamma * dt), 0.0);
  check_close("gaussian clock: scale 1 + gamma tau(dt) = growth",
              gaussian_scale(gamma, c.step_time), c.growth, 1e-15 * c.growth);
  double worst = 0.0;
  for (int m = 1; m < M; m++)
    worst = std::fmax(worst, std::fabs(c.sample_tau[m - 1] - tau_quad(dt * m / M)));
  check_close("gaussian clock: samples at tau(dt m/M)", worst, 0.0, 1e-12);
  check_true("gaussian clock: after the last sample, inf",
             (int) c.sample_tau.size() == M && std::isinf(c.sample_tau[M - 1]));
  GaussianClock small;
  small.set(true, 1e-12, dt, 1);
  check_close("gaussian clock: tau -> t as gamma -> 0", small.step_time, dt, 1e-11);
  GaussianClock plain;
  plain.set(false, gamma, dt, 1);
  check_true("no thermostat: step_time = dt, growth = 1", plain.step_time == dt &&
             plain.growth == 1.0);
  // the end of a step: v = V + (v - V) growth
  double v[4] = {1.0, 2.0, -3.0, 0.5};
  const double V[2] = {0.5, -0.25};
  scale_about<2>(v, 2, V, 2.0);
  check_true("scale_about: V + (v - V) growth", v[0] == 1.5 && v[1] == 4.25 && v[2] == -6.5 &&
             v[3] == 1.25);
}

/* ---------------------------------------------------------------------- */
// the pair rate and Enskog's chi

static void test_rate()
{
  // beta_d = int over the hemisphere of cos: 2 (2D), pi (3D), by quadrature
  const int K = 100000;
  double b2 = 0.0, b3 = 0.0;
  for (int k = 0; k < K; k++) {
    const double th = (k + 0.5) / K * M_PI / 2;
    b2 += 2.0 * std::cos(th) * (M_PI / 2 / K);
    b3 += 2.0 * M_PI * std::cos(th) * std::sin(th) * (M_PI / 2 / K);
  }
  check_close("pair rate 2D: beta_2 sigma chi / V", pair_rate(0.7, 1.3, 5.0, 2),
              b2 * 0.7 * 1.3 / 5.0, 1e-9);
  check_close("pair rate 3D: beta_3 sigma^2 chi / V", pair_rate(0.7, 1.3, 5.0, 3),
              b3 * 0.49 * 1.3 / 5.0, 1e-9);
  check_close("packing fraction 2D: pi n sigma^2 / 4", packing_fraction(10, 4.0, 0.5, 2),
              M_PI * 2.5 * 0.25 / 4.0, 1e-15);
  check_close("packing fraction 3D: pi n sigma^3 / 6", packing_fraction(10, 4.0, 0.5, 3),
              M_PI * 2.5 * 0.125 / 6.0, 1e-15);
  check_close("close packing 2D: pi/(2 sqrt 3)", close_packing(2), 0.9068996821171089, 1e-15);
  check_close("close packing 3D: pi/(3 sqrt 2)", close_packing(3), 0.7404804896930610, 1e-15);
  check_close("chi(0) = 1 (2D)", contact_chi(0.0, 2), 1.0, 0.0);
  check_close("chi(0) = 1 (3D)", contact_chi(0.0, 3), 1.0, 0.0);
  // the first density term: chi = 1 + 2 (B3/B2^2) (B2 n) / ... : exactly 5/2 eta for
  // spheres (B3/B2^2 = 5/8, B2 n = 4 eta); for disks 2 (4/3 - sqrt 3/pi) eta = 1.5640 eta,
  // which Henderson's 25/16 = 1.5625 matches to 0.1 %
  const double h = 1e-6;
  check_close("Carnahan-Starling: chi'(0) = 5/2",
              (contact_chi(h, 3) - contact_chi(-h, 3)) / (2 * h), 2.5, 1e-6);
  check_close("Henderson: chi'(0) = 2 (4/3 - sqrt 3/pi) to 0.2 %",
              (contact_chi(h, 2) - contact_chi(-h, 2)) / (2 * h),
              2.0 * (4.0 / 3.0 - std::sqrt(3.0) / M_PI), 0.002 * 1.564);
  check_close("Henderson at eta = 0.4", contact_chi(0.4, 2), (1.0 - 0.175) / 0.36, 1e-15);
  check_close("Carnahan-Starling at eta = 0.4", contact_chi(0.4, 3), 0.8 / 0.216, 1e-14);
}

/* ---------------------------------------------------------------------- */
// the cell coordinate at the edges, the edges at the sub-box bounds, the sort by tag

static void test_cell_axis(double lo, double hi, int n, int procs)
{
  CellAxis ax;
  ax.set(n, lo, hi, hi - lo);
  bool edges = true, inside = true, outside = true, lammps = true;
  for (int c = 0; c <= n; c++) {
    const double e = ax.edge[c];
    if (c < n) edges &= ax.coordinate(e) == c;    // the lower edge belongs to the cell
    if (c > 0) edges &= ax.coordinate(std::nextafter(e, -INFINITY)) == c - 1;
  }
  Xoshiro256pp rng(3);
  for (int k = 0; k < 100000; k++) {
    const double x = lo + (hi - lo) * rng.uniform();
    const int c = ax.coordinate(x);
    inside &= c >= 0 && c < n && ax.edge[c] <= x && x < ax.edge[c + 1];
  }
  outside &= ax.coordinate(lo - 1.0) == 0 && ax.coordinate(std::nextafter(lo, -INFINITY)) == 0;
  outside &= ax.coordinate(hi) == n - 1 && ax.coordinate(hi + 5.0) == n - 1;
  // LAMMPS's sub-box bound boxlo + prd (k/P) at the cell edge k N/P
  for (int k = 0; k < procs; k++) {
    volatile double span = (hi - lo) * ((double) k / procs);
    lammps &= ax.edge[k * (n / procs)] == lo + span;
  }
  char what[112];
  std::snprintf(what, sizeof what, "cells [%g, %g) / %d: a cell is [edge_c, edge_c+1)", lo, hi, n);
  check_true(what, edges && inside);
  std::snprintf(what, sizeof what, "cells [%g, %g) / %d: the edge cells outside", lo, hi, n);
  check_true(what, outside);
  std::snprintf(what, sizeof what, "cells [%g, %g) / %d: edges = sub-boxes of %d ranks", lo, hi,
                n, procs);
  check_true(what, lammps);
}

template <class Tag> static void test_sort_by_tag()
{
  Xoshiro256pp rng(11);
  TagSorter<Tag> sorter;
  const int nlocal = 3000;
  std::vector<Tag> tag(nlocal);
  for (int i = 0; i < nlocal; i++) tag[i] = (Tag) (i * 7919 % 100003 + 1);    // distinct
  if constexpr (sizeof(Tag) > 4)
    for (int i = 0; i < nlocal; i++) tag[i] += (Tag) ((int64_t) 1 << 40);
  bool ok = true;
  for (int trial = 0; trial < 50; trial++) {
    const int n = 1 + (int) (rng.next() % 200);
    std::vector<int> idx(n);
    for (int k = 0; k < n; k++) idx[k] = (int) ((trial * 613 + k * 37) % nlocal);
    std::vector<int> sorted = idx;
    sorter.sort(sorted.data(), n, tag.data());
    for (int k = 1; k < n; k++) ok &= tag[sorted[k - 1]] < tag[sorted[k]];
    std::vector<int> a = idx, b = sorted;    // a permutation of the same indices
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    ok &= a == b;
  }
  char what[64];
  std::snprintf(what, sizeof what, "sort by tag (%zu-byte tags)", sizeof(Tag));
  check_true(what, ok);
}

/* ---------------------------------------------------------------------- */
// the moments of the peculiar velocities

static void test_moments()
{
  Xoshiro256pp rng(17);
  const int n = 1000;
  const double mass = 1.7, scale = 1.3;
  std::vector<double> v(2 * n);
  for (double &x : v) x = rng.normal() + 0.7;
  double V[2] = {0.0, 0.0};
  for (int i = 0; i < n; i++)
    for (int a = 0; a < 2; a++) V[a] += v[2 * i + a] / n;
  double s2 = 0.0, s4 = 0.0;
  for (int i = 0; i < n; i++) {
    const double c2 = (v[2 * i] - V[0]) * (v[2 * i] - V[0]) +
        (v[2 * i + 1] - V[1]) * (v[2 * i + 1] - V[1]);
    s2 += c2;
    s4 += c2 * c2;
  }
  double m[3];
  peculiar_moments<2>(PackedAtoms<2>{v.data(), n, mass}, mass * n, m);
  check_close("peculiar moments: E = m sum|c|^2 / 2", m[0], 0.5 * mass * s2, 1e-12 * s2);
  check_close("peculiar moments: sum|c|^2", m[1], s2, 1e-12 * s2);
  check_close("peculiar moments: sum|c|^4", m[2], s4, 1e-12 * s4);
  scaled_moments<2>(v.data(), n, V, scale, mass, m);
  const double f2 = scale * scale;
  check_close("scaled moments: E of c = scale (v - V)", m[0], 0.5 * mass * f2 * s2,
              1e-12 * s2);
  check_close("scaled moments: sum|c|^2", m[1], f2 * s2, 1e-12 * s2);
  check_close("scaled moments: sum|c|^4", m[2], f2 * f2 * s4, 1e-12 * s4);
}

int main()
{
  test_collision<2>(0.5);
  test_collision<3>(0.5);
  test_collision<2>(1.0);
  test_collision<3>(0.9);
  test_attempt();
  test_class_tables();
  test_speed_classes<2>();
  test_speed_classes<3>();
  test_kernel<2, NONE>(20, "none (uniform pairs)");
  test_kernel<2, NONE>(100, "none (speed classes)");
  test_kernel<3, NONE>(100, "none (speed classes)");
  test_kernel<2, GAUSSIAN>(100, "gaussian", 0.0, 0.05);
  test_kernel<3, STOCHASTIC>(100, "stochastic", 0.2);
  test_kick<2>();
  test_kick<3>();
  test_gaussian_clock();
  test_rate();
  test_cell_axis(0.0, 21.0, 30, 2);
  test_cell_axis(-7.3, 13.1, 48, 16);
  test_cell_axis(-0.5, 0.5, 1, 1);
  test_cell_axis(1e3, 1e3 + 0.1, 1000, 8);
  test_sort_by_tag<int>();
  test_sort_by_tag<int64_t>();
  test_moments();
  if (failures) std::printf("%d check(s) FAILED\n", failures);
  else std::printf("all checks passed\n");
  return failures ? 1 : 0;
}
