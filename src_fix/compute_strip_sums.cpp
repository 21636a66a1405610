/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: compute strip/sums (doc in the header)
------------------------------------------------------------------------- */

#include "compute_strip_sums.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "update.h"
#include "utils.h"

#include "granfluct_checks.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

static const char *USAGE =
    "compute ID group strip/sums xlo xhi S [modes M] [cells NX NY] [outside yes|no] "
    "[sum exact|quantized|double]";

ComputeStripSums::ComputeStripSums(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), kind(EXACT)
{
  if (narg < 6)
    error->all(FLERR, "Compute strip/sums: expected xlo, xhi and S, got {} arguments; usage: {}",
               narg - 3, USAGE);
  if (domain->dimension != 2)
    error->all(FLERR, "Compute strip/sums: dimension {} is invalid, valid: 2 (a gas of disks)",
               domain->dimension);
  layout.xlo = utils::numeric(FLERR, arg[3], false, lmp);
  layout.xhi = utils::numeric(FLERR, arg[4], false, lmp);
  if (!(std::isfinite(layout.xlo) && std::isfinite(layout.xhi) && layout.xlo < layout.xhi))
    error->all(FLERR, "Compute strip/sums: xlo = {}, xhi = {} is invalid, valid: finite, "
                      "xlo < xhi", arg[3], arg[4]);
  layout.nbins = utils::inumeric(FLERR, arg[5], false, lmp);
  if (layout.nbins < 1 || layout.nbins > MAX_STRIPS)
    error->all(FLERR, "Compute strip/sums: S = {} is invalid, valid range is 1 <= S <= {}",
               arg[5], MAX_STRIPS);
  int iarg = 6;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "modes") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Compute strip/sums: keyword modes needs M, 0 <= M <= {}", MAX_MODES);
      layout.modes = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (layout.modes < 0 || layout.modes > MAX_MODES)
        error->all(FLERR, "Compute strip/sums: modes = {} is invalid, valid range is 0 <= M "
                          "<= {}", arg[iarg + 1], MAX_MODES);
      iarg += 2;
    } else if (strcmp(arg[iarg], "sum") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Compute strip/sums: keyword sum needs exact|quantized|double");
      if (strcmp(arg[iarg + 1], "exact") == 0) kind = EXACT;
      else if (strcmp(arg[iarg + 1], "quantized") == 0) kind = QUANTIZED;
      else if (strcmp(arg[iarg + 1], "double") == 0) kind = DOUBLE;
      else
        error->all(FLERR, "Compute strip/sums: sum = {} is invalid (valid: exact, quantized, "
                          "double)", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "outside") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Compute strip/sums: keyword outside needs yes|no");
      layout.outside = utils::logical(FLERR, arg[iarg + 1], false, lmp) == 1;
      iarg += 2;
    } else if (strcmp(arg[iarg], "cells") == 0) {
      if (iarg + 3 > narg)
        error->all(FLERR, "Compute strip/sums: keyword cells needs NX NY (0 0: none, or NX, NY "
                          ">= 1 with NX NY <= {})", MAX_CELLS);
      layout.nx = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      layout.ny = utils::inumeric(FLERR, arg[iarg + 2], false, lmp);
      if (layout.nx < 0 || layout.ny < 0 || (layout.nx == 0) != (layout.ny == 0)
          || (long) layout.nx * layout.ny > MAX_CELLS)
        error->all(FLERR, "Compute strip/sums: cells = {} {} is invalid, valid: 0 0 (none) or "
                          "NX, NY >= 1 with NX NY <= {}", arg[iarg + 1], arg[iarg + 2],
                   MAX_CELLS);
      iarg += 3;
    } else
      error->all(FLERR, "Compute strip/sums: unknown keyword '{}' (valid: modes, cells, "
                        "outside, sum); usage: {}", arg[iarg], USAGE);
  }
  vector_flag = 1;
  size_vector = layout.size();
  extvector = 1;
  vector = new double[size_vector];
}

ComputeStripSums::~ComputeStripSums()
{
  delete[] vector;
}

void ComputeStripSums::init()
{
  GranFluct::require_units_lj(lmp, "Compute", style);
  if (!domain->yperiodic)
    error->all(FLERR, "Compute strip/sums: the box must be periodic in y (its modes and cells "
                      "take y modulo the box's width)");
  layout.ylo = domain->boxlo[1];
  layout.L = domain->prd[1];
  if (kind == EXACT) sums = std::make_unique<GranFluct::StripSums<GranFluct::ExactSum>>(layout);
  else if (kind == QUANTIZED) sums = std::make_unique<GranFluct::QuantizedStripSums>(layout);
  else sums = std::make_unique<GranFluct::StripSums<GranFluct::DoubleSum>>(layout);
}

void ComputeStripSums::compute_vector()
{
  invoked_vector = update->ntimestep;
  sums->clear();
  sums->begin(atom->v, atom->mask, groupbit, atom->nlocal, world);
  sums->add_atoms(atom->x, atom->v, atom->mask, groupbit, atom->nlocal);
  sums->allreduce(world);
  sums->values(vector);
}
