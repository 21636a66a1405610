/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: fix dsmc (doc in the header)
------------------------------------------------------------------------- */

#include "fix_dsmc.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "group.h"
#include "update.h"
#include "utils.h"

#include "granfluct_checks.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr int NRESTART = 10;

/* ----------------------------------------------------------------------
   speed classes of the none/gaussian kernel (see collide_cell): the bound of
   class k in units of sqrt(top2) 2^-BITS is the integer
     B_k = ceil(2^(BITS - k/2)) >= 2^(BITS - k/2),
   so that the weights count_k B_k and their prefix sums are exact integers
------------------------------------------------------------------------- */

namespace {
struct ClassTables {
  static constexpr int BITS = 20;
  uint64_t bound[FixDSMC::NCLASS];
  double boundf[FixDSMC::NCLASS];    // the same, as doubles
  ClassTables()
  {
    for (int k = 0; k < FixDSMC::NCLASS; k++) {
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

const ClassTables &class_tables()
{
  static const ClassTables tables;
  return tables;
}
}    // namespace

/* ---------------------------------------------------------------------- */

FixDSMC::FixDSMC(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), alpha(-1.0), sigma(1.0), density(-1.0), xi2(0.0), gamma(0.0),
    wmax_factor(-1.0), thermostat(NONE), rng(1), step_time(0.0), growth(1.0), mass_atom(1.0),
    wmax_last(0.0), ncells(0), enskog(0), cell_volume(0.0)
{
  const char *usage = "fix ID group dsmc alpha A density n|cells N seed S [diameter sigma] "
                      "[thermostat none|stochastic xi2|gaussian gamma] [enskog yes|no] "
                      "[wmax_factor f]";
  int seed = 0;
  int iarg = 3;
  auto need = [&](int nvalues) {
    if (iarg + nvalues >= narg)
      error->all(FLERR, "Fix dsmc: keyword {} needs {} value(s); usage: {}", arg[iarg], nvalues,
                 usage);
  };
  while (iarg < narg) {
    if (strcmp(arg[iarg], "alpha") == 0) {
      need(1);
      alpha = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(alpha > 0.0 && alpha <= 1.0))
        error->all(FLERR, "Fix dsmc: alpha = {} is invalid, valid range is 0 < alpha <= 1",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "density") == 0) {
      need(1);
      density = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(density > 0.0))
        error->all(FLERR, "Fix dsmc: density = {} is invalid, valid range is density > 0",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "seed") == 0) {
      need(1);
      seed = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (seed <= 0)
        error->all(FLERR, "Fix dsmc: seed = {} is invalid, valid range is seed > 0", seed);
      iarg += 2;
    } else if (strcmp(arg[iarg], "diameter") == 0) {
      need(1);
      sigma = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(sigma > 0.0))
        error->all(FLERR, "Fix dsmc: diameter = {} is invalid, valid range is diameter > 0",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "cells") == 0) {
      need(1);
      ncells = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (ncells < 1)
        error->all(FLERR, "Fix dsmc: cells = {} is invalid, valid range is cells >= 1", ncells);
      iarg += 2;
    } else if (strcmp(arg[iarg], "enskog") == 0) {
      need(1);
      enskog = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "wmax_factor") == 0) {
      need(1);
      wmax_factor = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(wmax_factor >= 1.0))
        error->all(FLERR, "Fix dsmc: wmax_factor = {} is invalid, valid range is wmax_factor >= 1",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "thermostat") == 0) {
      need(1);
      const std::string kind = arg[iarg + 1];
      if (kind == "none") {
        thermostat = NONE;
        iarg += 2;
      } else if (kind == "stochastic") {
        iarg += 1;
        need(1);
        thermostat = STOCHASTIC;
        xi2 = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
        if (!(xi2 >= 0.0))
          error->all(FLERR, "Fix dsmc: thermostat stochastic xi2 = {} is invalid, valid range is "
                            "xi2 >= 0", arg[iarg + 1]);
        iarg += 2;
      } else if (kind == "gaussian") {
        iarg += 1;
        need(1);
        thermostat = GAUSSIAN;
        gamma = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
        if (!(gamma > 0.0))
          error->all(FLERR, "Fix dsmc: thermostat gaussian gamma = {} is invalid, valid range is "
                            "gamma > 0", arg[iarg + 1]);
        iarg += 2;
      } else
        error->all(FLERR, "Fix dsmc: thermostat '{}' is unknown (valid: none, stochastic, gaussian)",
                   kind);
    } else
      error->all(FLERR, "Fix dsmc: unknown keyword '{}'; usage: {}", arg[iarg], usage);
  }
  if (alpha < 0.0) error->all(FLERR, "Fix dsmc: missing required keyword alpha; usage: {}", usage);
  if (density < 0.0 && ncells == 0)
    error->all(FLERR, "Fix dsmc: needs keyword density (homogeneous gas) or cells (cells along x); "
                      "usage: {}", usage);
  if (density > 0.0 && ncells > 0)
    error->all(FLERR, "Fix dsmc: keywords density and cells exclude each other (with cells the "
                      "density of each cell is counted)");
  if (ncells > 0 && thermostat != NONE)
    error->all(FLERR, "Fix dsmc: a thermostat acts on the homogeneous gas only; with cells use "
                      "thermostat none and drive the gas with a wall fix");
  if (seed <= 0) error->all(FLERR, "Fix dsmc: missing required keyword seed; usage: {}", usage);
  if (wmax_factor < 0.0) wmax_factor = (thermostat == STOCHASTIC) ? 1.1 : 1.0;

  rng.reseed((uint64_t) seed);

  scalar_flag = 1;
  extscalar = 1;
  vector_flag = 1;
  size_vector = 5;
  extvector = -1;
  extlist = new int[5]{1, 1, 1, 1, 0};
  global_freq = 1;
  restart_global = 1;
  nevery = 1;
  dynamic_group_allow = 0;
}

FixDSMC::~FixDSMC()
{
  delete[] extlist;
}

/* ---------------------------------------------------------------------- */

int FixDSMC::setmask()
{
  return END_OF_STEP;
}

/* ---------------------------------------------------------------------- */

void FixDSMC::init()
{
  GranFluct::require_units_lj(lmp, "Fix", style);
  if (comm->nprocs > 1)
    error->all(FLERR, "Fix dsmc runs on one MPI rank, found {} ranks: run independent systems "
                      "in parallel (granfluct sweep) instead", comm->nprocs);
  const bigint count = group->count(igroup);
  if (count < 2) error->all(FLERR, "Fix dsmc needs at least 2 atoms in group, found {}", count);

  // all atoms of the group must have the same mass
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  double mmin = 1e300, mmax = -1e300;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double m = rmass ? rmass[i] : mass[type[i]];
    mmin = std::min(mmin, m);
    mmax = std::max(mmax, m);
  }
  if (mmax > mmin * (1.0 + 1e-12))
    error->all(FLERR, "Fix dsmc needs equal masses in the group, found {} to {}", mmin, mmax);
  mass_atom = mmin;
  if (ncells > 0) {
    cell_volume = domain->prd[0] / ncells * domain->prd[1];
    if (domain->dimension == 3) cell_volume *= domain->prd[2];
  }
  reset_dt();
}

void FixDSMC::reset_dt()
{
  const double dt = update->dt;
  if (thermostat == GAUSSIAN) {
    growth = std::exp(gamma * dt);
    step_time = std::expm1(gamma * dt) / gamma;    // internal time of one step
  } else {
    growth = 1.0;
    step_time = dt;
  }
}

/* ----------------------------------------------------------------------
   advance the velocities v[DIM*n] of one cell of n atoms (peculiar, zero
   mean; tl[n] their thermostat clocks, stochastic only) by one step;
   pair_rate = beta_d sigma^(d-1)/V_cell is the collision rate of a pair per
   unit relative speed

   Majorants of |v_ij| (thinning is exact whenever the majorant bounds the
   current relative speed of every pair):
   - none/gaussian: speed classes.  Class k holds the atoms with
     |v|^2 in (top2 2^-(k+1), top2 2^-k] and has a bound b_k >= sqrt(top2 2^-k)
     (the last class takes every slower atom; b_k = B_k sqrt(top2) 2^-20 with
     integer B_k, see ClassTables); w_ij = b_i + b_j >= |v_i| + |v_j|
     >= |v_ij|.  A candidate is a "lead" atom drawn with probability b_i/W,
     W = sum_i b_i, and a partner drawn uniformly: the unordered pair then has
     probability w_ij/((n-1) W), and the candidate rate is pair_rate (n-1) W.
   - stochastic: the pending Wiener increments make speeds unbounded, so the
     bound is 2 wmax_factor max|v| over the up-to-date speeds (uniform pairs),
     raised whenever a speed grows; a candidate above it is counted.
   - none in a cell of fewer than SMALL_CELL atoms (the inhomogeneous gas has
     ~10 per cell and ~0.1 collisions per cell and step, so setting up classes
     would cost more than it saves): uniform pairs with the exact bound
     2 max|v|, raised after each collision.
------------------------------------------------------------------------- */

template <int DIM, int THERMO>
void FixDSMC::collide_cell(double *const __restrict v, double *const __restrict tl, int n,
                           double pair_rate, Tally &out)
{
  // the tallies and the generator live in registers during the loop (v may not alias them)
  Tally tally;
  GranFluct::Xoshiro256pp rng = this->rng;
  const double half1pa = 0.5 * (1.0 + alpha);
  const double loss = 0.25 * (1.0 - alpha * alpha);
  const double tend = step_time;

  auto speed2 = [&](int i) {
    double s2 = 0.0;
    for (int a = 0; a < DIM; a++) s2 += v[DIM * i + a] * v[DIM * i + a];
    return s2;
  };
  // uniform pairs (white noise, small cells) or speed classes, whose set-up reuses the
  // speeds^2 of this first pass
  const bool uniform_pairs = THERMO == STOCHASTIC || (THERMO == NONE && n < SMALL_CELL);
  if (!uniform_pairs) s2buf.resize(n);
  double vmax2 = 0.0, eu = 0.0;
  for (int i = 0; i < n; i++) {
    const double s2 = speed2(i);
    if (!uniform_pairs) s2buf[i] = s2;
    vmax2 = std::max(vmax2, s2);
    eu += 0.5 * s2;
  }

  // post-collisional velocities, eq. (coll): dv = (1+alpha)/2 (g.s) s with s
  // drawn with density proportional to (g.s) on the hemisphere g.s > 0;
  // returns the energy lost per unit mass, (1-alpha^2)/4 (g.s)^2
  auto collide = [&](double *vi, double *vj, const double *g, double g2) {
    double dv[DIM], gs2;
    if (DIM == 2) {
      const double sn = 2.0 * rng.uniform() - 1.0;    // sin of the angle (g, s): uniform
      const double c2 = 1.0 - sn * sn;
      const double cs = std::sqrt(c2) * sn;
      dv[0] = half1pa * (c2 * g[0] - cs * g[1]);
      dv[1] = half1pa * (c2 * g[1] + cs * g[0]);
      gs2 = c2 * g2;
    } else {
      // s = (g_hat + u)/|g_hat + u| with u uniform on the sphere has the cosine
      // law, and then (g.s) s = (g + |g| u)/2 and (g.s)^2 = (g^2 + |g| g.u)/2
      double a, b, q;
      do {
        a = 2.0 * rng.uniform() - 1.0;
        b = 2.0 * rng.uniform() - 1.0;
        q = a * a + b * b;
      } while (q >= 1.0);
      const double f = 2.0 * std::sqrt(1.0 - q);
      const double u[3] = {a * f, b * f, 1.0 - 2.0 * q};
      const double gn = std::sqrt(g2);
      double gu = 0.0;
      for (int k = 0; k < DIM; k++) {
        dv[k] = 0.5 * half1pa * (g[k] + gn * u[k]);
        gu += g[k] * u[k];
      }
      gs2 = 0.5 * (g2 + gn * gu);
    }
    for (int a = 0; a < DIM; a++) {
      vi[a] -= dv[a];
      vj[a] += dv[a];
    }
    tally.ncoll += 1.0;
    return loss * gs2;
  };

  double t = 0.0;
  const double eu0 = eu, dissipated0 = tally.dissipated;
  if (uniform_pairs) {
    const double npairs_rate = 0.5 * n * (n - 1) * pair_rate;
    // stochastic: never below the typical kick of one step, so that a gas at rest
    // starts colliding; none: the bound is exact
    const double vfloor2 = xi2 * tend;
    const double factor = (THERMO == STOCHASTIC) ? wmax_factor : 1.0;
    double wmax = 2.0 * factor * std::sqrt(std::max(vmax2, vfloor2));
    double rate = npairs_rate * wmax;
    auto raise_bound = [&](double s2) {
      if (s2 > vmax2) {
        vmax2 = s2;
        wmax = 2.0 * factor * std::sqrt(std::max(vmax2, vfloor2));
        rate = npairs_rate * wmax;
      }
    };
    // apply the pending Wiener increment of atom i up to time tk (the energy it
    // injects follows from the energy balance of the step, below)
    auto kick = [&](int i, double tk) {
      const double amp = std::sqrt(xi2 * (tk - tl[i]));
      double *vi = v + DIM * i;
      double s2 = 0.0;
      for (int a = 0; a < DIM; a++) {
        vi[a] += amp * rng.normal();
        s2 += vi[a] * vi[a];
      }
      tl[i] = tk;
      raise_bound(s2);
    };
    while (rate > 0.0) {
      t += rng.exponential() / rate;
      if (t >= tend) break;
      tally.ncand += 1.0;
      const uint64_t r = rng.next();
      const int i = (int) (((r >> 32) * (uint64_t) n) >> 32);
      int j = (int) (((r & 0xffffffffULL) * (uint64_t) (n - 1)) >> 32);
      j += (j >= i);
      const double wcand = wmax;    // the majorant this candidate was drawn with
      if (THERMO == STOCHASTIC) {
        kick(i, t);
        kick(j, t);
      }
      double *vi = v + DIM * i, *vj = v + DIM * j;
      double g[DIM], g2 = 0.0;
      for (int a = 0; a < DIM; a++) {
        g[a] = vi[a] - vj[a];
        g2 += g[a] * g[a];
      }
      const double w = rng.uniform() * wcand;
      if (g2 > wcand * wcand)
        tally.nviol += 1.0;    // majorant exceeded: accept; the bound grows below
      else if (w * w >= g2)
        continue;
      tally.dissipated += collide(vi, vj, g, g2);
      raise_bound(std::max(speed2(i), speed2(j)));
    }
    if (THERMO == STOCHASTIC) {
      for (int i = 0; i < n; i++)
        if (tl[i] < tend) kick(i, tend);
      double mean[DIM] = {0.0};
      for (int i = 0; i < n; i++)
        for (int a = 0; a < DIM; a++) mean[a] += v[DIM * i + a];
      for (int a = 0; a < DIM; a++) mean[a] /= n;
      double eu1 = 0.0;
      for (int i = 0; i < n; i++) {
        for (int a = 0; a < DIM; a++) v[DIM * i + a] -= mean[a];
        eu1 += 0.5 * speed2(i);
      }
      // energy balance of the step in the centre-of-mass frame (the kicks' mean,
      // removed above, moves the centre of mass and is not the gas's energy)
      tally.injected += eu1 - eu0 + (tally.dissipated - dissipated0);
    }
    tally.wmax = wmax;
    out.add(tally);
    this->rng = rng;
    return;
  }

  // ---- none / gaussian: speed classes --------------------------------------
  if (vmax2 > 0.0) {
    constexpr int NC = NCLASS;
    const ClassTables &tab = class_tables();
    double top2 = 0.0, unit = 0.0;
    int count[NC];
    uint64_t cum[NC];    // cum[m] = sum_{l <= m} count_l B_l <= n 2^20 (exact integers)
    auto sum_weights = [&]() {
      uint64_t c = 0;
      for (int m = 0; m < NC; m++) cum[m] = (c += (uint64_t) count[m] * tab.bound[m]);
    };
    // class of a speed^2: floor(log2(top2/s2)), exactly, from the exponents and mantissas
    // (x = m 2^E, 1 <= m < 2: log2(top2/s2) = E_t - E_s + log2(m_t/m_s), |log2(m_t/m_s)| < 1)
    uint64_t top_bits = 0;
    auto class_of = [&](double s2) {
      if (!(s2 > 0.0)) return NC - 1;
      uint64_t b;
      std::memcpy(&b, &s2, sizeof(b));
      const int e = (int) (top_bits >> 52) - (int) (b >> 52) -
          ((top_bits & 0xfffffffffffffULL) < (b & 0xfffffffffffffULL) ? 1 : 0);
      return std::min(NC - 1, std::max(0, e));
    };
    // classes from the current speeds, top2 = 2 max|v|^2; redone when an atom outgrows
    // the top class, or when dissipation (and, for the Gaussian thermostat, the internal
    // time) has shrunk so many speeds that 1/16 of the atoms sit in the lowest class
    // (classify: from s2buf and its maximum m2)
    auto classify = [&](double m2) {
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
    };
    auto rebuild = [&]() {
      double m2 = 0.0;
      for (int i = 0; i < n; i++) {
        s2buf[i] = speed2(i);
        m2 = std::max(m2, s2buf[i]);
      }
      classify(m2);
    };
    cls.resize(n);
    pos.resize(n);
    members.resize((size_t) NC * n);
    classify(vmax2);
    const double rate_per_w = (n - 1) * pair_rate;
    double inv_rate = 1.0 / (rate_per_w * unit * (double) cum[NC - 1]);    // kept up to date
    // move atom i to the class of its new speed (also when it is the same one: no
    // branch); false if it left the top class; the caller updates the weights
    auto reclass = [&](int i) {
      const double s2 = speed2(i);
      if (s2 > top2) return false;
      const int k = class_of(s2), k0 = cls[i];
      const int last = members[k0 * n + --count[k0]];    // swap-remove from k0
      members[k0 * n + pos[i]] = last;
      pos[last] = pos[i];
      cls[i] = k;
      pos[i] = count[k];
      members[k * n + count[k]++] = i;
      return true;
    };
    while (true) {
      t += rng.exponential() * inv_rate;
      if (t >= tend) break;
      tally.ncand += 1.0;
      // lead atom: class k with probability count_k B_k / cum[NC-1] (u uniform in
      // [0, cum[NC-1]) falls in [cum[k-1], cum[k]), so class k is not empty), then a
      // member uniformly; one word: its high half picks the class, its low half decides
      // acceptance below
      const uint64_t ru = rng.next();
      const uint64_t u = ((ru >> 32) * (unsigned __int128) cum[NC - 1]) >> 32;
      int k = 0;
      for (int m = 0; m < NC - 1; m++) k += (u >= cum[m]);
      const uint64_t r = rng.next();
      const int i = members[k * n + (int) (((r >> 32) * (uint64_t) count[k]) >> 32)];
      int j = (int) (((r & 0xffffffffULL) * (uint64_t) (n - 1)) >> 32);
      j += (j >= i);
      double *vi = v + DIM * i, *vj = v + DIM * j;
      double g[DIM], g2 = 0.0;
      for (int a = 0; a < DIM; a++) {
        g[a] = vi[a] - vj[a];
        g2 += g[a] * g[a];
      }
      const double w = GranFluct::to_unit32((uint32_t) ru) * unit *
          (tab.boundf[cls[i]] + tab.boundf[cls[j]]);
      if (w * w >= g2) continue;
      const double dl = collide(vi, vj, g, g2);
      if (THERMO == GAUSSIAN) {
        const double sc = 1.0 + gamma * t;    // velocity scale at internal time t
        tally.dissipated += sc * sc * dl;     // the injection follows from the balance below
        eu -= dl;
      } else
        tally.dissipated += dl;
      if (!reclass(i) || !reclass(j) || 16 * count[NC - 1] > n)
        rebuild();
      else
        sum_weights();
      inv_rate = 1.0 / (rate_per_w * unit * (double) cum[NC - 1]);
    }
    tally.wmax = std::max(tally.wmax, 2.0 * std::sqrt(top2) * growth);
  }
  if (THERMO == GAUSSIAN) {
    // energy balance of the step: growth^2 eu(end) - eu(start) = injected - dissipated
    tally.injected += growth * growth * eu - eu0 + (tally.dissipated - dissipated0);
    for (int k = 0; k < DIM * n; k++) v[k] *= growth;
  }
  out.add(tally);
  this->rng = rng;
}

/* ---------------------------------------------------------------------- */

void FixDSMC::end_of_step()
{
  Tally tally;
  if (domain->dimension == 2) {
    if (thermostat == NONE) step_cells<2, NONE>(tally);
    else if (thermostat == STOCHASTIC) step_cells<2, STOCHASTIC>(tally);
    else step_cells<2, GAUSSIAN>(tally);
  } else {
    if (thermostat == NONE) step_cells<3, NONE>(tally);
    else if (thermostat == STOCHASTIC) step_cells<3, STOCHASTIC>(tally);
    else step_cells<3, GAUSSIAN>(tally);
  }
  total.injected += mass_atom * tally.injected;
  total.dissipated += mass_atom * tally.dissipated;
  total.ncoll += tally.ncoll;
  total.ncand += tally.ncand;
  total.nviol += tally.nviol;
  wmax_last = tally.wmax;
}

/* ----------------------------------------------------------------------
   one step: the group's atoms sorted by cell (counting sort on x), their
   velocities copied cell by cell into vel, each cell's collisions, and the
   velocities of the cells that changed copied back
------------------------------------------------------------------------- */

template <int DIM, int THERMO>
void FixDSMC::step_cells(Tally &tally)
{
  // atom->x and atom->v are contiguous nmax x 3 blocks
  const double *const x_atom = atom->x[0];
  double *const v_atom = atom->v[0];
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double beta = (DIM == 2) ? 2.0 : M_PI;    // int over the hemisphere of cos
  const double sig = (DIM == 2) ? sigma : sigma * sigma;

  const int ncell = std::max(ncells, 1);
  cell_start.assign(ncell + 1, 0);
  index.resize(nlocal);
  int n = 0;
  for (int i = 0; i < nlocal; i++) {
    index[n] = i;
    n += (mask[i] & groupbit) ? 1 : 0;
  }
  // order[p] = local index of the p-th atom in cell order, vel[DIM p + a] its velocity
  order.resize(n);
  vel.resize((size_t) DIM * n);
  auto copy_in = [&](int p, int i) {
    order[p] = i;
    for (int a = 0; a < DIM; a++) vel[(size_t) DIM * p + a] = v_atom[3 * i + a];
  };
  if (ncells > 0) {
    const double xlo = domain->boxlo[0], inv = ncells / domain->prd[0];
    cell_of.resize(n);
    for (int k = 0; k < n; k++) {
      // the walls keep x in the box; truncation is floor for x >= xlo
      const int c = (int) ((x_atom[3 * index[k]] - xlo) * inv);
      cell_of[k] = std::min(ncells - 1, std::max(0, c));
      ++cell_start[cell_of[k] + 1];
    }
    for (int c = 0; c < ncells; c++) cell_start[c + 1] += cell_start[c];
    cell_fill.assign(cell_start.begin(), cell_start.end() - 1);
    for (int k = 0; k < n; k++) copy_in(cell_fill[cell_of[k]]++, index[k]);
  } else {
    cell_start[1] = n;
    for (int k = 0; k < n; k++) copy_in(k, index[k]);
  }
  if (THERMO == STOCHASTIC) tlast.assign(n, 0.0);

  for (int c = 0; c < ncell; c++) {
    const int off = cell_start[c], nc = cell_start[c + 1] - off;
    if (nc < 2) continue;
    // velocities relative to the cell's mean (collisions conserve it)
    double *vc = vel.data() + (size_t) DIM * off;
    double vcm[DIM] = {0.0};
    for (int k = 0; k < nc; k++)
      for (int a = 0; a < DIM; a++) vcm[a] += vc[DIM * k + a];
    for (int a = 0; a < DIM; a++) vcm[a] /= nc;
    for (int k = 0; k < nc; k++)
      for (int a = 0; a < DIM; a++) vc[DIM * k + a] -= vcm[a];

    // collision rate of a pair per unit relative speed: beta_d sigma^(d-1) chi / V_cell
    const double volume = (ncells > 0) ? cell_volume : n / density;
    const double chi = enskog ? enskog_chi(nc / volume, DIM) : 1.0;
    const double pair_rate = beta * sig * chi / volume;
    double *tl = (THERMO == STOCHASTIC) ? tlast.data() + off : nullptr;
    const double ncoll0 = tally.ncoll;
    collide_cell<DIM, THERMO>(vc, tl, nc, pair_rate, tally);
    // a cell without collisions and thermostat keeps its velocities (no round-off)
    if (THERMO == NONE && tally.ncoll == ncoll0) continue;
    for (int k = 0; k < nc; k++)
      for (int a = 0; a < DIM; a++) v_atom[3 * order[off + k] + a] = vcm[a] + vc[DIM * k + a];
  }
}
/* ----------------------------------------------------------------------
   pair correlation at contact of hard disks (Henderson 1975) and spheres
   (Carnahan & Starling 1969) at number density n, diameter sigma
------------------------------------------------------------------------- */

double FixDSMC::enskog_chi(double n, int dim) const
{
  if (dim == 2) {
    const double eta = M_PI * n * sigma * sigma / 4.0;
    return (1.0 - 7.0 * eta / 16.0) / ((1.0 - eta) * (1.0 - eta));
  }
  const double eta = M_PI * n * sigma * sigma * sigma / 6.0;
  return (1.0 - 0.5 * eta) / ((1.0 - eta) * (1.0 - eta) * (1.0 - eta));
}

/* ---------------------------------------------------------------------- */

double FixDSMC::compute_scalar()
{
  return total.injected;
}

double FixDSMC::compute_vector(int n)
{
  switch (n) {
    case 0: return total.dissipated;
    case 1: return total.ncoll;
    case 2: return total.ncand;
    case 3: return total.nviol;
    case 4: return wmax_last;
    default: return 0.0;
  }
}

/* ---------------------------------------------------------------------- */

void FixDSMC::write_restart(FILE *fp)
{
  double list[NRESTART];
  list[0] = total.injected;
  list[1] = total.dissipated;
  list[2] = total.ncoll;
  list[3] = total.ncand;
  list[4] = total.nviol;
  list[5] = wmax_last;
  memcpy(&list[6], rng.s, sizeof(rng.s));
  GranFluct::write_record(lmp, fp, RESTART_LAYOUT, list, NRESTART);
}

void FixDSMC::restart(char *buf)
{
  double list[NRESTART];
  GranFluct::read_record(lmp, buf, style, RESTART_LAYOUT, list, NRESTART);
  total.injected = list[0];
  total.dissipated = list[1];
  total.ncoll = list[2];
  total.ncand = list[3];
  total.nviol = list[4];
  wmax_last = list[5];
  memcpy(rng.s, &list[6], sizeof(rng.s));
}
