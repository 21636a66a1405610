/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: registration of the styles with the host.
   Load with "plugin load granfluctplugin.so" or via LAMMPS_PLUGIN_PATH.
------------------------------------------------------------------------- */

#include "lammpsplugin.h"

#include "compute.h"
#include "compute_peculiar_moments.h"
#include "compute_strip_sums.h"
#include "fix_dsmc.h"
#include "fix_edmd.h"
#include "fix_sample_series.h"
#include "fix_thermostat_gaussian.h"
#include "fix_thermostat_stochastic.h"
#include "fix_wall_vibrating.h"

#ifndef GRANFLUCT_LAMMPS_VERSION
#error "define GRANFLUCT_LAMMPS_VERSION as the host's version string, e.g. \"22 Jul 2025\""
#endif
#ifndef GRANFLUCT_VERSION
#define GRANFLUCT_VERSION "unknown"
#endif

using namespace LAMMPS_NS;

template <class T> static Fix *create_fix(LAMMPS *lmp, int argc, char **argv)
{
  return new T(lmp, argc, argv);
}

template <class T> static Compute *create_compute(LAMMPS *lmp, int argc, char **argv)
{
  return new T(lmp, argc, argv);
}

static void register_style(lammpsplugin_regfunc reg, void *lmp, void *handle, const char *style,
                           const char *name, const char *info, lammpsplugin_factory2 *creator)
{
  lammpsplugin_t plugin;
  plugin.version = GRANFLUCT_LAMMPS_VERSION;
  plugin.style = style;
  plugin.name = name;
  plugin.info = info;
  plugin.author = "granfluct developers (granfluct " GRANFLUCT_VERSION ")";
  plugin.creator.v2 = creator;
  plugin.handle = handle;
  (*reg)(&plugin, lmp);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto reg = (lammpsplugin_regfunc) regfunc;
  register_style(reg, lmp, handle, "fix", "thermostat/stochastic",
               "white-noise thermostat (granfluct) v" GRANFLUCT_VERSION,
               (lammpsplugin_factory2 *) &create_fix<FixThermostatStochastic>);
  register_style(reg, lmp, handle, "fix", "thermostat/gaussian",
               "anti-drag Gaussian thermostat (granfluct) v" GRANFLUCT_VERSION,
               (lammpsplugin_factory2 *) &create_fix<FixThermostatGaussian>);
  register_style(reg, lmp, handle, "fix", "dsmc",
               "DSMC of inelastic hard spheres (granfluct) v" GRANFLUCT_VERSION,
               (lammpsplugin_factory2 *) &create_fix<FixDSMC>);
  register_style(reg, lmp, handle, "fix", "edmd",
                 "event-driven MD of inelastic hard spheres (granfluct) v" GRANFLUCT_VERSION,
                 (lammpsplugin_factory2 *) &create_fix<FixEDMD>);
  register_style(reg, lmp, handle, "fix", "wall/vibrating",
                 "vibrating, sawtooth or thermal hard wall (granfluct) v" GRANFLUCT_VERSION,
                 (lammpsplugin_factory2 *) &create_fix<FixWallVibrating>);
  register_style(reg, lmp, handle, "fix", "sample/series",
                 "time series of global values, unaveraged and buffered (granfluct) v"
                 GRANFLUCT_VERSION,
                 (lammpsplugin_factory2 *) &create_fix<FixSampleSeries>);
  register_style(reg, lmp, handle, "compute", "peculiar/moments",
                 "velocity moments in the centre-of-mass frame (granfluct) v" GRANFLUCT_VERSION,
                 (lammpsplugin_factory2 *) &create_compute<ComputePeculiarMoments>);
  register_style(reg, lmp, handle, "compute", "strip/sums",
                 "exact per-strip sums of a 2D gas between walls (granfluct) v" GRANFLUCT_VERSION,
                 (lammpsplugin_factory2 *) &create_compute<ComputeStripSums>);
}
