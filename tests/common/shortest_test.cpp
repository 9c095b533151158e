// writeShortest against the function it replaces, libstdc++'s std::to_chars(p, p + 32, v):
// byte for byte on random bit patterns, on random values like the load histories', on the
// edges of every branch (exponent ends, digit counts, the %f/%e switch-over, integers
// printed exactly), and reading back as the same bits. Every comparison also checks
// that nothing is written from 24 bytes past p on (the text and its scratch fit in 24).
#include "taxidyn/common/shortest.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <system_error>
#include <vector>

namespace taxidyn {
namespace {

constexpr int kLimit = 24;      // bytes writeShortest may write
constexpr int kGuard = 48;      // bytes of buffer, the rest are checked untouched
constexpr char kUntouched = '\x7f';

std::string describe(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a (bits 0x%016llx)", v,
                static_cast<unsigned long long>(std::bit_cast<std::uint64_t>(v)));
  return buf;
}

// Compares and counts; keeps the first few differences to print.
class Comparison {
 public:
  void check(double v) {
    ++compared_;
    char expected[32];
    const auto want = std::to_chars(expected, expected + sizeof expected, v);
    if (want.ec != std::errc{}) {
      fail(v, "std::to_chars failed");
      return;
    }
    char got[kGuard];
    std::memset(got, kUntouched, sizeof got);
    char* end = writeShortest(got, v);
    const std::string w(expected, want.ptr);
    if (end < got || end > got + kLimit) {
      fail(v, "end outside [p, p + 24): expected \"" + w + "\"");
      return;
    }
    const std::string g(got, end);
    if (g != w) {
      fail(v, "\"" + g + "\", std::to_chars \"" + w + "\"");
      return;
    }
    for (int i = kLimit; i < kGuard; ++i) {
      if (got[i] != kUntouched) {
        fail(v, "byte " + std::to_string(i) + " written");
        return;
      }
    }
  }

  // The text reads back as the same bits (finite v).
  void checkRoundTrip(double v) {
    if (!std::isfinite(v)) return;
    ++roundTrips_;
    char buf[kGuard];
    char* end = writeShortest(buf, v);
    double back = 0;
    const auto r = std::from_chars(buf, end, back);
    if (r.ec != std::errc{} || r.ptr != end ||
        std::bit_cast<std::uint64_t>(back) != std::bit_cast<std::uint64_t>(v)) {
      fail(v, "does not read back: \"" + std::string(buf, end) + "\"");
    }
  }

  long compared() const { return compared_; }
  long roundTrips() const { return roundTrips_; }
  long failures() const { return failures_; }
  std::string report() const { return report_; }

 private:
  void fail(double v, const std::string& what) {
    if (++failures_ <= 20) report_ += describe(v) + ": " + what + "\n";
  }
  long compared_ = 0, roundTrips_ = 0, failures_ = 0;
  std::string report_;
};

double fromBits(std::uint64_t b) { return std::bit_cast<double>(b); }
double parse(const std::string& s) { return std::strtod(s.c_str(), nullptr); }

// n values drawn by next(): compared, and read back.
template <typename Next>
void checkDrawn(Comparison& cmp, int n, Next next) {
  for (int i = 0; i < n; ++i) {
    const double v = next();
    cmp.check(v);
    cmp.checkRoundTrip(v);
  }
}

// v and its two neighbours, both signs.
void checkAround(Comparison& cmp, double v) {
  for (double x : {v, std::nextafter(v, 0.0), std::nextafter(v, HUGE_VAL)}) {
    cmp.check(x);
    cmp.check(-x);
  }
}

TEST(Shortest, RandomBitPatterns) {
  // Every exponent of the format equally often (subnormals, NaN and infinities among
  // them): the whole table of powers of ten and every output branch. (Powers of two, the
  // other interval shape, are one pattern in 2^52: PowersOfTwoAndTen has them.)
  Comparison cmp;
  std::mt19937_64 rng(20240601);
  checkDrawn(cmp, 3'500'000, [&] { return fromBits(rng()); });
  EXPECT_EQ(cmp.failures(), 0) << cmp.report();
  EXPECT_EQ(cmp.compared(), 3'500'000);
  EXPECT_GT(cmp.roundTrips(), 3'490'000);
}

TEST(Shortest, RandomSubnormals) {
  // One exponent in 2048 is subnormal among random patterns; here only subnormals: few
  // significant bits, short digit strings, the smallest powers of ten in the table.
  Comparison cmp;
  std::mt19937_64 rng(7);
  checkDrawn(cmp, 200'000, [&] {
    const std::uint64_t fraction = rng() >> (12 + rng() % 52);  // 0 ... 52 bits wide
    return fromBits(((rng() & 1) << 63) | fraction);
  });
  EXPECT_EQ(cmp.failures(), 0) << cmp.report();
}

TEST(Shortest, RandomValuesInTheLoadHistoriesRange) {
  // What the CSV writer sees: uniform in log magnitude from 1e-4 to 1e8, both signs,
  // mostly 16 and 17 digits, "0.000ddd" to "dddddddd.ddd" and the %e side below 1e-4.
  Comparison cmp;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> exponent(-4.0, 8.0);
  checkDrawn(cmp, 1'200'000, [&] {
    const double v = std::pow(10.0, exponent(rng));
    return rng() & 1 ? -v : v;
  });
  EXPECT_EQ(cmp.failures(), 0) << cmp.report();
}

TEST(Shortest, RandomShortValues) {
  // Values written with few digits ("3.996", "4", "0.25", "1.5e-07"): the digit string
  // after its trailing zeros go, every length from 1 to 17 at every decimal exponent
  // around the %f/%e switch-over and the layouts (digits before the point −3 ... 8 and
  // more, integers, %e on both sides).
  Comparison cmp;
  std::mt19937_64 rng(3996);
  for (int n = 1; n <= 17; ++n) {
    for (int e = -(n + 8); e <= 12; ++e) {
      for (int j = 0; j < 40; ++j) {
        std::string digits = std::to_string(1 + rng() % 9);
        for (int d = 1; d < n; ++d) digits += static_cast<char>('0' + rng() % 10);
        const double v = parse(digits + "e" + std::to_string(e));
        cmp.check(v);
        cmp.check(-v);
        cmp.checkRoundTrip(v);
      }
    }
  }
  EXPECT_EQ(cmp.failures(), 0) << cmp.report();
}

TEST(Shortest, PowersOfTwoAndTen) {
  // Powers of two are the asymmetric intervals (the one below is half as wide) but in
  // the smallest normal binade; powers of ten are where digit strings are shortest and
  // where the choice between neighbouring decimals is closest. Both with neighbours.
  Comparison cmp;
  for (int e = -1074; e <= 1023; ++e) checkAround(cmp, std::ldexp(1.0, e));
  for (int e = -323; e <= 308; ++e) {
    checkAround(cmp, parse("1e" + std::to_string(e)));
    checkAround(cmp, parse("5e" + std::to_string(e - 1)));
    checkAround(cmp, parse("9.999999999999999e" + std::to_string(e)));
  }
  EXPECT_EQ(cmp.failures(), 0) << cmp.report();
  EXPECT_EQ(cmp.compared(), (1023 + 1074 + 1) * 6 + (308 + 323 + 1) * 3 * 6);
}

TEST(Shortest, ExtremesAndSpecialValues) {
  // The ends of the format and what libstdc++ prints for the values that have no
  // digits: "0", "-0", "inf", "-inf", "nan", "-nan" (any payload, quiet or signaling).
  Comparison cmp;
  for (double v : {DBL_MIN, DBL_TRUE_MIN, DBL_MAX, 2 * DBL_TRUE_MIN, 3 * DBL_TRUE_MIN,
                   DBL_MIN - DBL_TRUE_MIN, std::ldexp(1.0, 1023), std::ldexp(1.0, -1022)}) {
    checkAround(cmp, v);
  }
  for (double v : {0.0, -0.0, HUGE_VAL, -HUGE_VAL, std::numeric_limits<double>::quiet_NaN(),
                   -std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::signaling_NaN(),
                   -std::numeric_limits<double>::signaling_NaN(), fromBits(0x7FF0000000000001ULL),
                   fromBits(0xFFFFFFFFFFFFFFFFULL), fromBits(0x7FF8000000000ABCULL)}) {
    cmp.check(v);
  }
  EXPECT_EQ(cmp.failures(), 0) << cmp.report();

  char buf[kGuard];
  EXPECT_EQ(std::string(buf, writeShortest(buf, -0.0)), "-0");
  EXPECT_EQ(std::string(buf, writeShortest(buf, -std::numeric_limits<double>::quiet_NaN())),
            "-nan");
  EXPECT_EQ(std::string(buf, writeShortest(buf, -HUGE_VAL)), "-inf");
  EXPECT_EQ(std::string(buf, writeShortest(buf, 1e22)), "1e+22");
  EXPECT_EQ(std::string(buf, writeShortest(buf, 1.5e-7)), "1.5e-07");
  EXPECT_EQ(std::string(buf, writeShortest(buf, DBL_TRUE_MIN)), "5e-324");
  EXPECT_EQ(std::string(buf, writeShortest(buf, -DBL_MAX)), "-1.7976931348623157e+308");
}

TEST(Shortest, Integers) {
  // %f prints an integral value exactly, every digit, not the shortest digits padded
  // with zeros: below 2^53 they are the same, above it they are not (2^70 is
  // 1180591620717411303424, its shortest digits 11805916207174113). Small integers,
  // both sides of 2^53, and large ones up to where %e takes over (about 1e22).
  Comparison cmp;
  for (int i = 0; i <= 100'000; ++i) cmp.check(i);
  const double two53 = std::ldexp(1.0, 53);
  for (int i = -2000; i <= 2000; ++i) checkAround(cmp, two53 + 2.0 * i);
  std::mt19937_64 rng(53);
  for (int i = 0; i < 100'000; ++i) {
    cmp.check(static_cast<double>(rng() >> (11 + rng() % 53)));  // < 2^53
    cmp.check(std::ldexp(static_cast<double>(rng() >> 11), 1 + static_cast<int>(rng() % 22)));
  }
  for (int e = 15; e <= 23; ++e) {
    // the %f/%e switch-over above: 10^e, 2^k near it, multiples with few digits
    for (int d = 1; d <= 99; ++d) {
      checkAround(cmp, parse(std::to_string(d) + "e" + std::to_string(e)));
    }
  }
  for (int k = 48; k <= 80; ++k) {
    for (int m = 1; m <= 64; ++m) checkAround(cmp, std::ldexp(static_cast<double>(m), k));
  }
  EXPECT_EQ(cmp.failures(), 0) << cmp.report();
}

TEST(Shortest, SwitchOverToScientificBelowOne) {
  // Below 1 %f wins while it has at most three zeros after the point ("0.000ddd"), one
  // fewer for a single digit: 1e-4 is "1e-04", 1.234e-4 is "0.0001234". Values from 1e-3
  // down to 1e-8 with 1 to 17 digits, and their neighbours.
  Comparison cmp;
  for (int e = 3; e <= 8; ++e) {
    for (const char* digits : {"1", "5", "9", "12", "99", "123", "999", "1234", "12345",
                               "1234567", "123456789", "1234567890123", "12345678901234567",
                               "99999999999999999"}) {
      const std::string d(digits);
      const std::string mantissa = d.size() == 1 ? d : d.substr(0, 1) + "." + d.substr(1);
      checkAround(cmp, parse(mantissa + "e-" + std::to_string(e)));
    }
  }
  EXPECT_EQ(cmp.failures(), 0) << cmp.report();
}

}  // namespace
}  // namespace taxidyn
