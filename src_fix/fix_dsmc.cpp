/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: fix dsmc (doc in the header), the glue: the
   arguments, init, setup, the LAMMPS hooks, the homogeneous gas's
   sub-steps and the restart record.  The cells' LAMMPS side is
   dsmc_cells.cpp, the outputs and samples dsmc_sampling.cpp; the arithmetic
   is in the dsmc_*.h headers (no LAMMPS in them).
------------------------------------------------------------------------- */

#include "fix_dsmc.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "group.h"
#include "modify.h"
#include "update.h"
#include "utils.h"

#include "granfluct_checks.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <mpi.h>
#include <string>

using namespace LAMMPS_NS;
using namespace FixConst;
using GranFluct::Xoshiro256pp;
using GranFluct::DSMC::GAUSSIAN;
using GranFluct::DSMC::NONE;
using GranFluct::DSMC::STOCHASTIC;

// restart record: 8-byte words (see the header)
static constexpr int NEXACT = GranFluct::ExactSum::NWORD;
static constexpr int NRESTART = 2 * NEXACT + 3 + 1 + 4 + 1 + 1 + 1;

static const char *USAGE = "fix ID group dsmc alpha A density n|cells NX [NY [NZ]] seed S "
                           "[diameter sigma] [thermostat none|stochastic xi2|gaussian gamma] "
                           "[enskog yes|no] [stream yes|no] [wmax_factor f] [substeps K] "
                           "[samples M]";

/* ----------------------------------------------------------------------
   the arguments: keyword value ... (parse_keyword), then their combinations
   (check_keywords)
------------------------------------------------------------------------- */

namespace {
// the keyword arg[iarg] needs nvalues values
void need(LAMMPS *lmp, int iarg, int narg, char **arg, int nvalues)
{
  if (iarg + nvalues >= narg)
    lmp->error->all(FLERR, "Fix dsmc: keyword {} needs {} value(s); usage: {}", arg[iarg],
                    nvalues, USAGE);
}

// the value of keyword NAME at arg[iarg + 1], a number for which valid(x) holds
template <class Valid>
double number_value(LAMMPS *lmp, int iarg, int narg, char **arg, const char *range,
                    Valid valid)
{
  need(lmp, iarg, narg, arg, 1);
  const double x = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
  if (!valid(x))
    lmp->error->all(FLERR, "Fix dsmc: {} = {} is invalid, valid range is {}", arg[iarg],
                    arg[iarg + 1], range);
  return x;
}

// the value of keyword NAME at arg[iarg + 1], an integer in [1, max]
int count_value(LAMMPS *lmp, int iarg, int narg, char **arg, int max)
{
  need(lmp, iarg, narg, arg, 1);
  const char *name = arg[iarg], *value = arg[iarg + 1];
  if (!utils::is_integer(value) || utils::bnumeric(FLERR, value, false, lmp) < 1 ||
      utils::bnumeric(FLERR, value, false, lmp) > max)
    lmp->error->all(FLERR, "Fix dsmc: {} = {} is invalid, valid range is 1 <= {} <= {} (an "
                    "integer)", name, value, name, max);
  return utils::inumeric(FLERR, value, false, lmp);
}
}    // namespace

FixDSMC::FixDSMC(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), alpha(-1.0), sigma(1.0), density(-1.0), xi2(0.0), gamma(0.0),
    wmax_factor(-1.0), thermostat(NONE), seed(0), rng(1), mass_atom(1.0), wmax_last(0.0),
    nsub(1), nsamp(1), out{0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, outputs_stale(true),
    mid_sample(false), mid_scale(1.0), mid_V{0.0, 0.0, 0.0}, in_step(false), mass_total(0.0),
    moments{0.0, 0.0, 0.0}, moments_stale(true), ncells(0), ncell{1, 1, 1}, enskog(0),
    stream(0), cell_volume(0.0), cell_key(0), cell_steps(0), cell_lo{0, 0, 0},
    cell_n{1, 1, 1}, nstray_dims(0), cell_rng(1)
{
  int iarg = 3;
  while (iarg < narg) iarg = parse_keyword(iarg, narg, arg);
  check_keywords();
  if (wmax_factor < 0.0) wmax_factor = (thermostat == STOCHASTIC) ? 1.1 : 1.0;
  kernel.alpha = alpha;
  kernel.xi2 = xi2;
  kernel.gamma = gamma;
  kernel.wmax_factor = wmax_factor;

  rng.reseed((uint64_t) seed);
  cell_key = GranFluct::mix64((uint64_t) seed ^ 0x6473'6d63'6365'6c6cULL);    // "dsmccell"
  set_flags();
}

FixDSMC::~FixDSMC()
{
  delete[] extlist;
}

int FixDSMC::parse_keyword(int iarg, int narg, char **arg)
{
  const char *key = arg[iarg];
  if (strcmp(key, "alpha") == 0) {
    alpha = number_value(lmp, iarg, narg, arg, "0 < alpha <= 1",
                         [](double x) { return x > 0.0 && x <= 1.0; });
  } else if (strcmp(key, "density") == 0) {
    density = number_value(lmp, iarg, narg, arg, "density > 0", [](double x) { return x > 0.0; });
  } else if (strcmp(key, "seed") == 0) {
    need(lmp, iarg, narg, arg, 1);
    seed = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
    if (seed <= 0)
      error->all(FLERR, "Fix dsmc: seed = {} is invalid, valid range is seed > 0", seed);
  } else if (strcmp(key, "diameter") == 0) {
    sigma = number_value(lmp, iarg, narg, arg, "diameter > 0", [](double x) { return x > 0.0; });
  } else if (strcmp(key, "cells") == 0) {
    return parse_cells(iarg, narg, arg);
  } else if (strcmp(key, "enskog") == 0) {
    need(lmp, iarg, narg, arg, 1);
    enskog = utils::logical(FLERR, arg[iarg + 1], false, lmp);
  } else if (strcmp(key, "stream") == 0) {
    need(lmp, iarg, narg, arg, 1);
    stream = utils::logical(FLERR, arg[iarg + 1], false, lmp);
  } else if (strcmp(key, "substeps") == 0) {
    nsub = count_value(lmp, iarg, narg, arg, INT_MAX);
  } else if (strcmp(key, "samples") == 0) {
    nsamp = count_value(lmp, iarg, narg, arg, MAX_SAMPLES);
  } else if (strcmp(key, "wmax_factor") == 0) {
    wmax_factor = number_value(lmp, iarg, narg, arg, "wmax_factor >= 1",
                               [](double x) { return x >= 1.0; });
  } else if (strcmp(key, "thermostat") == 0) {
    return parse_thermostat(iarg, narg, arg);
  } else
    error->all(FLERR, "Fix dsmc: unknown keyword '{}'; usage: {}", key, USAGE);
  return iarg + 2;
}

// cells NX [NY [NZ]]: the numbers that follow (keywords are words)
int FixDSMC::parse_cells(int iarg, int narg, char **arg)
{
  need(lmp, iarg, narg, arg, 1);
  static const char *name[3] = {"NX", "NY", "NZ"};
  const int dim = domain->dimension;
  int nvalue = 0;
  while (nvalue < 3 && iarg + 1 + nvalue < narg && utils::is_double(arg[iarg + 1 + nvalue])) {
    const char *value = arg[iarg + 1 + nvalue];
    if (nvalue == 2 && dim == 2)
      error->all(FLERR, "Fix dsmc: cells NZ = {} is invalid in 2D, valid is cells NX [NY] "
                        "(a 2D box has no cells along z)", value);
    if (!utils::is_integer(value) || utils::bnumeric(FLERR, value, false, lmp) < 1 ||
        utils::bnumeric(FLERR, value, false, lmp) > INT_MAX)
      error->all(FLERR, "Fix dsmc: cells {} = {} is invalid, valid range is {} >= 1 (an "
                        "integer)", name[nvalue], value, name[nvalue]);
    ncell[nvalue] = utils::inumeric(FLERR, value, false, lmp);
    ++nvalue;
  }
  if (nvalue == 0)
    error->all(FLERR, "Fix dsmc: cells needs NX [NY [NZ]] (integers >= 1), found '{}'; "
                      "usage: {}", arg[iarg + 1], USAGE);
  // the product in floating point: NX NY NZ of three ints can exceed any integer type
  const double total = (double) ncell[0] * (double) ncell[1] * (double) ncell[2];
  if (total > INT_MAX / 2)
    error->all(FLERR, "Fix dsmc: cells {} x {} x {} = {:.6g} cells is invalid, valid range "
                      "is NX NY NZ <= {}", ncell[0], ncell[1], ncell[2], total, INT_MAX / 2);
  ncells = ncell[0] * ncell[1] * ncell[2];
  return iarg + 1 + nvalue;
}

// thermostat none | stochastic xi2 | gaussian gamma
int FixDSMC::parse_thermostat(int iarg, int narg, char **arg)
{
  need(lmp, iarg, narg, arg, 1);
  const std::string kind = arg[iarg + 1];
  if (kind == "none") {
    thermostat = NONE;
    return iarg + 2;
  }
  if (kind != "stochastic" && kind != "gaussian")
    error->all(FLERR, "Fix dsmc: thermostat '{}' is unknown (valid: none, stochastic, "
               "gaussian)", kind);
  iarg += 1;
  need(lmp, iarg, narg, arg, 1);
  const double value = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
  if (kind == "stochastic") {
    thermostat = STOCHASTIC;
    xi2 = value;
    if (!(xi2 >= 0.0))
      error->all(FLERR, "Fix dsmc: thermostat stochastic xi2 = {} is invalid, valid range is "
                        "xi2 >= 0", arg[iarg + 1]);
  } else {
    thermostat = GAUSSIAN;
    gamma = value;
    if (!(gamma > 0.0))
      error->all(FLERR, "Fix dsmc: thermostat gaussian gamma = {} is invalid, valid range is "
                        "gamma > 0", arg[iarg + 1]);
  }
  return iarg + 2;
}

// the required keywords and those that exclude each other
void FixDSMC::check_keywords()
{
  if (alpha < 0.0) error->all(FLERR, "Fix dsmc: missing required keyword alpha; usage: {}", USAGE);
  if (density < 0.0 && ncells == 0)
    error->all(FLERR, "Fix dsmc: needs keyword density (homogeneous gas) or cells (a grid of "
                      "cells); usage: {}", USAGE);
  if (density > 0.0 && ncells > 0)
    error->all(FLERR, "Fix dsmc: keywords density and cells exclude each other (with cells the "
                      "density of each cell is counted)");
  if (ncells > 0 && thermostat != NONE)
    error->all(FLERR, "Fix dsmc: a thermostat acts on the homogeneous gas only; with cells use "
                      "thermostat none and drive the gas with a wall fix");
  if (seed <= 0) error->all(FLERR, "Fix dsmc: missing required keyword seed; usage: {}", USAGE);
  if (stream && ncells == 0)
    error->all(FLERR, "Fix dsmc: stream yes moves the atoms of a gas in cells; a homogeneous gas "
                      "(keyword density) has no positions to move");
  if (nsub > 1 && ncells > 0)
    error->all(FLERR, "Fix dsmc: substeps {} is invalid with cells, valid is substeps 1 (the "
               "sub-steps are those of the homogeneous gas, keyword density)", nsub);
  if (nsamp > 1 && (ncells > 0 || thermostat != GAUSSIAN))
    error->all(FLERR, "Fix dsmc: samples {} is invalid {}, valid is samples 1 (samples inside a "
               "step need the homogeneous gas with thermostat gaussian, whose velocities at any "
               "instant are the step's times one scale)", nsamp,
               ncells > 0 ? "with cells" : "without thermostat gaussian");
  if ((double) nsub * nsamp > INT_MAX)
    error->all(FLERR, "Fix dsmc: substeps {} x samples {} is invalid, valid range is substeps "
               "samples <= {} (samples per LAMMPS step)", nsub, nsamp, INT_MAX);
}

// the flags that tell LAMMPS what the fix computes and needs
void FixDSMC::set_flags()
{
  time_integrate = stream;
  scalar_flag = 1;
  extscalar = 1;
  vector_flag = 1;
  // the moments 6-8 of the homogeneous gas (one rank); with cells, the counts and energies
  size_vector = (ncells > 0) ? 5 : 8;
  extvector = -1;
  extlist = new int[8]{1, 1, 1, 1, 0, 1, 1, 1};
  global_freq = 1;
  restart_global = 1;
  nevery = 1;
  dynamic_group_allow = 0;
  // cells: LAMMPS reneighbours (exchanges) when an atom left its sub-box, see post_integrate
  force_reneighbor = (ncells > 0) ? 1 : 0;
  next_reneighbor = -1;
}

/* ---------------------------------------------------------------------- */

int FixDSMC::setmask()
{
  if (ncells == 0) return END_OF_STEP;
  return (stream ? INITIAL_INTEGRATE : 0) | POST_INTEGRATE | END_OF_STEP;
}

/* ---------------------------------------------------------------------- */

void FixDSMC::init()
{
  GranFluct::require_units_lj(lmp, "Fix", style);
  if (ncells == 0)
    GranFluct::require_one_rank(lmp, style, " with keyword density (one homogeneous cell)",
                                ", or use keyword cells (a grid of cells) on several ranks");
  const bigint count = group->count(igroup);
  if (count < 2) error->all(FLERR, "Fix dsmc needs at least 2 atoms in group, found {}", count);

  // all atoms of the group must have the same mass
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  double mlocal[2] = {1e300, 1e300}, mall[2];    // min, -max
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double m = rmass ? rmass[i] : mass[type[i]];
    mlocal[0] = std::min(mlocal[0], m);
    mlocal[1] = std::min(mlocal[1], -m);
  }
  MPI_Allreduce(mlocal, mall, 2, MPI_DOUBLE, MPI_MIN, world);
  const double mmin = mall[0], mmax = -mall[1];
  if (mmax != mmin)
    error->all(FLERR, "Fix dsmc needs equal masses in the group, found {} to {}", mmin, mmax);
  mass_atom = mmin;
  mass_total = group->mass(igroup);    // as compute peculiar/moments sums it
  moments_stale = true;                // a fix may read them in its setup before ours
  if (ncells > 0) init_cells(count);
  reset_dt();
}

/* ----------------------------------------------------------------------
   the fixes that sample this fix's sub-steps (granfluct_substeps.h), found
   anew for every run; the moments are those of atom->v until the next step
------------------------------------------------------------------------- */

void FixDSMC::setup(int)
{
  observers.clear();
  for (Fix *f : modify->get_fix_list()) {
    auto *o = dynamic_cast<GranFluct::SubstepObserver *>(f);
    if (o && o->substep_source() == id) observers.push_back(o);
  }
  in_step = false;
  moments_stale = true;
}

// the (sub-)step dt/K (exact when K is a power of 2) and its clock (dsmc_thermostat.h)
void FixDSMC::reset_dt()
{
  kernel.clock.set(thermostat == GAUSSIAN, gamma, update->dt / nsub, nsamp);
}

/* ----------------------------------------------------------------------
   the hooks of the cells (dsmc_cells.cpp): stream yes moves the atoms;
   after the streaming and the walls the periodic positions are wrapped
   (Domain::pbc, the arithmetic of LAMMPS's reneighbouring, at every step
   whatever the rank count), and LAMMPS made to reneighbour at this step if
   an atom is outside its rank's sub-box (to move it to its rank, or to lose
   it beyond a non-periodic face, as every reneighbouring would); on one rank
   with walls, never
------------------------------------------------------------------------- */

void FixDSMC::initial_integrate(int)
{
  stream_atoms();
}

void FixDSMC::post_integrate()
{
  domain->pbc();
  const int stray = any_stray();
  int any = stray;
  if (comm->nprocs > 1) MPI_Allreduce(&stray, &any, 1, MPI_INT, MPI_MAX, world);
  if (any) next_reneighbor = update->ntimestep;
}

/* ---------------------------------------------------------------------- */

void FixDSMC::end_of_step()
{
  double wmax = 0.0;
  if (ncells > 0) {
    step_cells(wmax);
  } else if (domain->dimension == 2) {
    if (thermostat == NONE) step_homogeneous<2, NONE>(wmax);
    else if (thermostat == STOCHASTIC) step_homogeneous<2, STOCHASTIC>(wmax);
    else step_homogeneous<2, GAUSSIAN>(wmax);
  } else {
    if (thermostat == NONE) step_homogeneous<3, NONE>(wmax);
    else if (thermostat == STOCHASTIC) step_homogeneous<3, STOCHASTIC>(wmax);
    else step_homogeneous<3, GAUSSIAN>(wmax);
  }
  wmax_last = wmax;
  outputs_stale = true;
}

/* ----------------------------------------------------------------------
   homogeneous gas: the group's atoms in local order, one cell of volume
   N/density, the fix's own stream; nsub sub-steps on an exact copy of the
   velocities (vel, the lab frame), each followed by the observers' samples,
   copied back once at the end (no rounding: see the header)
------------------------------------------------------------------------- */

template <int DIM, int THERMO>
void FixDSMC::step_homogeneous(double &wmax)
{
  double *const v_atom = atom->v[0];    // contiguous nmax x 3
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  order.resize(nlocal);
  int n = 0;
  for (int i = 0; i < nlocal; i++) {
    order[n] = i;
    n += (mask[i] & groupbit) ? 1 : 0;
  }
  vel.resize((size_t) DIM * n);
  for (int k = 0; k < n; k++)
    for (int a = 0; a < DIM; a++) vel[DIM * k + a] = v_atom[3 * order[k] + a];
  if (THERMO == STOCHASTIC) tlast.resize(n);
  double *tl = (THERMO == STOCHASTIC) ? tlast.data() : nullptr;
  const double rate = pair_rate(n, n / density, DIM);
  in_step = true;
  for (int k = 1; k <= nsub; k++) {
    // the thermostat clocks count from the start of each sub-step
    if (THERMO == STOCHASTIC) std::fill(tlast.begin(), tlast.end(), 0.0);
    Tally tally;
    if constexpr (THERMO == GAUSSIAN) {
      if (nsamp > 1)
        kernel.collide_classes<DIM, THERMO>(vel.data(), n, rate, rng, tally,
                                            StepSamples<DIM>{this, k});
      else
        kernel.collide_classes<DIM, THERMO>(vel.data(), n, rate, rng, tally);
    } else
      kernel.collide_cell<DIM, THERMO>(vel.data(), tl, n, rate, rng, tally);
    total.add(tally, mass_atom);
    wmax = wmax_last = tally.wmax;
    outputs_stale = moments_stale = true;
    for (auto *o : observers) o->substep_done(k * nsamp);
  }
  in_step = false;
  for (int k = 0; k < n; k++)
    for (int a = 0; a < DIM; a++) v_atom[3 * order[k] + a] = vel[DIM * k + a];
}

/* ----------------------------------------------------------------------
   bytes of the fix's own arrays (per-atom and per-cell work space, edges)
------------------------------------------------------------------------- */

template <class T> static double bytes(const std::vector<T> &v)
{
  return (double) v.capacity() * sizeof(T);
}

double FixDSMC::memory_usage()
{
  double b = bytes(vel) + bytes(tlast) + kernel.memory_usage() + bytes(order) + bytes(cell_of) +
      bytes(cell_start) + bytes(cell_fill) + by_tag.memory_usage();
  for (const auto &a : axis) b += bytes(a.edge);
  return b;
}

/* ----------------------------------------------------------------------
   the outputs (dsmc_sampling.cpp): vector 6-8 of the homogeneous gas, the
   tallies over the ranks
------------------------------------------------------------------------- */

double FixDSMC::compute_scalar()
{
  refresh_outputs();
  return out[0];
}

double FixDSMC::compute_vector(int n)
{
  if (n >= 5 && n < 8 && ncells == 0) {
    refresh_moments();
    return moments[n - 5];
  }
  refresh_outputs();
  return (n >= 0 && n < 5) ? out[n + 1] : 0.0;
}

/* ----------------------------------------------------------------------
   restart record (layout 4): 8-byte words, the exact sums as their int64
   words (bit copies in the double slots), the counts as int64, the
   majorant, the homogeneous generator, the count of collision steps
   (cell_steps), substeps K and samples M (checked against this fix's on
   reading).  Written from the totals over the ranks; read back, rank 0
   carries them (the others start from zero), so that a run continues
   exactly on any number of ranks
------------------------------------------------------------------------- */

void FixDSMC::write_restart(FILE *fp)
{
  GranFluct::ExactSum sums[2] = {total.injected, total.dissipated};
  GranFluct::allreduce(sums, 2, world);
  int64_t counts[3] = {total.ncoll, total.ncand, total.nviol}, all[3];
  MPI_Allreduce(counts, all, 3, MPI_INT64_T, MPI_SUM, world);
  double wmax = 0.0;
  MPI_Allreduce(&wmax_last, &wmax, 1, MPI_DOUBLE, MPI_MAX, world);

  double list[NRESTART];
  sums[0].pack(list);
  sums[1].pack(list + NEXACT);
  memcpy(list + 2 * NEXACT, all, sizeof(all));
  list[2 * NEXACT + 3] = wmax;
  memcpy(list + 2 * NEXACT + 4, rng.s, sizeof(rng.s));
  memcpy(list + 2 * NEXACT + 8, &cell_steps, sizeof(cell_steps));
  const int64_t k = nsub, m = nsamp;
  memcpy(list + 2 * NEXACT + 9, &k, sizeof(k));
  memcpy(list + 2 * NEXACT + 10, &m, sizeof(m));
  GranFluct::write_record(lmp, fp, RESTART_LAYOUT, list, NRESTART);
}

void FixDSMC::restart(char *buf)
{
  double list[NRESTART];
  GranFluct::read_record(lmp, buf, style, RESTART_LAYOUT, list, NRESTART);
  int64_t counts[3];
  memcpy(counts, list + 2 * NEXACT, sizeof(counts));
  total = Totals();
  if (comm->me == 0) {
    total.injected.unpack(list);
    total.dissipated.unpack(list + NEXACT);
    total.ncoll = counts[0];
    total.ncand = counts[1];
    total.nviol = counts[2];
  }
  wmax_last = list[2 * NEXACT + 3];
  memcpy(rng.s, list + 2 * NEXACT + 4, sizeof(rng.s));
  memcpy(&cell_steps, list + 2 * NEXACT + 8, sizeof(cell_steps));
  int64_t k, m;
  memcpy(&k, list + 2 * NEXACT + 9, sizeof(k));
  memcpy(&m, list + 2 * NEXACT + 10, sizeof(m));
  if (k != nsub)
    error->all(FLERR, "Fix dsmc: substeps {} is invalid for this restart file, valid is the "
               "substeps {} it was written with (sub-steps are numbered from the LAMMPS step, "
               "so another K would renumber the samples)", nsub, k);
  if (m != nsamp)
    error->all(FLERR, "Fix dsmc: samples {} is invalid for this restart file, valid is the "
               "samples {} it was written with (another M would renumber the samples and "
               "change the trajectory)", nsamp, m);
  outputs_stale = true;
}
