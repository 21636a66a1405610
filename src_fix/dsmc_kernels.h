/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin, fix dsmc: the collision kernels, one DSMC step
   of one cell (SPARTA's collisions_one of a collide style).

   Kernel::collide_cell advances the velocities v[DIM*n] of a cell of n
   atoms (tl[n] their thermostat clocks, stochastic only) by one step of
   clock.step_time; pair_rate = beta_d sigma^(d-1) chi/V_cell is the
   collision rate of a pair per unit relative speed (dsmc_rate.h).  The
   Boltzmann rate of the pair (i,j) per unit solid angle,
   (pair_rate/beta_d) (v_ij . s) theta(v_ij . s), is realised exactly by
   thinning (docs/methods.md "DSMC", ARCHITECTURE.md "Key decisions"):
   candidates arrive as a Poisson process of a rate that bounds the true one
   (dsmc_majorant.h) and are accepted with probability |v_ij|/w_ij, then
   collide (dsmc_collision.h):
   - none/gaussian: speed classes (collide_classes; gaussian in the internal
     time, the scale applied at the end of the step, dsmc_thermostat.h);
   - stochastic: uniform pairs under 2 wmax_factor max|v| over the
     up-to-date speeds, raised whenever a speed grows (the pending kicks
     make speeds unbounded: a candidate above it is counted, Tally::nviol);
   - none in a cell of fewer than SMALL_CELL atoms (the inhomogeneous gas
     has ~10 per cell and ~0.1 collisions per cell and step, so setting up
     classes would cost more than it saves): uniform pairs with the exact
     bound 2 max|v|, raised after each collision.
   The tallies are per unit mass (energies in velocity^2) and counts.  No
   LAMMPS header (tests/cpp/test_dsmc_parts.cpp).
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_DSMC_KERNELS_H
#define GRANFLUCT_DSMC_KERNELS_H

#include "dsmc_collision.h"
#include "dsmc_majorant.h"
#include "dsmc_thermostat.h"
#include "granfluct_random.h"

#include <algorithm>
#include <cstddef>
#include <vector>

namespace GranFluct::DSMC {

// running totals of one cell update; the kernel only adds to them
struct Tally {
  double injected = 0.0;      // thermostat energy, per unit mass
  double dissipated = 0.0;    // collisional loss, per unit mass
  double ncoll = 0.0;
  double ncand = 0.0;
  double nviol = 0.0;
  double wmax = 0.0;    // largest majorant used
  void add(const Tally &o)
  {
    injected += o.injected;
    dissipated += o.dissipated;
    ncoll += o.ncoll;
    ncand += o.ncand;
    nviol += o.nviol;
    wmax = wmax > o.wmax ? wmax : o.wmax;
  }
};

// collide_classes's samples inside the step: none (a Sampler is called as
// sample(m, scale, V, tally of the interval) at the internal times clock.sample_tau)
struct NoSamples {
  static constexpr bool active = false;
  void operator()(int, double, const double *, const Tally &) const {}
};

// the first pass of a step over v[DIM*n]: the largest speed^2 vmax2, the energy eu =
// sum |v|^2/2 and, WITH_MEAN, the mean velocity V (else V = 0); STORE: the speeds^2 into s2
template <int DIM, bool WITH_MEAN, bool STORE>
GF_FORCE_INLINE void first_pass(const double *v, int n, double *s2, double &vmax2, double &eu,
                                double *V)
{
  double vsum[DIM] = {0.0};
  for (int i = 0; i < n; i++) {
    const double s = speed2<DIM>(v, i);
    if constexpr (STORE) s2[i] = s;
    vmax2 = std::max(vmax2, s);
    eu += 0.5 * s;
    if constexpr (WITH_MEAN)
      for (int a = 0; a < DIM; a++) vsum[a] += v[DIM * i + a];
  }
  for (int a = 0; a < DIM; a++) V[a] = vsum[a] / n;
}

struct Kernel {
  static constexpr int SMALL_CELL = 64;    // none: a cell of fewer atoms uses uniform pairs
  // parameters
  double alpha = 1.0;          // normal restitution
  double xi2 = 0.0;            // stochastic: white-noise strength (velocity^2/time)
  double gamma = 0.0;          // gaussian: anti-drag rate (1/time)
  double wmax_factor = 1.0;    // stochastic: majorant 2 wmax_factor max|v|
  GaussianClock clock;         // the step's time, growth, sample times
  // work space of the speed classes: class of each atom, its slot, member lists, speeds^2
  std::vector<int> cls, pos, members;
  std::vector<double> s2buf;

  template <int DIM, int THERMO>
  void collide_cell(double *v, double *tl, int n, double pair_rate, Xoshiro256pp &gen,
                    Tally &out);
  template <int DIM, int THERMO>
  void collide_uniform(double *v, double *tl, int n, double pair_rate, Xoshiro256pp &gen,
                       Tally &out);
  template <int DIM, int THERMO, class Sampler = NoSamples>
  void collide_classes(double *v, int n, double pair_rate, Xoshiro256pp &gen, Tally &out,
                       const Sampler &sample = Sampler());

  double memory_usage() const
  {
    return (double) (cls.capacity() + pos.capacity() + members.capacity()) * sizeof(int) +
        (double) s2buf.capacity() * sizeof(double);
  }
};

// the kernel of the thermostat and the cell size
template <int DIM, int THERMO>
void Kernel::collide_cell(double *v, double *tl, int n, double pair_rate, Xoshiro256pp &gen,
                          Tally &out)
{
  if constexpr (THERMO == STOCHASTIC)
    collide_uniform<DIM, THERMO>(v, tl, n, pair_rate, gen, out);
  else if constexpr (THERMO == GAUSSIAN)
    collide_classes<DIM, THERMO>(v, n, pair_rate, gen, out);
  else if (n < SMALL_CELL)
    collide_uniform<DIM, THERMO>(v, tl, n, pair_rate, gen, out);
  else
    collide_classes<DIM, THERMO>(v, n, pair_rate, gen, out);
}

/* ----------------------------------------------------------------------
   uniform pairs kernel (stochastic; none in a small cell): candidates at
   rate n(n-1)/2 pair_rate wmax, a pair drawn uniformly, accepted with
   probability |v_ij|/wmax
------------------------------------------------------------------------- */

template <int DIM, int THERMO>
void Kernel::collide_uniform(double *const __restrict v, double *const __restrict tl, int n,
                             double pair_rate, Xoshiro256pp &gen, Tally &out)
{
  static_assert(THERMO != GAUSSIAN, "the Gaussian thermostat uses speed classes");
  // the tallies and the generator live in registers during the loop (v may not alias them)
  Tally tally;
  Xoshiro256pp rng = gen;
  const Restitution e(alpha);
  const double tend = clock.step_time, xi2_ = xi2;

  // stochastic: the velocities as they are (homogeneous gas), V their mean at the start,
  // eu0 the energy in that frame
  double vmax2 = 0.0, eu = 0.0, V[DIM];
  first_pass<DIM, THERMO == STOCHASTIC, false>(v, n, nullptr, vmax2, eu, V);
  const double eu0 = eu - 0.5 * n * speed2<DIM>(V, 0);
  // stochastic: never below the typical kick of one step, so that a gas at rest
  // starts colliding; none: the bound is exact
  UniformBound bound(vmax2, xi2_ * tend, (THERMO == STOCHASTIC) ? wmax_factor : 1.0,
                     0.5 * n * (n - 1) * pair_rate);
  double t = 0.0;
  while (bound.rate > 0.0) {
    t += rng.exponential() / bound.rate;
    if (t >= tend) break;
    tally.ncand += 1.0;
    // attempt: i from the high half of one word, its partner from the low half
    const uint64_t r = rng.next();
    const int i = scale32(r >> 32, (uint64_t) n), j = partner(r, n, i);
    const double wcand = bound.wmax;    // the majorant this candidate was drawn with
    if constexpr (THERMO == STOCHASTIC) {
      bound.raise(kick<DIM>(rng, xi2_, v, tl, i, t));
      bound.raise(kick<DIM>(rng, xi2_, v, tl, j, t));
    }
    double *vi = v + DIM * i, *vj = v + DIM * j;
    double g[DIM];
    const double g2 = relative_velocity<DIM>(vi, vj, g);
    const double w = rng.uniform() * wcand;
    if (!test_uniform(w, wcand, g2, tally.nviol)) continue;
    tally.dissipated += perform_collision<DIM>(rng, e, vi, vj, g, g2);
    tally.ncoll += 1.0;
    // the collision changed two speeds: the bound follows (exact for none)
    bound.raise(std::max(speed2<DIM>(v, i), speed2<DIM>(v, j)));
  }
  if constexpr (THERMO == STOCHASTIC) {
    // the increments pending at the end of the step (the energy they inject follows
    // from the energy balance, below), then the mean kick removed
    for (int i = 0; i < n; i++)
      if (tl[i] < tend) bound.raise(kick<DIM>(rng, xi2_, v, tl, i, tend));
    const double eu1 = remove_mean_kick<DIM>(v, n, V);
    // energy balance of the step in the centre-of-mass frame (the kicks' mean,
    // removed above, moves the centre of mass and is not the gas's energy)
    tally.injected += eu1 - eu0 + tally.dissipated;
  }
  tally.wmax = bound.wmax;
  out.add(tally);
  gen = rng;
}

/* ----------------------------------------------------------------------
   speed classes kernel (none, gaussian): candidates at rate
   (n-1) pair_rate W, a lead atom drawn with probability b_i/W and a partner
   uniformly, accepted with probability |v_ij|/w_ij (dsmc_majorant.h);
   gaussian: in the internal time, the scale applied at the end of the step
------------------------------------------------------------------------- */

template <int DIM, int THERMO, class Sampler>
void Kernel::collide_classes(double *const __restrict v, int n, double pair_rate,
                             Xoshiro256pp &gen, Tally &out, const Sampler &sample)
{
  static_assert(THERMO != STOCHASTIC, "the stochastic thermostat uses uniform pairs");
  Tally tally;
  Xoshiro256pp rng = gen;
  const Restitution e(alpha);
  const double tend = clock.step_time, gamma_ = gamma, growth = clock.growth;
  const double *const sample_tau = clock.sample_tau.data();

  // the speeds^2 of this first pass set up the classes; gaussian: the velocities as they
  // are (homogeneous gas), scaled about their mean V at the start; eu the energy in that frame
  s2buf.resize(n);
  double vmax2 = 0.0, eu = 0.0, V[DIM];
  first_pass<DIM, THERMO == GAUSSIAN, true>(v, n, s2buf.data(), vmax2, eu, V);
  if constexpr (THERMO == GAUSSIAN) eu -= 0.5 * n * speed2<DIM>(V, 0);
  // samples inside the step (gaussian, samples M > 1): at internal time tau_m the
  // injected energy of the interval since the last one follows from the energy balance,
  // e_last being the energy in the frame of V then; the tallies so far go to the sampler
  double e_last = eu;
  int m = 1;                                      // the next sample
  double tnext = Sampler::active ? sample_tau[0] : INF_TIME;
  auto take_sample = [&]() {
    const double scale = gaussian_scale(gamma_, tnext), e_now = scale * scale * eu;
    tally.injected += e_now - e_last + tally.dissipated;
    e_last = e_now;
    sample(m, scale, V, tally);
    tally = Tally();
    tnext = sample_tau[m++];
  };
  if (vmax2 > 0.0) {
    cls.resize(n);
    pos.resize(n);
    members.resize((size_t) NCLASS * n);
    SpeedClasses<DIM> sc(v, s2buf.data(), cls.data(), pos.data(), members.data(), n);
    sc.setup(vmax2);
    const double rate_per_w = (n - 1) * pair_rate;
    double inv_rate = 1.0 / (rate_per_w * sc.unit * (double) sc.weight());    // kept up to date
    double t = 0.0;
    while (true) {
      t += rng.exponential() * inv_rate;
      if constexpr (Sampler::active)
        while (t >= tnext) take_sample();
      if (t >= tend) break;
      tally.ncand += 1.0;
      // attempt: ru's high half picks the lead's class and its low half decides the
      // test; r's high half picks the lead in its class and its low half the partner
      const uint64_t ru = rng.next();
      const uint64_t r = rng.next();
      const int i = sc.lead(ru, r), j = partner(r, n, i);
      double *vi = v + DIM * i, *vj = v + DIM * j;
      double g[DIM];
      const double g2 = relative_velocity<DIM>(vi, vj, g);
      if (!sc.test(ru, i, j, g2)) continue;
      const double dl = perform_collision<DIM>(rng, e, vi, vj, g, g2);
      tally.ncoll += 1.0;
      if constexpr (THERMO == GAUSSIAN) {
        const double scale = gaussian_scale(gamma_, t);    // velocity scale at internal time t
        tally.dissipated += scale * scale * dl;    // the injection follows from the balance below
        eu -= dl;
      } else
        tally.dissipated += dl;
      sc.update(i, j);
      inv_rate = 1.0 / (rate_per_w * sc.unit * (double) sc.weight());
    }
    tally.wmax = std::max(tally.wmax, 2.0 * std::sqrt(sc.top2) * growth);
  }
  if constexpr (Sampler::active)
    while (tnext < INF_TIME) take_sample();    // a gas at rest: no candidate came
  if constexpr (THERMO == GAUSSIAN) {
    // energy balance of the step (of its last interval with samples M): growth^2 eu(end)
    // - e_last = injected - dissipated
    tally.injected += growth * growth * eu - e_last + tally.dissipated;
    scale_about<DIM>(v, n, V, growth);
  }
  out.add(tally);
  gen = rng;
}

}    // namespace GranFluct::DSMC

#endif
