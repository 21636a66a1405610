/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin

   fix ID group-ID dsmc alpha A density n|cells NX [NY [NZ]] seed S keyword value ...

     alpha   = normal restitution coefficient, 0 < alpha <= 1
     density = number density n (atoms per unit volume, sigma^-d when
               sigma = 1) of a homogeneous gas (one cell: positions play no
               role); with diameter sigma it sets the rate n sigma^(d-1)
     cells   = NX [NY [NZ]]: an inhomogeneous gas in a grid of NX x NY (x NZ)
               equal cells spanning the box (NX, NY, NZ >= 1 integers, an
               omitted one is 1; NZ only in 3D).  Collisions among the atoms
               of a cell with the cell's own density (count/volume) and
               velocities taken relative to the cell's mean velocity;
               positions are streamed (fix nve, or stream yes) and bounded by
               walls or periodic boundaries.  cells N alone is N slabs
               along x spanning the box in y (and z)
     seed    = positive integer
     keyword = diameter | thermostat | enskog | stream | wmax_factor | substeps |
               samples
       diameter value = sigma (distance units, > 0, default 1)
       thermostat values = none | stochastic xi2 | gaussian gamma
         none           = free cooling (default)
         stochastic xi2 = white-noise acceleration, xi0^2 >= 0 (velocity^2/time)
         gaussian gamma = anti-drag dv/dt = gamma (v - V), gamma > 0 (1/time)
       enskog value = yes | no: multiply the collision rate by the pair
         correlation at contact chi(n) (Henderson in 2D, Carnahan-Starling in
         3D) at the cell's density (default no: the Boltzmann limit)
       stream value = yes | no (cells only): yes = the fix moves its atoms
         itself, x += v dt in initial_integrate (free flight: the same
         numbers as fix nve and, in 2D, fix enforce2d on a gas without
         forces, at a fraction of their cost); default no (integrate with
         fix nve)
       wmax_factor value = f >= 1 (used by stochastic only, ignored otherwise):
         the majorant of the relative speed of candidate pairs is f * 2 max|v|
         (lab frame; default 1.1); none/gaussian use exact bounds: speed
         classes, or 2 max|v| in a cell of fewer than 64 atoms
         (dsmc_majorant.h)
       substeps value = K, 1 <= K <= 2^31 - 1 (density only; default 1): each
         LAMMPS step of length dt is K DSMC steps ("sub-steps") of dt/K, done
         in one call; after each the fix calls the fixes that sample its
         sub-steps (fix sample/series ... substeps ID, granfluct_substeps.h),
         so that a time series sampled every sub-step costs no LAMMPS step per
         sample.  The
         run is the same, bit for bit, as K times as many LAMMPS steps of
         dt/K with substeps 1 (choose K a power of 2: dt/K is then exactly
         the step the shorter timestep gives)
       samples value = M, 1 <= M <= 2^20, K M <= 2^31 - 1 (density and
         thermostat gaussian only; default 1): each sub-step of dt/K holds M
         samples, at dt/(K M) apart, the last at its end, so that the speed
         classes, the first pass and the scale of a DSMC step are paid once
         per M samples.  The observers are
         called after every sample, numbered (s - 1) K M + (k - 1) M + m; at
         sample m < M every output is that of the instant: the tallies so far
         (the injected energy from the energy balance of the interval), and
         vector 6-8 of the peculiar velocities (1 + gamma tau_m)(v - V) (v:
         the internal velocities, V: the centre-of-mass velocity of the
         step's start, which collisions keep to round-off; tau_m: the
         sample's internal time), in one pass (not the arithmetic of compute
         peculiar/moments, which the step's end keeps).  The trajectory
         depends on the DSMC step dt/K, not on K: K such steps in one LAMMPS
         step, or in K, are the same run bit for bit (for K a power of 2);
         samples M = 1 is the run without the keyword.  Samples inside a
         step need the velocities at any instant from those of the step:
         the Gaussian thermostat's scale; the white noise would need every
         atom's kick at every sample

   Direct simulation Monte Carlo of inelastic smooth hard spheres (d = 3)
   or disks (d = 2) in a homogeneous state (Visco et al. 2006, sec. III).
   A pair (i,j) collides with the Boltzmann rate, per unit solid angle,
     (n sigma^(d-1)/N) (v_ij . s) theta(v_ij . s),
   and leaves with the velocities of eq. (coll) of the paper.  The rate is
   realised exactly by thinning: candidate pairs arrive as a Poisson process
   of rate (N-1)/2 n sigma^(d-1) beta_d w_max (beta_2 = 2, beta_3 = pi) and
   are accepted with probability |v_ij|/w_max; the direction s is drawn
   with the cosine weight.  Between collisions the thermostat acts exactly:
     stochastic: each atom's pending Wiener increment N(0, xi2 t) is applied
                 lazily when the atom is next a candidate; at the end of the
                 step the mean kick is removed (momentum-conserving kicks,
                 equal in law to independent kicks measured in the
                 centre-of-mass frame, docs/theory.md §M3);
     gaussian:   a global scale s(t) = exp(gamma t) of peculiar velocities,
                 with candidate times drawn in the internal time
                 tau = (exp(gamma t) - 1)/gamma, in which the rate is constant.
   Each LAMMPS step advances the gas by dt (K sub-steps of dt/K with
   substeps K); positions play no role (do not integrate them).  The
   group's centre-of-mass velocity is conserved.  Homogeneous gas (density):
   one MPI rank (independent systems run in parallel as a sweep), one
   sequential xoshiro256++ stream.  The fix works on an exact copy of the
   velocities as they are (the lab frame; the majorants bound |v_i| + |v_j|,
   efficient for a gas at rest as a whole), copied back at the end of the
   LAMMPS step, so that the end of a LAMMPS step changes no bit: a step of K
   sub-steps and K steps of one are the same arithmetic.  Per DSMC step the
   thermostat's end-of-step work (stochastic: the pending increments and the
   removal of the mean kick; gaussian: the scale about the centre-of-mass
   velocity V of the step's start) is done as described.

   Cells.  No thermostat (the gas is driven by a wall).  Each cell is a
   homogeneous gas of its own atoms (count/volume, the majorant from its own
   velocities: the same exact bounds as above, uniform pairs under 2 max|v|
   below 64 atoms, speed classes above); an empty cell or a single atom
   costs O(1) and draws nothing.  Rules:
     - mean atoms per cell: N_group >= NX NY NZ (checked in init()).  A
       collision needs two atoms in a cell; at a mean of m atoms per cell an
       atom has on average m others in its cell and is alone with
       probability exp(-m), so below m = 1 most atoms cannot collide, and the
       few pairs collide again and again (the rate stays unbiased in the
       mean, E[n(n-1)] = m^2, but the collisions are correlated).  The
       floor 1 is that of "a grid finer than the atoms can fill"; good
       statistics want more (the slabs of the workflow hold ~2-20 atoms; in
       a vibrated gas, cells of 5 atoms made the cold end 1-3 % warmer than
       slabs of 20, tests/test_dsmc_grid.py).
     - MPI: any number of ranks.  The cells are aligned with LAMMPS's
       subdomains: a uniform processor layout (comm_style brick, no balance)
       and, in every dimension, the cell count divisible by the processor
       count (comm->procgrid), e.g. "processors 1 * 1" keeps x whole, so
       that each rank owns whole cells and collides only its own atoms.
       The cell edges are boxlo + prd (c/N) (boxhi for c = N), which at the
       subdomain boundaries are bit for bit LAMMPS's own sub-box bounds (a
       cell is [edge_c, edge_c+1) as a sub-box is [sublo, subhi)).  Atoms
       stream (fix nve) and migrate by LAMMPS's own comm.
     - Reneighbouring (post_integrate, after the streaming and the walls):
       the fix wraps the periodic positions at every step (Domain::pbc, the
       arithmetic of a reneighbouring) and makes LAMMPS reneighbour at this
       step (force_reneighbor, next_reneighbor) only if an atom is outside
       its rank's sub-box, so that at end_of_step, when it collides, every
       atom is on the rank of its position; on one rank between walls, never.
       The positions, hence the numbers, do not depend on when LAMMPS
       reneighbours; to spare the cost of reneighbourings nothing needs, set
       neigh_modify every 1000000000 check no (no pair style can then run).
       The fix must come after the fixes that move atoms in post_integrate
       (walls; checked in init()), and an atom found outside its sub-box when
       the cells collide is an error; run_style respa (no post_integrate) and
       neigh_modify once yes are refused.  No
       ghost atoms are needed (comm_modify cutoff 0 is fine).
     - Rank independence, bit for bit: a cell's atoms are sorted by tag; its
       random numbers come from a xoshiro256++ stream seeded at every step
       with counter_hash(key(seed), global cell index, k), k the fix's own
       count of collision steps (saved in restarts, so that reset_timestep
       does not replay the streams; two fixes need two seeds, as in LAMMPS),
       and drawn sequentially in the cell; the tallies are exact sums
       (granfluct_exact_sum.h) of per-cell terms.  The same seed gives the
       same trajectory and outputs on any number of ranks and across
       restarts written on one rank count and read on another (the initial
       state must itself be rank-independent: LAMMPS's velocity create
       rescales by a double MPI sum).  A restart may also be read with
       another grid: the run goes on with the new cells (a new trajectory).
     - enskog yes: chi at the cell's own density count/volume; a cell whose
       atoms would be beyond close packing (packing fraction >= pi/(2 sqrt 3)
       in 2D, pi/(3 sqrt 2) in 3D) stops the run with an error: such cells
       are too small for their atoms.
     - An orthogonal box of fixed size (no shrink-wrapped boundary, no box
       change).  An atom beyond a non-periodic face is lost by LAMMPS at the
       exchange before the fix sees it (thermo_modify lost); walls keep the
       atoms in the box.

   Output: global scalar = cumulative energy injected by the thermostat into
   the centre-of-mass-frame kinetic energy (energy units).  Global vector:
     1 = cumulative energy dissipated in collisions (energy units)
     2 = accepted collisions (cumulative)
     3 = candidate pairs (cumulative)
     4 = candidates whose |v_ij| exceeded the majorant they were drawn
         with (cumulative; 0 for an exact run; possible with the stochastic
         thermostat only, about 2e-6 of the candidates at wmax_factor 1.1)
     5 = largest majorant of the last step (velocity units)
   and, with density (homogeneous gas) only, the moments of the peculiar
   velocities c = v - V, V = sum m v / sum m the centre-of-mass velocity,
   with the arithmetic of compute peculiar/moments frame com sum double
   (granfluct_moments.h: the same doubles), after the last (sub-)step:
     6 = E = sum m |c|^2 / 2 (energy units)
     7 = sum |c|^2, 8 = sum |c|^4 (velocity units)
   computed only when read (one O(N) pass).  During the sub-steps (from
   substep_done) every output is that of the sub-step just done.
   The energies are exact sums of the per-step (homogeneous) or per-cell and
   step terms, rounded once to double (resolution 2^-96 per term: a term
   below 5.7e-14 energy units keeps its bits down to 1.3e-29 only, relative
   1e-15 still at 1e-14); the counts are integers.  The outputs are reduced
   over the ranks once per step, however many of them are read.  All of
   these, and the generator state, are saved in restart files.
   Restart record: layout 4, the header of granfluct_checks.h, 25 words of
   8 bytes: the exact sums of scalar and vector 1 (7 int64 each,
   granfluct_exact_sum.h), vector 2-4 (int64), vector 5 (double), the
   homogeneous generator's 4 words, the count of collision steps (int64),
   substeps K (int64), samples M (int64).  A restart read with another K or
   M is an error: the samples are numbered (s - 1) K M + ... from the LAMMPS
   step s (granfluct_substeps.h), so the numbering would jump (and another M
   is another trajectory).  A record of another layout is refused, naming
   both layouts (granfluct_checks.h).  Units lj only.

   Source files (each part's header says what it is, its units and the
   equations it implements):
     fix_dsmc.h/.cpp    the fix: arguments, init, setup, the LAMMPS hooks, the
                        homogeneous gas's sub-steps, outputs, restart record
     dsmc_cells.cpp     the grid on the LAMMPS side: checks, alignment with
                        the sub-boxes, wrapping, the atoms sorted into cells
     dsmc_sampling.cpp  the outputs over the ranks, vector 6-8, the samples
                        inside a step
   and, without LAMMPS headers (tests/cpp/test_dsmc_parts.cpp):
     dsmc_collision.h   one pair: attempt, test, perform, scatter (eq. coll)
     dsmc_majorant.h    the majorants: uniform bound, speed classes
     dsmc_kernels.h     one DSMC step of one cell (the collision kernels)
     dsmc_thermostat.h  white-noise kicks, the Gaussian internal time
     dsmc_rate.h        the pair rate per unit speed, Enskog's chi
     dsmc_cells.h       cell edges and coordinates, the sort by tag
     dsmc_sampling.h    the moments of the peculiar velocities
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(dsmc,FixDSMC);
// clang-format on
#else

#ifndef GRANFLUCT_FIX_DSMC_H
#define GRANFLUCT_FIX_DSMC_H

#include "fix.h"

#include "dsmc_cells.h"
#include "dsmc_kernels.h"
#include "granfluct_exact_sum.h"
#include "granfluct_random.h"
#include "granfluct_substeps.h"

#include <cstdint>
#include <vector>

namespace LAMMPS_NS {

class FixDSMC : public Fix, public GranFluct::SubstepSource {
 public:
  static constexpr int RESTART_LAYOUT = 4;    // bump when the restart record changes
  static constexpr int MAX_SAMPLES = 1 << 20;  // samples M per sub-step

  FixDSMC(class LAMMPS *, int, char **);
  ~FixDSMC() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void reset_dt() override;
  void initial_integrate(int) override;
  void post_integrate() override;
  void end_of_step() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  double memory_usage() override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  // the samples per LAMMPS step: K sub-steps of M samples each
  int substeps() const override { return ncells > 0 ? 0 : nsub * nsamp; }

  using Tally = GranFluct::DSMC::Tally;    // the running totals of one cell update

  // cumulative outputs of this rank (rank 0 also holds those read from a restart file):
  // exact sums of the per-cell tallies, so that their MPI sum does not depend on the
  // partition
  struct Totals {
    GranFluct::ExactSum injected, dissipated;    // energy units
    int64_t ncoll = 0, ncand = 0, nviol = 0;
    void add(const Tally &t, double mass)
    {
      // most cells of a step do not collide: a zero term adds nothing
      if (t.injected != 0.0) injected.add(mass * t.injected);
      if (t.dissipated != 0.0) dissipated.add(mass * t.dissipated);
      ncoll += (int64_t) t.ncoll;
      ncand += (int64_t) t.ncand;
      nviol += (int64_t) t.nviol;
    }
  };

 private:
  // the arguments (fix_dsmc.cpp): each parse_* reads the keyword at arg[iarg] and its
  // values, and returns the index of the next keyword
  double alpha, sigma, density, xi2, gamma, wmax_factor;
  int thermostat, seed;
  int parse_keyword(int iarg, int narg, char **arg);
  int parse_cells(int iarg, int narg, char **arg);
  int parse_thermostat(int iarg, int narg, char **arg);
  void check_keywords();
  void set_flags();

  GranFluct::DSMC::Kernel kernel;    // the collision kernels, their parameters, work space
  GranFluct::Xoshiro256pp rng;       // the homogeneous gas's stream
  double mass_atom;     // common mass of the group's atoms
  double wmax_last;     // this rank's largest majorant of the last step
  Totals total;         // cumulative since the fix was created (restart-safe)
  // collision rate of a pair of a cell of count atoms per unit relative speed (dsmc_rate.h;
  // in dsmc_cells.cpp, beside the loop over the cells)
  double pair_rate(int count, double volume, int dim) const;

  // homogeneous gas (fix_dsmc.cpp): sub-steps on the packed velocities vel
  int nsub;                     // sub-steps per LAMMPS step
  int nsamp;                    // samples per sub-step (gaussian; the last at its end)
  std::vector<double> vel;      // the group's velocities, packed dim by dim
  std::vector<double> tlast;    // time of each atom's last thermostat update (stochastic)
  template <int DIM, int THERMO> void step_homogeneous(double &wmax);

  // outputs and samples (dsmc_sampling.cpp): the observers of the sub-steps, vector 6-8
  double out[6];        // scalar and vector over the ranks (refresh_outputs)
  bool outputs_stale;   // a step or a restart since out was filled
  bool mid_sample;              // the observers are sampling inside a sub-step
  double mid_scale, mid_V[3];   // then the velocities are mid_V + mid_scale (vel - mid_V)
  std::vector<GranFluct::SubstepObserver *> observers;    // collected at setup
  bool in_step;          // the packed velocities vel are the current ones (not atom->v)
  double mass_total;     // the group's mass, summed atom by atom as group->mass does
  double moments[3];     // E, sum|c|^2, sum|c|^4
  bool moments_stale;    // a (sub-)step or a setup since moments was filled
  void refresh_outputs();
  void refresh_moments();
  template <int DIM> void moments_dim();
  void sample_inside(int k, int m, double scale, const double *V, int dim, const Tally &part);
  // collide_classes's sampler of sub-step k: sample_inside
  template <int DIM> struct StepSamples {
    static constexpr bool active = true;
    FixDSMC *fix;
    int k;
    void operator()(int m, double scale, const double *V, const Tally &part) const
    {
      fix->sample_inside(k, m, scale, V, DIM, part);
    }
  };

  // cells (ncells > 0, dsmc_cells.cpp); the geometry is set in init()
  int ncells;                  // NX NY NZ (0: homogeneous gas, one cell)
  int ncell[3];                // NX, NY, NZ (1 when omitted)
  int enskog;                  // 1: multiply the rate by the contact value chi(n)
  int stream;                  // 1: the fix moves its atoms (free flight) itself
  double cell_volume;          // volume (area in 2D) of a cell
  uint64_t cell_key;           // key of the per-cell, per-step streams
  int64_t cell_steps;          // collision steps done with cells (the streams' counter)
  int cell_lo[3], cell_n[3];   // this rank's block: first global cell and count per dimension
  GranFluct::DSMC::CellAxis axis[3];    // the cell edges of each dimension
  int stray_dims[3], nstray_dims;       // dimensions along which an atom can leave its sub-box
  GranFluct::Xoshiro256pp cell_rng;     // reseeded for every cell and step
  // order = local indices of the group's atoms (by cell: cell_start, cell_fill; cell_of
  // = the local cell of each local atom, -1 outside the group)
  std::vector<int> order, cell_of, cell_start, cell_fill;
  GranFluct::DSMC::TagSorter<tagint> by_tag;    // a cell's atoms in tag order
  void init_cells(bigint count);
  void check_cells_run(bigint count);
  void check_cells_processors();
  void set_cell_grid();
  void stream_atoms();
  template <int DIM> void stream_atoms_dim();
  int any_stray() const;
  void step_cells(double &wmax);
  template <int DIM> int sort_into_cells();
  template <int DIM> void collide_cells(double &wmax);
  // one cell: the velocities of order[off, off+n) relative to their mean, collided with
  // the generator gen, added to the totals and copied back
  template <int DIM, int THERMO>
  void collide_block(int off, int n, double volume, GranFluct::Xoshiro256pp &gen, double &wmax);
};

}    // namespace LAMMPS_NS

#endif
#endif
