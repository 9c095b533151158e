// The vector kernels against an independent reference (the x87 long-double libm, 11 more
// bits than double), their special values against std::pow / std::tanh, and the claim
// that a value does not depend on the batch it is computed in.
#include "taxidyn/common/vecmath.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace taxidyn::vm {
namespace {

// |a − exact| in units of the last place of the double nearest `exact`.
double ulps(double a, long double exact) {
  const double e = static_cast<double>(exact);
  const double ulp = std::nextafter(std::abs(e), std::numeric_limits<double>::infinity()) - std::abs(e);
  return static_cast<double>(std::abs(static_cast<long double>(a) - exact) / ulp);
}

bool sameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

constexpr int kSamples = 200000;

TEST(VecPow, AirSpringRangeWithinFourUlp) {
  // The air spring: V0/(V0 − A·s) from 1 to 6 (the reference nose gear at full stroke),
  // polytropic exponents 1 (isothermal) to 1.4 (adiabatic).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(1.0, 6.0), uy(1.0, 1.4);
  std::vector<double> x(kSamples), y(kSamples), out(kSamples);
  for (int i = 0; i < kSamples; ++i) {
    x[i] = ux(rng);
    y[i] = uy(rng);
  }
  pow(x.data(), y.data(), out.data(), kSamples);
  double worst = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    worst = std::max(worst, ulps(out[i], std::pow(static_cast<long double>(x[i]), static_cast<long double>(y[i]))));
  }
  std::printf("pow on [1, 6]^[1, 1.4]: worst %.2f ulp\n", worst);
  EXPECT_LE(worst, 4.0);
}

TEST(VecPow, WideRangeErrorGrowsOnlyWithTheExponent) {
  // x from e^-600 to e^600: the error bound is (4 + |y·ln x|) ulp, the log's rounding
  // carried through exp.
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> ul(-600.0, 600.0), uy(-1.1, 1.1);
  std::vector<double> x(kSamples), y(kSamples), out(kSamples);
  for (int i = 0; i < kSamples; ++i) {
    x[i] = std::exp(ul(rng));
    y[i] = uy(rng);
  }
  pow(x.data(), y.data(), out.data(), kSamples);
  double worst = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const long double exact = std::pow(static_cast<long double>(x[i]), static_cast<long double>(y[i]));
    worst = std::max(worst, ulps(out[i], exact) / (4.0 + std::abs(y[i] * std::log(x[i]))));
  }
  std::printf("pow, wide: worst error / (4 + |y ln x|) ulp = %.3f\n", worst);
  EXPECT_LE(worst, 1.0);
}

TEST(VecPow, ExactCases) {
  for (double y : {0.5, 1.1, 1.4, -2.0, 7.0}) EXPECT_EQ(pow(1.0, y), 1.0) << y;  // the extended strut
  for (double x : {0.3, 1.0, 2.5, 1e10}) EXPECT_EQ(pow(x, 0.0), 1.0) << x;
}

TEST(VecPow, OutsideTheFastPathEqualsLibm) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  const double cases[][2] = {{0.0, 1.1},    {-0.0, 3.0},     {-2.0, 2.0},  {-2.0, 0.5},
                             {inf, 1.1},    {inf, -1.1},     {nan, 1.1},   {2.0, nan},
                             {1.0, nan},    {nan, 0.0},      {2.0, inf},   {0.5, inf},
                             {1e-310, 1.1}, {1e-310, -0.5},  {1e300, 3.0}, {1e-300, 3.0},
                             {10.0, 400.0}, {0.1, 400.0}};
  for (const auto& c : cases) {
    const double got = pow(c[0], c[1]), want = std::pow(c[0], c[1]);
    EXPECT_TRUE(sameBits(got, want) || (std::isnan(got) && std::isnan(want)))
        << c[0] << "^" << c[1] << ": " << got << " vs " << want;
  }
}

TEST(VecTanh, WithinThreeUlpAndOddToTheBit) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> ul(-35.0, 4.0), u(0.0, 1.0);
  std::vector<double> x(kSamples), out(kSamples), neg(kSamples), out_neg(kSamples);
  for (int i = 0; i < kSamples; ++i) {
    x[i] = std::exp(ul(rng)) * (u(rng) < 0.5 ? -1.0 : 1.0);  // 6e-16 … 55 in magnitude
    neg[i] = -x[i];
  }
  tanh(x.data(), out.data(), kSamples);
  tanh(neg.data(), out_neg.data(), kSamples);
  double worst = 0.0;
  int odd = 0;
  for (int i = 0; i < kSamples; ++i) {
    worst = std::max(worst, ulps(out[i], std::tanh(static_cast<long double>(x[i]))));
    odd += sameBits(out_neg[i], -out[i]);
  }
  std::printf("tanh: worst %.2f ulp\n", worst);
  EXPECT_LE(worst, 3.0);
  EXPECT_EQ(odd, kSamples);
}

TEST(VecTanh, SpecialValues) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(sameBits(tanh(0.0), 0.0));
  EXPECT_TRUE(sameBits(tanh(-0.0), -0.0));
  EXPECT_EQ(tanh(inf), 1.0);
  EXPECT_EQ(tanh(-inf), -1.0);
  EXPECT_EQ(tanh(25.0), 1.0);  // 1 − tanh 25 ≈ 4e-22, below half an ulp of 1
  EXPECT_EQ(tanh(1e-300), 1e-300);
  EXPECT_EQ(tanh(5e-324), 5e-324);
  EXPECT_TRUE(std::isnan(tanh(std::numeric_limits<double>::quiet_NaN())));
}

TEST(VecMath, ValueDoesNotDependOnTheBatch) {
  // Each element alone (a batch of one) and inside batches of every length 1 … 150 at
  // every offset: the same bits (no reassociation, no FMA in one lane and not another).
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> ux(0.5, 9.0), uy(0.9, 1.5), ut(-3.0, 3.0);
  const int n = 150;
  std::vector<double> x(n), y(n), t(n), p1(n), t1(n), pb(n), tb(n);
  for (int i = 0; i < n; ++i) {
    x[i] = ux(rng);
    y[i] = uy(rng);
    t[i] = ut(rng) * std::pow(10.0, -8.0 * (i % 3));
    p1[i] = pow(x[i], y[i]);
    t1[i] = tanh(t[i]);
  }
  int mismatches = 0;
  for (int len = 1; len <= n; ++len) {
    for (int off = 0; off + len <= n; off += len) {
      pow(&x[off], &y[off], &pb[off], len);
      tanh(&t[off], &tb[off], len);
      for (int i = off; i < off + len; ++i) mismatches += !sameBits(pb[i], p1[i]) + !sameBits(tb[i], t1[i]);
    }
  }
  EXPECT_EQ(mismatches, 0);
}

// |got − exact| in units of 2^-52·e^a: e^a·cos b and e^a·sin b are the damped phasor
// of a mode, summed with others of its scale, so the trigonometric factor's error is
// absolute (relative to 1), the exponential's relative.
double phasorUnits(double got, long double exact, long double scale) {
  return static_cast<double>(std::abs(static_cast<long double>(got) - exact) / (scale * 0x1p-52L));
}

TEST(VecExpCosSin, WithinTwoUnitsOnAModesRange) {
  // a = −ζωτ from 0 to −40, b = ω_dτ log-uniform from 1e-3 to 2^19 rad, either sign.
  // Bound: 2 units of 2^-52·e^a (measured 1.2: the exp within ~½ ulp, the reduction by
  // π/2 within ½ ulp of π/4, the kernels' and the product's roundings); a reduction
  // without π/2's third part would be off by up to 3 units at 2^19.
  // Reference: the x87 long-double libm (glibc reduces its argument exactly).
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> ua(-40.0, 0.0), ul(std::log(1e-3), std::log(0x1p19)), u(0.0, 1.0);
  std::vector<double> a(kSamples), b(kSamples), c(kSamples), s(kSamples);
  for (int i = 0; i < kSamples; ++i) {
    a[i] = ua(rng);
    b[i] = std::exp(ul(rng)) * (u(rng) < 0.5 ? -1.0 : 1.0);
  }
  expCosSin(a.data(), b.data(), c.data(), s.data(), kSamples);
  double worst = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const long double e = std::exp(static_cast<long double>(a[i])), bl = b[i];
    worst = std::max(worst, phasorUnits(c[i], e * std::cos(bl), e));
    worst = std::max(worst, phasorUnits(s[i], e * std::sin(bl), e));
  }
  std::printf("expCosSin: worst %.2f units of 2^-52 e^a\n", worst);
  EXPECT_LE(worst, 2.0);
}

TEST(VecExpCosSin, ExactCasesAndOutsideTheFastPathLibm) {
  double c, s;
  const double zero = 0.0;
  expCosSin(&zero, &zero, &c, &s, 1);
  EXPECT_EQ(c, 1.0);
  EXPECT_TRUE(sameBits(s, 0.0));
  constexpr double inf = std::numeric_limits<double>::infinity();
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  // Beyond |a| ≤ 708 or |b| ≤ 2^19, or not finite: libm's e^a·cos b, e^a·sin b.
  const double cases[][2] = {{-750.0, 1.0}, {-709.5, 2.0}, {710.0, 0.5}, {0.0, 1e7},  {-1.0, -3e6},
                             {nan, 1.0},    {0.0, nan},    {-inf, 1.0},  {0.0, inf},  {1.0, 0x1p19 + 1.0}};
  for (const auto& k : cases) {
    expCosSin(&k[0], &k[1], &c, &s, 1);
    const double e = std::exp(k[0]), wc = e * std::cos(k[1]), ws = e * std::sin(k[1]);
    EXPECT_TRUE(sameBits(c, wc) || (std::isnan(c) && std::isnan(wc))) << k[0] << ", " << k[1] << ": " << c;
    EXPECT_TRUE(sameBits(s, ws) || (std::isnan(s) && std::isnan(ws))) << k[0] << ", " << k[1] << ": " << s;
  }
}

TEST(VecExpCosSin, ValueDoesNotDependOnTheBatch) {
  // As for pow and tanh: alone and in batches of every length 1 … 150 at every offset.
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> ua(-20.0, 0.0), ub(-2000.0, 2000.0);
  const int n = 150;
  std::vector<double> a(n), b(n), c1(n), s1(n), cb(n), sb(n);
  for (int i = 0; i < n; ++i) {
    a[i] = ua(rng);
    b[i] = ub(rng) * std::pow(10.0, -3.0 * (i % 3));
    expCosSin(&a[i], &b[i], &c1[i], &s1[i], 1);
  }
  int mismatches = 0;
  for (int len = 1; len <= n; ++len) {
    for (int off = 0; off + len <= n; off += len) {
      expCosSin(&a[off], &b[off], &cb[off], &sb[off], len);
      for (int i = off; i < off + len; ++i) mismatches += !sameBits(cb[i], c1[i]) + !sameBits(sb[i], s1[i]);
    }
  }
  EXPECT_EQ(mismatches, 0);
}

// floorIndex is ⌊x⌋ exactly: integers and their neighbours one ulp either side, both
// signs, up to the 2^52 where every double is an integer, and random fractions.
TEST(VecFloor, EqualsFloorOnIntegersTheirNeighboursAndFractions) {
  int mismatches = 0, checked = 0;
  auto check = [&](double x) {
    ++checked;
    mismatches += floorIndex(x) != static_cast<std::int64_t>(std::floor(x));
  };
  for (double m = 1.0; m <= 0x1p52; m *= 3.0) {
    for (double k : {std::floor(m), std::floor(m) + 1.0}) {
      for (double x : {k, std::nextafter(k, 0.0), std::nextafter(k, 2.0 * k + 1.0)}) {
        check(x);
        check(-x);
      }
    }
  }
  for (double x : {0.0, -0.0, 0x1p-1074, -0x1p-1074, 0.5, -0.5, 0x1p52, -0x1p52, 0x1p61, -0x1p61}) check(x);
  std::mt19937_64 rng(20261225);
  std::uniform_real_distribution<double> u(-1e7, 1e7);
  for (int i = 0; i < 100000; ++i) check(u(rng));
  EXPECT_EQ(mismatches, 0) << "of " << checked;
}

}  // namespace
}  // namespace taxidyn::vm
