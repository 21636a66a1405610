// The checks of the C++ tests of granfluct's engine parts (tests/cpp/test_*_parts.cpp): each
// prints one line (what, the value, the expectation, ok or FAIL) and counts its failures; a
// test's main returns failures ? 1 : 0.
#ifndef GRANFLUCT_TEST_CHECKS_H
#define GRANFLUCT_TEST_CHECKS_H

#include <cmath>
#include <cstdio>

static int failures = 0;

// |got - want| <= tol
static inline void check_close(const char *what, double got, double want, double tol)
{
  const bool ok = std::fabs(got - want) <= tol;
  std::printf("%-58s %14.8g  expected %14.8g +- %.2e  %s\n", what, got, want, tol,
              ok ? "ok" : "FAIL");
  if (!ok) ++failures;
}

// a statistical estimate within 5 standard errors
static inline void check_stat(const char *what, double got, double want, double err)
{
  check_close(what, got, want, 5.0 * err);
}

static inline void check_true(const char *what, bool ok)
{
  std::printf("%-58s %s\n", what, ok ? "ok" : "FAIL");
  if (!ok) ++failures;
}

#endif
