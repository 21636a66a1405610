/* A straightforward single-file event-driven MD of hard disks: the baseline that keeps the
   speed ratio of fix edmd honest (bench/bench_edmd_baseline.py builds and runs it).

   What a competent physicist writes in an afternoon: cells of side >= 5 sigma (linked lists),
   one event per disk (its earliest collision, cell crossing or wall impact) in an indexed
   4-ary heap, positions at each disk's own time, lazy invalidation of a predicted collision
   by the partner's collision counter, and after a cell crossing a scan of the new row of
   cells only.  No neighbour lists, no calendar queue, no layout tuning.

   Usage:
     edmd_baseline homogeneous N density alpha collisions_per_disk seed [relax]
     edmd_baseline vibrated    N density alpha collisions_per_disk seed T0 [relax]
   homogeneous: periodic square box, square lattice, Gaussian velocities at T = 1, melted
   for relax (default 5) collisions per disk before the timed window.  vibrated: the square
   box of side H = sqrt(N / density), a thermal wall (flux-weighted Maxwellian at T0,
   contact at sigma/2) at x = 0, an elastic wall at x = H (on the centres), periodic in y,
   relaxed for relax (default 5) collisions per disk first.  Prints one line of key=value
   pairs: collisions, events, crossings, seconds (the timed window), collisions_per_second,
   energy_per_disk.
   sigma = 1, mass = 1. */

#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define CELL_MIN 5.0
#define INF 1e300
#define PI 3.14159265358979323846

typedef struct {
  double x, y, vx, vy, t;
  int next, prev, cell, cx, cy;
  unsigned count;
} Disk;

/* a disk's next events: its earliest predicted collision and its next crossing or wall
   impact; its heap key t is the earlier of the two */
typedef struct {
  double t, tcoll, tmove;
  int kind; /* of the move: 1 crossing x-, 2 x+, 3 y-, 4 y+, 5 wall lo, 6 wall hi */
  int partner;
  unsigned pcount;
} Event;

static Disk *d;
static Event *ev;
static int *head, *heap, *pos;
static int n, ncx, ncy, nheap, walled;
static double L, wx, wy, alpha, T0;
static double ncoll, nevents, ncross, dissipated, injected;
static uint64_t rng;

static double urand(void)
{ /* splitmix64 */
  uint64_t z = (rng += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return ((z >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

static double gauss(void) { return sqrt(-2.0 * log(urand())) * cos(2.0 * PI * urand()); }

/* ---- the 4-ary heap of disks keyed by their event times ---- */
static void heap_up(int k)
{
  int i = heap[k];
  double t = ev[i].t;
  while (k > 0) {
    int p = (k - 1) / 4;
    if (ev[heap[p]].t <= t) break;
    heap[k] = heap[p];
    pos[heap[k]] = k;
    k = p;
  }
  heap[k] = i;
  pos[i] = k;
}

static void heap_down(int k)
{
  int i = heap[k];
  double t = ev[i].t;
  for (;;) {
    int c = 4 * k + 1, best = -1;
    double tb = t;
    for (int m = c; m < c + 4 && m < nheap; m++)
      if (ev[heap[m]].t < tb) {
        tb = ev[heap[m]].t;
        best = m;
      }
    if (best < 0) break;
    heap[k] = heap[best];
    pos[heap[k]] = k;
    k = best;
  }
  heap[k] = i;
  pos[i] = k;
}

/* ---- cells ---- */
static void cell_insert(int i)
{
  int c = d[i].cx + ncx * d[i].cy;
  d[i].cell = c;
  d[i].prev = -1;
  d[i].next = head[c];
  if (head[c] >= 0) d[head[c]].prev = i;
  head[c] = i;
}

static void cell_remove(int i)
{
  if (d[i].prev >= 0)
    d[d[i].prev].next = d[i].next;
  else
    head[d[i].cell] = d[i].next;
  if (d[i].next >= 0) d[d[i].next].prev = d[i].prev;
}

static void move(int i, double t)
{
  d[i].x += d[i].vx * (t - d[i].t);
  d[i].y += d[i].vy * (t - d[i].t);
  d[i].t = t;
}

/* collision time of i (at t) with j, shifted by the periodic image (sx, sy) */
static double pair_time(int i, int j, double t, double sx, double sy)
{
  double s = t - d[j].t;
  double rx = d[j].x + d[j].vx * s - d[i].x + sx, ry = d[j].y + d[j].vy * s - d[i].y + sy;
  double ux = d[j].vx - d[i].vx, uy = d[j].vy - d[i].vy;
  double b = rx * ux + ry * uy;
  if (b >= 0.0) return INF;
  double r2 = rx * rx + ry * ry, u2 = ux * ux + uy * uy, c = r2 - 1.0;
  if (c <= 0.0) return t;
  double disc = b * b - u2 * c;
  if (disc < 0.0) return INF;
  return t + c / (-b + sqrt(disc));
}

/* scan the cells (cx + ox, cy + oy) for ox in [ox0, ox1], oy in [oy0, oy1] */
static void scan(int i, double t, int ox0, int ox1, int oy0, int oy1)
{
  for (int oy = oy0; oy <= oy1; oy++) {
    int cy = d[i].cy + oy;
    double sy = 0.0;
    if (cy < 0) {
      cy += ncy;
      sy = -L;
    } else if (cy >= ncy) {
      cy -= ncy;
      sy = L;
    }
    for (int ox = ox0; ox <= ox1; ox++) {
      int cx = d[i].cx + ox;
      double sx = 0.0;
      if (walled) {
        if (cx < 0 || cx >= ncx) continue;
      } else if (cx < 0) {
        cx += ncx;
        sx = -L;
      } else if (cx >= ncx) {
        cx -= ncx;
        sx = L;
      }
      for (int j = head[cx + ncx * cy]; j >= 0; j = d[j].next) {
        if (j == i) continue;
        double tc = pair_time(i, j, t, sx, sy);
        if (tc < ev[i].tcoll) {
          ev[i].tcoll = tc;
          ev[i].partner = j;
          ev[i].pcount = d[j].count;
        }
      }
    }
  }
}

/* the next crossing or wall event of i (at t) into ev[i] */
static void predict_move(int i, double t)
{
  Disk *q = &d[i];
  double best = INF;
  int kind = 1;
  if (q->vx > 0.0) {
    if (walled && q->cx == ncx - 1) {
      best = (L - q->x) / q->vx;
      kind = 6;
    } else {
      best = ((q->cx + 1) * wx - q->x) / q->vx;
      kind = 2;
    }
  } else if (q->vx < 0.0) {
    if (walled && q->cx == 0) {
      best = (0.5 - q->x) / q->vx;
      kind = 5;
    } else {
      best = (q->cx * wx - q->x) / q->vx;
      kind = 1;
    }
  }
  if (q->vy > 0.0) {
    double s = ((q->cy + 1) * wy - q->y) / q->vy;
    if (s < best) {
      best = s;
      kind = 4;
    }
  } else if (q->vy < 0.0) {
    double s = (q->cy * wy - q->y) / q->vy;
    if (s < best) {
      best = s;
      kind = 3;
    }
  }
  ev[i].tmove = t + (best > 0.0 ? best : 0.0);
  ev[i].kind = kind;
}

static void predict_collision(int i, double t)
{
  ev[i].tcoll = INF;
  scan(i, t, -1, 1, -1, 1);
}

static void predict(int i, double t)
{
  predict_move(i, t);
  predict_collision(i, t);
}

static void heap_update(int i)
{
  ev[i].t = ev[i].tcoll < ev[i].tmove ? ev[i].tcoll : ev[i].tmove;
  heap_up(pos[i]);
  heap_down(pos[i]);
}

static void cross(int i, double t)
{
  Disk *q = &d[i];
  move(i, t);
  cell_remove(i);
  int ox0 = -1, ox1 = 1, oy0 = -1, oy1 = 1;
  switch (ev[i].kind) {
    case 1:
      if (--q->cx < 0) {
        q->cx += ncx;
        q->x += L;
      }
      ox0 = ox1 = -1;
      break;
    case 2:
      if (++q->cx >= ncx) {
        q->cx -= ncx;
        q->x -= L;
      }
      ox0 = ox1 = 1;
      break;
    case 3:
      if (--q->cy < 0) {
        q->cy += ncy;
        q->y += L;
      }
      oy0 = oy1 = -1;
      break;
    default:
      if (++q->cy >= ncy) {
        q->cy -= ncy;
        q->y -= L;
      }
      oy0 = oy1 = 1;
      break;
  }
  cell_insert(i);
  /* the collision predicted stays (the velocity did not change); the new row of cells
     may hold an earlier one */
  predict_move(i, t);
  scan(i, t, ox0, ox1, oy0, oy1);
  ncross += 1.0;
}

static void wall(int i, double t)
{
  Disk *q = &d[i];
  move(i, t);
  double e0 = q->vx * q->vx + q->vy * q->vy;
  if (ev[i].kind == 6) {
    q->vx = -q->vx;
  } else {
    double s = sqrt(T0);
    q->vx = s * sqrt(-2.0 * log(urand())); /* flux-weighted normal component */
    q->vy = s * gauss();
    injected += 0.5 * (q->vx * q->vx + q->vy * q->vy - e0);
  }
  q->count++;
  predict(i, t);
}

static void collide(int i, int j, double t)
{
  move(i, t);
  move(j, t);
  double rx = d[j].x - d[i].x, ry = d[j].y - d[i].y;
  if (!walled && rx > 0.5 * L) rx -= L;
  if (!walled && rx < -0.5 * L) rx += L;
  if (ry > 0.5 * L) ry -= L;
  if (ry < -0.5 * L) ry += L;
  double ux = d[j].vx - d[i].vx, uy = d[j].vy - d[i].vy;
  double b = rx * ux + ry * uy, r2 = rx * rx + ry * ry;
  if (b < 0.0) {
    double f = 0.5 * (1.0 + alpha) * b / r2;
    d[i].vx += f * rx;
    d[i].vy += f * ry;
    d[j].vx -= f * rx;
    d[j].vy -= f * ry;
    dissipated += 0.25 * (1.0 - alpha * alpha) * b * b / r2;
    d[i].count++;
    d[j].count++;
    ncoll += 1.0;
  }
  predict(i, t);
  heap_update(i);
  predict(j, t);
  heap_update(j);
}

/* process events until ncoll reaches target */
static double run(double target)
{
  double t = 0.0;
  while (ncoll < target) {
    int i = heap[0];
    t = ev[i].t;
    nevents += 1.0;
    if (ev[i].tcoll < ev[i].tmove) {
      int j = ev[i].partner;
      if (d[j].count == ev[i].pcount)
        collide(i, j, t);
      else {
        move(i, t);
        predict_collision(i, t);
        heap_update(i);
      }
    } else if (ev[i].kind >= 5) {
      wall(i, t);
      heap_update(i);
    } else {
      cross(i, t);
      heap_update(i);
    }
  }
  return t;
}

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv)
{
  if (argc < 7 || argc > 9 || (strcmp(argv[1], "homogeneous") && strcmp(argv[1], "vibrated"))) {
    fprintf(stderr, "usage: %s homogeneous|vibrated N density alpha collisions seed [T0] [relax]\n",
            argv[0]);
    return 2;
  }
  walled = !strcmp(argv[1], "vibrated");
  n = atoi(argv[2]);
  double density = atof(argv[3]);
  alpha = atof(argv[4]);
  double per_disk = atof(argv[5]);
  rng = strtoull(argv[6], NULL, 10);
  T0 = walled && argc > 7 ? atof(argv[7]) : 1.0;
  const int relax_arg = walled ? 8 : 7;
  double relax = argc > relax_arg ? atof(argv[relax_arg]) : 5.0;
  L = sqrt(n / density);
  ncx = ncy = (int) floor(L / CELL_MIN);
  wx = wy = L / ncx;
  d = calloc(n, sizeof(Disk));
  ev = calloc(n, sizeof(Event));
  head = malloc(sizeof(int) * ncx * ncy);
  heap = malloc(sizeof(int) * n);
  pos = malloc(sizeof(int) * n);
  for (int c = 0; c < ncx * ncy; c++) head[c] = -1;
  int side = (int) ceil(sqrt((double) n));
  double a = L / side;
  for (int i = 0; i < n; i++) {
    d[i].x = (i % side + 0.5) * a;
    d[i].y = (i / side + 0.5) * a;
    d[i].vx = gauss();
    d[i].vy = gauss();
    d[i].cx = (int) (d[i].x / wx);
    d[i].cy = (int) (d[i].y / wy);
    cell_insert(i);
  }
  for (int i = 0; i < n; i++) {
    predict(i, 0.0);
    ev[i].t = ev[i].tcoll < ev[i].tmove ? ev[i].tcoll : ev[i].tmove;
    heap[i] = i;
    pos[i] = i;
  }
  nheap = n;
  for (int k = n - 1; k >= 0; k--) heap_down(k);
  run(relax * n / 2.0);
  double c0 = ncoll, e0 = nevents, x0 = ncross;
  double t0 = now();
  run(c0 + per_disk * n / 2.0);
  double secs = now() - t0;
  double kin = 0.0;
  for (int i = 0; i < n; i++) kin += 0.5 * (d[i].vx * d[i].vx + d[i].vy * d[i].vy);
  printf("collisions=%.0f events=%.0f crossings=%.0f seconds=%.6f collisions_per_second=%.6g "
         "energy_per_disk=%.6f\n",
         ncoll - c0, nevents - e0, ncross - x0, secs, (ncoll - c0) / secs, kin / n);
  return 0;
}
