/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: fixes that advance the system in sub-steps
   inside one LAMMPS step, and the fixes that sample at those sub-steps.

   A source (fix dsmc with keyword substeps K) does K sub-steps of dt/K in
   each LAMMPS step of length dt and, after sub-step k = 1..K, calls
   substep_done(k) of every observer that names it (its substep_source()).
   During that call the source's own global outputs are those after sub-step
   k; nothing else of the system is (atom->v and every compute are updated
   at the end of the LAMMPS step only).  The sub-step count of LAMMPS step s
   after sub-step k is (s - 1) K + k: the steps of a run of K times as many
   LAMMPS steps of length dt/K.

   The source collects its observers at each run's setup (the fixes of
   Modify whose substep_source() is its ID), so neither holds a pointer to
   the other between runs.
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_SUBSTEPS_H
#define GRANFLUCT_SUBSTEPS_H

#include <string>

namespace GranFluct {

// interfaces only: never deleted through them (a LAMMPS fix is deleted as a Fix)
class SubstepSource {
 public:
  // sub-steps per LAMMPS step (>= 1); 0: this fix does not sub-step (e.g. fix dsmc cells)
  virtual int substeps() const = 0;

 protected:
  ~SubstepSource() = default;
};

class SubstepObserver {
 public:
  // the ID of the fix whose sub-steps this one samples ("": none)
  virtual const std::string &substep_source() const = 0;
  // called by the source after sub-step k (1..K) of the current LAMMPS step
  virtual void substep_done(int k) = 0;

 protected:
  ~SubstepObserver() = default;
};

}    // namespace GranFluct

#endif
