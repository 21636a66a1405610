/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: fix wall/vibrating (doc in the header)
------------------------------------------------------------------------- */

#include "fix_wall_vibrating.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "update.h"
#include "utils.h"

#include "granfluct_checks.h"
#include "granfluct_random.h"
#include "granfluct_wall_laws.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ---------------------------------------------------------------------- */

FixWallVibrating::FixWallVibrating(LAMMPS *lmp, int narg, char **arg) :
    FixEnergyTally(lmp, narg, arg, 2, RESTART_LAYOUT), mode(SINE), side(1), amplitude(0.0),
    omega(0.0), vwall(0.0), twall(0.0), alpha_w(1.0), diameter(1.0), x0(0.0), x0_set(0), key(0),
    clock(0.0)
{
  const char *usage = "fix ID group wall/vibrating xlo|xhi sine A omega|sawtooth V|thermal T0 "
                      "[alpha_w a] [diameter sigma] [position x0] [seed S]";
  if (narg < 5) error->all(FLERR, "Fix wall/vibrating: too few arguments; usage: {}", usage);
  if (strcmp(arg[3], "xlo") == 0) side = 1;
  else if (strcmp(arg[3], "xhi") == 0) side = -1;
  else error->all(FLERR, "Fix wall/vibrating: face = {} is invalid (valid: xlo, xhi)", arg[3]);

  int iarg = 5;
  const std::string m = arg[4];
  auto value = [&](const char *name, bool positive) {
    if (iarg >= narg)
      error->all(FLERR, "Fix wall/vibrating: mode {} needs a value for {}; usage: {}", m, name,
                 usage);
    const double x = utils::numeric(FLERR, arg[iarg], false, lmp);
    if (positive && !(x > 0.0))
      error->all(FLERR, "Fix wall/vibrating: {} = {} is invalid, valid range is {} > 0", name,
                 arg[iarg], name);
    ++iarg;
    return x;
  };
  if (m == "sine") {
    mode = SINE;
    amplitude = value("A", false);
    if (!(amplitude >= 0.0))
      error->all(FLERR, "Fix wall/vibrating: A = {} is invalid, valid range is A >= 0", amplitude);
    omega = value("omega", true);
  } else if (m == "sawtooth") {
    mode = SAWTOOTH;
    vwall = value("V", true);
  } else if (m == "thermal") {
    mode = THERMAL;
    twall = value("T0", true);
  } else
    error->all(FLERR, "Fix wall/vibrating: mode = {} is invalid (valid: sine, sawtooth, thermal)",
               m);

  int seed = 0;
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    if (iarg + 1 >= narg)
      error->all(FLERR, "Fix wall/vibrating: keyword {} needs a value; usage: {}", kw, usage);
    const char *val = arg[iarg + 1];
    if (kw == "alpha_w") {
      alpha_w = utils::numeric(FLERR, val, false, lmp);
      if (!(alpha_w > 0.0 && alpha_w <= 1.0))
        error->all(FLERR, "Fix wall/vibrating: alpha_w = {} is invalid, valid range is "
                          "0 < alpha_w <= 1", val);
    } else if (kw == "diameter") {
      diameter = utils::numeric(FLERR, val, false, lmp);
      if (!(diameter > 0.0))
        error->all(FLERR, "Fix wall/vibrating: diameter = {} is invalid, valid range is "
                          "diameter > 0", val);
    } else if (kw == "position") {
      x0 = utils::numeric(FLERR, val, false, lmp);
      x0_set = 1;
    } else if (kw == "seed") {
      seed = utils::inumeric(FLERR, val, false, lmp);
      if (seed <= 0)
        error->all(FLERR, "Fix wall/vibrating: seed = {} is invalid, valid range is seed > 0",
                   seed);
    } else
      error->all(FLERR, "Fix wall/vibrating: unknown keyword '{}'; usage: {}", kw, usage);
    iarg += 2;
  }
  if (mode == THERMAL && seed <= 0)
    error->all(FLERR, "Fix wall/vibrating: mode thermal needs keyword seed S (S > 0)");
  key = GranFluct::mix64((uint64_t) seed + 0x5bd1e995ULL);

  vector_flag = 1;
  size_vector = 3;
  extvector = -1;
  extlist = new int[3]{1, 1, 0};
  time_integrate = 0;
}

FixWallVibrating::~FixWallVibrating()
{
  delete[] extlist;
}

/* ---------------------------------------------------------------------- */

int FixWallVibrating::setmask()
{
  return POST_INTEGRATE;
}

void FixWallVibrating::init()
{
  GranFluct::require_units_lj(lmp, "Fix", style);
  if (domain->xperiodic)
    error->all(FLERR, "Fix wall/vibrating: the x direction must be non-periodic (boundary f ...)");
  const double face = (side > 0) ? domain->boxlo[0] : domain->boxhi[0];
  if (!x0_set) x0 = face + side * amplitude;    // lowest wall position on the face
  // the wall may not leave the box
  if (side * (x0 - side * amplitude - face) < -1e-12 * (1.0 + std::fabs(face)))
    error->all(FLERR, "Fix wall/vibrating: the wall (position {} amplitude {}) leaves the box "
                      "face at {}", x0, amplitude, face);
}

/* ---------------------------------------------------------------------- */

double FixWallVibrating::wall_position(double t) const
{
  return (mode == SINE) ? x0 + side * amplitude * std::sin(omega * t) : x0;
}

double FixWallVibrating::wall_velocity(double t) const
{
  return (mode == SINE) ? side * amplitude * omega * std::cos(omega * t) : 0.0;
}

/* ----------------------------------------------------------------------
   after the drift x1 = x0 + v dt: take back atoms that crossed the wall
------------------------------------------------------------------------- */

template <int MODE> void FixWallVibrating::reflect(double dt)
{
  double **x = atom->x;
  double **v = atom->v;
  const int *mask = atom->mask;
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  const int dim = domain->dimension;
  const double t0 = clock, t1 = clock + dt;
  const double xw0 = wall_position(t0), xw1 = wall_position(t1);
  const double rdef = 0.5 * diameter;
  const uint64_t step = (uint64_t) update->ntimestep;

  e_step.clear();
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double r = radius ? radius[i] : rdef;
    const double D1 = side * (x[i][0] - xw1) - r;    // gap at the end of the step
    if (D1 >= 0.0) continue;

    // gap along the straight path: D(tau) = side (x1 - v (dt - tau) - x_w(t0 + tau)) - r
    const double vx = v[i][0];
    const double D0 = D1 - side * vx * dt + side * (xw1 - xw0);
    double tau;
    if (D0 <= 0.0)
      tau = 0.0;    // already in contact when the step began
    else if (MODE == SINE) {
      // the first contact along the step's straight path (granfluct_wall_laws.h)
      const double c = side * (x[i][0] - vx * dt - x0) - r;
      tau = GranFluct::Wall::sine_first_contact(c, side * vx, amplitude, omega, omega * t0, dt);
      if (!(tau <= dt)) tau = dt;    // round-off at a grazing exit: contact at the end
    } else
      tau = dt * D0 / (D0 - D1);
    const double rest = dt - tau;
    const double m = rmass ? rmass[i] : mass[type[i]];
    double vnew[3] = {v[i][0], v[i][1], v[i][2]};
    if (MODE == THERMAL) {
      const uint64_t h0 = GranFluct::counter_hash(key, (uint64_t) tag[i], 2 * step);
      const uint64_t h1 = GranFluct::counter_hash(key, (uint64_t) tag[i], 2 * step + 1);
      GranFluct::Wall::thermal_velocity(h0, h1, std::sqrt(twall / m), dim, side, vnew);
    } else {
      const double u = (MODE == SINE) ? wall_velocity(t0 + tau) : side * vwall;
      vnew[0] = GranFluct::Wall::reflect(vx, u, alpha_w);
    }
    // contact point, then the rest of the step with the new velocity
    const double xc = x[i][0] - vx * rest;
    x[i][0] = xc + vnew[0] * rest;
    if (MODE == THERMAL) {
      x[i][1] += (vnew[1] - v[i][1]) * rest;
      if (dim == 3) x[i][2] += (vnew[2] - v[i][2]) * rest;
    }
    // a wall faster than the atom (sine) cannot leave it behind
    if (side * (x[i][0] - xw1) - r < 0.0) x[i][0] = xw1 + side * r;
    // each collision's energy is a term of the exact sums (rank-independent totals)
    const double de = 0.5 * m *
        (vnew[0] * vnew[0] + vnew[1] * vnew[1] + vnew[2] * vnew[2] -
         (v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]));
    v[i][0] = vnew[0];
    v[i][1] = vnew[1];
    v[i][2] = vnew[2];
    t_local[0].add(de);
    t_local[1].add(1.0);
    e_step.add(de);    // this rank's share; summed in compute_vector
  }
}

void FixWallVibrating::post_integrate()
{
  const double dt = update->dt;
  if (mode == SINE) reflect<SINE>(dt);
  else if (mode == SAWTOOTH) reflect<SAWTOOTH>(dt);
  else reflect<THERMAL>(dt);
  clock += dt;
}

/* ---------------------------------------------------------------------- */

double FixWallVibrating::compute_vector(int n)
{
  if (n == 2) return wall_position(clock);
  if (n == 1) return tally(1);
  return GranFluct::allreduce_value(e_step, world) / update->dt;
}

void FixWallVibrating::pack_state(std::vector<double> &list)
{
  list.push_back(clock);
}

void FixWallVibrating::unpack_state(const double *state)
{
  clock = state[0];
}
