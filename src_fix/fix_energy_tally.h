/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: common base of the energy-injecting fixes
   (thermostat/stochastic, thermostat/gaussian, wall/vibrating).

   Not a style.  Holds extensive tallies (tally 0 = energy injected, energy
   units; others as a subclass defines them, e.g. wall collisions): each rank
   adds to its local tally, tally(k) is the MPI sum, the global scalar is
   tally(0).  The totals are saved in restart files and, after a restart,
   carried by rank 0 whatever the number of ranks; a subclass adds further
   global state (e.g. a clock) through pack_state()/unpack_state().
   Restart record: the subclass's layout number, the header of
   granfluct_checks.h, the tallies, then the subclass's state (doubles).
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_FIX_ENERGY_TALLY_H
#define GRANFLUCT_FIX_ENERGY_TALLY_H

#include "fix.h"

#include <vector>

namespace LAMMPS_NS {

class FixEnergyTally : public Fix {
 public:
  // layout = the subclass's restart layout number (bump when its record changes)
  FixEnergyTally(class LAMMPS *, int, char **, int ntally, int layout);
  double compute_scalar() override;
  void write_restart(FILE *) override;
  void restart(char *) override;

 protected:
  std::vector<double> t_local;      // this rank's tallies since the run began
  std::vector<double> t_restart;    // totals before the restart (rank 0 only)
  const int layout;                 // of the restart record
  double tally(int k);              // MPI sum of tally k
  // further global state saved in restart files (not summed over ranks)
  virtual void pack_state(std::vector<double> &) {}
  virtual void unpack_state(const double *) {}    // the doubles after the tallies
  // parse "every M" at arg[iarg]; returns the number of arguments consumed (0 if not "every")
  int parse_every(int narg, char **arg, int iarg);
};

}    // namespace LAMMPS_NS

#endif
