// Statistical checks of the plugin's random deviates (src_fix/granfluct_random.h).
// Exit status 0 when every moment and the KS distance are within their
// statistical tolerance (5 standard errors for moments, p > 1e-4 for KS).
#include "granfluct_random.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

using GranFluct::Xoshiro256pp;

static int failures = 0;

static void check(const char *what, double got, double want, double err)
{
  const bool ok = std::fabs(got - want) <= 5.0 * err;
  std::printf("%-32s %12.6f  expected %12.6f +- %.2e  %s\n", what, got, want, err, ok ? "ok" : "FAIL");
  if (!ok) ++failures;
}

// Kolmogorov-Smirnov distance of a sorted sample against a CDF, asymptotic p-value
template <class CDF> static void ks(const char *what, std::vector<double> &x, CDF cdf)
{
  std::sort(x.begin(), x.end());
  const double n = (double) x.size();
  double dmax = 0.0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double f = cdf(x[i]);
    dmax = std::max(dmax, std::max(f - i / n, (i + 1) / n - f));
  }
  const double lam = (std::sqrt(n) + 0.12 + 0.11 / std::sqrt(n)) * dmax;
  double p = 0.0;
  for (int k = 1; k < 100; ++k) p += 2.0 * ((k % 2) ? 1.0 : -1.0) * std::exp(-2.0 * k * k * lam * lam);
  p = std::min(1.0, std::max(0.0, p));
  const bool ok = p > 1e-4;
  std::printf("%-32s D=%.3e p=%.3g  %s\n", what, dmax, p, ok ? "ok" : "FAIL");
  if (!ok) ++failures;
}

int main()
{
  Xoshiro256pp rng(12345);
  const int n = 4000000;
  std::vector<double> xs(n), es(n);
  double m1 = 0, m2 = 0, m4 = 0, e1 = 0, e2 = 0, u1 = 0, u2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal(), e = rng.exponential(), u = rng.uniform();
    xs[i] = x;
    es[i] = e;
    m1 += x; m2 += x * x; m4 += x * x * x * x;
    e1 += e; e2 += e * e;
    u1 += u; u2 += u * u;
  }
  m1 /= n; m2 /= n; m4 /= n; e1 /= n; e2 /= n; u1 /= n; u2 /= n;
  check("normal mean", m1, 0.0, 1.0 / std::sqrt(n));
  check("normal <x^2>", m2, 1.0, std::sqrt(2.0 / n));
  check("normal <x^4>", m4, 3.0, std::sqrt(96.0 / n));
  check("exponential mean", e1, 1.0, 1.0 / std::sqrt(n));
  check("exponential <x^2>", e2, 2.0, std::sqrt(20.0 / n));
  check("uniform mean", u1, 0.5, std::sqrt(1.0 / 12.0 / n));
  check("uniform <x^2>", u2, 1.0 / 3.0, std::sqrt((1.0 / 5 - 1.0 / 9) / n));
  // tails: P(|x| > 3.5) and P(e > 8) exercise the ziggurat base strips
  double t_norm = 0, t_exp = 0;
  for (int i = 0; i < n; ++i) { t_norm += std::fabs(xs[i]) > 3.5; t_exp += es[i] > 8.0; }
  const double pn = std::erfc(3.5 / std::sqrt(2.0)), pe = std::exp(-8.0);
  check("normal P(|x|>3.5)", t_norm / n, pn, std::sqrt(pn / n));
  check("exponential P(x>8)", t_exp / n, pe, std::sqrt(pe / n));
  ks("normal KS", xs, [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); });
  ks("exponential KS", es, [](double x) { return 1.0 - std::exp(-x); });
  // counter hash: uniform, and distinct streams uncorrelated
  double c1 = 0, c12 = 0;
  const int nc = 1000000;
  for (int i = 0; i < nc; ++i) {
    const double a = GranFluct::to_unit(GranFluct::counter_hash(7, i, 3));
    const double b = GranFluct::to_unit(GranFluct::counter_hash(7, i, 4));
    c1 += a; c12 += (a - 0.5) * (b - 0.5);
  }
  check("counter_hash mean", c1 / nc, 0.5, std::sqrt(1.0 / 12.0 / nc));
  check("counter_hash lag correlation", c12 / nc, 0.0, 1.0 / 12.0 / std::sqrt(nc));
  std::printf("%d failure(s)\n", failures);
  return failures ? 1 : 0;
}
