#include "iso8608.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/common/vecmath.hpp"

namespace taxidyn::runway {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kN0 = 0.1;              // ISO 8608 reference spatial frequency [cycles/m]
constexpr double kMaxWaviness = 10.0;    // beyond any measured road (1.5..3.5); keeps the PSD finite
constexpr int kMaxComponents = 1 << 16;  // a block costs K·kBlock phasor steps
// Grid indices stay exact in a double and far from int64 overflow.
constexpr double kMaxGrid = 0x1p50;
constexpr std::int64_t kNoBlock = std::numeric_limits<std::int64_t>::min();

std::string keyOf(const std::string& name, const char* field) {
  return name.empty() ? std::string(field) : "runway." + name + "." + field;
}

[[noreturn]] void fail(const std::string& name, const char* field, const std::string& what) {
  throw ConfigError("", keyOf(name, field), what);
}

void requireFinite(double v, const std::string& name, const char* field) {
  if (!std::isfinite(v)) fail(name, field, shortest(v) + " is not finite; expected a finite number");
}

// A double in [0, 1) from the generator's top 53 bits: the same on every platform.
double unit(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1p-53; }

// ∫ over [a, a·e^L] of (n/n0)^−w dn, written to stay accurate as w → 1 and L → 0.
double powerLawIntegral(double a, double L, double w) {
  const double y = (1.0 - w) * L;
  const double shape = y == 0.0 ? L : L * (std::expm1(y) / y);
  return a * std::pow(a / kN0, -w) * shape;
}

// Fraction of the cycles c·i, in [0, 1) up to the rounding of the last bits: c·i's own
// rounding error is recovered exactly by the fma, so a phase far down the runway (i up
// to 2^50) is as accurate as one near its start.
double fractionalCycles(double c, double i) {
  const double p = c * i;
  const double e = std::fma(c, i, -p);
  return (p - std::floor(p)) + e;
}

std::int64_t floorDiv(std::int64_t i, std::int64_t m) {
  const std::int64_t q = i / m;
  return (i % m != 0 && (i < 0) != (m < 0)) ? q - 1 : q;
}

}  // namespace

Iso8608::Iso8608(const Iso8608Params& p, const std::string& name)
    : start_(p.start), end_(p.start + p.length), taper_(0.0), metre_(p.metre) {
  requireFinite(p.level, name, "level");
  requireFinite(p.waviness, name, "waviness");
  requireFinite(p.n_min, name, "n_min");
  requireFinite(p.n_max, name, "n_max");
  requireFinite(p.start, name, "start");
  requireFinite(p.length, name, "length");
  if (!(p.metre > 0.0) || !std::isfinite(p.metre))
    fail(name, "type", shortest(p.metre) + " length units per metre; expected a positive factor");
  if (!(p.level > 0.0))
    fail(name, "level", shortest(p.level) + " is not positive; expected G_d(n0) > 0 [m^3]");
  if (!(p.waviness > 0.0) || p.waviness > kMaxWaviness)
    fail(name, "waviness", shortest(p.waviness) + " is out of range; expected 0 < waviness <= " +
                               shortest(kMaxWaviness));
  if (!(p.n_min > 0.0))
    fail(name, "n_min", shortest(p.n_min) + " is not positive; expected n_min > 0 [cycles/m]");
  if (!(p.n_max > p.n_min))
    fail(name, "n_max", shortest(p.n_max) + " is not above n_min = " + shortest(p.n_min) +
                            "; expected n_max > n_min [cycles/m]");
  if (p.components < 1 || p.components > kMaxComponents)
    fail(name, "components", std::to_string(p.components) + " harmonics; expected 1.." +
                                 std::to_string(kMaxComponents));
  if (!(p.length > 0.0) || !(end_ > start_))
    fail(name, "length", shortest(p.length) + " is not a resolvable positive length at start " +
                             shortest(p.start) + "; expected length > 0");
  inv_delta_ = kGridPerWave * p.n_max;
  grid_per_unit_ = inv_delta_ / metre_;
  if (!(p.length * grid_per_unit_ < kMaxGrid))
    fail(name, "length", shortest(p.length) + " spans " + shortest(p.length * grid_per_unit_) +
                             " grid intervals of 1/(16 n_max); expected at most 2^50");

  // The ramps in and out: one longest wavelength by default, so that the first
  // harmonics come in over a cycle rather than as a jolt.
  if (p.taper) {
    requireFinite(*p.taper, name, "taper");
    if (*p.taper < 0.0)
      fail(name, "taper", shortest(*p.taper) + " is negative; expected taper >= 0 (0 for a step)");
    if (2.0 * *p.taper > p.length)
      fail(name, "taper", shortest(*p.taper) + " does not fit twice in length " + shortest(p.length) +
                              "; expected taper <= length/2");
    taper_ = *p.taper;
  } else {
    taper_ = metre_ / p.n_min;
    if (2.0 * taper_ > p.length)
      fail(name, "length",
           shortest(p.length) + " is shorter than the two default tapers of one longest wavelength, 1/n_min = " +
               shortest(taper_) + " [length] each; expected length >= " + shortest(2.0 * taper_) +
               " or a shorter taper");
  }
  mid_lo_ = std::min(start_ + taper_, end_);
  mid_hi_ = std::max(end_ - taper_, mid_lo_);
  for (double b : {start_, mid_lo_, mid_hi_, end_})
    if (n_breaks_ == 0 || b > breaks_[static_cast<std::size_t>(n_breaks_ - 1)])
      breaks_[static_cast<std::size_t>(n_breaks_++)] = b;

  // The harmonics, sub-band by sub-band from n_min up; two draws each, n then φ.
  const auto K = static_cast<std::size_t>(p.components);
  amp_.resize(K);
  cycles_.resize(K);
  phase_.resize(K);
  rot_.resize(2 * K);
  rot8_.resize(2 * K);
  std::mt19937_64 gen(p.seed);
  const double span = std::log(p.n_max / p.n_min);  // of the band, in e-folds
  const double delta = 1.0 / inv_delta_;
  variance_ = 0.0;
  double lo = p.n_min;
  for (std::size_t k = 0; k < K; ++k) {
    const double hi =
        k + 1 == K ? p.n_max : p.n_min * std::exp(span * static_cast<double>(k + 1) / static_cast<double>(K));
    const double power = p.level * powerLawIntegral(lo, std::log(hi / lo), p.waviness);
    if (!std::isfinite(power))
      fail(name, "waviness",
           "the PSD " + shortest(p.level) + "*(n/0.1)^-" + shortest(p.waviness) + " is not representable over [" +
               shortest(p.n_min) + ", " + shortest(p.n_max) + "]; expected a smaller waviness or a narrower band");
    const double n = lo + (hi - lo) * unit(gen);
    phase_[k] = kTwoPi * unit(gen);
    amp_[k] = std::sqrt(2.0 * power);
    cycles_[k] = n * delta;
    rot_[2 * k] = std::cos(kTwoPi * cycles_[k]);
    rot_[2 * k + 1] = std::sin(kTwoPi * cycles_[k]);
    const double c8 = fractionalCycles(cycles_[k], kLanes);
    rot8_[2 * k] = std::cos(kTwoPi * c8);
    rot8_[2 * k + 1] = std::sin(kTwoPi * c8);
    variance_ += power;
    lo = hi;
  }
  store_.assign(static_cast<std::size_t>(kSlots * kSlotSize + kCoef), 0.0);
  const auto misalign = reinterpret_cast<std::uintptr_t>(store_.data()) % (kCoef * sizeof(double));
  slots_ = store_.data() + (misalign ? (kCoef * sizeof(double) - misalign) / sizeof(double) : 0);
  scratch_.assign(static_cast<std::size_t>(3 * kStride), 0.0);
  index_.fill(kNoBlock);
}

namespace {

// Eight doubles, elementwise IEEE operations (GCC/Clang vector extension): AVX-512 does
// them in one instruction, AVX2 in two, the baseline in four; the bits are the same.
typedef double V8 __attribute__((vector_size(64)));

// Unaligned: the blocks are plain doubles. Always inlined (a V8 passed by value would
// have a different ABI in the builds).
[[gnu::always_inline]] inline void load(V8& v, const double* p) { std::memcpy(&v, p, sizeof v); }
[[gnu::always_inline]] inline void store(double* p, const V8& v) { std::memcpy(p, &v, sizeof v); }

// H harmonics' terms added at every grid point of the block (value, slope, curvature
// over kStride points), harmonic h before h + 1 at each, each lane's phasor advanced by
// its exact rotation over kLanes points (c8, s8) after use.
template <int H>
[[gnu::always_inline]] inline void accumulate(int stride, double* value, double* slope, double* curv, const double* a,
                                              const double* d, const double* e, const double* c8, const double* s8,
                                              V8* vre, V8* vim) {
  for (int q = 0; q < stride; q += Iso8608::kLanes) {
    V8 v, sl, cv;
    load(v, value + q);
    load(sl, slope + q);
    load(cv, curv + q);
    for (int h = 0; h < H; ++h) {
      v = v + a[h] * vre[h];
      sl = sl + d[h] * vim[h];
      cv = cv + e[h] * vre[h];
      const V8 nr = vre[h] * c8[h] - vim[h] * s8[h], ni = vre[h] * s8[h] + vim[h] * c8[h];
      vre[h] = nr, vim[h] = ni;
    }
    store(value + q, v);
    store(slope + q, sl);
    store(curv + q, cv);
  }
}

}  // namespace

// Block b: grid points b·kBlock + j, j = 0..kStride−1. Harmonic by harmonic (the order
// of the sum is fixed: the same bits whatever the instruction set), kLanes consecutive
// points at a time, each lane's phasor advanced by the exact rotation over kLanes points:
// the recurrence runs kBlock/kLanes steps from an exact anchor, so its rounding stays
// ~1e-14 of the amplitude and the last point matches the next block's anchored first.
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
void Iso8608::compute(std::int64_t b, double* coef) const {
  static_assert(kLanes == 8 && kStride % kLanes == 0, "one V8 per lane group");
  double* value = scratch_.data();
  double* slope = value + kStride;
  double* curv = slope + kStride;
  std::fill(value, value + 3 * kStride, 0.0);
  const double i0 = static_cast<double>(b) * kBlock;  // exact: |b·kBlock| < 2^51
  const std::size_t K = amp_.size();
  // kGroup harmonics a pass over the block: their phasor recurrences are independent
  // (one alone is a chain of a multiply and an add per step, which set the pace), and
  // each point still takes them in harmonic order, so the sums are the same.
  constexpr int kGroup = 4;
  for (std::size_t k0 = 0; k0 < K; k0 += kGroup) {
    const int n = static_cast<int>(std::min<std::size_t>(kGroup, K - k0));
    V8 vre[kGroup], vim[kGroup];
    double a[kGroup], d[kGroup], e[kGroup], c8[kGroup], s8[kGroup];
    for (int h = 0; h < n; ++h) {
      const std::size_t k = k0 + h;
      const double theta = kTwoPi * fractionalCycles(cycles_[k], i0) + phase_[k];
      const double rc = rot_[2 * k], rs = rot_[2 * k + 1];
      double re[kLanes], im[kLanes];
      re[0] = std::cos(theta);
      im[0] = std::sin(theta);
      for (int l = 1; l < kLanes; ++l) {
        re[l] = re[l - 1] * rc - im[l - 1] * rs;
        im[l] = re[l - 1] * rs + im[l - 1] * rc;
      }
      a[h] = amp_[k];
      d[h] = -kTwoPi * cycles_[k] * a[h];  // d/dj of a·cos(2π c j + θ), over sin
      e[h] = kTwoPi * cycles_[k] * d[h];   // d²/dj², over cos
      c8[h] = rot8_[2 * k], s8[h] = rot8_[2 * k + 1];
      load(vre[h], re);
      load(vim[h], im);
    }
    if (n == kGroup) {
      accumulate<kGroup>(kStride, value, slope, curv, a, d, e, c8, s8, vre, vim);
    } else {
      for (int h = 0; h < n; ++h)
        accumulate<1>(kStride, value, slope, curv, a + h, d + h, e + h, c8 + h, s8 + h, vre + h, vim + h);
    }
  }
  // Each interval's quintic p(t) = Σ c_n tⁿ: p, p′, p″ at t = 0 and t = 1 the grid
  // points' (c0, c1, c2 from the left end; c3 … c5 from the right end's conditions).
  for (int j = 0; j < kBlock; ++j) {
    const double p0 = value[j], m0 = slope[j], m1 = slope[j + 1], k0 = curv[j], k1 = curv[j + 1];
    const double dp = value[j + 1] - p0;
    double* c = coef + static_cast<std::ptrdiff_t>(j) * kCoef;
    c[0] = p0;
    c[1] = m0;
    c[2] = 0.5 * k0;
    c[3] = 10.0 * dp - 6.0 * m0 - 4.0 * m1 - 1.5 * k0 + 0.5 * k1;
    c[4] = -15.0 * dp + 8.0 * m0 + 7.0 * m1 + 1.5 * k0 - k1;
    c[5] = 6.0 * dp - 3.0 * (m0 + m1) - 0.5 * (k0 - k1);
    c[6] = c[7] = 0.0;
  }
  double* end = coef + static_cast<std::ptrdiff_t>(kBlock) * kCoef;
  end[0] = value[kBlock];
  end[1] = slope[kBlock];
  end[2] = 0.5 * curv[kBlock];
}

Iso8608::Block Iso8608::block(std::int64_t b) const {
  auto at = [&](int s) { return Block{slots_ + static_cast<std::ptrdiff_t>(s) * kSlotSize}; };
  ++clock_;
  if (index_[static_cast<std::size_t>(last_)] != b) {
    int s = 0;
    while (s < kSlots && index_[static_cast<std::size_t>(s)] != b) ++s;
    if (s == kSlots) {
      // Miss: the least recently used slot takes block b.
      s = static_cast<int>(std::min_element(used_.begin(), used_.end()) - used_.begin());
      compute(b, slots_ + static_cast<std::ptrdiff_t>(s) * kSlotSize);
      index_[static_cast<std::size_t>(s)] = b;
      ++computed_;
    }
    last_ = s;
  }
  used_[static_cast<std::size_t>(last_)] = clock_;
  return at(last_);
}

ProfileSample Iso8608::sum(double x) const {
  const double g = (x - start_) * grid_per_unit_;
  // Beyond the grid's exact range (only a formula extended far off its piece, or NaN).
  if (!(std::abs(g) < kMaxGrid)) return {std::nan(""), std::nan("")};
  const std::int64_t i = vm::floorIndex(g);
  const double gi = static_cast<double>(i);
  const std::int64_t b = floorDiv(i, kBlock);
  const auto j = static_cast<std::size_t>(i - b * kBlock);
  const Block blk = block(b);
  // In grid units (t = g − i in [0, 1)): the coefficients are per grid interval^n.
  // Estrin's scheme (the time history waits on it).
  const double* c = blk.coef + j * kCoef;
  const double t = g - gi, t2 = t * t;
  const double h = (c[0] + c[1] * t) + t2 * ((c[2] + c[3] * t) + t2 * (c[4] + c[5] * t));
  const double d = (c[1] + 2.0 * c[2] * t) + t2 * ((3.0 * c[3] + 4.0 * c[4] * t) + t2 * (5.0 * c[5]));
  return {metre_ * h, inv_delta_ * d};
}

ProfileSample Iso8608::gridPoint(std::int64_t b, int j) const {
  const double* c = block(b).coef + static_cast<std::ptrdiff_t>(j) * kCoef;
  return {metre_ * c[0], inv_delta_ * c[1]};
}

ProfileSample Iso8608::exactSum(double x) const {
  const double g = (x - start_) * grid_per_unit_;
  double h = 0.0, d = 0.0;
  for (std::size_t k = 0; k < amp_.size(); ++k) {
    const double theta = kTwoPi * fractionalCycles(cycles_[k], g) + phase_[k];
    h += amp_[k] * std::cos(theta);
    d -= kTwoPi * cycles_[k] * amp_[k] * std::sin(theta);
  }
  return {metre_ * h, inv_delta_ * d};
}

ProfileSample Iso8608::evalOnPiece(double x, double x_piece) const {
  if (x_piece < start_ || x_piece >= end_) return {0.0, 0.0};
  const ProfileSample s = sum(x);
  // Raised-cosine ramps: w = (1 − cos(π t/taper))/2 over the distance t from the
  // nearer end, so that r and dr/dX are 0 at the ends and w' = 0 where w reaches 1.
  double w = 1.0, dw = 0.0;
  const double k = std::numbers::pi / taper_;
  if (x_piece < mid_lo_) {
    w = 0.5 * (1.0 - std::cos(k * (x - start_)));
    dw = 0.5 * k * std::sin(k * (x - start_));
  } else if (x_piece >= mid_hi_) {
    w = 0.5 * (1.0 - std::cos(k * (end_ - x)));
    dw = -0.5 * k * std::sin(k * (end_ - x));
  }
  return {w * s.height, w * s.slope + dw * s.height};
}

double Iso8608::nextBreak(double x) const {
  for (int i = 0; i < n_breaks_; ++i)
    if (breaks_[static_cast<std::size_t>(i)] > x) return breaks_[static_cast<std::size_t>(i)];
  return kNoBreak;
}

}  // namespace taxidyn::runway
