/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin, fix dsmc: the outputs and the samples on the
   LAMMPS side (the outputs in fix_dsmc.h, "Output"; the moments'
   arithmetic in dsmc_sampling.h).

   refresh_outputs: the scalar and vector 1-5 over the ranks, once per step
   (exact sums, granfluct_exact_sum.h); refresh_moments: vector 6-8 of the
   homogeneous gas; sample_inside: a sample inside a Gaussian sub-step
   (samples M), whose observers (granfluct_substeps.h) read the outputs of
   that instant.
   Units: energies (lj), velocities, counts.
------------------------------------------------------------------------- */

#include "fix_dsmc.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "update.h"

#include "dsmc_sampling.h"

#include <mpi.h>

using namespace LAMMPS_NS;
using GranFluct::DSMC::GroupAtoms;
using GranFluct::DSMC::PackedAtoms;

/* ----------------------------------------------------------------------
   sample m (1..M-1) inside sub-step k (gaussian, samples M): the tallies of
   the interval since the last sample added to the totals, the outputs made
   those of the instant (the velocities are V + scale (vel - V), vector 6-8
   computed from them as from atom->v), and the observers called with the
   sample's number (k - 1) M + m in the LAMMPS step
------------------------------------------------------------------------- */

void FixDSMC::sample_inside(int k, int m, double scale, const double *V, int dim,
                            const Tally &part)
{
  total.add(part, mass_atom);
  mid_sample = true;
  mid_scale = scale;
  for (int a = 0; a < dim; a++) mid_V[a] = V[a];
  outputs_stale = moments_stale = true;
  for (auto *o : observers) o->substep_done((k - 1) * nsamp + m);
  mid_sample = false;
  outputs_stale = moments_stale = true;
}

/* ----------------------------------------------------------------------
   vector 6-8: the moments of the peculiar velocities, as compute
   peculiar/moments frame com sum double computes them, of the packed
   velocities during a step, else of atom->v (the same doubles in the same
   order after a step); at a sample inside a step, those of the scaled
   internal velocities (dsmc_sampling.h)
------------------------------------------------------------------------- */

void FixDSMC::refresh_moments()
{
  // between runs a command (velocity, set) may change atom->v unseen: no cache there
  if (!moments_stale && update->whichflag != 0) return;
  if (domain->dimension == 2) moments_dim<2>();
  else moments_dim<3>();
  moments_stale = false;
}

template <int DIM> void FixDSMC::moments_dim()
{
  const int n = (int) (vel.size() / DIM);
  if (in_step && mid_sample)
    GranFluct::DSMC::scaled_moments<DIM>(vel.data(), n, mid_V, mid_scale, mass_atom, moments);
  else if (in_step)
    GranFluct::DSMC::peculiar_moments<DIM>(PackedAtoms<DIM>{vel.data(), n, mass_atom},
                                           mass_total, moments);
  else
    GranFluct::DSMC::peculiar_moments<DIM>(
        GroupAtoms{atom->v[0], atom->mask, atom->nlocal, groupbit, mass_atom}, mass_total,
        moments);
}

/* ----------------------------------------------------------------------
   the outputs over the ranks, once per step whatever is asked for: one
   MPI sum of the exact sums' words and the counts, one MPI max of the
   majorant (none on one rank)
------------------------------------------------------------------------- */

void FixDSMC::refresh_outputs()
{
  if (!outputs_stale) return;
  if (comm->nprocs == 1) {    // the totals are this rank's (the homogeneous gas's every sub-step)
    out[0] = total.injected.value();
    out[1] = total.dissipated.value();
    out[2] = (double) total.ncoll;
    out[3] = (double) total.ncand;
    out[4] = (double) total.nviol;
    out[5] = wmax_last;
    outputs_stale = false;
    return;
  }
  constexpr int W = GranFluct::ExactSum::NWORD;
  int64_t local[2 * W + 3], all[2 * W + 3];
  total.injected.pack(local);
  total.dissipated.pack(local + W);
  local[2 * W] = total.ncoll;
  local[2 * W + 1] = total.ncand;
  local[2 * W + 2] = total.nviol;
  double wmax = wmax_last;
  MPI_Allreduce(local, all, 2 * W + 3, MPI_INT64_T, MPI_SUM, world);
  MPI_Allreduce(&wmax_last, &wmax, 1, MPI_DOUBLE, MPI_MAX, world);
  GranFluct::ExactSum sum;
  sum.unpack(all);
  out[0] = sum.value();
  sum.unpack(all + W);
  out[1] = sum.value();
  for (int k = 0; k < 3; k++) out[2 + k] = (double) all[2 * W + k];
  out[5] = wmax;
  outputs_stale = false;
}
