/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: fix edmd (doc in the header)

   The glue between LAMMPS and the event-driven engine (edmd_engine.h): the
   arguments, the atoms in and out, restarts and outputs.  The dynamics runs
   on the engine's own arrays; the fix maps them to LAMMPS's atoms once a
   step:
   - rebuild(): atoms -> engine (positions, velocities, image flags, the
     TC clocks), the cell lists and a fresh calendar; at setup, at restart
     steps (the next step's start) and after changes made by others;
   - initial_integrate(): the events up to t + dt, then the engine's state
     at t + dt written back into the atom arrays.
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

#include "edmd_engine.h"
#include "granfluct_checks.h"
#include "granfluct_random.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <mpi.h>
#include <utility>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace LAMMPS_NS::EDMD;

static constexpr int NRESTART = 12;
static constexpr double NEVER = -1e300;    // "last collision" of an atom that never collided
static constexpr double XHI_MARGIN = 1e-10;    // the elastic wall's offset inside the xhi face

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
