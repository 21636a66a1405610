// granfluct_format.h: to_chars_shortest writes exactly what std::to_chars writes
#include "granfluct_format.h"
#include "granfluct_random.h"

#include <cstdio>
#include <cstring>
#include <vector>

static int failures = 0;

static void check(double x)
{
  char a[64], b[64];
  char *ea = std::to_chars(a, a + sizeof(a), x).ptr;
  char *eb = GranFluct::to_chars_shortest(b, b + sizeof(b), x);
  if (ea - a != eb - b || std::memcmp(a, b, ea - a) != 0) {
    if (++failures <= 10)
      std::printf("FAIL %.17g: to_chars '%.*s', to_chars_shortest '%.*s'\n", x, (int) (ea - a), a,
                  (int) (eb - b), b);
  }
}

int main()
{
  long long count = 0;
  // every integer up to 2e6, and d-digit mantissas times powers of 10 (trailing zeros:
  // the fixed/scientific boundary), both signs
  for (long long n = 0; n <= 2000000; n++, count += 2) {
    check((double) n);
    check(-(double) n);
  }
  for (long long m = 1; m < 100000; m = m * 3 + 1)
    for (double p = 1; p < 1e16; p *= 10, count += 2) {
      check((double) m * p);
      check(-(double) m * p);
    }
  // random doubles, random integers of every size, the edges
  GranFluct::Xoshiro256pp rng(7);
  for (int i = 0; i < 1000000; i++, count += 3) {
    check(rng.normal() * std::ldexp(1.0, (int) (rng.next() % 120) - 60));
    check(std::trunc(rng.uniform() * std::ldexp(1.0, (int) (rng.next() % 55))));
    check((double) (long long) (rng.next() % 1000000000000000ULL));
  }
  for (double x : {-0.0, 0.0, 1e15, 1e15 - 1, 999999999999999.0, 1e14, 1e16, 0.5, 1e-300})
    check(x), count++;
  std::printf("%s: %lld values, %d differ\n", failures ? "FAIL" : "ok", count, failures);
  return failures ? 1 : 0;
}
