/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: fix thermostat/gaussian (doc in the header)
------------------------------------------------------------------------- */

#include "fix_thermostat_gaussian.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ---------------------------------------------------------------------- */

FixThermostatGaussian::FixThermostatGaussian(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), gamma(0.0), growth(1.0), e_local(0.0), e_restart(0.0)
{
  if (narg < 4)
    error->all(FLERR, "Fix thermostat/gaussian: expected 'fix ID group thermostat/gaussian gamma "
                      "[every M]', got {} arguments", narg);
  gamma = utils::numeric(FLERR, arg[3], false, lmp);
  if (!(gamma > 0.0))
    error->all(FLERR, "Fix thermostat/gaussian: gamma = {} is invalid, valid range is gamma > 0",
               arg[3]);
  nevery = 1;
  int iarg = 4;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "every") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Fix thermostat/gaussian: keyword every needs a value M >= 1");
      nevery = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (nevery < 1)
        error->all(FLERR, "Fix thermostat/gaussian: every = {} is invalid, valid range is "
                          "every >= 1", nevery);
      iarg += 2;
    } else
      error->all(FLERR, "Fix thermostat/gaussian: unknown keyword '{}' (valid: every)", arg[iarg]);
  }

  scalar_flag = 1;
  extscalar = 1;
  global_freq = 1;
  restart_global = 1;
  dynamic_group_allow = 0;
}

/* ---------------------------------------------------------------------- */

int FixThermostatGaussian::setmask()
{
  return END_OF_STEP;
}

void FixThermostatGaussian::init()
{
  reset_dt();
}

void FixThermostatGaussian::reset_dt()
{
  growth = std::exp(gamma * nevery * update->dt);
}

/* ---------------------------------------------------------------------- */

void FixThermostatGaussian::end_of_step()
{
  double **v = atom->v;
  const int *mask = atom->mask;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;

  double p[4] = {0.0, 0.0, 0.0, 0.0}, ptot[4];
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double m = rmass ? rmass[i] : mass[type[i]];
    p[0] += m * v[i][0];
    p[1] += m * v[i][1];
    p[2] += m * v[i][2];
    p[3] += m;
  }
  MPI_Allreduce(p, ptot, 4, MPI_DOUBLE, MPI_SUM, world);
  if (ptot[3] <= 0.0) return;
  const double vcm[3] = {ptot[0] / ptot[3], ptot[1] / ptot[3], ptot[2] / ptot[3]};

  double e2 = 0.0;    // twice the peculiar kinetic energy before the update
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double m = rmass ? rmass[i] : mass[type[i]];
    double c2 = 0.0;
    for (int a = 0; a < 3; a++) {
      const double c = v[i][a] - vcm[a];
      c2 += c * c;
      v[i][a] = vcm[a] + growth * c;
    }
    e2 += m * c2;
  }
  e_local += 0.5 * e2 * (growth * growth - 1.0);
}

/* ---------------------------------------------------------------------- */

double FixThermostatGaussian::compute_scalar()
{
  double mine = e_local + e_restart, all = 0.0;
  MPI_Allreduce(&mine, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

void FixThermostatGaussian::write_restart(FILE *fp)
{
  double list[1];
  list[0] = compute_scalar();
  if (comm->me == 0) {
    int size = sizeof(list);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(list), 1, fp);
  }
}

void FixThermostatGaussian::restart(char *buf)
{
  double list[1];
  memcpy(list, buf, sizeof(list));
  e_local = 0.0;
  e_restart = (comm->me == 0) ? list[0] : 0.0;
}
