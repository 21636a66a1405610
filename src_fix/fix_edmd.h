/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin

   fix ID group-ID edmd alpha A keyword value ...

     alpha   = normal restitution coefficient, 0 < alpha <= 1
     keyword = diameter | thermostat | kick | xlo | xhi | alpha_w | position |
               seed | tc | check | cell | rebuild
       diameter value = sigma (distance units, > 0, default 1): every atom of
         the group is a smooth hard disk (d = 2) or sphere (d = 3) of this
         diameter; atoms with a radius (atom_style sphere) must have sigma/2
       thermostat values = none | gaussian gamma | noise xi2 S
         none           = free cooling (default)
         gaussian gamma = anti-drag dv/dt = gamma (v - V), gamma > 0 (1/time),
                          V = the group's centre-of-mass velocity
         noise xi2 S    = white noise of strength xi0^2 = xi2 > 0 (velocity^2/
                          time; <xi_ia(t) xi_jb(t')> = xi2 d_ij d_ab d(t - t')),
                          seed S > 0: at the times m tau_k (m = 1, 2, ...) every
                          atom gets the exact Wiener increment of tau_k, a normal
                          kick of variance xi2 tau_k per component, less the
                          mean kick (momentum conserved), and its events are
                          predicted again; draws keyed by (S, atom tag, kick)
       kick value = tau_k (time units, > 0): the interval of the white-noise
         kicks (default: the interval in which the noise injects KICK_HEATING =
         1 % of the kinetic energy, tau_k = 0.01 T/(m xi2), at most one Enskog mean
         free time, at the temperature T of the first run's setup; saved in
         restart files)
       xlo values = sine A omega | sawtooth V | thermal T0: the driving wall at the
         box's xlo face, with the laws, parameters and energy tally of fix
         wall/vibrating xlo (granfluct_wall_laws.h):
           sine A omega = wall at x0 + A sin(omega t) (A >= 0 distance, omega > 0
                          1/time); the impact time found exactly (a bracketed root)
           sawtooth V   = wall at x0 moving into the gas at V > 0 at every impact
           thermal T0   = diffuse wall at x0: outgoing velocity from the
                          flux-weighted Maxwellian at T0 > 0 (needs seed)
         contact at a distance sigma/2 of the atom's centre
       xhi value = elastic: a hard elastic wall at the box's xhi face acting on
         the atoms' centres (as fix wall/reflect xhi EDGE; at xhi - 1e-10 (1 +
         |xhi|), so that no centre reaches the face, where LAMMPS would lose
         it); needed with xlo
       alpha_w value = restitution of the driving wall (sine, sawtooth), 0 <
         alpha_w <= 1 (default 1)
       position value = x0, mean position of the driving wall (default: the xlo
         face + A, so that its lowest position is the face)
       seed value = positive integer (thermal wall; its draws are keyed by the
         number of impacts so far, saved in restart files)
       tc value = t_c (time units, > 0): TC model of Luding & McNamara (1998):
         a collision of a pair one of whose atoms collided less than t_c
         before is elastic (default: off)
       check value = yes | no: after every step assert that every pair
         distance is at least sigma (1 - 1e-10) and every atom is in front of
         the walls, else stop naming the atoms and the step (default no; an O(N)
         pass per step)
       cell value = s (distance units, >= sigma): smallest side of the cells
         of the cell lists (default: auto, about 0.6 atoms per cell in 2D,
         0.2 in 3D, and at least sigma (1 + 1e-10))
       rebuild value = restart | every: rebuild the event calendar from the
         atoms' positions and velocities at the steps that write a restart
         file (default) or at every step (a diagnostic: slower)

   Event-driven molecular dynamics of smooth inelastic hard disks/spheres of
   equal mass in a periodic box, or between a driving wall at xlo and an
   elastic wall at xhi with y (z) periodic (Visco et al. 2006: the paper's own
   method).
   The fix takes over the motion of its group (define no fix nve or other
   integrator for these atoms: init() refuses one that overlaps the group):
   each LAMMPS step of length dt processes, in time order, every event up to
   t + dt exactly, and leaves positions (wrapped into the box, image flags
   updated) and velocities at t + dt.  Events:
     collision of an approaching pair at contact (|r_ij| = sigma):
       v_i' = v_i - (1+alpha)/2 (v_ij . n) n,  v_j' = v_j + (1+alpha)/2 (v_ij . n) n,
       n = r_ij/|r_ij|, v_ij = v_i - v_j (v_ij . n < 0 before);
     cell crossing (cell lists of side >= sigma);
     wall impacts (walls: x non-periodic, the x cells end at the walls; the
     sine wall is searched for up to one period or the next crossing, then
     again);
     the end of the LAMMPS step.
   The calendar is Paul's (2007) O(1) queue of each atom's next event
   (buckets of time, the current one a small heap; events at equal times in
   atom order); each atom keeps
   its earliest predicted collision and its next crossing, and a collision
   prediction is valid while the partner's velocity counter is unchanged
   (lazy invalidation; after a crossing only the new neighbour cells are
   scanned).  Predictions follow Bannerman, Lue & Woodcock (2014): an
   overlapping, approaching pair collides now; no time in the past is
   predicted; an overlap never grows.  Prediction and collision compute the
   pair vector by the same expression (they agree on approaching/receding to
   the last bit), and a grazing pair (|v_ij . n| < 1e-10 |v_ij|) gets the
   impulse of that normal speed, so that it recedes after the collision.
   Gaussian thermostat: the peculiar velocities grow as exp(gamma t) between
   collisions; within a step the flights are straight in the internal time
   tau = (exp(gamma t) - 1)/gamma and all velocities are scaled by
   exp(gamma dt) at its end (exact, as in fix dsmc).  The TC model and the
   collision bound: more than 1000 collisions per atom in one step stop the
   run with an error naming the keyword tc (inelastic collapse; so do
   100 N + 10000 events at one instant), so a run never hangs.  Note: with a
   fixed gamma the Gaussian thermostat gives a rescaled homogeneous cooling
   state, which is unstable in large boxes (clusters, and collapse inside them at alpha ~ 0.5).
   Velocity changes made by other fixes or commands between steps are seen
   at the start of the next step: the changed atoms' events are predicted
   again (a position change, or any change with the Gaussian thermostat,
   rebuilds the calendar).  Atoms outside the group are not seen.
   Bit-for-bit restarts: the calendar holds predictions made from older
   positions, so at every step that writes a restart file (LAMMPS's
   output->next_restart) and at the setup of every run it is rebuilt from
   the atoms' positions and velocities: a run resumed from a restart file
   repeats the uninterrupted trajectory exactly.
   Orthogonal box periodic in every direction (boundary p p p), or, with
   walls, f p p (f p p in 3D); at least 3 cells per side; a thermostat and
   walls exclude each other; one MPI rank (independent systems run in
   parallel as a sweep).

   Output: global scalar = cumulative energy injected by the thermostat into
   the centre-of-mass-frame kinetic energy, or by the driving wall into the
   kinetic energy (energy units; 0 for none), as fix dsmc and fix
   wall/vibrating.  Global vector:
     1 = cumulative energy dissipated in collisions (energy units)
     2 = pair collisions (cumulative)
     3 = cell crossings (cumulative)
     4 = cumulative energy injected (energy units, = the scalar)
     5 = events processed in the last step (collisions, crossings, stale
         predictions)
     6 = stale predictions (cumulative: a partner's velocity had changed)
     7 = collisions made elastic by the TC model (cumulative)
     8 = impacts on the driving wall (cumulative)
     9 = power injected by the driving wall during the last step (energy/time)
     10 = position of the driving wall now (distance)
     11 = white-noise kicks (cumulative; each kicks every atom)
     12 = impacts on the elastic wall at xhi (cumulative)
   injected - dissipated = the change of the kinetic energy (centre-of-mass
   frame with the Gaussian thermostat), to round-off.  Restart record: layout
   2, the header of granfluct_checks.h, 12 doubles (scalar, vector 1-3, 5-8,
   11, 12, the fix's clock, tau_k); per atom: the time of its last collision
   (TC model).  Units lj.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(edmd,FixEDMD);
// clang-format on
#else

#ifndef GRANFLUCT_FIX_EDMD_H
#define GRANFLUCT_FIX_EDMD_H

#include "fix.h"

#include <memory>
#include <vector>

namespace LAMMPS_NS {

namespace EDMD {
class Engine;    // the event-driven dynamics on the fix's own arrays (edmd_engine.h)
}

class FixEDMD : public Fix {
 public:
  // default tau_k: the noise injects this fraction of the kinetic energy per kick,
  // xi2 tau_k / T (0.027 Enskog mean free times at alpha = 0.5, 0.1 at 0.9, 1 at 0.99
  // in 2D), at most one mean free time (KICK_MAX_MFT); granfluct study kick-interval
  // compares 0.003 ... 0.1 with the DSMC's exact white noise at alpha = 0.3 ... 0.99
  static constexpr double KICK_HEATING = 0.01;
  static constexpr double KICK_MAX_MFT = 1.0;
  static constexpr int RESTART_LAYOUT = 2;    // bump when the restart record changes
  static constexpr int COLLISIONS_PER_ATOM_MAX = 1000;    // per step, without tc

  FixEDMD(class LAMMPS *, int, char **);
  ~FixEDMD() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void reset_dt() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  // per-atom state (time of the last collision), carried by LAMMPS
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  double memory_usage() override;

 private:
  double alpha, sigma, gamma, xi2, tau_k, tc, cell_request;
  int drive, check, rebuild_every;    // drive: EDMD::Drive (edmd_engine.h)
  // walls
  double amplitude, omega, vwall, twall, alpha_w, x0;
  int x0_set, seed, xhi_elastic;

  // cumulative tallies (restart-safe); energies in energy units
  double injected, dissipated, ncoll, ncross, nstale, nelastic, events_last, clock;
  double nwall, nwall_hi, nkicks, power_last;

  std::unique_ptr<EDMD::Engine> engine;
  bool rebuild_pending;    // rebuild the calendar at the start of the next step
  bool engine_stale;       // the timestep changed: a new engine first
  int n;                   // atoms of the group
  double mass_atom;        // their common mass
  double box[6];           // boxlo, boxhi the engine was made for
  std::vector<long> tags;  // their tags, ascending: the engine's order
  std::vector<int> local;  // local index of each, in the engine's order
  // what the fix last wrote into the atom arrays (engine order, packed by dimension):
  // a difference at the start of a step is a change made by someone else
  std::vector<double> xw, vw, tw;
  std::vector<int> imgw;
  double *tlast_atom;      // per-atom: time of the last collision (relative to now)
  int nmax_atom;

  void check_setup();
  void make_engine();
  void map_atoms();
  bool mapping_valid() const;
  void rebuild();
  void pick_up_changes();
  void write_atoms();
  void check_overlaps(const char *when);
  void check_walls();
  double wall_position(double t) const;
  double default_kick_interval() const;
  void raise_step_error(int status);
};

}    // namespace LAMMPS_NS

#endif
#endif
