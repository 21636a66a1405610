/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: the text of a double in a time series.

   to_chars_shortest(p, end, x) writes what std::to_chars(p, end, x) writes
   (the shortest characters that read back as x: fixed, or scientific when
   that is shorter, a tie going to fixed) and returns the end pointer.  The
   counts of a series (collisions, candidates: integers held in doubles) take
   a path through the integer conversion, ~10x cheaper than the shortest
   double conversion (~400 instructions): an integer n of k digits, d of
   them before its trailing zeros, is written fixed (k characters) unless
   the scientific form D[.D...]e+XX (d + 1 or 1 digits and point, then e+
   and two or three exponent digits) is shorter, where it takes the double
   path.  Checked against std::to_chars by tests/cpp/test_format.cpp.
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_FORMAT_H
#define GRANFLUCT_FORMAT_H

#include <charconv>
#include <cmath>

namespace GranFluct {

inline char *to_chars_shortest(char *p, char *end, double x)
{
  // integers below 1e15 (exact in a double), not -0 (written "-0")
  if (std::fabs(x) < 1e15 && x == std::trunc(x) && !(x == 0.0 && std::signbit(x))) {
    const long long n = (long long) x;
    char *q = std::to_chars(p, end, n).ptr;
    const int k = (int) (q - p) - (n < 0 ? 1 : 0);    // digits
    int zeros = 0;
    while (zeros < k - 1 && q[-1 - zeros] == '0') ++zeros;
    const int d = k - zeros;    // significant digits
    const int scientific = (d > 1 ? d + 1 : 1) + 2 + (k - 1 >= 100 ? 3 : 2);
    if (k <= scientific) return q;
  }
  return std::to_chars(p, end, x).ptr;
}

}    // namespace GranFluct

#endif
