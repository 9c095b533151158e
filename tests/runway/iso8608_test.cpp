// The ISO 8608 random profile (docs/runway-iso8608.md): its PSD against the class band
// by band (Welch), its rms, reproducibility from the seed whatever the query order,
// continuity at the block boundaries and the ends, the grid interpolant against the
// exact sum, no allocation once warm, memory independent of the length.
#include "iso8608.hpp"  // engine/runway, internal

#include <gtest/gtest.h>

#include "support/config_error.hpp"
#include "taxidyn/common/fftw.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "support/alloc_counts.hpp"  // the counting operator new: support/alloc_counter.cpp
#include "taxidyn/common/error.hpp"
#include "taxidyn/runway/profile.hpp"

namespace taxidyn::runway {
namespace {

constexpr double kClassC = 256e-6;  // G_d(n0) of class C, the geometric mean [m³]
constexpr double kN0 = 0.1;         // [cycles/m]

Iso8608Params classC(double length, std::uint64_t seed) {
  Iso8608Params p;
  p.level = kClassC;
  p.seed = seed;
  p.length = length;
  return p;
}

// ∫ over [a, b] of level·(n/n0)^−w dn, closed form.
double bandPower(double level, double w, double a, double b) {
  if (w == 1.0) return level * kN0 * std::log(b / a);
  return level * std::pow(kN0, w) * (std::pow(b, 1 - w) - std::pow(a, 1 - w)) / (1 - w);
}

// ∫ over [a, b] of level² (n/n0)^−2w dn: the Gaussian-process variance of a band power
// estimated over a length L is this over L (see BandTolerance).
double bandPowerSquared(double level, double w, double a, double b) {
  return bandPower(level * level * std::pow(kN0, w), 2 * w, a, b) / std::pow(kN0, w);
}

// ISO 8608 class of a level G_d(n0): A below 32e-6 m³, then one letter per factor 4.
char classOf(double level) {
  const double k = std::floor(std::log(level / 32e-6) / std::log(4.0)) + 1;
  return static_cast<char>('A' + std::clamp(static_cast<int>(k), 0, 7));
}

// One-sided PSD [m³] by Welch's method: Hann-windowed segments of `n` samples, half
// overlapping; bin m is at m·df, df = 1/(n·dx).
std::vector<double> welch(const std::vector<double>& r, int n, double dx) {
  std::vector<double> window(static_cast<std::size_t>(n)), psd(static_cast<std::size_t>(n / 2 + 1), 0.0);
  double w2 = 0.0;
  for (int j = 0; j < n; ++j) {
    window[static_cast<std::size_t>(j)] = 0.5 * (1 - std::cos(2 * std::numbers::pi * j / n));
    w2 += window[static_cast<std::size_t>(j)] * window[static_cast<std::size_t>(j)];
  }
  const auto in = taxidyn::fftwArray<double>(static_cast<std::size_t>(n));
  const auto out = taxidyn::fftwArray<fftw_complex>(static_cast<std::size_t>(n / 2 + 1));
  const taxidyn::FftwPlan plan = taxidyn::fftwPlan(fftw_plan_dft_r2c_1d(n, in.get(), out.get(), FFTW_ESTIMATE), "test's Welch transform");
  int segments = 0;
  for (std::size_t s = 0; s + static_cast<std::size_t>(n) <= r.size(); s += static_cast<std::size_t>(n / 2)) {
    for (int j = 0; j < n; ++j) in[j] = r[s + static_cast<std::size_t>(j)] * window[static_cast<std::size_t>(j)];
    fftw_execute(plan.get());
    for (int m = 0; m <= n / 2; ++m) psd[static_cast<std::size_t>(m)] += out[m][0] * out[m][0] + out[m][1] * out[m][1];
    ++segments;
  }
  // |X|²·dx/Σw² is the two-sided density; one-sided doubles it (except DC and Nyquist).
  for (int m = 0; m <= n / 2; ++m)
    psd[static_cast<std::size_t>(m)] *= (m == 0 || m == n / 2 ? 1.0 : 2.0) * dx / (w2 * segments);
  return psd;
}

// ∫ over [a, b] of the estimate, bins weighted by their overlap with [a, b].
double integrate(const std::vector<double>& psd, double df, double a, double b) {
  double sum = 0.0;
  for (std::size_t m = 0; m < psd.size(); ++m) {
    const double lo = (static_cast<double>(m) - 0.5) * df, hi = lo + df;
    const double overlap = std::min(hi, b) - std::max(lo, a);
    if (overlap > 0) sum += psd[m] * overlap;
  }
  return sum;
}

// The standard's octave bands: centres 2^k cycles/m, k = −6..1, edges centre·2^∓½
// (0.01105..2.828), the outer edges taken at the band's rounded ends 0.011 and 2.83.
struct OctaveBand {
  double centre, lo, hi;
};
std::vector<OctaveBand> octaveBands() {
  std::vector<OctaveBand> bands;
  for (int k = -6; k <= 1; ++k) {
    const double c = std::ldexp(1.0, k);
    bands.push_back({c, k == -6 ? 0.011 : c / std::numbers::sqrt2, k == 1 ? 2.83 : c * std::numbers::sqrt2});
  }
  return bands;
}

// Samples the profile at every grid point of its untapered middle, through Profile.
std::vector<double> middleSamples(const Iso8608Params& p, double* dx) {
  const Profile profile({{"iso", p}});
  const Iso8608 feature(p, "iso");
  *dx = feature.gridSpacing();
  const double taper = p.taper ? *p.taper : p.metre / p.n_min;
  const double from = p.start + taper, to = p.start + p.length - taper;
  const auto first = static_cast<std::int64_t>(std::ceil((from - p.start) / *dx));
  std::vector<double> r;
  r.reserve(static_cast<std::size_t>((to - from) / *dx) + 1);
  for (std::int64_t i = first;; ++i) {
    const double x = p.start + static_cast<double>(i) * *dx;
    if (x >= to) break;
    r.push_back(profile.height(x));
  }
  return r;
}

struct BandCheck {
  double lo, hi;     // band [cycles/m]
  double expected;   // ∫ G_d over the band [m²]
  double estimated;  // ∫ of the Welch estimate [m²]
  double sigma;      // Gaussian-process bound of the estimate's relative standard deviation
  double tolerance;  // relative
};

// Welch over the realization, integrated band by band, against the PSD's integral.
//
// Tolerance: with the amplitudes fixed, the band power of the sum is exact; what its
// estimate from one realization of length L adds is (1) the interference of harmonics
// closer than the resolution 1/L, which at the most makes the band power that of a
// Gaussian process: relative standard deviation σ = sqrt(∫G² dn / (L (∫G dn)²)); (2)
// leakage across band edges through the Hann window's main lobe (±2 bins): between two
// octaves it cancels to first order; at n_min and n_max, where the power stops, the
// outer bands are integrated 2 bins further out to catch it. Tolerance 3σ + 1 % (the
// remaining leakage and the bin-overlap weighting), σ by the bound above, which is
// conservative: over 24 seeds the spread is 0.5 (lowest octave) to 0.2 (highest) of it,
// as harmonics resolved by 1/L do not interfere (docs/runway-iso8608.md).
std::vector<BandCheck> checkBands(const Iso8608Params& p, int segment) {
  double dx = 0.0;
  const std::vector<double> r = middleSamples(p, &dx);
  const double L = static_cast<double>(r.size()) * dx;
  const std::vector<double> psd = welch(r, segment, dx);
  const double df = 1.0 / (segment * dx);
  std::vector<BandCheck> out;
  const auto bands = octaveBands();
  for (std::size_t i = 0; i < bands.size(); ++i) {
    const double lo = std::max(bands[i].lo, p.n_min), hi = std::min(bands[i].hi, p.n_max);
    const double a = i == 0 ? lo - 2 * df : lo, b = i + 1 == bands.size() ? hi + 2 * df : hi;
    const double expected = bandPower(p.level, p.waviness, lo, hi);
    const double sigma = std::sqrt(bandPowerSquared(p.level, p.waviness, lo, hi) / L) / expected;
    out.push_back({lo, hi, expected, integrate(psd, df, a, b), sigma, 3 * sigma + 0.01});
  }
  return out;
}

void print(const std::vector<BandCheck>& bands) {
  std::printf("  band [cycles/m]       expected [m^2]  estimated [m^2]  ratio   tolerance\n");
  for (const BandCheck& b : bands)
    std::printf("  %.5f-%.5f   %.4e      %.4e       %.4f  +-%.3f\n", b.lo, b.hi, b.expected, b.estimated,
                b.estimated / b.expected, b.tolerance);
}

// ---- The PSD --------------------------------------------------------------------------

TEST(Iso8608Psd, ClassCOctaveBandsMatchTheStandardAndClassifyAsC) {
  // 20 km of class C (w = 2): 26 half-overlapping Welch segments of 2^16 grid
  // points (1.45 km, resolution 6.9e-4 cycles/m, 16 bins in the lowest octave).
  const Iso8608Params p = classC(20000.0, 8608);
  const std::vector<BandCheck> bands = checkBands(p, 1 << 16);
  print(bands);
  double log_sum = 0.0, var_sum = 0.0;
  for (const BandCheck& b : bands) {
    EXPECT_NEAR(b.estimated / b.expected, 1.0, b.tolerance) << "band " << b.lo << ".." << b.hi;
    // Each band's equivalent level, the G_d(n0) that gives its power, is class C's.
    const double level = b.estimated / bandPower(1.0, p.waviness, b.lo, b.hi);
    EXPECT_EQ(classOf(level), 'C') << "band " << b.lo << ".." << b.hi << " level " << level;
    log_sum += std::log(level);
    var_sum += b.sigma * b.sigma;
  }
  // The fit over the bands (w fixed at 2: the geometric mean of their levels, a
  // least-squares line of slope −2 through the log-log points) is within 3σ + 1 % of
  // the level asked for, σ = sqrt(Σσ_band²)/8; and class C.
  const double n = static_cast<double>(bands.size());
  const double fitted = std::exp(log_sum / n);
  const double tolerance = 3 * std::sqrt(var_sum) / n + 0.01;
  std::printf("  fitted G_d(n0) = %.4e m^3 (asked %.4e), ratio %.4f, tolerance +-%.3f\n", fitted, p.level,
              fitted / p.level, tolerance);
  EXPECT_NEAR(fitted / p.level, 1.0, tolerance);
  EXPECT_EQ(classOf(fitted), 'C');
}

TEST(Iso8608Psd, Waviness2point5ByLevelMatchesBandByBand) {
  Iso8608Params p = classC(20000.0, 25);
  p.level = 1e-4;
  p.waviness = 2.5;
  const std::vector<BandCheck> bands = checkBands(p, 1 << 16);
  print(bands);
  for (const BandCheck& b : bands)
    EXPECT_NEAR(b.estimated / b.expected, 1.0, b.tolerance) << "band " << b.lo << ".." << b.hi;
}

TEST(Iso8608Psd, RmsIsTheSquareRootOfThePsdIntegral) {
  // The variance over 20 km against ∫G_d over the band; its Gaussian-process bound
  // σ(variance)/variance = sqrt(∫G²/(L(∫G)²)) = 3.9 % here, so the rms is within
  // 4·σ/2 = 8 %. The generator's own Σ A_k²/2 is the integral to rounding.
  const Iso8608Params p = classC(20000.0, 8608);
  double dx = 0.0;
  const std::vector<double> r = middleSamples(p, &dx);
  double s2 = 0.0;
  for (double v : r) s2 += v * v;
  const double rms = std::sqrt(s2 / static_cast<double>(r.size()));
  const double expected = std::sqrt(bandPower(p.level, 2.0, p.n_min, p.n_max));
  const double L = static_cast<double>(r.size()) * dx;
  const double sigma = std::sqrt(bandPowerSquared(p.level, 2.0, p.n_min, p.n_max) / L) /
                       bandPower(p.level, 2.0, p.n_min, p.n_max);
  std::printf("  rms %.6e m, sqrt(int G_d) %.6e m, ratio %.4f, tolerance +-%.3f\n", rms, expected,
              rms / expected, 2 * sigma);
  EXPECT_NEAR(rms / expected, 1.0, 2 * sigma);
  EXPECT_NEAR(Iso8608(p, "iso").variance() / (expected * expected), 1.0, 1e-12);
}

// ---- The seed ---------------------------------------------------------------------------

std::vector<double> pointsAlong(double from, double to, int n) {
  // Irregular spacing, so that the points fall anywhere in their grid intervals.
  std::mt19937_64 g(5);
  std::vector<double> xs;
  for (int i = 0; i < n; ++i) xs.push_back(from + (to - from) * static_cast<double>(g() >> 11) * 0x1p-53);
  std::sort(xs.begin(), xs.end());
  return xs;
}

TEST(Iso8608Seed, SameSeedGivesTheSameBitsWhateverTheQueryOrder) {
  const Iso8608Params p = classC(50000.0, 42);
  const std::vector<double> xs = pointsAlong(0.0, 3000.0, 4000);
  const Profile forward({{"iso", p}});
  std::vector<ProfileSample> first;
  for (double x : xs) first.push_back(forward.eval(x));
  // Another instance, from the gear tracks' constructor: a far block first, then the
  // points backwards with far queries between them that evict the cache.
  const Profile other(std::vector<NamedFeature>{{"iso", p}}, 0.0);
  (void)other.eval(48000.0);
  for (std::size_t i = xs.size(); i-- > 0;) {
    const ProfileSample s = other.eval(xs[i]);
    EXPECT_EQ(s.height, first[i].height) << "x = " << xs[i];
    EXPECT_EQ(s.slope, first[i].slope) << "x = " << xs[i];
    if (i % 7 == 0) (void)other.eval(20000.0 + 3.0 * static_cast<double>(i));
  }
}

TEST(Iso8608Seed, DifferentSeedsGiveDifferentProfiles) {
  const Profile a({{"iso", classC(5000.0, 42)}}), b({{"iso", classC(5000.0, 43)}});
  double d2 = 0.0, a2 = 0.0;
  int equal = 0;
  for (double x : pointsAlong(100.0, 4900.0, 2000)) {
    equal += a.height(x) == b.height(x);
    d2 += std::pow(a.height(x) - b.height(x), 2);
    a2 += std::pow(a.height(x), 2);
  }
  EXPECT_EQ(equal, 0);
  // Independent realizations: E(a − b)² = 2 E a²; over 4.8 km (some 150 independent
  // samples at the band's correlation length) well above half of E a².
  EXPECT_GT(d2, 0.5 * a2);
}

// ---- The grid, its blocks and the ends ---------------------------------------------------

TEST(Iso8608Grid, ContinuousAcrossBlockBoundaries) {
  // Block b's last grid point is block b + 1's first, reached by 128 rotations from
  // one anchor and computed at the other: they differ by the recurrence's round-off.
  const Iso8608 f(classC(2e6, 3), "iso");
  const double rms = std::sqrt(f.variance());
  double worst_h = 0.0, worst_s = 0.0;
  for (std::int64_t b : {-1, 0, 1, 2, 17, 100, 1001, 60000}) {  // up to 1360 km down the runway
    const ProfileSample end = f.gridPoint(b, Iso8608::kBlock), next = f.gridPoint(b + 1, 0);
    worst_h = std::max(worst_h, std::abs(end.height - next.height) / rms);
    worst_s = std::max(worst_s, std::abs(end.slope - next.slope));
  }
  std::printf("  largest jump at a block boundary: height %.2e of the rms, slope %.2e\n", worst_h, worst_s);
  EXPECT_LT(worst_h, 1e-12);
  EXPECT_LT(worst_s, 1e-12);
  // And through the profile, either side of a boundary: the change is the slope's.
  const double x = f.gridSpacing() * Iso8608::kBlock * 5, dx = 1e-9;
  const ProfileSample left = f.sum(x - dx), right = f.sum(x + dx);
  EXPECT_NEAR(right.height - left.height, 2 * dx * right.slope, 1e-12 * rms);
}

TEST(Iso8608Grid, InterpolantMatchesTheExactSum) {
  const Iso8608 f(classC(30000.0, 11), "iso");
  double worst_h = 0.0, worst_s = 0.0, s2 = 0.0;
  const std::vector<double> xs = pointsAlong(0.0, 30000.0, 3000);
  for (double x : xs) {
    const ProfileSample exact = f.exactSum(x), grid = f.sum(x);
    worst_h = std::max(worst_h, std::abs(grid.height - exact.height));
    worst_s = std::max(worst_s, std::abs(grid.slope - exact.slope));
    s2 += exact.slope * exact.slope;
  }
  const double rms = std::sqrt(f.variance()), slope_rms = std::sqrt(s2 / static_cast<double>(xs.size()));
  std::printf("  largest interpolation error: height %.2e of the rms %.3e m, slope %.2e of the slope rms %.3e\n",
              worst_h / rms, rms, worst_s / slope_rms, slope_rms);
  // Quintic Hermite with exact slopes and curvatures, 16 points per shortest wavelength:
  // the error of a harmonic of wavelength λ is at most (2πΔ/λ)⁶/46080 of its amplitude in
  // height (f⁽⁶⁾·t³(1 − t)³Δ⁶/6!), ~(2πΔ/λ)⁵/26000 in slope; the short waves carry little
  // of the height (w = 2) but most of the slope. At n_max a harmonic (7e-5 m, 5e-3 of the
  // rms, for class C) is off by 8e-8 of itself in height; the few hundred of the top
  // octave add up to ~1e-8 of the rms (the cubic Hermite of values and slopes alone was
  // 4.8e-6 and 5.9e-4).
  EXPECT_LT(worst_h / rms, 1e-7);
  EXPECT_LT(worst_s / slope_rms, 1e-5);
}

TEST(Iso8608Grid, SlopeIsTheDerivativeOfTheHeight) {
  const Profile p({{"iso", classC(30000.0, 12)}});
  const double d = Iso8608(classC(30000.0, 12), "iso").gridSpacing() / 256;  // half step
  double worst = 0.0, s2 = 0.0;
  const std::vector<double> xs = pointsAlong(200.0, 29800.0, 3000);
  for (double x : xs) {
    const double numeric = (p.height(x + d) - p.height(x - d)) / (2 * d);
    worst = std::max(worst, std::abs(numeric - p.slope(x)));
    s2 += p.slope(x) * p.slope(x);
  }
  const double slope_rms = std::sqrt(s2 / static_cast<double>(xs.size()));
  std::printf("  largest |central difference - slope|: %.2e of the slope rms\n", worst / slope_rms);
  // The interpolant's d³r/dx³ (at most ~15 /m² here) times d²/6 = 1.2e-9 m², ~1e-6 of
  // the slope rms; the rounding of the difference, ~1e-17 m/d, is far below.
  EXPECT_LT(worst / slope_rms, 1e-5);
}

TEST(Iso8608Grid, CurvatureIsContinuousAtTheGridPoints) {
  // C²: the slope's one-sided differences either side of a grid point agree to their
  // own O(d) error, d·r‴ ≈ 2πd/λ of the curvature at the shortest waves (d = Δ/10⁴: 4e-5
  // there). A C¹ interpolant's curvature jumps there: the cubic Hermite of values and
  // slopes by up to ~(2πΔ/λ)²/12 = 1.3 % of a short wave's curvature (8e-3 of the rms here).
  const Iso8608 f(classC(30000.0, 13), "iso");
  const double delta = f.gridSpacing(), d = delta / 1e4;
  double worst = 0.0, k2 = 0.0;
  int n = 0;
  for (int j = 1000; j < 1001000; j += 997) {  // grid points, across many blocks
    const double x = 100.0 + j * delta;  // 100 m: clear of the taper (90.9 m)
    const double s0 = f.sum(x).slope, left = (s0 - f.sum(x - d).slope) / d, right = (f.sum(x + d).slope - s0) / d;
    worst = std::max(worst, std::abs(right - left));
    k2 += 0.25 * (left + right) * (left + right);
    ++n;
  }
  const double curv_rms = std::sqrt(k2 / n);
  std::printf("  largest curvature jump at a grid point: %.2e of the curvature rms %.3e /m\n", worst / curv_rms,
              curv_rms);
  EXPECT_LT(worst / curv_rms, 2e-3);
}

TEST(Iso8608Ends, StartsAndEndsAtRestAndIsC1AtTheTaperJoints) {
  Iso8608Params p = classC(3000.0, 8);
  p.start = 500.0;
  p.taper = 200.0;
  const Profile r({{"iso", p}});
  const double rms = std::sqrt(Iso8608(p, "iso").variance());
  std::vector<double> breaks;
  for (double b = r.nextBreak(-kNoBreak); b != kNoBreak; b = r.nextBreak(b)) breaks.push_back(b);
  EXPECT_EQ(breaks, (std::vector<double>{500.0, 700.0, 3300.0, 3500.0}));
  // The ends: 0 and flat on both sides, exactly.
  for (double x : {500.0, 3500.0}) {
    for (double piece : {x - 1.0, x}) {
      EXPECT_EQ(r.evalOnPiece(x, piece).height, 0.0) << x << " from " << piece;
      EXPECT_EQ(r.evalOnPiece(x, piece).slope, 0.0) << x << " from " << piece;
    }
  }
  // The joints of the ramps with the full profile: the same height and slope from both
  // pieces, to round-off (w = 1 and w' = 0 there).
  for (double x : {700.0, 3300.0}) {
    const ProfileSample left = r.evalOnPiece(x, x - 1.0), right = r.evalOnPiece(x, x);
    EXPECT_NEAR(left.height, right.height, 1e-14 * rms) << x;
    EXPECT_NEAR(left.slope, right.slope, 1e-14) << x;
    EXPECT_NE(right.height, 0.0);
  }
  // Inside the ramp in: the sum times (1 − cos(π t/taper))/2.
  const Iso8608 f(p, "iso");
  EXPECT_NEAR(r.height(550.0), f.sum(550.0).height * 0.5 * (1 - std::cos(std::numbers::pi * 0.25)), 1e-15);
  EXPECT_EQ(r.height(499.0), 0.0);
  EXPECT_EQ(r.height(3500.0), 0.0);

  // Taper 0: a step in and out, two breakpoints.
  p.taper = 0.0;
  const Profile step({{"iso", p}});
  EXPECT_EQ(step.nextBreak(0.0), 500.0);
  EXPECT_EQ(step.nextBreak(500.0), 3500.0);
  EXPECT_EQ(step.height(600.0), f.sum(600.0).height);
  EXPECT_EQ(step.evalOnPiece(500.0, 499.0).height, 0.0);
  // The default taper: one longest wavelength, 1/n_min = 90.9 m.
  p.taper.reset();
  EXPECT_DOUBLE_EQ(Profile({{"iso", p}}).nextBreak(500.0), 500.0 + 1 / 0.011);
}

TEST(Iso8608Ends, ConfigUnitsScaleHeightsNotSlopes) {
  // The same road in inches: heights ×1/0.0254, positions too, slopes unchanged.
  Iso8608Params m = classC(1000.0, 9);
  Iso8608Params in = m;
  in.metre = 1 / 0.0254;
  in.length = 1000.0 / 0.0254;
  const Iso8608 fm(m, "m"), fin(in, "in");
  for (double x : pointsAlong(100.0, 900.0, 200)) {
    EXPECT_NEAR(fin.sum(x / 0.0254).height * 0.0254, fm.sum(x).height, 1e-12 * std::sqrt(fm.variance()));
    EXPECT_NEAR(fin.sum(x / 0.0254).slope, fm.sum(x).slope, 1e-10);
  }
  EXPECT_DOUBLE_EQ(fin.gridSpacing() * 0.0254, fm.gridSpacing());
}

// ---- Memory ----------------------------------------------------------------------------------

TEST(Iso8608Memory, QueriesDoNotAllocateEvenOnCacheMisses) {
  const Profile p({{"iso", classC(20000.0, 1)}});
  (void)p.eval(10.0);
  testing::g_news = 0;
  testing::g_count = true;
  double sum = 0.0;
  for (int i = 0; i < 100000; ++i) sum += p.eval(100.0 + 0.19 * i).height + p.evalOnPiece(5000.0 - 0.01 * i, 5000.0).slope;
  testing::g_count = false;
  EXPECT_EQ(testing::g_news.load(), 0);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(Iso8608Memory, StorageDoesNotGrowWithTheLength) {
  // A 1 km and a 1000 km profile allocate alike; a query at the far end computes one
  // block and allocates nothing.
  auto newsToBuild = [](double length) {
    testing::g_news = 0;
    testing::g_count = true;
    auto f = std::make_unique<Iso8608>(classC(length, 2), "iso");
    testing::g_count = false;
    return std::make_pair(testing::g_news.load(), std::move(f));
  };
  auto [short_news, short_f] = newsToBuild(1e3);
  auto [long_news, long_f] = newsToBuild(1e6);
  EXPECT_EQ(short_news, long_news);
  testing::g_news = 0;
  testing::g_count = true;
  const ProfileSample far = long_f->evalOnPiece(999000.0, 999000.0);
  testing::g_count = false;
  EXPECT_EQ(testing::g_news.load(), 0);
  EXPECT_EQ(long_f->blocksComputed(), 1u);
  EXPECT_NE(far.height, 0.0);
}

// ---- Parameters --------------------------------------------------------------------------------

using taxidyn::testing::configErrorOf;

TEST(Iso8608Params, InvalidParametersNameTheKey) {
  struct Case {
    const char* what;
    void (*edit)(Iso8608Params&);
    const char* key;
    const char* word;
  };
  const Case cases[] = {
      {"level 0", [](Iso8608Params& p) { p.level = 0.0; }, "runway.f.level", "G_d(n0) > 0"},
      {"level nan", [](Iso8608Params& p) { p.level = NAN; }, "runway.f.level", "finite"},
      {"waviness 0", [](Iso8608Params& p) { p.waviness = 0.0; }, "runway.f.waviness", "0 < waviness <= 10"},
      {"waviness 11", [](Iso8608Params& p) { p.waviness = 11.0; }, "runway.f.waviness", "<= 10"},
      {"n_min 0", [](Iso8608Params& p) { p.n_min = 0.0; }, "runway.f.n_min", "n_min > 0"},
      {"n_max below n_min", [](Iso8608Params& p) { p.n_max = 0.01; }, "runway.f.n_max", "n_max > n_min"},
      {"no components", [](Iso8608Params& p) { p.components = 0; }, "runway.f.components", "1..65536"},
      {"length 0", [](Iso8608Params& p) { p.length = 0.0; }, "runway.f.length", "length > 0"},
      {"taper too long", [](Iso8608Params& p) { p.taper = 600.0; }, "runway.f.taper", "length/2"},
      {"negative taper", [](Iso8608Params& p) { p.taper = -1.0; }, "runway.f.taper", ">= 0"},
      {"default taper too long", [](Iso8608Params& p) { p.length = 150.0; }, "runway.f.length",
       "two default tapers"},
      {"grid too long", [](Iso8608Params& p) { p.length = 1e20; }, "runway.f.length", "2^50"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    Iso8608Params p = classC(1000.0, 1);
    c.edit(p);
    const ConfigError e = configErrorOf([&] { Profile({{"f", p}}); });
    EXPECT_EQ(e.key(), c.key) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.word), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace taxidyn::runway
