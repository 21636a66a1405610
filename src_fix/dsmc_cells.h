/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin, fix dsmc: the arithmetic of the grid of cells
   (the LAMMPS side, which aligns it with the subdomains and sorts the atoms
   into it, is dsmc_cells.cpp; the rules in fix_dsmc.h, "Cells").

   - CellAxis: the N cells of one dimension of the box [boxlo, boxhi):
     edges boxlo + prd (c/N) (boxhi for c = N), bit for bit LAMMPS's own
     sub-box bounds boxlo + prd xsplit[k] at the subdomain boundaries (the
     fractions are the correctly rounded k/P, the product rounded before the
     sum); coordinate(x) = the cell c with edge_c <= x < edge_c+1 exactly
     (a cell is [edge_c, edge_c+1) as a sub-box is [sublo, subhi)), the
     edge cell outside the box.
   - TagSorter: a cell's local indices in tag order, so that the pairs drawn
     do not depend on the local order of the atoms (rank independence,
     DEVELOPERS.md "Rank independence").
   Units: distances.  No LAMMPS header (tests/cpp/test_dsmc_parts.cpp).
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_DSMC_CELLS_H
#define GRANFLUCT_DSMC_CELLS_H

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace GranFluct::DSMC {

struct CellAxis {
  int n = 1;                   // cells along this dimension
  std::vector<double> edge;    // the n+1 edges
  double inv = 0.0;            // n / prd: a first guess of the cell of a coordinate
  double tol = 1.0;            // its round-off in cells: within it of an edge, the edges decide

  void set(int ncell, double boxlo, double boxhi, double prd)
  {
    n = ncell;
    inv = ncell / prd;
    // round-off bound of the scaled coordinate and of the edges, in cells: a few ulp of
    // |boxlo|, |boxhi| and prd, times N/prd (generous: 64 ulp)
    tol = 64.0 * 0x1p-52 * ncell * (1.0 + (std::fabs(boxlo) + std::fabs(boxhi)) / prd);
    // edge c = boxlo + prd (c/N), as LAMMPS's sublo = boxlo + prd xsplit[k] with
    // xsplit[k] = k/P: for c = k N/P both fractions are the correctly rounded k/P, and the
    // product is rounded before the sum (volatile: no fused multiply-add), as in LAMMPS
    edge.resize(ncell + 1);
    for (int c = 0; c < ncell; c++) {
      volatile double span = prd * ((double) c / (double) ncell);
      edge[c] = boxlo + span;
    }
    edge[ncell] = boxhi;
  }

  // the cell of coordinate x, in [0, n): edge_c <= x < edge_c+1 exactly.  The first guess
  // from the scaled coordinate f = (x - boxlo) n/prd is the cell unless f lies within tol
  // of an integer (its round-off and that of the edges, in cell units, are below tol);
  // there the two edges decide.  Outside the box, the edge cell
  inline __attribute__((always_inline)) int coordinate(double x) const
  {
    const double *e = edge.data();
    const int last = n - 1;
    const double f = std::min((double) last, std::max(0.0, (x - e[0]) * inv));
    int c = (int) f;
    const double frac = f - c;
    if (__builtin_expect(frac < tol || frac > 1.0 - tol, 0)) {
      c -= (c > 0) & (x < e[c]);
      c += (c < last) & (x >= e[c + 1]);
    }
    return c;
  }
};

// the local indices idx[0, n) sorted by tag: keys tag 2^32 + index (one integer
// comparison) when tags fit in 32 bits (-DLAMMPS_SMALLBIG), else (tag, index) pairs
template <class Tag> struct TagSorter {
  std::vector<uint64_t> keys;
  std::vector<std::pair<Tag, int>> pairs;

  void sort(int *idx, int n, const Tag *tag)
  {
    // often sorted already (the counting sort keeps the local order, which changes only
    // when atoms migrate): one pass
    bool sorted = true;
    for (int k = 1; k < n; k++) sorted &= tag[idx[k - 1]] < tag[idx[k]];
    if (sorted) return;
    if constexpr (sizeof(Tag) <= 4) {
      keys.resize(n);
      for (int k = 0; k < n; k++)
        keys[k] = ((uint64_t) (uint32_t) tag[idx[k]] << 32) | (uint32_t) idx[k];
      std::sort(keys.begin(), keys.end());
      for (int k = 0; k < n; k++) idx[k] = (int) (uint32_t) keys[k];
    } else {
      pairs.resize(n);
      for (int k = 0; k < n; k++) pairs[k] = {tag[idx[k]], idx[k]};
      std::sort(pairs.begin(), pairs.end());
      for (int k = 0; k < n; k++) idx[k] = pairs[k].second;
    }
  }

  double memory_usage() const
  {
    return (double) keys.capacity() * sizeof(uint64_t) +
        (double) pairs.capacity() * sizeof(std::pair<Tag, int>);
  }
};

}    // namespace GranFluct::DSMC

#endif
