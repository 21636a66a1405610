/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: the spatial structure of fix edmd's engine.

   The atoms (Particle: position and velocity at the atom's own time, its
   cell links), their next events (Slot), the pair prediction (pair_time)
   and the cell lists (CellGrid: cells of side >= sigma, linked lists
   through the particles, the 3^d neighbour cells with their periodic
   shifts, the face crossings).  With walls (WALLED) x is bounded: the x
   cells are padded by an empty layer on each side (real cells 1 ..
   ncell[0] - 2) and their outer faces are not crossed.  Tested alone in
   tests/cpp/test_edmd_parts.cpp.
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_EDMD_CELLS_H
#define GRANFLUCT_EDMD_CELLS_H

#include "edmd_calendar.h"
#include "edmd_engine.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace LAMMPS_NS {
namespace EDMD {

// an atom: position x at its own time t (internal time of the current step), velocity
// v (internal units: physical = scale(t) v), the next atom of its cell, and a counter
// of its velocity changes (a collision predicted with it is valid while unchanged);
// then its cell (index, previous atom of the list, coordinates), which a crossing
// reads and writes.  One 64-byte line per atom in 2D: the 48-byte particle with the
// cell in separate arrays straddled two lines for half the atoms of a scan, and a
// crossing touched four arrays (cachegrind: D1 misses per collision)
template <int DIM> struct alignas(DIM == 2 ? 64 : 32) Particle {
  double x[DIM];
  double v[DIM];
  double t;
  int next;
  uint32_t count;
  int cell, prev;
  int c[DIM];
};
static_assert(sizeof(Particle<2>) == 64 && sizeof(Particle<3>) == 96, "particle layout");

// an atom's next events: its earliest predicted collision (with partner, whose counter
// was pcount) and its next cell crossing (xcode = 2 dim + (direction > 0)) or wall event
// (xcode >= WALL_LO); its calendar key is the earlier of the two
enum WallEvent { WALL_LO = 6, WALL_HI = 7, WALL_RECHECK = 8 };

struct Slot {
  double tcoll, tcross;
  int partner;
  uint32_t pcount;
  int xcode, pad;
};

// the best collision found so far by a scan
struct Best {
  double t;
  int j;
};

/* ----------------------------------------------------------------------
   pair prediction (Bannerman, Lue & Woodcock 2014): r = x_j - x_i, u = v_j - v_i at the
   current time t.  Receding (r.u >= 0): none.  Overlapping and approaching: now.  Else
   the smaller root of |r + u s| = sigma, in the cancellation-free form
     s = (r^2 - sigma^2) / (-b + sqrt(b^2 - u^2 (r^2 - sigma^2))),  b = r.u < 0,
   which is >= 0.  A candidate that cannot beat bound (s >= c/(-2b) > bound - t) is
   rejected by the cheap test c >= -2b (bound - t).  Every case is a mask (no branch on the
   data): the square root and the division are computed for every pair.
------------------------------------------------------------------------- */

// a or b by a mask, without a branch (the compiler may turn a ?: of doubles into one)
GF_INLINE double select(bool which, double a, double b)
{
  uint64_t ua, ub;
  std::memcpy(&ua, &a, 8);
  std::memcpy(&ub, &b, 8);
  const uint64_t m = -(uint64_t) which;
  const uint64_t r = (ua & m) | (ub & ~m);
  double out;
  std::memcpy(&out, &r, 8);
  return out;
}

template <int DIM>
GF_INLINE double pair_time(const double *r, const double *u, double sigma2, double t, double bound)
{
  // without branches on the data (a scan's pairs are approaching or not at random: a
  // branch per test was most of the mispredictions of a run); the cases as masks
  double b = 0.0, r2 = 0.0, u2 = 0.0;
  for (int a = 0; a < DIM; a++) {
    b += r[a] * u[a];
    r2 += r[a] * r[a];
    u2 += u[a] * u[a];
  }
  const double c = r2 - sigma2;
  const double disc = b * b - u2 * c;
  const double root = std::sqrt(select(disc > 0.0, disc, 0.0));
  const double s = c / (-b + root);
  const bool approaching = b < 0.0;
  const bool hit = approaching & (disc >= 0.0) & (c < -2.0 * b * (bound - t));
  const bool now = approaching & (c <= 0.0);    // overlapping and approaching: collide now
  return select(now, t, select(hit, t + s, INF));
}

/* ----------------------------------------------------------------------
   the cell lists: a box of ncell[a] cells of side w[a] along each dimension, periodic
   (images shifted by len[a]) except x with walls
------------------------------------------------------------------------- */

template <int DIM, bool WALLED> class CellGrid {
 public:
  explicit CellGrid(const Params &p) : sigma2(p.sigma * p.sigma)
  {
    ncells = 1;
    for (int a = 0; a < DIM; a++) {
      ncell[a] = p.ncell[a];
      lo[a] = p.lo[a];
      len[a] = p.len[a];
      w[a] = p.len[a] / p.ncell[a];
      halflen[a] = 0.5 * p.len[a];
      ncells *= p.ncell[a];
    }
    int stride = 1;
    for (int a = 0; a < DIM; a++) {
      nb_cell[a].resize(3 * ncell[a]);
      nb_shift[a].resize(3 * ncell[a]);
      for (int c = 0; c < ncell[a]; c++)
        for (int o = -1; o <= 1; o++) {
          int idx;
          double shift;
          neighbour_cells(&c, 0, a, o, idx, shift);
          nb_cell[a][3 * c + o + 1] = idx * stride;
          nb_shift[a][3 * c + o + 1] = shift;
        }
      stride *= ncell[a];
    }
  }

  int cells() const { return ncells; }
  int size(int a) const { return ncell[a]; }

  GF_INLINE int cell_index(const int *c) const
  {
    int k = c[DIM - 1];
    for (int a = DIM - 2; a >= 0; a--) k = k * ncell[a] + c[a];
    return k;
  }

  // the cell coordinates of position x (clamped to the real cells)
  void coordinates(const double *x, int *c) const
  {
    for (int a = 0; a < DIM; a++) {
      const int ca = (int) std::floor((x[a] - lo[a]) / w[a]);
      const int pad = (WALLED && a == 0) ? 1 : 0;    // the empty layers beyond the walls
      c[a] = std::min(ncell[a] - 1 - pad, std::max(pad, ca));
    }
  }

  // empty lists over n atoms; the lists end at the ghost, atom n of the particle array,
  // whose links may be written without a test (its position is NaN: a pair test with it
  // never predicts a collision)
  void clear(int n)
  {
    ghost = n;
    head.assign(ncells, ghost);
  }
  static void make_ghost(Particle<DIM> &q, int n)
  {
    q = Particle<DIM>();
    for (int a = 0; a < DIM; a++) {
      q.x[a] = std::numeric_limits<double>::quiet_NaN();
      q.v[a] = 0.0;
    }
    q.t = 0.0;
    q.next = n;
    q.prev = -1;
  }

  GF_INLINE void insert(Particle<DIM> *part, int i, int c)
  {
    const int h = head[c];
    part[i].next = h;
    part[i].prev = -1;
    part[h].prev = i;    // the ghost's prev is never read
    head[c] = i;
    part[i].cell = c;
  }

  GF_INLINE void remove(Particle<DIM> *part, int i)
  {
    const int nx = part[i].next, pv = part[i].prev;
    if (pv >= 0)
      part[pv].next = nx;
    else
      head[part[i].cell] = nx;
    part[nx].prev = pv;
  }

  // the time from now to q's next crossing of a face of its cell (best, INF: none) and its
  // code 2 a + (direction > 0); with walls the outer x faces are left out
  GF_INLINE void next_crossing(const Particle<DIM> &q, double &best, int &code) const
  {
    // the face ahead along each dimension, selected without branches (the signs of the
    // velocity are random: a branch per dimension was a misprediction in two)
    const int *c = q.c;
    best = INF;
    code = 0;
    for (int a = 0; a < DIM; a++) {
      const double va = q.v[a];
      const int up = va > 0.0;
      bool moving = va != 0.0;
      if constexpr (WALLED)
        if (a == 0) moving = moving & (c[0] != (up ? ncell[0] - 2 : 1));
      const double s = (lo[a] + (c[a] + up) * w[a] - q.x[a]) / va;
      const bool earlier = moving & (s < best);
      best = earlier ? s : best;
      code = earlier ? 2 * a + up : code;
    }
  }

  // atom i (at its time) crosses the face code into the next cell: its coordinates, its
  // periodic wrap (position and image flags img), its list
  GF_INLINE void cross(Particle<DIM> *part, int i, int code, int *img)
  {
    Particle<DIM> &q = part[i];
    const int a = code >> 1, dir = (code & 1) ? 1 : -1;
    int *c = q.c;
    c[a] += dir;
    if (c[a] == ncell[a]) {
      c[a] = 0;
      q.x[a] -= len[a];
      img[a] += 1;
    } else if (c[a] < 0) {
      c[a] = ncell[a] - 1;
      q.x[a] += len[a];
      img[a] -= 1;
    }
    remove(part, i);
    insert(part, i, cell_index(c));
  }

  // the nearest-image component of a pair vector d along a
  GF_INLINE double nearest(double d, int a) const
  {
    const double shift = d > halflen[a] ? -len[a] : (d < -halflen[a] ? len[a] : 0.0);
    return d + shift;
  }

  /* ----------------------------------------------------------------------
     collisions of atom i (at time t) with the atoms of one cell whose periodic image is
     shifted by shift; best improves if one comes earlier (returns whether it did).
     The pair vector is r = (x_j(t) - x_i(t)) + shift, the form of the collision too (it
     takes the nearest image), so that the prediction and the collision agree on the sign
     of r.u to the last bit, and the prediction of (j, i) is that of (i, j) (r and u change
     sign exactly)
  ------------------------------------------------------------------------- */
  GF_INLINE bool scan_cell(const Particle<DIM> *part, int i, int cell, const double *shift,
                           double t, Best &best) const
  {
    const Particle<DIM> &qi = part[i];
    bool found = false;
    // i itself (r = u = 0, not approaching) gives INF: no test for it
    auto test = [&](int j) {
      const Particle<DIM> &qj = part[j];
      const double s = t - qj.t;
      double r[DIM], u[DIM];
      for (int a = 0; a < DIM; a++) {
        r[a] = ((qj.x[a] + qj.v[a] * s) - qi.x[a]) + shift[a];
        u[a] = qj.v[a] - qi.v[a];
      }
      const double tc = pair_time<DIM>(r, u, sigma2, t, best.t);
      const bool better = tc < best.t;
      best.t = better ? tc : best.t;
      best.j = better ? j : best.j;
      found |= better;
    };
    for (int j = head[cell]; j != ghost; j = part[j].next) test(j);
    return found;
  }

  // ALL: the 3^DIM cells around atom i's; else the 3^(DIM-1) cells that became neighbours
  // when it crossed the face code (the layer beyond its new cell on that side)
  template <bool ALL>
  GF_INLINE bool scan_neighbours(const Particle<DIM> *part, int i, double t, int code,
                                 Best &best) const
  {
    const int *c = part[i].c;
    int lo_[3] = {0, 0, 0}, hi_[3] = {2, 2, 2};
    if (!ALL) {
      const int a = code >> 1, o = (code & 1) ? 2 : 0;
      lo_[a] = hi_[a] = o;
    }
    const int *cell0 = &nb_cell[0][3 * c[0]], *cell1 = &nb_cell[1][3 * c[1]];
    const double *sh0 = &nb_shift[0][3 * c[0]], *sh1 = &nb_shift[1][3 * c[1]];
    bool found = false;
    double shift[3];
    if constexpr (DIM == 2 && !ALL) {
      // the new row or column of 3 cells, one loop of fixed length whichever the axis
      const int a = code >> 1, o = (code & 1) ? 2 : 0;
      const int fixed = a == 0 ? cell0[o] : cell1[o];
      const double fixed_shift = a == 0 ? sh0[o] : sh1[o];
      const int *run = a == 0 ? cell1 : cell0;
      const double *run_shift = a == 0 ? sh1 : sh0;
      for (int k = 0; k < 3; k++) {
        shift[a] = fixed_shift;
        shift[1 - a] = run_shift[k];
        found |= scan_cell(part, i, fixed + run[k], shift, t, best);
      }
    } else if constexpr (DIM == 2) {
      for (int o1 = lo_[1]; o1 <= hi_[1]; o1++) {
        shift[1] = sh1[o1];
        for (int o0 = lo_[0]; o0 <= hi_[0]; o0++) {
          shift[0] = sh0[o0];
          found |= scan_cell(part, i, cell0[o0] + cell1[o1], shift, t, best);
        }
      }
    } else {
      const int *cell2 = &nb_cell[2][3 * c[2]];
      const double *sh2 = &nb_shift[2][3 * c[2]];
      for (int o2 = lo_[2]; o2 <= hi_[2]; o2++) {
        shift[2] = sh2[o2];
        for (int o1 = lo_[1]; o1 <= hi_[1]; o1++) {
          shift[1] = sh1[o1];
          for (int o0 = lo_[0]; o0 <= hi_[0]; o0++) {
            shift[0] = sh0[o0];
            found |= scan_cell(part, i, cell0[o0] + cell1[o1] + cell2[o2], shift, t, best);
          }
        }
      }
    }
    return found;
  }

  // a pair of the n atoms (all at the same time) closer than lim, if any
  bool find_overlap(const Particle<DIM> *part, int n, double lim, int &io, int &jo,
                    double &dist) const
  {
    const double lim2 = lim * lim;
    for (int i = 0; i < n; i++) {
      const int *c = part[i].c;
      int idx[DIM][3];
      double sh[DIM][3];
      for (int a = 0; a < DIM; a++)
        for (int o = -1; o <= 1; o++) neighbour_cells(c, a, a, o, idx[a][o + 1], sh[a][o + 1]);
      const int ncomb = (DIM == 2) ? 9 : 27;
      for (int m = 0; m < ncomb; m++) {
        int o[3] = {m % 3, (m / 3) % 3, m / 9}, cell = 0;
        double shift[3];
        for (int a = DIM - 1; a >= 0; a--) {
          cell = cell * ncell[a] + idx[a][o[a]];
          shift[a] = sh[a][o[a]];
        }
        for (int j = head[cell]; j != ghost; j = part[j].next) {
          if (j <= i) continue;
          double r2 = 0.0;
          for (int a = 0; a < DIM; a++) {
            const double d = part[j].x[a] + shift[a] - part[i].x[a];
            r2 += d * d;
          }
          if (r2 < lim2) {
            io = i;
            jo = j;
            dist = std::sqrt(r2);
            return true;
          }
        }
      }
    }
    return false;
  }

  // the atoms of cell c, in the order of the scans (a test's view)
  std::vector<int> atoms(const Particle<DIM> *part, int c) const
  {
    std::vector<int> out;
    for (int j = head[c]; j != ghost; j = part[j].next) out.push_back(j);
    return out;
  }

 private:
  double sigma2;
  int ncell[3] = {1, 1, 1}, ncells = 1;
  double lo[3] = {0, 0, 0}, len[3] = {1, 1, 1}, w[3] = {1, 1, 1}, halflen[3] = {0.5, 0.5, 0.5};
  std::vector<int> head;
  int ghost = 0;    // the end of every list (clear)
  // neighbour cells along each dimension: for coordinate c and offset o in {-1,0,1},
  // [3c + o + 1] = the neighbour's coordinate times the dimension's stride in the linear
  // cell index, and the shift of its atoms' periodic image
  std::vector<int> nb_cell[3];
  std::vector<double> nb_shift[3];

  // the coordinate of the cell at offset o in {-1, 0, 1} along dimension a from coordinate
  // c[k], and the shift of the periodic image of its atoms as seen from there
  void neighbour_cells(const int *c, int k, int a, int o, int &idx, double &shift) const
  {
    const int r = c[k] + o;
    if (r < 0) {
      idx = r + ncell[a];
      shift = -len[a];
    } else if (r >= ncell[a]) {
      idx = r - ncell[a];
      shift = len[a];
    } else {
      idx = r;
      shift = 0.0;
    }
  }
};


}    // namespace EDMD
}    // namespace LAMMPS_NS

#endif
