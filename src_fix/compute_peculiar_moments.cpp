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
#include "granfluct_exact_sum.h"
#include "granfluct_moments.h"

#include <cmath>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;

ComputePeculiarMoments::ComputePeculiarMoments(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), com(1), exact(1), all(1), masstotal(0.0)
{
  // a keyword of two values: 1 for the first, 0 for the second
  auto choice = [&](int iarg, const char *key, const char *one, const char *zero) {
    if (iarg + 2 > narg)
      error->all(FLERR, "Compute peculiar/moments: keyword {} needs a value {}|{}", key, one, zero);
    if (strcmp(arg[iarg + 1], one) == 0) return 1;
    if (strcmp(arg[iarg + 1], zero) == 0) return 0;
    error->all(FLERR, "Compute peculiar/moments: {} = {} is invalid (valid: {}, {})", key,
               arg[iarg + 1], one, zero);
    return 0;
  };
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "frame") == 0) com = choice(iarg, "frame", "com", "lab");
    else if (strcmp(arg[iarg], "sum") == 0) exact = choice(iarg, "sum", "exact", "double");
    else if (strcmp(arg[iarg], "moments") == 0) all = choice(iarg, "moments", "all", "second");
    else
      error->all(FLERR, "Compute peculiar/moments: unknown keyword '{}' (valid: frame, sum, "
                 "moments)", arg[iarg]);
    iarg += 2;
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
  if (!exact) {
    masstotal = group->mass(igroup);
    return;
  }
  // the group's mass as an exact sum (group->mass() sums doubles by rank)
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  GranFluct::ExactSum m;
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit) m.add(rmass ? rmass[i] : mass[type[i]]);
  masstotal = GranFluct::allreduce_value(m, world);
}

void ComputePeculiarMoments::compute_vector()
{
  invoked_vector = update->ntimestep;
  const int r = atom->rmass ? 1 : 0;
  if (!all) {    // the energies only (elements 1-4), one exact sum a component
    if (domain->dimension == 2) r ? moments<2, 1, false>() : moments<2, 0, false>();
    else r ? moments<3, 1, false>() : moments<3, 0, false>();
  } else if (domain->dimension == 2) r ? moments<2, 1>() : moments<2, 0>();
  else r ? moments<3, 1>() : moments<3, 0>();
}

namespace {
// the atoms of this rank for granfluct_moments.h: local order, the group's mask, per-atom or
// per-type masses, velocities in atom->v (3 components a slot)
template <int RMASS> struct LocalAtoms {
  const double *vel, *rmass, *mass_type;
  const int *type, *mask;
  int n, groupbit;
  int size() const { return n; }
  bool in(int k) const { return mask[k] & groupbit; }
  double mass(int k) const { return RMASS ? rmass[k] : mass_type[type[k]]; }
  const double *v(int k) const { return vel + 3 * k; }
};

template <int RMASS> LocalAtoms<RMASS> local_atoms(const Atom *atom, int groupbit)
{
  return {atom->v[0], atom->rmass, atom->mass, atom->type, atom->mask, atom->nlocal, groupbit};
}
}    // namespace

/* ----------------------------------------------------------------------
   sum exact: the sums are ExactSums reduced over the ranks as integers (the
   moments do not depend on the partition of the atoms; each is its exact
   sum rounded once, E too).  sum double: double sums, an MPI sum of doubles
   (the last bits depend on the partition), E = E_x + E_y + E_z
------------------------------------------------------------------------- */

template <int DIM, int RMASS, bool ALL> void ComputePeculiarMoments::moments()
{
  constexpr int NS = 2 * DIM + 3;
  const auto atoms = local_atoms<RMASS>(atom, groupbit);
  double vcm[3] = {0.0, 0.0, 0.0};
  const bool frame = com && masstotal > 0.0;
  for (int k = 0; k < NMOMENTS; k++) vector[k] = 0.0;
  if (exact) {
    using GranFluct::ExactSum;
    if (frame) {
      ExactSum p[DIM];
      GranFluct::momentum_sums<DIM>(atoms, p);
      GranFluct::allreduce(p, DIM, world);
      for (int a = 0; a < DIM; a++) vcm[a] = p[a].value() / masstotal;
    }
    ExactSum s[NS];
    GranFluct::moment_sums<DIM, ExactSum, decltype(atoms), ALL>(atoms, vcm, s);
    GranFluct::allreduce(s, ALL ? NS : 1 + DIM, world);
    if (!ALL) {
      for (int a = 0; a < DIM; a++) vector[1 + a] = 0.5 * s[1 + a].value();
      vector[0] = vector[1] + vector[2] + vector[3];
      for (int k = 4; k < NMOMENTS; k++) vector[k] = std::nan("");
      return;
    }
    vector[0] = 0.5 * s[0].value();
    for (int a = 0; a < DIM; a++) {
      vector[1 + a] = 0.5 * s[1 + a].value();
      vector[6 + a] = s[1 + DIM + a].value();
    }
    vector[4] = s[2 * DIM + 1].value();
    vector[5] = s[2 * DIM + 2].value();
    return;
  }
  if (frame) {
    GranFluct::DoubleSum p[DIM];
    GranFluct::momentum_sums<DIM>(atoms, p);
    double mine[3] = {0.0, 0.0, 0.0};
    for (int a = 0; a < DIM; a++) mine[a] = p[a].s;
    MPI_Allreduce(mine, vcm, 3, MPI_DOUBLE, MPI_SUM, world);
    for (int a = 0; a < DIM; a++) vcm[a] /= masstotal;
  }
  GranFluct::DoubleSum s[NS];
  GranFluct::moment_sums<DIM, GranFluct::DoubleSum, decltype(atoms), ALL>(atoms, vcm, s);
  double mine[NMOMENTS];
  GranFluct::double_moments<DIM>(s, mine);
  MPI_Allreduce(mine, vector, NMOMENTS, MPI_DOUBLE, MPI_SUM, world);
  if (!ALL)
    for (int k = 4; k < NMOMENTS; k++) vector[k] = std::nan("");
}
