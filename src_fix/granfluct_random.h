/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin: random numbers.

   The LAMMPS wheel does not ship random_mars.h, and the styles here need
   (a) a fast sequential generator for the DSMC engine (one rank), and
   (b) a counter-based generator keyed on (seed, atom tag, step) so that the
       MD thermostat gives the same noise whatever the number of MPI ranks.

   - Xoshiro256pp: xoshiro256++ (Blackman & Vigna 2019), seeded by
     SplitMix64.  State is four 64-bit words (saved in restart files).
   - counter_hash(): SplitMix64 finaliser applied to a keyed counter,
     a stateless 64-bit hash (Steele, Lea & Flood 2014).
   - Ziggurat normal (128 layers) and exponential (256 layers) deviates
     (Marsaglia & Tsang, J. Stat. Softw. 5(8), 2000), driven by 64-bit
     words so that the layer index and the abscissa use disjoint bits.
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_RANDOM_H
#define GRANFLUCT_RANDOM_H

#include <cmath>
#include <cstdint>
#include <cstring>

namespace GranFluct {

// SplitMix64 finaliser: a bijective avalanche mix of a 64-bit word
inline uint64_t mix64(uint64_t z)
{
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// stateless hash of (key, a, b): independent 64-bit words for distinct (a, b)
inline uint64_t counter_hash(uint64_t key, uint64_t a, uint64_t b)
{
  return mix64(mix64(key ^ mix64(a + 0x9e3779b97f4a7c15ULL)) + b * 0xd1b54a32d192ed03ULL);
}

// uniform double in [0,1) from the top 53 bits of a word
inline double to_unit(uint64_t r) { return (r >> 11) * 0x1.0p-53; }
// uniform double in [0,1) from a 32-bit half
inline double to_unit32(uint32_t r) { return r * 0x1.0p-32; }

struct ZigguratTables {
  uint32_t kn[128];
  double wn[128], fn[128];
  uint32_t ke[256];
  double we[256], fe[256];
  ZigguratTables()
  {
    // normal, 128 layers (Marsaglia & Tsang 2000, zigset)
    const double m1 = 2147483648.0;
    double dn = 3.442619855899, tn = dn;
    const double vn = 9.91256303526217e-3;
    double q = vn / std::exp(-0.5 * dn * dn);
    kn[0] = (uint32_t) ((dn / q) * m1);
    kn[1] = 0;
    wn[0] = q / m1;
    wn[127] = dn / m1;
    fn[0] = 1.0;
    fn[127] = std::exp(-0.5 * dn * dn);
    for (int i = 126; i >= 1; i--) {
      dn = std::sqrt(-2.0 * std::log(vn / dn + std::exp(-0.5 * dn * dn)));
      kn[i + 1] = (uint32_t) ((dn / tn) * m1);
      tn = dn;
      fn[i] = std::exp(-0.5 * dn * dn);
      wn[i] = dn / m1;
    }
    // exponential, 256 layers
    const double m2 = 4294967296.0;
    double de = 7.697117470131487, te = de;
    const double ve = 3.949659822581572e-3;
    q = ve / std::exp(-de);
    ke[0] = (uint32_t) ((de / q) * m2);
    ke[1] = 0;
    we[0] = q / m2;
    we[255] = de / m2;
    fe[0] = 1.0;
    fe[255] = std::exp(-de);
    for (int i = 254; i >= 1; i--) {
      de = -std::log(ve / de + std::exp(-de));
      ke[i + 1] = (uint32_t) ((de / te) * m2);
      te = de;
      fe[i] = std::exp(-de);
      we[i] = de / m2;
    }
  }
};

inline const ZigguratTables &ziggurat_tables()
{
  static const ZigguratTables tables;
  return tables;
}

class Xoshiro256pp {
 public:
  uint64_t s[4];

  explicit Xoshiro256pp(uint64_t seed = 1) : zig(&ziggurat_tables()) { reseed(seed); }

  void reseed(uint64_t seed)
  {
    uint64_t x = seed;
    for (auto &w : s) {
      x += 0x9e3779b97f4a7c15ULL;
      w = mix64(x);
    }
  }

  inline uint64_t next()
  {
    const uint64_t result = rotl(s[0] + s[3], 23) + s[0];
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
  }

  // uniform in [0,1)
  inline double uniform() { return to_unit(next()); }
  // uniform in (0,1]
  inline double uniform_pos() { return 1.0 - to_unit(next()); }

  // standard normal deviate
  inline double normal()
  {
    const uint64_t u = next();
    const int iz = (int) (u & 127);
    const int32_t hz = (int32_t) (uint32_t) (u >> 32);
    const uint32_t ahz = hz < 0 ? (uint32_t) (-(int64_t) hz) : (uint32_t) hz;
    if (ahz < zig->kn[iz]) return hz * zig->wn[iz];
    return normal_fix(hz, iz);
  }

  // exponential deviate of unit mean
  inline double exponential()
  {
    const uint64_t u = next();
    const int iz = (int) (u & 255);
    const uint32_t jz = (uint32_t) (u >> 32);
    if (jz < zig->ke[iz]) return jz * zig->we[iz];
    return exponential_fix(jz, iz);
  }

 private:
  const ZigguratTables *zig;

  static inline uint64_t rotl(const uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

  double normal_fix(int32_t hz, int iz)
  {
    const double r = 3.442619855899;
    for (;;) {
      double x = hz * zig->wn[iz];
      if (iz == 0) {    // base strip: sample the tail beyond r
        double y;
        do {
          x = -std::log(uniform_pos()) / r;
          y = -std::log(uniform_pos());
        } while (y + y < x * x);
        return (hz > 0) ? r + x : -r - x;
      }
      if (zig->fn[iz] + uniform() * (zig->fn[iz - 1] - zig->fn[iz]) < std::exp(-0.5 * x * x))
        return x;
      const uint64_t u = next();
      iz = (int) (u & 127);
      hz = (int32_t) (uint32_t) (u >> 32);
      const uint32_t ahz = hz < 0 ? (uint32_t) (-(int64_t) hz) : (uint32_t) hz;
      if (ahz < zig->kn[iz]) return hz * zig->wn[iz];
    }
  }

  double exponential_fix(uint32_t jz, int iz)
  {
    for (;;) {
      if (iz == 0) return 7.697117470131487 - std::log(uniform_pos());
      const double x = jz * zig->we[iz];
      if (zig->fe[iz] + uniform() * (zig->fe[iz - 1] - zig->fe[iz]) < std::exp(-x)) return x;
      const uint64_t u = next();
      iz = (int) (u & 255);
      jz = (uint32_t) (u >> 32);
      if (jz < zig->ke[iz]) return jz * zig->we[iz];
    }
  }
};

}    // namespace GranFluct

#endif
