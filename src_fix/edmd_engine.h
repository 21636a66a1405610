/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: the event-driven engine of fix edmd, as fix
   edmd sees it (no LAMMPS type: tests/cpp/test_edmd_parts.cpp drives it
   alone).

   The engine runs the dynamics of smooth inelastic hard disks/spheres on
   its own arrays (edmd_engine.cpp: the event loop, templated on the
   dimension, the drive and the TC model so that it has no option branch;
   its parts: edmd_calendar.h the event calendar, edmd_cells.h the pair
   kernel and the cell lists, edmd_walls.h the walls, edmd_thermostats.h
   the thermostats).  Time inside a step is the internal time from the
   step's start (the physical time, or with the Gaussian thermostat
   tau = expm1(gamma t)/gamma); units lj, per unit mass.
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_EDMD_ENGINE_H
#define GRANFLUCT_EDMD_ENGINE_H

#include <cstdint>
#include <memory>

namespace LAMMPS_NS {
namespace EDMD {

// the energy source: none (free cooling), a thermostat, or a driving wall (>= SINE)
enum Drive { NONE = 0, GAUSSIAN = 1, NOISE = 2, SINE = 3, SAWTOOTH = 4, THERMAL = 5 };

struct Params {
  int n = 0;                      // atoms
  double sigma = 1.0, alpha = 1.0, gamma = 0.0, tc = 0.0;
  double dt = 0.0;                // LAMMPS step (physical time)
  double step_time = 0.0;         // the step in internal time (dt, or expm1(gamma dt)/gamma)
  double growth = 1.0;            // velocity scale over a step, exp(gamma dt)
  double lo[3] = {0.0, 0.0, 0.0}, hi[3] = {1.0, 1.0, 1.0}, len[3] = {1.0, 1.0, 1.0};
  int ncell[3] = {1, 1, 1};
  double max_collisions = 0.0;    // per step
  // walls (a driving THERMO): the x cells are padded by an empty layer on each side
  // (real cells 1 .. ncell[0] - 2); the driving wall at xlo (normal position x0 +
  // A sin(omega t); contact at a distance radius from the atom's centre), the elastic
  // wall at xhi acting on atom centres (as fix wall/reflect EDGE)
  double x0 = 0.0, amplitude = 0.0, omega = 0.0, vwall = 0.0, thermal_speed = 0.0;
  double alpha_w = 1.0, radius = 0.5, xhi_wall = 0.0;
  int reach = 0;                  // atoms in x cells below reach can touch the driving wall
  uint64_t key = 0;               // thermal wall, white noise: counter-hash key
  // white noise: a kick of every atom at the times m tau_k (m = 1, 2, ...), of variance
  // xi2 tau_k per component
  double tau_k = 0.0, kick_sd = 0.0;
};

// what one step adds (per unit mass for energies)
struct Tally {
  double injected = 0.0, dissipated = 0.0;
  double ncoll = 0.0, ncross = 0.0, nstale = 0.0, nelastic = 0.0, events = 0.0;
  double wall = 0.0, wall_hi = 0.0, rechecks = 0.0;    // impacts on the walls; sine re-searches
  double kicks = 0.0;                                  // white-noise kicks of all atoms
};

enum Status { OK = 0, TOO_MANY_COLLISIONS = 1, STUCK = 2 };

class Engine {
 public:
  virtual ~Engine() = default;
  // the clock (physical time at the start of the step) and the number of driving events so
  // far (wall impacts or white-noise kicks: the random-number counter); before load
  virtual void set_clock(double clock, double events) = 0;
  // white noise: the atoms' tags in the engine's order (the keys of their draws); after load
  virtual void set_labels(const long *tags) = 0;
  // positions, physical velocities, image flags (n x DIM), TC clocks (n) of the atoms in
  // ascending tag order; the engine stores them sorted by cell (memory locality of the
  // cell scans; canonical: ties in tag order) and returns its order: engine atom k is
  // input atom order[k].  Every other call uses the engine's order.
  virtual void load(const double *x, const double *v, const int *img, const double *tlast,
                    int *order) = 0;
  // the kick hook: atom k's velocity became v at the start of the step (thermostat none)
  virtual void kick(int k, const double *v) = 0;
  // every event up to the end of the step
  virtual int advance(Tally &) = 0;
  // the state at the end of the step (same layout as load); the calendar's origin moves there
  virtual void finish_step(double *x, double *v, int *img, double *tlast, Tally &) = 0;
  // a pair closer than sigma (1 - tol), if any (engine indices, distance)
  virtual bool find_overlap(double tol, int &i, int &j, double &dist) const = 0;
};

// the engine of dimension dim (2, 3), drive (Drive) and TC model (on or off)
std::unique_ptr<Engine> new_engine(const Params &p, int dim, int drive, bool tc);

}    // namespace EDMD
}    // namespace LAMMPS_NS

#endif
