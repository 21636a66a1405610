/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: FixEnergyTally (doc in the header)
------------------------------------------------------------------------- */

#include "fix_energy_tally.h"

#include "comm.h"
#include "error.h"
#include "utils.h"

#include "granfluct_checks.h"

#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;

FixEnergyTally::FixEnergyTally(LAMMPS *lmp, int narg, char **arg, int ntally, int layout) :
    Fix(lmp, narg, arg), t_local(ntally, 0.0), t_restart(ntally, 0.0), layout(layout)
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

double FixEnergyTally::tally(int k)
{
  double mine = t_local[k] + t_restart[k], all = 0.0;
  MPI_Allreduce(&mine, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

double FixEnergyTally::compute_scalar()
{
  return tally(0);
}

void FixEnergyTally::write_restart(FILE *fp)
{
  std::vector<double> list;
  for (int k = 0; k < (int) t_local.size(); k++) list.push_back(tally(k));
  pack_state(list);
  GranFluct::write_record(lmp, fp, layout, list.data(), (int) list.size());
}

void FixEnergyTally::restart(char *buf)
{
  const int n = (int) t_local.size();
  std::vector<double> list(n);
  pack_state(list);    // the current state: the length the record must have
  GranFluct::read_record(lmp, buf, style, layout, list.data(), (int) list.size());
  for (int k = 0; k < n; k++) {
    t_local[k] = 0.0;
    t_restart[k] = (comm->me == 0) ? list[k] : 0.0;
  }
  unpack_state(list.data() + n);
}
