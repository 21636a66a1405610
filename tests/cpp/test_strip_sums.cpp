// The per-strip sums of compute strip/sums (src_fix/strip_sums.h) without LAMMPS: the slot
// of every x (edges, outside), the cells, the modes against direct cos/sin, and the
// independence of the sums from the order of the atoms (the rank-count independence of the
// compute), bit for bit.
#include "strip_sums.h"
#include "granfluct_random.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

static int failures = 0, checks = 0;
#define CHECK(cond, ...)                                                                     \
  do {                                                                                       \
    ++checks;                                                                                \
    if (!(cond)) {                                                                           \
      ++failures;                                                                            \
      std::printf("FAIL %s:%d: ", __FILE__, __LINE__);                                       \
      std::printf(__VA_ARGS__);                                                              \
      std::printf("\n");                                                                     \
    }                                                                                        \
  } while (0)

using GranFluct::StripLayout;
using GranFluct::DoubleSum;
using GranFluct::ExactSum;
using GranFluct::StripSums;

static StripLayout layout(int S, int M, int nx, int ny, bool outside = true)
{
  StripLayout lay;
  lay.xlo = 0.0, lay.xhi = 10.0, lay.ylo = -2.0, lay.L = 8.0;
  lay.nbins = S, lay.modes = M, lay.nx = nx, lay.ny = ny, lay.outside = outside;
  return lay;
}

static void test_slots()
{
  const StripLayout lay = layout(5, 0, 0, 0);
  CHECK(lay.slot(-1e-12) == 0, "below xlo: slot 0");
  CHECK(lay.slot(0.0) == 1, "x = xlo: strip 0 (slot 1)");
  CHECK(lay.slot(1.999999) == 1 && lay.slot(2.0) == 2, "the edge at 2 opens strip 1");
  CHECK(lay.slot(10.0) == 5, "x = xhi: the last strip");
  CHECK(lay.slot(std::nextafter(10.0, 11.0)) == 6, "above xhi: slot S + 1");
  CHECK(lay.size() == 7 * 6, "size (S + 2) K, got %d", lay.size());
  const StripLayout cells = layout(5, 2, 4, 3);
  CHECK(cells.size() == 7 * 10 + 1, "size with modes and cells, got %d", cells.size());
  CHECK(cells.cell(10.0, 0.0) == -1 && cells.cell(-0.1, 0.0) == -1, "x outside: no cell");
  CHECK(cells.cell(0.0, -2.0) == 0, "the first cell at (xlo, ylo)");
  CHECK(cells.cell(9.99, 5.99) == 3 * 3 + 2, "the last cell, got %d", cells.cell(9.99, 5.99));
  CHECK(cells.cell(0.0, 6.0) == 0 && cells.cell(0.0, -10.0 + 1e-9) == 0,
        "y wrapped by the period");
}

struct Atom {
  double x, y, vx, vy;
};

static std::vector<Atom> gas(int n, unsigned seed)
{
  GranFluct::Xoshiro256pp rng(seed);
  std::vector<Atom> a(n);
  for (auto &p : a)
    p = {-1.0 + 12.0 * rng.uniform(), -2.0 + 8.0 * rng.uniform(), rng.normal(),
         rng.normal()};
  return a;
}

// the frame's sums of the atoms by the sums s (begin, the atoms one by one, values)
static std::vector<double> frame_of(GranFluct::StripSumsBase &s, const StripLayout &lay,
                                    const std::vector<Atom> &atoms)
{
  std::vector<double> v(2 * atoms.size());
  std::vector<const double *> vp(atoms.size());
  std::vector<int> mask(atoms.size(), 1);
  for (size_t k = 0; k < atoms.size(); k++) {
    v[2 * k] = atoms[k].vx, v[2 * k + 1] = atoms[k].vy;
    vp[k] = &v[2 * k];
  }
  s.clear();
  s.begin(vp.data(), mask.data(), 1, static_cast<int>(atoms.size()), MPI_COMM_SELF);
  for (const auto &p : atoms) s.add(p.x, p.y, p.vx, p.vy);
  std::vector<double> out(lay.size());
  s.values(out.data());
  return out;
}

template <class Sum = ExactSum>
static std::vector<double> sums_of(const StripLayout &lay, const std::vector<Atom> &atoms)
{
  StripSums<Sum> s(lay);
  return frame_of(s, lay, atoms);
}

static std::vector<double> quantized_of(const StripLayout &lay, const std::vector<Atom> &atoms)
{
  GranFluct::QuantizedStripSums s(lay);
  return frame_of(s, lay, atoms);
}

static void test_against_direct_sums()
{
  const StripLayout lay = layout(4, 3, 5, 2);
  const auto atoms = gas(2000, 7);
  const auto got = sums_of(lay, atoms);
  const int K = lay.per_slot(), M = lay.modes;
  std::vector<double> ref(lay.size(), 0.0);
  std::vector<int> cell(lay.nx * lay.ny, 0);
  for (const auto &p : atoms) {
    double *r = &ref[lay.slot(p.x) * K];
    const double vx2 = p.vx * p.vx, vy2 = p.vy * p.vy, e = 0.5 * (vx2 + vy2);
    r[0] += 1, r[1] += vx2, r[2] += vy2, r[3] += vx2 * vx2, r[4] += vy2 * vy2, r[5] += e * e;
    for (int m = 1; m <= M; m++) {
      const double k = 2.0 * M_PI * m / lay.L * (p.y - lay.ylo);
      r[5 + m] += e * std::cos(k);
      r[5 + M + m] += e * std::sin(k);
    }
    if (lay.cell(p.x, p.y) >= 0) cell[lay.cell(p.x, p.y)]++;
  }
  ref.back() = *std::max_element(cell.begin(), cell.end());
  double worst = 0.0;
  for (size_t k = 0; k < ref.size(); k++)
    worst = std::max(worst, std::fabs(got[k] - ref[k]) / std::max(1.0, std::fabs(ref[k])));
  CHECK(worst < 1e-12, "the sums against direct double sums: worst relative %.3g", worst);
  CHECK(got.back() == ref.back(), "the largest cell count %g, direct %g", got.back(),
        ref.back());
  double count = 0.0;
  for (int s = 0; s < lay.slots(); s++) count += got[s * K];
  CHECK(count == 2000.0, "every atom in one slot: %g", count);
  const auto dbl = sums_of<DoubleSum>(lay, atoms);
  double dworst = 0.0;
  for (size_t k = 0; k < ref.size(); k++)
    dworst = std::max(dworst, std::fabs(dbl[k] - got[k]) / std::max(1.0, std::fabs(got[k])));
  CHECK(dworst < 1e-12, "sum double against sum exact: worst relative %.3g", dworst);
}

static void test_order_independence()
{
  const StripLayout lay = layout(6, 4, 3, 3);
  auto atoms = gas(5000, 11);
  const auto a = sums_of(lay, atoms);
  std::reverse(atoms.begin(), atoms.end());
  std::rotate(atoms.begin(), atoms.begin() + 1234, atoms.end());
  const auto b = sums_of(lay, atoms);
  CHECK(a == b, "the same atoms in another order give the same sums bit for bit");
}

static void test_quantized_sums()
{
  const StripLayout lay = layout(6, 4, 3, 3);
  auto atoms = gas(5000, 13);
  const auto exact = sums_of(lay, atoms);
  const auto a = quantized_of(lay, atoms);
  double worst = 0.0;
  for (size_t k = 0; k < exact.size(); k++)
    worst = std::max(worst, std::fabs(a[k] - exact[k]) / std::max(1.0, std::fabs(exact[k])));
  CHECK(worst < 1e-14, "quantized against exact sums: worst relative %.3g", worst);
  std::reverse(atoms.begin(), atoms.end());
  std::rotate(atoms.begin(), atoms.begin() + 777, atoms.end());
  CHECK(quantized_of(lay, atoms) == a, "quantized sums: another order, the same bits");
  // two "ranks" (halves) summed through the limbs: the sums of the whole, bit for bit
  const __int128 big = (static_cast<__int128>(1) << 100) + 12345, neg = -big / 3 - 7;
  int64_t la[4], lb[4], lc[4];
  GranFluct::split_limbs(big, la);
  GranFluct::split_limbs(neg, lb);
  for (int j = 0; j < 4; j++) lc[j] = la[j] + lb[j];
  CHECK(GranFluct::join_limbs(la) == big && GranFluct::join_limbs(lb) == neg,
        "limbs: split and joined back");
  CHECK(GranFluct::join_limbs(lc) == big + neg, "limbs: the limbs of a sum are summed limbs");
}

static void test_outside_skipped()
{
  const auto atoms = gas(1000, 3);
  const auto with = sums_of(layout(3, 0, 0, 0, true), atoms);
  const auto without = sums_of(layout(3, 0, 0, 0, false), atoms);
  const int K = 6;
  bool same_inside = std::equal(with.begin() + K, with.begin() + 4 * K, without.begin() + K);
  bool empty_outside = std::all_of(without.begin(), without.begin() + K,
                                   [](double v) { return v == 0.0; })
      && std::all_of(without.begin() + 4 * K, without.end(), [](double v) { return v == 0.0; });
  CHECK(same_inside && empty_outside, "outside no: the strips unchanged, slots 0 and S+1 zero");
  CHECK(with[0] > 0 && with[4 * K] > 0, "the gas has atoms on both sides (the test's premise)");
}

int main(int argc, char **argv)
{
  MPI_Init(&argc, &argv);    // QuantizedStripSums::begin reduces its bound (MPI_COMM_SELF)
  test_slots();
  test_against_direct_sums();
  test_order_independence();
  test_quantized_sums();
  test_outside_skipped();
  std::printf("strip sums: %d checks, %d failures\n", checks, failures);
  MPI_Finalize();
  return failures ? 1 : 0;
}
