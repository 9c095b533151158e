// writeShortest (shortest.hpp): the bytes of libstdc++ 12's std::to_chars(p, p + 32, v).
//
// The digits are found by Schubfach: Raffaello Giulietti, "The Schubfach way to render
// doubles" (2020, revised 2022), the algorithm of Java's DoubleToDecimal; this is our
// own code. For v = c·2^q with rounding interval [vl, vr] (open when c is odd),
// k = floor(log10 of the interval's width) puts at most one multiple of 10^(k+1) in the
// interval and at least one of 10^k; so the multiple of 10^(k+1), if there is one, is
// the shortest decimal, and otherwise the nearer of s·10^k and (s+1)·10^k that is
// inside, s = floor(v / 10^k), ties to even. That is the shortest-then-closest decimal
// that Ryu (libstdc++'s choice) finds too. 4v/10^k and the ends of the interval are
// computed as their integer part and whether they have a fraction ("round to odd"),
// from a 128-bit power of ten: see tools/gen-pow10-table for the table and for the
// check, over every exponent, that this is exact. In the common case (toDecimal) the
// look for the shorter decimal is R. Jeon's, from Dragonbox (2020), and needs one end.
//
// The text follows libstdc++'s __floating_to_chars_shortest: %f when the decimal
// exponent E of the digit string D (v ≈ D·10^E, D without trailing zeros, n digits) is
// in [-(n + 3), 5] ([-(n + 2), 4] when n = 1), %e otherwise (at least two exponent
// digits); in %f an integral value is printed exactly, every digit of it (2^70 is
// "1180591620717411303424", not "1180591620717411300000"). The digits are made 16 at a
// time (in SSE2 registers, or eight at a time in a 64-bit word without SSE2) and stored
// whole, 17 of them whatever n is: the bytes after the text, up to p + 24, are scratch.
// Speed here is mostly latency: a number's text depends on a chain of multiplications,
// so the code keeps that chain short and free of branches that data could mispredict.
#include "taxidyn/common/shortest.hpp"

#include <bit>
#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace taxidyn {

namespace {

using u64 = std::uint64_t;
using u32 = std::uint32_t;
using u16 = std::uint16_t;
__extension__ typedef unsigned __int128 u128;

static_assert(std::endian::native == std::endian::little, "digit words are stored little-endian");

// ceil(10^e · 2^(127 − floor(e·log2 10))) for e = kMinE ... kMaxE: 10^e's significand,
// 2^127 <= g < 2^128, rounded up.
struct Pow10 {
  u64 hi, lo;
};
constexpr int kMinE = -292;  // 10^-k for k = floor(q·log10 2), q = 971 (DBL_MAX)
constexpr int kMaxE = 324;   // q = −1074 (subnormals)
constexpr Pow10 kPow10[] = {
#include "pow10_table.inc"
};
static_assert(sizeof kPow10 / sizeof kPow10[0] == kMaxE - kMinE + 1);

// Exact over the exponents used here (checked by tools/gen-pow10-table). C++20 defines
// >> of a negative int as floor division by 2^n.
constexpr int floorLog10Pow2(int q) { return (q * 315653) >> 20; }
constexpr int floorLog10ThreeQuartersPow2(int q) { return (q * 315653 - 131237) >> 20; }
constexpr int floorLog2Pow10(int e) { return (e * 1741647) >> 19; }

constexpr u64 kPowers10[] = {
    1ULL, 10ULL, 100ULL, 1000ULL, 10000ULL, 100000ULL, 1000000ULL, 10000000ULL,
    100000000ULL, 1000000000ULL, 10000000000ULL, 100000000000ULL, 1000000000000ULL,
    10000000000000ULL, 100000000000000ULL, 1000000000000000ULL, 10000000000000000ULL,
    100000000000000000ULL, 1000000000000000000ULL, 10000000000000000000ULL};
constexpr u64 k1e8 = 100000000ULL;
constexpr u64 k1e16 = 10000000000000000ULL;

// The number of decimal digits of x >= 1.
inline int decimalLength(u64 x) {
  const int t = (std::bit_width(x) * 1233) >> 12;  // floor or floor − 1 of log10 x
  return t + (x >= kPowers10[t]);
}

struct Decimal {
  u64 digits;  // no trailing zeros, at most 17 digits
  int exp;     // v ≈ digits · 10^exp
  int length;  // of digits
  int whole;   // length + exp: the digits before the point in %f (<= 0 below 1)
};

// floor(y) | (y is not an integer) for y = X·2^q·10^-k from the 192-bit product
// (X << s)·g = top·2^128 + mid·2^64 + low, s = q + floorLog2Pow10(-k) + 1: then
// y = (X << s)·g_exact / 2^128, and the table's g exceeds g_exact by less than 1, so the
// product is y·2^128 + d with 0 <= d < X << s < 2^59. A nonzero fraction of y is at
// least 2^-67 and at most 1 − 2^-69 (the generator checks), so y is an integer iff
// mid·2^64 + low is below 2^61, and top is floor(y).
inline u64 roundToOdd(u128 topMid, u64 low) {
  const u64 fraction = static_cast<u64>(topMid) | (low >> 61);
  return static_cast<u64>(topMid >> 64) | (fraction != 0);
}

// d·10^e with its trailing zeros removed: at most 15 of them (d < 10^16); `whole` is
// n + e unless d ends in zeros (then it is worked out again).
inline Decimal withoutTrailingZeros(u64 d, int e, int whole) {
  int n = whole - e;
  if (d % 10 == 0) [[unlikely]] {
    n = 15 + (d >= kPowers10[15]) + (d >= kPowers10[16]);
    if (d % 100000000 == 0) d /= 100000000, e += 8, n -= 8;
    if (d % 10000 == 0) d /= 10000, e += 4, n -= 4;
    if (d % 100 == 0) d /= 100, e += 2, n -= 2;
    if (d % 10 == 0) d /= 10, e += 1, n -= 1;
    whole = n + e;
  }
  return {d, e, n, whole};
}

// 4v / 10^k = 4c·2^q·10^-k as the product (c << (s + 2))·g, and 2·2^s·g (half the
// interval's width), both in three words: top (the integer part), mid, low. One
// multiplication; the width is a shift of the table entry.
struct Scaled {
  u128 vHigh;  // top, mid
  u64 vLow;
  u128 upHigh;
  u64 upLow;
};
inline Scaled scaled(u64 c, int s, const Pow10& g) {
  const u64 x = c << (s + 2);
  const u128 lo = static_cast<u128>(g.lo) * x;
  const int up = s + 1;  // 2 ... 5
  return {static_cast<u128>(g.hi) * x + static_cast<u64>(lo >> 64), static_cast<u64>(lo),
          (static_cast<u128>(g.hi >> (64 - up)) << 64) | (g.hi << up) | (g.lo >> (64 - up)),
          g.lo << up};
}

// Schubfach for v = c·2^q > 0, every case. Asymmetric: c = 2^52 above the smallest
// exponent, where the interval below v is half as wide as above. (length and whole are
// right for normal v only; writeUncommon works them out for subnormals.)
template <bool kAsymmetric>
[[gnu::noinline]] Decimal toDecimalExact(u64 c, int q) {
  const int k = kAsymmetric ? floorLog10ThreeQuartersPow2(q) : floorLog10Pow2(q);
  const Pow10& g = kPow10[-k - kMinE];
  const int s = q + floorLog2Pow10(-k) + 1;  // 1 ... 4

  // The ends of the interval (4c ± 2)·2^q (4c − 1 below when asymmetric): 4v ± 2·2^s·g
  // (2^s·g below).
  const Scaled p = scaled(c, s, g);
  const u128 vHigh = p.vHigh, upHigh = p.upHigh;
  const u64 vLow = p.vLow, upLow = p.upLow;
  u64 downLow = upLow;
  u128 downHigh = upHigh;
  if constexpr (kAsymmetric) {
    downLow = g.lo << s;
    downHigh = (static_cast<u128>(g.hi >> (64 - s)) << 64) | (g.hi << s) | (g.lo >> (64 - s));
  }
  const u64 rLow = vLow + upLow;
  const u128 rHigh = vHigh + upHigh + (rLow < vLow);
  const u64 lLow = vLow - downLow;
  const u128 lHigh = vHigh - downHigh - (vLow < downLow);

  const u64 vb = roundToOdd(vHigh, vLow);  // 4v / 10^k, rounded to odd
  const u64 open = c & 1;                  // the interval is open when c is odd
  // 4u >= lower iff u·10^k is at or above vl (above when open); 4u <= upper likewise.
  const u64 lower = roundToOdd(lHigh, lLow) + open;
  const u64 upper = roundToOdd(rHigh, rLow) - open;
  const u64 sd = vb >> 2;

  // At most one multiple of 10^(k+1) in the interval: sp·10^(k+1) or (sp + 1)·10^(k+1)
  // (sp = 0 when sd < 10, for the smallest subnormals: 0 is never inside). Otherwise sd
  // or sd + 1 at 10^k, the one inside or, both inside, the nearer, ties to even. Both
  // are computed and one is selected with masks, not branches: which one varies from
  // number to number (about half of random doubles need only 16 digits).
  const u64 sp = sd / 10;
  const u64 spHighIn = 40 * sp + 40 <= upper;
  const u64 shorter = (lower <= 40 * sp) ^ spHighIn;
  const u64 lowIn = lower <= 4 * sd;
  const u64 highIn = 4 * sd + 4 <= upper;
  // vb vs the midpoint 4·sd + 2 by vb mod 8: above it (3, 7), or on it with sd odd (6).
  const u64 nearerUp = (0xC8U >> (vb & 7)) & 1;
  const u64 roundUp = highIn & ((lowIn ^ 1) | nearerUp);  // lowIn or highIn, or both
  const u64 longer = sd + roundUp;
  const u64 d = longer ^ ((longer ^ (sp + spHighIn)) & (0 - shorter));
  // For normal v, 4.5·10^15 <= sd < 10^17, and the digits before the point do not
  // depend on which candidate is taken, except when sp + 1 = 10^15 (then d ends in zeros
  // and they are worked out again).
  return withoutTrailingZeros(d, k + static_cast<int>(shorter), k + 16 + (sd >= kPowers10[16]));
}

// The common case: v normal, c > 2^52 (the interval symmetric). Then the nearer of
// sd·10^k and (sd + 1)·10^k is always strictly inside the interval: the half-width,
// 2^(q−1), is at least 10^k / 2 and equal only for q = k = 0, where v is an integer and
// its own nearest. So only the shorter candidate needs the ends, and it is looked for as
// in R. Jeon's Dragonbox (2020): the one multiple of 10^(k+1) that can be inside is the
// largest at or below vr, 40m in units of 10^k / 4, inside iff vr − 40m <= W, the
// interval's width (W in [4, 40)). Their integer parts decide, but when they are equal
// (then toDecimalExact), or when 40m = vr (an open interval excludes it; then too).
// The digits before the point are known early, off the critical path of the caller's
// next store (the text's end).
inline Decimal toDecimal(u64 c, int q) {
  const int k = floorLog10Pow2(q);
  const Pow10& g = kPow10[-k - kMinE];
  const int s = q + floorLog2Pow10(-k) + 1;  // 1 ... 4

  // 4vr = (4c + 2)·2^q: 4v + 2·2^s·g.
  const Scaled p = scaled(c, s, g);
  const u128 vHigh = p.vHigh, upHigh = p.upHigh;
  const u64 vLow = p.vLow, upLow = p.upLow;
  const u64 rLow = vLow + upLow;
  const u128 rHigh = vHigh + upHigh + (rLow < vLow);
  const u64 rTop = static_cast<u64>(rHigh >> 64);  // floor(4vr / 10^k)
  const bool rIsInteger = (static_cast<u64>(rHigh) | (rLow >> 61)) == 0;
  const u64 width = g.hi >> (62 - s);  // floor(W), W = 4·2^q / 10^k (the generator checks)

  const u64 m = rTop / 40;
  const u64 r = rTop - 40 * m;
  if (r == width || (r == 0 && rIsInteger)) [[unlikely]] return toDecimalExact<false>(c, q);
  const u64 shorter = r < width;
  const u64 vb = roundToOdd(vHigh, vLow);  // 4v / 10^k, rounded to odd
  const u64 sd = vb >> 2;
  // The nearer by vb mod 8: above the midpoint 4·sd + 2 (3, 7), or on it with sd odd (6).
  const u64 nearer = sd + ((0xC8U >> (vb & 7)) & 1);
  const u64 d = nearer ^ ((nearer ^ m) & (0 - shorter));
  return withoutTrailingZeros(d, k + static_cast<int>(shorter), k + 16 + (sd >= kPowers10[16]));
}

#if !defined(__SSE2__)
// Digits: x < 10^8 as eight ASCII digits in a word (leading zeros kept), the first in
// the lowest byte (the portable path of storeSixteenDigits below).
inline u64 eightDigits(u64 x) {
  // Two 32-bit lanes of four digits, four 16-bit lanes of two, eight bytes of one:
  // q/100 is (q·10486) >> 20 for q < 10^4 and q/10 is (q·103) >> 10 for q < 100.
  u64 v = (x / 10000) | ((x % 10000) << 32);
  const u64 hundreds = ((v * 10486) >> 20) & 0x0000007F0000007FULL;
  v = hundreds | ((v - hundreds * 100) << 16);
  const u64 tens = ((v * 103) >> 10) & 0x000F000F000F000FULL;
  v = tens | ((v - tens * 10) << 8);
  return v | 0x3030303030303030ULL;
}
#endif

inline void store8(char* d, u64 w) { std::memcpy(d, &w, 8); }
inline void store4(char* d, u32 w) { std::memcpy(d, &w, 4); }

// Stores the 16 digits of hi·10^8 + lo (hi, lo < 10^8) at d; returns the first eight as
// a word.
inline u64 storeSixteenDigits(char* d, u64 hi, u64 lo) {
#if defined(__SSE2__)
  // Both halves at once, eightDigits in 128 bits: x / 10^4 as (x·0xD1B71759) >> 45
  // (exact for x < 2^32), then in 16-bit lanes y / 100 as the high half of y·5243, >> 3
  // (exact for y < 43699), and y / 10 as the high half of y·6554 (exact for y < 16384).
  const __m128i both = _mm_set_epi64x(static_cast<long long>(lo), static_cast<long long>(hi));
  const __m128i q4 = _mm_srli_epi64(_mm_mul_epu32(both, _mm_set1_epi64x(0xD1B71759)), 45);
  const __m128i r4 = _mm_sub_epi32(both, _mm_mul_epu32(q4, _mm_set1_epi64x(10000)));
  const __m128i v4 = _mm_or_si128(q4, _mm_slli_epi64(r4, 32));  // 4-digit groups, 32 bits
  const __m128i q2 = _mm_srli_epi16(_mm_mulhi_epu16(v4, _mm_set1_epi16(5243)), 3);
  const __m128i r2 = _mm_sub_epi16(v4, _mm_mullo_epi16(q2, _mm_set1_epi16(100)));
  const __m128i v2 = _mm_or_si128(q2, _mm_slli_epi32(r2, 16));  // 2-digit groups, 16 bits
  const __m128i q1 = _mm_mulhi_epu16(v2, _mm_set1_epi16(6554));
  const __m128i r1 = _mm_sub_epi16(v2, _mm_mullo_epi16(q1, _mm_set1_epi16(10)));
  const __m128i v1 = _mm_or_si128(q1, _mm_slli_epi16(r1, 8));  // digits, 8 bits
  const __m128i digits = _mm_or_si128(v1, _mm_set1_epi8('0'));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(d), digits);
  return static_cast<u64>(_mm_cvtsi128_si64(digits));
#else
  const u64 first = eightDigits(hi);
  store8(d, first);
  store8(d + 8, eightDigits(lo));
  return first;
#endif
}

inline u64 storeSixteenDigits(char* d, u64 x) { return storeSixteenDigits(d, x / k1e8, x % k1e8); }

// Stores the 17 digits of x < 10^17 at d; returns the first eight as a word. (The three
// divisions are independent: the conversion is on the critical path.)
inline u64 storeSeventeenDigits(char* d, u64 x) {
  const u64 lead = x / k1e16;
  const u64 top9 = x / k1e8;
  const u64 lo = x - top9 * k1e8;
  const u64 hi = top9 - lead * k1e8;
  d[0] = static_cast<char>('0' + lead);
  return ('0' + lead) | (storeSixteenDigits(d + 1, hi, lo) << 8);
}

// %e: "d.ddde+XX" (or "de-XXX" with a single digit). 23 bytes at most (+ the sign's).
inline char* writeScientific(char* p, u64 digits, int n, int sciExp) {
  storeSeventeenDigits(p + 1, digits * kPowers10[17 - n]);
  p[0] = p[1];
  p[1] = '.';
  p += n == 1 ? 1 : n + 1;
  const u32 sign = sciExp < 0 ? '-' : '+';
  const u32 a = static_cast<u32>(sciExp < 0 ? -sciExp : sciExp);  // <= 324
  if (a < 100) {
    store4(p, 'e' | (sign << 8) | ((a / 10 + '0') << 16) | ((a % 10 + '0') << 24));
    return p + 4;
  }
  store4(p, 'e' | (sign << 8) | ((a / 100 + '0') << 16) | ((a / 10 % 10 + '0') << 24));
  p[4] = static_cast<char>('0' + a % 10);
  return p + 5;
}

// %f of an integral v: every digit of its exact value. 22 bytes at most.
inline char* writeIntegral(char* p, const Decimal& dec, int n, u64 c, int q) {
  if (q <= 0) {  // v < 2^53: v is digits · 10^exp exactly, <= 16 digits
    storeSeventeenDigits(p, dec.digits * kPowers10[17 - n]);
    return p + n + dec.exp;
  }
  const u128 x = static_cast<u128>(c) << q;  // < 10^22: exp <= 5, n <= 17
  const u64 hi = static_cast<u64>(x / k1e16);
  const u64 lo = static_cast<u64>(x % k1e16);
  const int m = hi == 0 ? 0 : decimalLength(hi);  // x >= 2^53: lo has 16 digits
  storeSeventeenDigits(p, hi * kPowers10[17 - m]);
  storeSixteenDigits(p + m, lo);
  return p + m + 16;
}

// %f of "ddd.ddd" with more than 8 digits before the point (|v| >= 10^8). 18 bytes.
inline char* writeLargeWithPoint(char* p, u64 digits, int n, int whole) {
  storeSeventeenDigits(p, digits * kPowers10[17 - n]);
  for (int j = n; j > whole; --j) p[j] = p[j - 1];
  p[whole] = '.';
  return p + n + 1;
}

// The first word of "ddd.ddd" or "0.00ddd" by the number of digits before the point,
// whole = −3 ... 8, from the first eight digits (f) and the digits stored at p + digits:
// (f & keepFirst) | prefix | ((f << 8·digits) & keepShifted).
struct Layout {
  u64 keepFirst, prefix, keepShifted;
  int digits, point;
};
constexpr u64 lowBytes(int n) { return n >= 8 ? ~0ULL : (1ULL << (8 * n)) - 1; }
constexpr Layout layoutFor(int whole) {
  constexpr u64 kZeroPoint = 0x3030303030302E30ULL;  // "0.000000"
  if (whole <= 0) {
    const int at = 2 - whole;  // "0." and −whole zeros
    return {0, kZeroPoint & lowBytes(at), ~lowBytes(at), at, 1};
  }
  return {lowBytes(whole), 0, ~lowBytes(whole), 1, whole};
}
constexpr Layout kLayouts[] = {layoutFor(-3), layoutFor(-2), layoutFor(-1), layoutFor(0),
                               layoutFor(1),  layoutFor(2),  layoutFor(3),  layoutFor(4),
                               layoutFor(5),  layoutFor(6),  layoutFor(7),  layoutFor(8)};

// The formats other than writeDecimal's common one. Out of line, so that the common
// path has the registers.
[[gnu::noinline, gnu::cold]] char* writeOther(char* p, u64 digits, int e, int n, u64 c, int q) {
  const Decimal dec{digits, e, n, n + e};
  const int lowest = n == 1 ? -3 : -(n + 3);
  const int highest = n == 1 ? 4 : 5;
  if (e < lowest || e > highest) return writeScientific(p, dec.digits, n, e + n - 1);
  if (e >= 0) return writeIntegral(p, dec, n, c, q);
  return writeLargeWithPoint(p, dec.digits, n, n + e);
}

// The text of v = c·2^q ≈ dec.digits·10^dec.exp, after the sign.
inline char* writeDecimal(char* p, const Decimal& dec, u64 c, int q) {
  // libstdc++'s choice between %f and %e: %f when no longer, so when E is in
  // [-(n + 3), 5] ([-(n + 2), 4] for n = 1). The common case here: "ddd.ddd" or
  // "0.00ddd" for 10^-3 <= |v| < 10^8 (0 < whole <= 8 or, with fewer than 4 zeros after
  // the point, whole <= 0).
  const int e = dec.exp;
  const int n = dec.length;
  const int whole = dec.whole;
  if (e >= 0 || whole > 8 || whole < (n == 1 ? -2 : -3)) [[unlikely]]
    return writeOther(p, dec.digits, e, n, c, q);
  // The same stores whatever the digits' position (no branch to mispredict on
  // magnitudes that vary from number to number): the digits, left-aligned in 17 (zeros
  // after them), where they start in the text; then the first word again: what comes
  // before them (the digits before the point, or "0.00"), then them; then the point.
  const Layout& layout = kLayouts[whole + 3];
  char* const digits = p + layout.digits;
  const u64 first = storeSeventeenDigits(digits, dec.digits * kPowers10[17 - n]);
  store8(p, (first & layout.keepFirst) | layout.prefix |
                ((first << (8 * layout.digits)) & layout.keepShifted));
  p[layout.point] = '.';
  return digits + n;
}

// ±0, subnormals, powers of 2, infinities and NaN.
[[gnu::noinline, gnu::cold]] char* writeUncommon(char* p, u64 fraction, int biased) {
  if (biased == 0x7FF) {
    std::memcpy(p, fraction != 0 ? "nan" : "inf", 3);
    return p + 3;
  }
  if (biased == 0) {
    if (fraction == 0) {
      *p = '0';
      return p + 1;
    }
    Decimal dec = toDecimalExact<false>(fraction, -1074);
    dec.length = decimalLength(dec.digits);  // fewer than 15 digits, possibly
    dec.whole = dec.length + dec.exp;
    return writeDecimal(p, dec, fraction, -1074);
  }
  // c = 2^52; the interval is asymmetric except in the smallest normal binade.
  const u64 c = 1ULL << 52;
  const int q = biased - 1075;
  const Decimal dec = biased == 1 ? toDecimalExact<false>(c, q) : toDecimalExact<true>(c, q);
  return writeDecimal(p, dec, c, q);
}

}  // namespace

char* writeShortest(char* p, double v) noexcept {
  const u64 bits = std::bit_cast<u64>(v);
  const u64 fraction = bits & ((1ULL << 52) - 1);
  const int biased = static_cast<int>((bits >> 52) & 0x7FF);
  *p = '-';
  p += bits >> 63;  // the sign's byte is overwritten when there is no sign
  if (biased - 1U >= 0x7FEU || fraction == 0) [[unlikely]]
    return writeUncommon(p, fraction, biased);
  const u64 c = fraction | (1ULL << 52);
  const int q = biased - 1075;
  const Decimal dec = toDecimal(c, q);
  return writeDecimal(p, dec, c, q);
}

}  // namespace taxidyn
