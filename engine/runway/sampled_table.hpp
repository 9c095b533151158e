#pragma once
// Sampled profiles (internal to the runway stage): the tabulated feature that reads its
// points through a bounded window (a file of any length streamed, or a table in
// memory), linear or smooth between them, optionally high-pass filtered. Its heights
// are a pure function of the samples and x: whatever the window has seen before, a
// query gives the same bits (docs/runway-measured.md).
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "profile_reader.hpp"
#include "taxidyn/runway/profile.hpp"

namespace taxidyn::runway {

struct Sample {
  double x;  // runway position [length]
  double r;  // elevation [length]
};

// A forward sequence of samples that can start again from its beginning.
class SampleSource {
 public:
  virtual ~SampleSource() = default;
  virtual void rewind() = 0;
  // The next sample; false at the end.
  virtual bool next(Sample& s) = 0;
};

// The points of a file: rows as written, units, scale and offset applied.
class FileSource final : public SampleSource {
 public:
  explicit FileSource(const TabulatedParams& t, const std::string& keys = "");
  void rewind() override;
  bool next(Sample& s) override;
  const ProfileRowReader& reader() const { return reader_; }

 private:
  ProfileRowReader reader_;
  double fd_, fh_, scale_, offset_;
  bool open_ = false;
};

// The points of an in-memory table, scale and offset applied.
class MemorySource final : public SampleSource {
 public:
  explicit MemorySource(const TabulatedParams& t);
  void rewind() override { i_ = 0; }
  bool next(Sample& s) override;

 private:
  std::vector<double> x_, r_;
  double scale_, offset_;
  std::size_t i_ = 0;
};

// Zero-phase high-pass: the input minus its mean line, the mean line being kHighPassBoxes
// cascaded moving averages of length L = kHighPassBoxLength·cutoff over the linear
// interpolant of the samples (an approximation of the ISO 16610-21 Gaussian profile
// filter: 50 % transmission at the cutoff wavelength). Each average extends its input
// past the ends by point reflection, so a straight line passes into the mean line
// unchanged and the filtered profile has no end effect on drift. Streamed: a lookahead
// of kHighPassBoxes·L/2, memory of about kHighPassBoxes·L/spacing samples, O(1) per sample.
inline constexpr int kHighPassBoxes = 4;
// L/cutoff: the root of (sin u/u)⁴ = 1/2, u = πL/λc, divided by π.
double highPassBoxLength();
// Transmission of the high-pass at wavelength λ for a cutoff λc: 1 − sinc⁴(πL/λ).
double highPassTransmission(double wavelength, double cutoff);

class HighPassSource final : public SampleSource {
 public:
  HighPassSource(std::unique_ptr<SampleSource> in, double cutoff);
  ~HighPassSource() override;
  void rewind() override;
  bool next(Sample& s) override;

 private:
  struct Stage;
  std::unique_ptr<SampleSource> in_;
  std::vector<std::unique_ptr<Stage>> stages_;
  double ref_ = 0.0;  // first input elevation, subtracted so that the sums stay small
  bool started_ = false;
};

// What a sampled table knows before reading it: its point count and extent, and where
// its pieces break (every point, or with `smooth` the ends and the kinks).
struct SampledShape {
  long rows = 0;
  double first = 0.0, last = 0.0;  // runway positions of the first and last points
  bool smooth = false;
  std::vector<long> break_rows;  // smooth: rows of the ends and kinks, increasing
  std::vector<double> break_x;   // and their positions
  std::string file;              // for messages
};

class SampledTable final : public Feature {
 public:
  // `capacity`: points the window holds at first (rounded up to a power of two, at least 128).
  SampledTable(std::unique_ptr<SampleSource> source, SampledShape shape, std::size_t capacity = 4096);
  ProfileSample evalOnPiece(double x, double x_piece) const override;
  double nextBreak(double x) const override;
  // Its window follows one wheel along the file: each track reads its own.
  bool shareable() const override { return false; }

  // The window: samples held, times it started again from the file's beginning.
  long windowCapacity() const { return static_cast<long>(buf_.size()); }
  long rewinds() const { return rewinds_; }

 private:
  // The number of points at or before x (0 … rows), with the window around it.
  long locate(double x) const;
  // Reads until point i is in the window (i < rows).
  void fill(long i) const;
  void restart() const;
  const Sample& at(long i) const { return buf_[static_cast<std::size_t>(i) & mask_]; }
  double slopeAt(long i, long a, long b) const;
  // The slope of the smooth interpolant at point i of the piece [a, b] (cached).
  double smoothSlope(long i, long a, long b) const;
  void resize(std::size_t capacity) const;

  static constexpr long kSplineReach = 28;  // points each side a spline slope is computed from

  SampledShape shape_;
  std::unique_ptr<SampleSource> source_;
  mutable std::vector<Sample> buf_;  // ring: points lo_ … hi_−1 at index i & mask_
  mutable std::size_t mask_ = 0;
  mutable long lo_ = 0, hi_ = 0;
  mutable std::vector<double> dbuf_;  // smooth: the slope of point i at i & mask_,
  mutable std::vector<long> dkey_;    // if dkey_ there is i
  mutable std::array<double, 2 * kSplineReach> scratch_c_{}, scratch_d_{};
  mutable long hint_ = 1;  // the last answer of locate
  // The interval of the last evaluation: [x0, x1) of the points (r0, d0), (r1, d1) (linear:
  // d0 the chord's slope) in the piece [px0, px1) (smooth).
  struct Last {
    double x0 = 0.0, x1 = 0.0, r0 = 0.0, r1 = 0.0, d0 = 0.0, d1 = 0.0, px0 = 0.0, px1 = 0.0;
  };
  mutable Last last_;
  mutable long rewinds_ = 0;
  mutable double r_first_ = 0.0, r_last_ = 0.0;
  mutable bool have_first_ = false, have_last_ = false;
};

// Builds the feature of a streamed table, or of an in-memory one with smooth or
// highpass (plain in-memory tables stay Tabulated). `capacity` as SampledTable's.
std::shared_ptr<const SampledTable> makeSampledTable(const TabulatedParams& t, const std::string& name,
                                                     std::size_t capacity = 4096);

}  // namespace taxidyn::runway
