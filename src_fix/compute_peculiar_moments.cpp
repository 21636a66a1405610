/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: compute peculiar/moments (doc in the header)
------------------------------------------------------------------------- */

#include "compute_peculiar_moments.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "group.h"
#include "update.h"

#include "granfluct_checks.h"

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
  GranFluct::require_units_lj(lmp, "Compute", style);
  masstotal = group->mass(igroup);
}

void ComputePeculiarMoments::compute_vector()
{
  invoked_vector = update->ntimestep;
  double s[NMOMENTS] = {0.0};
  if (domain->dimension == 2) sums<2>(s);
  else sums<3>(s);
  MPI_Allreduce(s, vector, NMOMENTS, MPI_DOUBLE, MPI_SUM, world);
}

/* ----------------------------------------------------------------------
   the local sums (DIM components; the z ones stay 0 in 2D): the centre-of-mass
   velocity first (frame com), then the moments of c = v - V
------------------------------------------------------------------------- */

template <int DIM> void ComputePeculiarMoments::sums(double *s)
{
  if (atom->rmass) sums<DIM, 1>(s);
  else sums<DIM, 0>(s);
}

template <int DIM, int RMASS> void ComputePeculiarMoments::sums(double *s)
{
  const double *const v = atom->v[0];    // contiguous nmax x 3
  const int *mask = atom->mask;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;

  double vcm[3] = {0.0, 0.0, 0.0};
  if (com && masstotal > 0.0) {
    double p[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) {
        const double m = RMASS ? rmass[i] : mass[type[i]];
        for (int a = 0; a < DIM; a++) p[a] += m * v[3 * i + a];
      }
    MPI_Allreduce(p, vcm, 3, MPI_DOUBLE, MPI_SUM, world);
    for (int a = 0; a < DIM; a++) vcm[a] /= masstotal;
  }
  double e[3] = {0.0, 0.0, 0.0}, q[3] = {0.0, 0.0, 0.0}, s2 = 0.0, s4 = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double m = RMASS ? rmass[i] : mass[type[i]];
    double c2 = 0.0;
    for (int a = 0; a < DIM; a++) {
      const double c = v[3 * i + a] - vcm[a];
      const double ca2 = c * c;
      c2 += ca2;
      e[a] += m * ca2;
      q[a] += ca2 * ca2;
    }
    s2 += c2;
    s4 += c2 * c2;
  }
  for (int a = 0; a < 3; a++) {
    s[1 + a] = 0.5 * e[a];
    s[6 + a] = q[a];
  }
  s[0] = s[1] + s[2] + s[3];
  s[4] = s2;
  s[5] = s4;
}
