/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin

   fix ID group-ID dsmc alpha A density n|cells N seed S keyword value ...

     alpha   = normal restitution coefficient, 0 < alpha <= 1
     density = number density n (atoms per unit volume, sigma^-d when
               sigma = 1) of a homogeneous gas (one cell: positions play no
               role); with diameter sigma it sets the rate n sigma^(d-1)
     cells   = N >= 1 equal cells along x spanning the box: an inhomogeneous
               gas, collisions among the atoms of a cell with the cell's own
               density (count/volume); positions are streamed by LAMMPS
               (fix nve) and bounded by walls in x
     seed    = positive integer
     keyword = diameter | thermostat | enskog | wmax_factor
       diameter value = sigma (distance units, > 0, default 1)
       thermostat values = none | stochastic xi2 | gaussian gamma
         none           = free cooling (default)
         stochastic xi2 = white-noise acceleration, xi0^2 > 0 (velocity^2/time)
         gaussian gamma = anti-drag dv/dt = gamma (v - V), gamma > 0 (1/time)
       enskog value = yes | no: multiply the collision rate by the pair
         correlation at contact chi(n) (Henderson in 2D, Carnahan-Starling in
         3D) at the cell's density (default no: the Boltzmann limit)
       wmax_factor value = f >= 1 (stochastic only): the majorant of the
         relative speed of candidate pairs is f * 2 max|v - V| (default 1.1);
         none/gaussian use exact bounds: speed classes, or 2 max|v| in a cell of
         fewer than 64 atoms (see fix_dsmc.cpp)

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
   Each LAMMPS step advances the gas by dt; positions play no role (do not
   integrate them).  The group's centre-of-mass velocity is conserved.
   With cells, no thermostat is allowed (the gas is driven by a wall) and the
   velocities of each cell are taken relative to the cell's mean velocity.
   Runs on one MPI rank: independent systems run in parallel as a sweep.

   Output: global scalar = cumulative energy injected by the thermostat into
   the centre-of-mass-frame kinetic energy (energy units).  Global vector:
     1 = cumulative energy dissipated in collisions (energy units)
     2 = accepted collisions (cumulative)
     3 = candidate pairs (cumulative)
     4 = candidates whose |v_ij| exceeded the majorant they were drawn
         with (cumulative; 0 for an exact run; possible with the stochastic
         thermostat only, about 2e-6 of the candidates at wmax_factor 1.1)
     5 = largest majorant of the last step (velocity units)
   All of these, and the generator state, are saved in restart files.
   Restart record: layout 1, the header of granfluct_checks.h, 10 doubles
   (scalar, vector 1-5, the generator's 4 words).  Units lj only.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(dsmc,FixDSMC);
// clang-format on
#else

#ifndef GRANFLUCT_FIX_DSMC_H
#define GRANFLUCT_FIX_DSMC_H

#include "fix.h"

#include "granfluct_random.h"

#include <vector>

namespace LAMMPS_NS {

class FixDSMC : public Fix {
 public:
  enum Thermostat { NONE = 0, STOCHASTIC = 1, GAUSSIAN = 2 };
  static constexpr int RESTART_LAYOUT = 1;    // bump when the restart record changes
  static constexpr int NCLASS = 16;    // speed classes (none, gaussian): bounds top * 2^(-k/2)

  FixDSMC(class LAMMPS *, int, char **);
  ~FixDSMC() override;
  int setmask() override;
  void init() override;
  void reset_dt() override;
  void end_of_step() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  // running totals of one cell update; the kernel only adds to them
  struct Tally {
    double injected = 0.0;      // thermostat energy, per unit mass
    double dissipated = 0.0;    // collisional loss, per unit mass
    double ncoll = 0.0;
    double ncand = 0.0;
    double nviol = 0.0;
    double wmax = 0.0;    // largest majorant used
    void add(const Tally &o)
    {
      injected += o.injected;
      dissipated += o.dissipated;
      ncoll += o.ncoll;
      ncand += o.ncand;
      nviol += o.nviol;
      wmax = wmax > o.wmax ? wmax : o.wmax;
    }
  };

 private:
  double alpha, sigma, density, xi2, gamma, wmax_factor;
  int thermostat;
  GranFluct::Xoshiro256pp rng;

  double step_time;     // time advanced per step: dt, or the internal time for gaussian
  double growth;        // exp(gamma dt) for gaussian
  double mass_atom;     // common mass of the group's atoms
  double wmax_last;     // majorant at the end of the last step
  Tally total;          // cumulative since the fix was created (restart-safe)

  std::vector<int> index;       // local indices of the group's atoms
  std::vector<double> vel;      // their peculiar velocities, packed dim by dim
  std::vector<double> tlast;    // time of each atom's last thermostat update (stochastic)
  static constexpr int SMALL_CELL = 64;    // none: a cell of fewer atoms uses uniform pairs
  std::vector<int> cls, pos, members;    // class of each atom, its slot, class member lists
  std::vector<double> s2buf;             // speeds^2 while the classes are rebuilt

  int ncells;              // cells along x (0: homogeneous gas, one cell)
  int enskog;              // 1: multiply the rate by the contact value chi(n)
  double cell_volume;      // volume (area in 2D) of a cell, set in init()
  std::vector<int> order, cell_of, cell_start, cell_fill;    // atoms sorted by cell

  template <int DIM, int THERMO> void step_cells(Tally &tally);
  // one cell's step: collide_cell picks the kernel, uniform pairs or speed classes
  template <int DIM, int THERMO>
  void collide_cell(double *v, double *tl, int n, double pair_rate, Tally &tally);
  template <int DIM, int THERMO>
  void collide_uniform(double *v, double *tl, int n, double pair_rate, Tally &tally);
  template <int DIM, int THERMO>
  void collide_classes(double *v, int n, double pair_rate, Tally &tally);
  double enskog_chi(double n, int dim) const;
};

}    // namespace LAMMPS_NS

#endif
#endif
