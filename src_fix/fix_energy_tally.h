/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: common base of the thermostat fixes.

   Not a style.  Holds the energy a thermostat fix has injected: each rank
   adds to its local tally; the global scalar is the MPI sum (extensive,
   energy units); the total is saved in restart files and, after a restart,
   carried by rank 0 whatever the number of ranks.
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_FIX_ENERGY_TALLY_H
#define GRANFLUCT_FIX_ENERGY_TALLY_H

#include "fix.h"

namespace LAMMPS_NS {

class FixEnergyTally : public Fix {
 public:
  FixEnergyTally(class LAMMPS *, int, char **);
  double compute_scalar() override;
  void write_restart(FILE *) override;
  void restart(char *) override;

 protected:
  double e_local;      // energy injected by this rank since the run began
  double e_restart;    // energy injected before the restart (rank 0 only)
  // parse "every M" at arg[iarg]; returns the number of arguments consumed (0 if not "every")
  int parse_every(int narg, char **arg, int iarg);
};

}    // namespace LAMMPS_NS

#endif
