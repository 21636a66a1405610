/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: FixEnergyTally (doc in the header)
------------------------------------------------------------------------- */

#include "fix_energy_tally.h"

#include "comm.h"
#include "error.h"
#include "utils.h"

#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;

FixEnergyTally::FixEnergyTally(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), e_local(0.0), e_restart(0.0)
{
  scalar_flag = 1;
  extscalar = 1;
  global_freq = 1;
  restart_global = 1;
  nevery = 1;
  dynamic_group_allow = 0;
}

int FixEnergyTally::parse_every(int narg, char **arg, int iarg)
{
  if (strcmp(arg[iarg], "every") != 0) return 0;
  if (iarg + 2 > narg) error->all(FLERR, "Fix {}: keyword every needs a value M >= 1", style);
  nevery = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
  if (nevery < 1)
    error->all(FLERR, "Fix {}: every = {} is invalid, valid range is every >= 1", style, nevery);
  return 2;
}

double FixEnergyTally::compute_scalar()
{
  double mine = e_local + e_restart, all = 0.0;
  MPI_Allreduce(&mine, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

void FixEnergyTally::write_restart(FILE *fp)
{
  double list[1];
  list[0] = compute_scalar();
  if (comm->me == 0) {
    int size = sizeof(list);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(list), 1, fp);
  }
}

void FixEnergyTally::restart(char *buf)
{
  double list[1];
  memcpy(list, buf, sizeof(list));
  e_local = 0.0;
  e_restart = (comm->me == 0) ? list[0] : 0.0;
}
