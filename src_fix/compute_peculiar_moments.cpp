/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: compute peculiar/moments (doc in the header)
------------------------------------------------------------------------- */

#include "compute_peculiar_moments.h"

#include "atom.h"
#include "error.h"
#include "group.h"
#include "update.h"

#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;

ComputePeculiarMoments::ComputePeculiarMoments(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), com(1), masstotal(0.0)
{
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "frame") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Compute peculiar/moments: keyword frame needs a value com|lab");
      if (strcmp(arg[iarg + 1], "com") == 0) com = 1;
      else if (strcmp(arg[iarg + 1], "lab") == 0) com = 0;
      else
        error->all(FLERR, "Compute peculiar/moments: frame = {} is invalid (valid: com, lab)",
                   arg[iarg + 1]);
      iarg += 2;
    } else
      error->all(FLERR, "Compute peculiar/moments: unknown keyword '{}' (valid: frame)", arg[iarg]);
  }
  vector_flag = 1;
  size_vector = NMOMENTS;
  extvector = 1;
  vector = new double[NMOMENTS];
}

ComputePeculiarMoments::~ComputePeculiarMoments()
{
  delete[] vector;
}

void ComputePeculiarMoments::init()
{
  masstotal = group->mass(igroup);
}

void ComputePeculiarMoments::compute_vector()
{
  invoked_vector = update->ntimestep;
  double **v = atom->v;
  const int *mask = atom->mask;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;

  double vcm[3] = {0.0, 0.0, 0.0};
  if (com && masstotal > 0.0) group->vcm(igroup, masstotal, vcm);

  double s[NMOMENTS] = {0.0};
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double m = rmass ? rmass[i] : mass[type[i]];
    double c2 = 0.0;
    for (int a = 0; a < 3; a++) {
      const double c = v[i][a] - vcm[a];
      const double ca2 = c * c;
      c2 += ca2;
      s[1 + a] += 0.5 * m * ca2;
      s[6 + a] += ca2 * ca2;
    }
    s[0] += 0.5 * m * c2;
    s[4] += c2;
    s[5] += c2 * c2;
  }
  MPI_Allreduce(s, vector, NMOMENTS, MPI_DOUBLE, MPI_SUM, world);
}
