#pragma once
// The ISO 8608 random profile (internal to the runway stage; docs/runway-iso8608.md).
//
// Harmonic superposition: the band [n_min, n_max] is split into K log-spaced sub-bands;
// sub-band k carries one cosine s_k(u) = A_k cos(2π n_k u + φ_k), u the distance from
// `start` in metres, with n_k uniform inside the sub-band (so the sum never repeats),
// A_k = sqrt(2 ∫_band k G_d(n) dn) (its variance is the sub-band's power exactly) and φ_k
// uniform on [0, 2π); n_k and φ_k come from std::mt19937_64(seed), whose output the
// standard fixes, its bits turned into [0, 1) here (no <random> distribution, whose
// algorithms are the library's own).
//
// The sum is sampled, values and exact slopes and curvatures, on a uniform grid of
// spacing Δ = 1/(16 n_max) metres, in blocks of kBlock intervals; between grid points it
// is the quintic Hermite interpolant (C²: no breakpoints inside, and no jump in the
// curvature at the grid points, which with a tire's damping would be a kink in the
// right-hand side at every grid point, where the adaptive steps were rejected). A block
// is a pure function of (parameters, block index): each harmonic's phasor is anchored
// with cos/sin at the block's first grid point and advanced by exact rotations inside
// it. So the profile is
// the same whatever the order of the queries, the window length or a resume, and only a
// few blocks are kept (kSlots, least recently used out): memory does not grow with the
// length. Cache misses recompute into the slots allocated at construction: no query
// allocates.
//
// The cache is mutable state behind const queries: an instance (and the Profiles that
// share it) must not be queried from two threads at once. Each gear track builds its own.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "taxidyn/runway/profile.hpp"

namespace taxidyn::runway {

class Iso8608 final : public Feature {
 public:
  static constexpr int kBlock = 1024;  // grid intervals per block
  static constexpr int kSlots = 8;     // blocks kept: each gear's queries, a step back, the next
  static constexpr int kLanes = 8;     // phasors advanced together (independent, vectorizable)
  static constexpr int kGridPerWave = 16;  // grid points per shortest wavelength 1/n_max

  // `name` is the config table name, used in error key paths (runway.<name>.<key>).
  Iso8608(const Iso8608Params& p, const std::string& name);
  // Not copied: its cache's slots point into its own store.
  Iso8608(const Iso8608&) = delete;
  Iso8608& operator=(const Iso8608&) = delete;

  ProfileSample evalOnPiece(double x, double x_piece) const override;
  double nextBreak(double x) const override;

  // The untapered sum at x, summed harmonic by harmonic with cos/sin: the reference the
  // grid interpolant is checked against (tests). Slow: K cos and sin per call.
  ProfileSample exactSum(double x) const;
  // The untapered sum at x as the profile evaluates it (grid interpolant).
  ProfileSample sum(double x) const;
  // Grid point j (0..kBlock) of block b, as that block holds it: block b's point kBlock
  // is block b + 1's point 0 computed from the other anchor (tests of the boundaries).
  ProfileSample gridPoint(std::int64_t b, int j) const;
  // Grid spacing in config units.
  double gridSpacing() const { return 1.0 / grid_per_unit_; }
  // Variance of the sum, Σ A_k²/2 = ∫ G_d over the band [m²].
  double variance() const { return variance_; }
  // Blocks computed so far (cache misses), for tests of the cache.
  std::uint64_t blocksComputed() const { return computed_; }

 private:
  // Block b's interpolant: for each grid interval j = 0..kBlock−1 the quintic's Taylor
  // coefficients at its left end, in grid units (t = 0..1 over it; [m per grid
  // interval^n]), kCoef doubles from coef + j·kCoef (one cache line); at j = kBlock the
  // last grid point's value, slope and half curvature.
  static constexpr int kCoef = 8;
  struct Block {
    const double* coef;
  };
  Block block(std::int64_t b) const;
  void compute(std::int64_t b, double* coef) const;

  // Harmonics (structure of arrays, the block kernel's inner loop runs over lanes).
  std::vector<double> amp_;     // A_k [m]
  std::vector<double> cycles_;  // n_k Δ: cycles per grid interval
  std::vector<double> phase_;   // φ_k [rad]
  std::vector<double> rot_;     // cos, sin of 2π n_k Δ (interleaved)
  std::vector<double> rot8_;    // cos, sin of 2π kLanes n_k Δ (interleaved)

  double start_;          // [length]
  double end_;            // start + length [length]
  double taper_;          // [length]
  double mid_lo_;         // start + taper: the ramp in is [start, mid_lo) [length]
  double mid_hi_;         // end − taper: the ramp out is [mid_hi, end) [length]
  double metre_;          // config units per metre
  double grid_per_unit_;  // grid intervals per config unit, 16 n_max / metre
  double inv_delta_;      // grid intervals per metre, 16 n_max
  double variance_;       // [m²]
  std::array<double, 4> breaks_{};  // start, start + taper, end − taper, end; distinct
  int n_breaks_ = 0;

  // Block cache: kSlots blocks of (kBlock + 1)·kCoef coefficients, from slots_ (aligned to
  // a cache line in store_); the kernel's sums (values, slopes, curvatures: kBlock + kLanes
  // each, past kBlock its padding to whole lanes) in scratch_.
  static constexpr int kStride = kBlock + kLanes;
  static constexpr int kSlotSize = (kBlock + 1) * kCoef;
  mutable std::vector<double> store_;
  double* slots_ = nullptr;
  mutable std::vector<double> scratch_;
  mutable std::array<std::int64_t, kSlots> index_{};
  mutable std::array<std::uint64_t, kSlots> used_{};
  mutable std::uint64_t clock_ = 0;
  mutable std::uint64_t computed_ = 0;
  mutable int last_ = 0;  // slot of the last query: most queries fall in it again
};

}  // namespace taxidyn::runway
