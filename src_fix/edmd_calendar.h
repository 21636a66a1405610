/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: the event calendar of fix edmd's engine.

   One entry per atom, its key the time of its next event; top() is the
   least (key, atom) pair, update() changes an entry's key, transform() maps
   every key through a non-decreasing function (a step's end moves the
   origin).  Keys are times >= 0 from the calendar's origin, or INF (no
   event).  Tested alone in tests/cpp/test_edmd_parts.cpp.
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_EDMD_CALENDAR_H
#define GRANFLUCT_EDMD_CALENDAR_H

#include <algorithm>
#include <limits>
#include <vector>

#define GF_INLINE inline __attribute__((always_inline))

namespace LAMMPS_NS {
namespace EDMD {

static constexpr double INF = std::numeric_limits<double>::infinity();

// the calendar: Paul's (2007) O(1) event queue over one entry per atom (its key, the
// earlier of its two events), in place of the indexed 4-ary heap, whose sift-down (a
// random path of log4 N levels, each an unpredictable choice among 4 children, at every
// event) was ~30 % of the run at N = 1e4 and the main cache misser at 1e5 (perf).  Time
// from the calendar's origin is cut into buckets of width W, bucket b = floor(key / W):
// the entries of the current bucket (b <= cur) are in a small binary heap, those of the
// rest of the current lap of NB buckets in the lists of a ring, later ones in an overflow
// list redistributed once per lap, INF keys in a list never looked at.  W = 2 m / N
// (m = the mean key at build: about 2 entries per bucket, the lap about 4 m).  The small
// heap orders by (key, atom), and floor is monotone, so the earliest entry is the least
// (key, atom) whatever W: events at equal times come in atom order, canonically
class EventCalendar {
 public:
  // n entries, entry i of key key(i)
  template <class Key> void build(int n_, Key key)
  {
    n = n_;
    e.resize(n);
    for (int i = 0; i < n; i++) e[i].key = key(i);
    rebuild();
  }
  GF_INLINE int top() const { return hp.empty() ? 0 : hp[0]; }
  GF_INLINE double top_key() const { return hp.empty() ? INF : e[hp[0]].key; }
  GF_INLINE void update(int id, double key)
  {
    remove(id);
    live += (long) (key < INF) - (long) (e[id].key < INF);
    e[id].key = key;
    insert(id);
    settle();
  }
  // every key through a non-decreasing map that keeps them >= 0 (the new origin)
  template <class F> void transform(F f)
  {
    for (auto &x : e) x.key = f(x.key);
    rebuild();
  }

 private:
  struct Entry {
    double key;
    int next, prev;
    int loc;    // >= 0: list (ring slot < NB, OVERFLOW, NEVER); < 0: heap position -loc-1
    int pad;
  };
  std::vector<Entry> e;
  std::vector<int> head;    // the lists: NB ring slots, overflow, never
  std::vector<int> hp;      // the current bucket's heap of atoms
  int n = 0, NB = 1, OVERFLOW = 1, NEVER = 2;
  long live = 0;            // entries with a finite key
  double inv_w = 1.0;
  long long cur = 0, lap = 0;    // the current bucket, the first bucket of the lap

  void rebuild()
  {
    NB = 1;
    while (NB < 2 * n) NB <<= 1;
    OVERFLOW = NB;
    NEVER = NB + 1;
    head.assign(NB + 2, -1);
    hp.clear();
    double sum = 0.0;
    live = 0;
    for (const auto &x : e)
      if (x.key < INF) {
        sum += std::max(x.key, 0.0);
        ++live;
      }
    const double mean = live ? sum / live : 0.0;
    inv_w = mean > 0.0 ? 0.5 * n / mean : 1.0;
    cur = lap = 0;
    for (int i = n - 1; i >= 0; i--) insert(i);
    settle();
  }
  GF_INLINE long long bucket(double key) const
  {
    const double b = key * inv_w;
    return b < 4e18 ? (b > 0.0 ? (long long) b : 0) : (1LL << 62);
  }
  GF_INLINE bool less(int a, int b) const
  {
    return e[a].key < e[b].key || (e[a].key == e[b].key && a < b);
  }
  GF_INLINE void push_list(int l, int id)
  {
    Entry &x = e[id];
    const int h = head[l];
    x.next = h;
    x.prev = -1;
    x.loc = l;
    if (h >= 0) e[h].prev = id;
    head[l] = id;
  }
  GF_INLINE void unlink(int id)
  {
    const Entry &x = e[id];
    if (x.prev >= 0)
      e[x.prev].next = x.next;
    else
      head[x.loc] = x.next;
    if (x.next >= 0) e[x.next].prev = x.prev;
  }
  GF_INLINE void insert(int id)
  {
    const double key = e[id].key;
    if (!(key < INF)) {
      push_list(NEVER, id);
      return;
    }
    const long long b = bucket(key);
    if (b <= cur)
      heap_push(id);
    else if (b < lap + NB)
      push_list((int) (b - lap), id);
    else
      push_list(OVERFLOW, id);
  }
  GF_INLINE void remove(int id)
  {
    const int l = e[id].loc;
    if (l >= 0)
      unlink(id);
    else
      heap_remove(-l - 1);
  }
  // the next non-empty bucket into the heap (nothing to do while the heap holds one)
  GF_INLINE void settle()
  {
    while (hp.empty() && live > 0) next_bucket();
  }
  void next_bucket()
  {
    if (++cur >= lap + NB) next_lap();
    const int slot = (int) (cur - lap);
    for (int id = head[slot]; id >= 0;) {
      const int nx = e[id].next;
      heap_push(id);
      id = nx;
    }
    head[slot] = -1;
  }
  // the overflow into the ring of the next lap; if none falls in it, the lap of the
  // earliest overflow entry (finite keys: live > 0 and the ring is empty here)
  void next_lap()
  {
    lap += NB;
    long long bmin = 1LL << 62;
    for (int id = head[OVERFLOW]; id >= 0; id = e[id].next)
      bmin = std::min(bmin, bucket(e[id].key));
    if (bmin >= lap + NB) lap = bmin - bmin % NB;
    cur = std::max(cur, lap);
    for (int id = head[OVERFLOW]; id >= 0;) {
      const int nx = e[id].next;
      const long long b = bucket(e[id].key);
      if (b < lap + NB) {
        unlink(id);
        if (b <= cur)
          heap_push(id);
        else
          push_list((int) (b - lap), id);
      }
      id = nx;
    }
  }
  GF_INLINE void heap_set(int k, int id)
  {
    hp[k] = id;
    e[id].loc = -k - 1;
  }
  GF_INLINE void heap_push(int id)
  {
    hp.push_back(id);
    heap_up((int) hp.size() - 1, id);
  }
  GF_INLINE void heap_remove(int k)
  {
    const int last = hp.back();
    hp.pop_back();
    if (k == (int) hp.size()) return;
    heap_up(k, last);
    heap_down(-e[last].loc - 1, last);
  }
  GF_INLINE void heap_up(int k, int id)
  {
    while (k > 0) {
      const int parent = (k - 1) >> 1;
      if (!less(id, hp[parent])) break;
      heap_set(k, hp[parent]);
      k = parent;
    }
    heap_set(k, id);
  }
  GF_INLINE void heap_down(int k, int id)
  {
    const int m = (int) hp.size();
    for (;;) {
      int c = 2 * k + 1;
      if (c >= m) break;
      if (c + 1 < m && less(hp[c + 1], hp[c])) ++c;
      if (!less(hp[c], id)) break;
      heap_set(k, hp[c]);
      k = c;
    }
    heap_set(k, id);
  }
};

}    // namespace EDMD
}    // namespace LAMMPS_NS

#endif
