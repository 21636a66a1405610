/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin, fix dsmc: the collision rate of a pair of a
   cell per unit relative speed,
     pair_rate = beta_d sigma^(d-1) chi / V_cell    (beta_2 = 2, beta_3 = pi),
   the hemisphere integral of the collision kernel times the density of
   one partner (docs/theory.md §H3, §M2), with chi = 1 (Boltzmann) or the
   pair correlation at contact at the cell's density n = count/V_cell
   (enskog yes): Henderson (1975) for disks, (1 - 7 eta/16)/(1 - eta)^2 with
   eta = pi n sigma^2/4; Carnahan & Starling (1969) for spheres,
   (1 - eta/2)/(1 - eta)^3 with eta = pi n sigma^3/6 (theory.contact_value).
   Beyond close packing (eta >= pi/(2 sqrt 3) in 2D, pi/(3 sqrt 2) in 3D)
   chi has no meaning: the caller refuses such a cell.
   Units: sigma in distance, V_cell in distance^d (area in 2D), the rate
   in 1/(time velocity).  No LAMMPS header (tests/cpp/test_dsmc_parts.cpp).
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_DSMC_RATE_H
#define GRANFLUCT_DSMC_RATE_H

#include <cmath>

namespace GranFluct::DSMC {

// packing fraction eta of count atoms of diameter sigma in a volume (area in 2D)
inline double packing_fraction(int count, double volume, double sigma, int dim)
{
  const double n = count / volume;
  return (dim == 2) ? M_PI * n * sigma * sigma / 4.0 : M_PI * n * sigma * sigma * sigma / 6.0;
}

// the packing fraction of close packing (hexagonal disks, fcc spheres)
inline double close_packing(int dim)
{
  return (dim == 2) ? M_PI / (2.0 * std::sqrt(3.0)) : M_PI / (3.0 * std::sqrt(2.0));
}

// the pair correlation at contact chi(eta) of hard disks (Henderson) and spheres
// (Carnahan-Starling), eta below close packing
inline double contact_chi(double eta, int dim)
{
  if (dim == 2) return (1.0 - 7.0 * eta / 16.0) / ((1.0 - eta) * (1.0 - eta));
  return (1.0 - 0.5 * eta) / ((1.0 - eta) * (1.0 - eta) * (1.0 - eta));
}

// beta_d sigma^(d-1) chi / volume
inline double pair_rate(double sigma, double chi, double volume, int dim)
{
  const double beta = (dim == 2) ? 2.0 : M_PI;    // int over the hemisphere of cos
  const double sig = (dim == 2) ? sigma : sigma * sigma;
  return beta * sig * chi / volume;
}

}    // namespace GranFluct::DSMC

#endif
