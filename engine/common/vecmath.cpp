// Vectorizable pow and tanh (vecmath.hpp). log is fdlibm's (Sun Microsystems, 1993:
// e_log.c); exp and expm1 are Taylor polynomials after Cody–Waite reduction. Argument
// reduction is done by integer arithmetic on the bits so that every operation has a
// packed form in SSE2: no branch, no lookup table, no int64 ↔ double conversion.
// Elements outside pow's fast path are redone by libm.
//
// This file is built with -ffp-contract=off (CMakeLists.txt): an FMA in one instruction
// set and not in the other would change the bits between machines.
#include "taxidyn/common/vecmath.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace taxidyn::vm {

namespace {

using u64 = std::uint64_t;

constexpr double kShifter = 0x1.8p52;                  // adding it rounds to an integer
constexpr u64 kShifterBits = 0x4338000000000000ULL;    // its bits; + k is 0x1.8p52 + k

// log(x) for positive normal x: x = 2^k·z, z ∈ [√½, √2), log x = k·ln 2 + log z with
// log z = log(1 + f) by fdlibm's series in s = f/(2 + f). Error < 1 ulp.
inline double logPositive(double x) {
  constexpr u64 kSqrtHalf = 0x3fe6a09e667f3bcdULL;  // the bits of √½
  constexpr double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
  constexpr double Lg1 = 6.666666666666735130e-01, Lg2 = 3.999999999940941908e-01,
                   Lg3 = 2.857142874366239149e-01, Lg4 = 2.222219843214978396e-01,
                   Lg5 = 1.818357216161805012e-01, Lg6 = 1.531383769920937332e-01,
                   Lg7 = 1.479819860511658591e-01;
  const u64 ix = std::bit_cast<u64>(x);
  const u64 tmp = ix - kSqrtHalf;                       // its exponent field is k (mod 2^12)
  const u64 kb = (tmp + 0x4000000000000000ULL) >> 52;   // k + 1024, without a signed shift
  const double z = std::bit_cast<double>(ix - (tmp & 0xfff0000000000000ULL));
  const double k = std::bit_cast<double>(kb + kShifterBits) - kShifter - 1024.0;
  const double f = z - 1.0;
  const double s = f / (2.0 + f);
  const double zz = s * s, w = zz * zz;
  const double t1 = w * (Lg2 + w * (Lg4 + w * Lg6));
  const double t2 = zz * (Lg1 + w * (Lg3 + w * (Lg5 + w * Lg7)));
  const double R = t2 + t1;
  const double hfsq = 0.5 * f * f;
  return k * ln2_hi - ((hfsq - (s * (hfsq + R) + k * ln2_lo)) - f);
}

// 1/k!, k = 0 … 17: the Taylor coefficients of exp.
constexpr double kInvFact[18] = {1.0,
                                 1.0,
                                 0.5,
                                 0.16666666666666666,
                                 0.041666666666666664,
                                 0.008333333333333333,
                                 0.001388888888888889,
                                 0.0001984126984126984,
                                 2.48015873015873e-05,
                                 2.7557319223985893e-06,
                                 2.755731922398589e-07,
                                 2.505210838544172e-08,
                                 2.08767569878681e-09,
                                 1.6059043836821613e-10,
                                 1.1470745597729725e-11,
                                 7.647163731819816e-13,
                                 4.779477332387385e-14,
                                 2.8114572543455206e-15};

// exp(v) = 2^k·(1 + q) for |v| ≤ 708: v = k·ln 2 + r, |r| ≤ ½ln 2 (Cody–Waite, ln 2 in
// two parts), q = expm1 r by its Taylor polynomial of degree 13 (truncation < 0.05 ulp)
// in Estrin's scheme (depth 4, where Horner's is 12: this is on the time history's
// critical path). Returns q; scale = 2^k.
inline double expReduced(double v, double& scale) {
  constexpr double inv_ln2 = 1.44269504088896338700e+00;
  constexpr double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
  const double* c = kInvFact;
  const double t = v * inv_ln2 + kShifter;  // 0x1.8p52 + k, k = round(v / ln 2)
  const double k = t - kShifter;
  const double r = (v - k * ln2_hi) - k * ln2_lo;  // k·ln2_hi exact: 11 trailing zero bits
  const double r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  const double a1 = c[2] + c[3] * r, a2 = c[4] + c[5] * r, a3 = c[6] + c[7] * r,
               a4 = c[8] + c[9] * r, a5 = c[10] + c[11] * r, a6 = c[12] + c[13] * r;
  const double p = ((a1 + r2 * a2) + r4 * (a3 + r2 * a4)) + r8 * (a5 + r2 * a6);
  scale = std::bit_cast<double>((std::bit_cast<u64>(t) - kShifterBits + 1023) << 52);
  return r + r2 * p;
}

// exp(v) for |v| ≤ 708.
inline double expModerate(double v) {
  double scale;
  const double q = expReduced(v, scale);
  return (1.0 + q) * scale;
}

// expm1(u) = (2^k − 1) + 2^k·q for 0 ≤ u ≤ 40 (2^k − 1 exact): no cancellation, so
// accurate relative to the result near 0 too.
inline double expm1NonNegative(double u) {
  double scale;
  const double q = expReduced(u, scale);
  return (scale - 1.0) + scale * q;
}

// The fast path of pow: elements it does not cover are left NaN (a value it never gives
// otherwise) for pow() to redo. Built for AVX2 and for the baseline, chosen at load time.
#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("avx2", "default")))
#endif
void powFast(const double* x, const double* y, double* out, int n) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < n; ++i) {
    const double xi = x[i], yi = y[i];
    const bool normal = (xi >= 0x1p-1022) & (xi <= 0x1.fffffffffffffp1023);  // not NaN
    const double v = yi * logPositive(normal ? xi : 1.0);
    const bool ok = normal & (std::abs(v) <= 700.0);  // false for non-finite y too
    const double r = expModerate(ok ? v : 0.0);
    out[i] = ok ? r : kNaN;
  }
}

// tanh|x| = e/(e + 2) with e = expm1(2|x|); the sign put back. NaN passes through.
#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("avx2", "default")))
#endif
void tanhFast(const double* x, double* out, int n) {
  for (int i = 0; i < n; ++i) {
    const double xi = x[i];
    const u64 ix = std::bit_cast<u64>(xi);
    const u64 sign = ix & 0x8000000000000000ULL;
    const double a = std::bit_cast<double>(ix ^ sign);
    const bool nan = !(a == a);
    const double u = nan ? 0.0 : 2.0 * a;
    const double e = expm1NonNegative(u < 40.0 ? u : 40.0);  // tanh 20 rounds to 1
    const double th = std::bit_cast<double>(std::bit_cast<u64>(e / (e + 2.0)) | sign);
    out[i] = nan ? xi : th;
  }
}

// sin r and cos r for |r| ≤ π/4 (a little more is harmless): fdlibm's kernels
// (k_sin.c, k_cos.c) without the reduction's tail, error < 1 ulp.
inline void sinCosReduced(double r, double& s, double& c) {
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                   S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                   S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                   C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                   C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  const double z = r * r;
  const double sr = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  s = r + (z * r) * (S1 + z * sr);
  const double cr = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  const double hz = 0.5 * z, w = 1.0 - hz;
  c = w + (((1.0 - w) - hz) + z * cr);
}

// The fast path of expCosSin: elements it does not cover are left NaN for expCosSin()
// to redo with libm.
#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("avx2", "default")))
#endif
void expCosSinFast(const double* a, const double* b, double* c, double* s, int n) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  // π/2 in three parts of 33 bits (fdlibm's pio2_1, pio2_2, and the tail pio2_2t):
  // n·pio2_1 and n·pio2_2 are exact for |n| < 2^20, so b − n·π/2 is within ~1 ulp of
  // its magnitude (≤ π/4) in absolute terms for |b| ≤ 2^19.
  constexpr double invpio2 = 6.36619772367581382433e-01, pio2_1 = 1.57079632673412561417e+00,
                   pio2_2 = 6.07710050630396597660e-11, pio2_2t = 2.02226624879595063154e-21;
  for (int i = 0; i < n; ++i) {
    const double ai = a[i], bi = b[i], aa = std::abs(ai), ab = std::abs(bi);
    const bool ok = (aa <= 708.0) & (ab <= 0x1p19);  // false for NaN
    const double av = ok ? ai : 0.0, bv = ok ? bi : 0.0;
    const double t = bv * invpio2 + kShifter;  // 0x1.8p52 + k, k = round(b·2/π)
    const double k = t - kShifter;
    const double r = ((bv - k * pio2_1) - k * pio2_2) - k * pio2_2t;
    const u64 q = std::bit_cast<u64>(t) - kShifterBits;  // k mod 2^64: its low bits are k's
    double sr, cr;
    sinCosReduced(r, sr, cr);
    // Quadrant k mod 4: sin b = (sin r, cos r, −sin r, −cos r), cos b = (cos r, −sin r,
    // −cos r, sin r).
    const bool swap = (q & 1) != 0;
    const double sv = swap ? cr : sr, cv = swap ? sr : cr;
    const u64 ss = (q & 2) << 62, cs = ((q + 1) & 2) << 62;
    const double e = expModerate(av);
    const double sb = std::bit_cast<double>(std::bit_cast<u64>(sv) ^ ss);
    const double cb = std::bit_cast<double>(std::bit_cast<u64>(cv) ^ cs);
    c[i] = ok ? e * cb : kNaN;
    s[i] = ok ? e * sb : kNaN;
  }
}

}  // namespace

void expCosSin(const double* a, const double* b, double* c, double* s, int n) {
  expCosSinFast(a, b, c, s, n);
  for (int i = 0; i < n; ++i) {
    if (std::isnan(c[i])) {
      const double e = std::exp(a[i]);
      c[i] = e * std::cos(b[i]);
      s[i] = e * std::sin(b[i]);
    }
  }
}

void pow(const double* x, const double* y, double* out, int n) {
  powFast(x, y, out, n);
  for (int i = 0; i < n; ++i) {
    if (std::isnan(out[i])) out[i] = std::pow(x[i], y[i]);
  }
}

void tanh(const double* x, double* out, int n) { tanhFast(x, out, n); }

}  // namespace taxidyn::vm
