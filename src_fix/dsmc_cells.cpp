/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin, fix dsmc: the grid of cells on the LAMMPS side
   (the rules in fix_dsmc.h, "Cells"; the arithmetic in dsmc_cells.h).

   init_cells: what a grid needs of the run (checks), its alignment with
   LAMMPS's subdomains (whole cells on each rank) and the cell edges;
   stream_atoms: free flight x += v dt (stream yes); any_stray: an atom
   outside its rank's sub-box (post_integrate then has LAMMPS reneighbour);
   step_cells: the group's atoms sorted into this rank's cells, in each cell
   by tag, each cell collided (dsmc_kernels.h) with its own stream seeded
   from (seed, global cell index, step), the tallies added per cell (exact
   sums): the same numbers on any number of ranks; pair_rate: the rate of a
   pair per unit speed (dsmc_rate.h) with the close-packing check.
   Units: distances, velocities, energies (lj).
------------------------------------------------------------------------- */

#include "fix_dsmc.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include "dsmc_rate.h"

#include <algorithm>
#include <cmath>
#include <string>

using namespace LAMMPS_NS;
using namespace FixConst;
using GranFluct::Xoshiro256pp;
using GranFluct::DSMC::NONE;
using GranFluct::DSMC::STOCHASTIC;

static const char AXIS[3] = {'x', 'y', 'z'};

/* ----------------------------------------------------------------------
   the grid: checks, this rank's block of cells, the cell edges
------------------------------------------------------------------------- */

void FixDSMC::init_cells(bigint count)
{
  check_cells_run(count);
  check_cells_processors();
  set_cell_grid();
}

// what the grid needs of the atoms, the box, the run style and the other fixes
void FixDSMC::check_cells_run(bigint count)
{
  const int dim = domain->dimension;
  if (count < (bigint) ncells)
    error->all(FLERR, "Fix dsmc: cells {} is a grid finer than the atoms can fill: {} cells for "
               "N = {} atoms ({:.3g} atoms per cell); the valid range is NX NY NZ <= N (at "
               "least one atom per cell on average)",
               dim == 2 ? fmt::format("{} x {}", ncell[0], ncell[1])
                        : fmt::format("{} x {} x {}", ncell[0], ncell[1], ncell[2]),
               ncells, count, (double) count / ncells);
  if (domain->triclinic)
    error->all(FLERR, "Fix dsmc: cells need an orthogonal box (this box is triclinic)");
  if (domain->nonperiodic == 2)
    error->all(FLERR, "Fix dsmc: cells need a box of fixed size: use boundary p or f, not s or m "
                      "(shrink-wrapped)");
  // fix balance also sets box_change: name it first
  for (Fix *f : modify->get_fix_list())
    if (utils::strmatch(f->style, "^balance"))
      error->all(FLERR, "Fix dsmc: cells need a uniform processor grid, which fix {} (style {}) "
                 "would change: remove it (the cells are aligned with the sub-boxes once, in "
                 "init)", f->id, f->style);
  if (domain->box_change)
    error->all(FLERR, "Fix dsmc: cells need a box of fixed size: a fix changes the box");
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix dsmc: cells need run_style verlet (run_style {} does not call "
               "post_integrate, where the fix wraps the positions)", update->integrate_style);
  if (neighbor->build_once)
    error->all(FLERR, "Fix dsmc: cells make LAMMPS reneighbour whenever an atom leaves its "
                      "sub-box, which neigh_modify once yes forbids");
  // post_integrate decides on the reneighbouring from the positions after every fix that
  // moves atoms in post_integrate (the walls): those must come before this fix
  const int me = modify->find_fix(id);
  for (int i = me + 1; i < modify->nfix; i++)
    if (modify->fmask[i] & POST_INTEGRATE)
      error->all(FLERR, "Fix dsmc: with cells it must be defined after fix {} (style {}), which "
                 "moves atoms after the streaming (post_integrate): define the wall fixes first",
                 modify->fix[i]->id, modify->fix[i]->style);
}

// the cells must be aligned with the subdomains: whole cells on each rank
void FixDSMC::check_cells_processors()
{
  const int dim = domain->dimension;
  const int *pg = comm->procgrid;
  const std::string grid = dim == 2 ? fmt::format("{} x {}", pg[0], pg[1])
                                    : fmt::format("{} x {} x {}", pg[0], pg[1], pg[2]);
  const std::string cells = dim == 2 ? fmt::format("{} x {}", ncell[0], ncell[1])
                                     : fmt::format("{} x {} x {}", ncell[0], ncell[1], ncell[2]);
  if (comm->style != Comm::BRICK || comm->layout != Comm::LAYOUT_UNIFORM)
    error->all(FLERR, "Fix dsmc: cells {} need a uniform processor grid (comm_style brick, no "
               "balance or fix balance), found a {} layout on the processor grid {}",
               cells, comm->layout == Comm::LAYOUT_TILED ? "tiled" : "load-balanced", grid);
  for (int d = 0; d < dim; d++)
    if (ncell[d] % pg[d] != 0) {
      // the processors command that keeps this dimension on one rank
      std::string keep = "processors";
      for (int k = 0; k < 3; k++) keep += (k == d || (k == 2 && dim == 2)) ? " 1" : " *";
      error->all(FLERR, "Fix dsmc: cells {} is not divisible by the processor grid {} (N{} = {} "
                 "is not a multiple of the {} ranks along {}): each rank must hold whole cells; "
                 "choose cell counts that are multiples of the processor grid, or set the grid "
                 "with the processors command before the box is made (e.g. {})",
                 cells, grid, (char) (AXIS[d] - 32), ncell[d], pg[d], AXIS[d], keep);
    }
}

// this rank's block of cells, the cell edges (dsmc_cells.h), the volume of a cell and the
// dimensions along which an atom can leave its sub-box
void FixDSMC::set_cell_grid()
{
  const int dim = domain->dimension;
  const int *pg = comm->procgrid;
  cell_volume = 1.0;
  nstray_dims = 0;
  for (int d = 0; d < 3; d++) {
    const int nd = ncell[d];
    cell_n[d] = nd / pg[d];
    cell_lo[d] = comm->myloc[d] * cell_n[d];
    if (d < dim) cell_volume *= domain->prd[d] / nd;
    axis[d].set(nd, domain->boxlo[d], domain->boxhi[d], domain->prd[d]);
    // an atom can leave the sub-box along d only if d is cut among ranks or not periodic
    if (d < dim && (pg[d] > 1 || !domain->periodicity[d])) stray_dims[nstray_dims++] = d;
    // the same numbers as this rank's sub-box (a failure would be a bug, not an input error)
    const std::vector<double> &edge = axis[d].edge;
    if (edge[cell_lo[d]] != domain->sublo[d] || edge[cell_lo[d] + cell_n[d]] != domain->subhi[d])
      error->one(FLERR, "Fix dsmc: the cell edges {} {} along {} differ from the sub-box {} {} of "
                 "rank {}", edge[cell_lo[d]], edge[cell_lo[d] + cell_n[d]], AXIS[d],
                 domain->sublo[d], domain->subhi[d], comm->me);
  }
}

/* ----------------------------------------------------------------------
   stream yes: free flight x += v dt of the group's atoms (the same
   arithmetic as fix nve without forces, so the same trajectory)
------------------------------------------------------------------------- */

void FixDSMC::stream_atoms()
{
  if (domain->dimension == 2) stream_atoms_dim<2>();
  else stream_atoms_dim<3>();
}

template <int DIM> void FixDSMC::stream_atoms_dim()
{
  double *const x = atom->x[0];    // contiguous nmax x 3
  const double *const v = atom->v[0];
  const int *const mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double dt = update->dt;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    for (int a = 0; a < DIM; a++) x[3 * i + a] += dt * v[3 * i + a];
  }
}

// 1 if a local atom lies outside this rank's sub-box [sublo, subhi) (the test of
// CommBrick::exchange) along a dimension where it can (stray_dims, set_cell_grid: cut
// among ranks, or non-periodic)
int FixDSMC::any_stray() const
{
  const double *const x = atom->x[0];
  const int nlocal = atom->nlocal;
  int out = 0;
  for (int k = 0; k < nstray_dims; k++) {
    const int d = stray_dims[k];
    const double lo = domain->sublo[d], hi = domain->subhi[d];
    for (int i = 0; i < nlocal; i++) out |= (x[3 * i + d] < lo) | (x[3 * i + d] >= hi);
  }
  return out;
}

/* ----------------------------------------------------------------------
   cells: the group's atoms sorted into this rank's cells (counting sort),
   in each cell by tag; each cell collided with its own stream, seeded from
   (seed, global cell index, step); empty and singleton cells skipped
------------------------------------------------------------------------- */

void FixDSMC::step_cells(double &wmax)
{
  if (domain->dimension == 2) collide_cells<2>(wmax);
  else collide_cells<3>(wmax);
}

/* ----------------------------------------------------------------------
   each atom's cell among the rank's own (cell_of, -1 outside the group) and
   order = the group's local indices by cell (cell_start: each cell's first),
   in local order within a cell; returns the group's local count.
   post_integrate had LAMMPS move every atom outside its sub-box, whose
   bounds are cell edges (the clamp only guards round-off at the box's
   faces); an atom outside its sub-box here was moved by a later fix: an
   error.  Only the dimensions cut into several cells are looked at
------------------------------------------------------------------------- */

template <int DIM> int FixDSMC::sort_into_cells()
{
  const double *const x_atom = atom->x[0];    // contiguous nmax x 3
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int nlx = cell_n[0], nly = cell_n[1];
  const int nlocal_cells = cell_n[0] * cell_n[1] * cell_n[2];

  cell_of.resize(nlocal);
  cell_start.assign(nlocal_cells + 1, 0);
  int *const cof = cell_of.data();
  int *const count = cell_start.data() + 1;
  const int stride[3] = {1, nlx, nlx * nly};
  int cut[3], lo[3], top[3], mult[3], ncut = 0;
  for (int d = 0; d < DIM; d++)
    if (ncell[d] > 1) {
      cut[ncut] = d;
      lo[ncut] = cell_lo[d];
      top[ncut] = cell_n[d] - 1;
      mult[ncut++] = stride[d];
    }
  int n = 0, stray = 0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) {
      cof[i] = -1;
      continue;
    }
    const double *xi = x_atom + 3 * i;
    int c = 0;
    for (int k = 0; k < ncut; k++) {
      const int l = axis[cut[k]].coordinate(xi[cut[k]]) - lo[k];
      stray |= (unsigned) l > (unsigned) top[k];
      c += mult[k] * std::min(top[k], std::max(0, l));
    }
    cof[i] = c;
    ++count[c];
    ++n;
  }
  if (stray)
    error->one(FLERR, "Fix dsmc: an atom is outside the sub-box of rank {} when the cells "
               "collide: a fix moved it after fix dsmc's post_integrate (define fix dsmc after "
               "every fix that moves atoms)", comm->me);
  for (int c = 0; c < nlocal_cells; c++) cell_start[c + 1] += cell_start[c];
  cell_fill.assign(cell_start.begin(), cell_start.end() - 1);
  order.resize(n);
  int *const fill = cell_fill.data();
  int *const ord = order.data();
  for (int i = 0; i < nlocal; i++)
    if (cof[i] >= 0) ord[fill[cof[i]]++] = i;
  return n;
}

// the local cells in order (c = lx + nlx (ly + nly lz)) with their global indices
template <int DIM> void FixDSMC::collide_cells(double &wmax)
{
  const tagint *tag = atom->tag;
  const int nlx = cell_n[0], nly = cell_n[1];
  const int n = sort_into_cells<DIM>();
  vel.resize((size_t) DIM * n);

  // the fix's own count of collision steps (saved in restarts): reset_timestep does not
  // replay the streams
  const uint64_t step = (uint64_t) cell_steps++;
  const uint64_t gnx = (uint64_t) ncell[0], gny = (uint64_t) ncell[1];
  int c = 0;
  for (int lz = 0; lz < cell_n[2]; lz++)
    for (int ly = 0; ly < nly; ly++) {
      const uint64_t grow =
          gnx * ((uint64_t) (cell_lo[1] + ly) + gny * (uint64_t) (cell_lo[2] + lz));
      for (int lx = 0; lx < nlx; lx++, c++) {
        const int off = cell_start[c], nc = cell_start[c + 1] - off;
        if (nc < 2) continue;
        // the cell's atoms by tag: the pairs drawn do not depend on the local order
        by_tag.sort(order.data() + off, nc, tag);
        const uint64_t gc = grow + (uint64_t) (cell_lo[0] + lx);    // global cell index
        cell_rng.reseed(GranFluct::counter_hash(cell_key, gc, step));
        collide_block<DIM, NONE>(off, nc, cell_volume, cell_rng, wmax);
      }
    }
}

/* ----------------------------------------------------------------------
   one cell of n atoms, order[off, off+n): their velocities copied into vel
   relative to their mean (collisions conserve it), collided with the
   generator gen, the tallies added to the totals, the velocities copied
   back if they changed
------------------------------------------------------------------------- */

template <int DIM, int THERMO>
void FixDSMC::collide_block(int off, int n, double volume, Xoshiro256pp &gen, double &wmax)
{
  double *const v_atom = atom->v[0];    // contiguous nmax x 3
  const int *const ord = order.data() + off;
  double *const vc = vel.data() + (size_t) DIM * off;
  double vcm[DIM] = {0.0};
  for (int k = 0; k < n; k++)
    for (int a = 0; a < DIM; a++) {
      vc[DIM * k + a] = v_atom[3 * ord[k] + a];
      vcm[a] += vc[DIM * k + a];
    }
  for (int a = 0; a < DIM; a++) vcm[a] /= n;
  for (int k = 0; k < n; k++)
    for (int a = 0; a < DIM; a++) vc[DIM * k + a] -= vcm[a];

  const double rate = pair_rate(n, volume, DIM);
  double *tl = (THERMO == STOCHASTIC) ? tlast.data() + off : nullptr;
  Tally tally;
  kernel.collide_cell<DIM, THERMO>(vc, tl, n, rate, gen, tally);
  total.add(tally, mass_atom);
  wmax = std::max(wmax, tally.wmax);
  // a cell without collisions and thermostat keeps its velocities (no round-off)
  if (THERMO == NONE && tally.ncoll == 0.0) return;
  for (int k = 0; k < n; k++)
    for (int a = 0; a < DIM; a++) v_atom[3 * ord[k] + a] = vcm[a] + vc[DIM * k + a];
}

// beta_d sigma^(d-1) chi / V_cell, chi at the cell's density (enskog yes; a cell beyond
// close packing stops the run); here, beside its caller in the loop over the cells
double FixDSMC::pair_rate(int count, double volume, int dim) const
{
  double chi = 1.0;
  if (enskog) {
    // beyond close packing the formulas have no meaning (and diverge at eta = 1): a cell
    // this full is too small for the atoms it holds, whatever its mean occupation
    const double eta = GranFluct::DSMC::packing_fraction(count, volume, sigma, dim);
    const double eta_max = GranFluct::DSMC::close_packing(dim);
    if (eta >= eta_max)
      error->one(FLERR, "Fix dsmc: enskog yes: a cell of volume {:.6g} holds {} atoms, packing "
                 "fraction {:.4g} >= {:.4g} (close packing): the contact value chi is undefined; "
                 "use fewer, larger cells or enskog no", volume, count, eta, eta_max);
    chi = GranFluct::DSMC::contact_chi(eta, dim);
  }
  return GranFluct::DSMC::pair_rate(sigma, chi, volume, dim);
}
