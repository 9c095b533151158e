#pragma once
// Fatigue and spectra of channel histories, fed sample by sample in bounded memory:
// level crossings, rainflow cycles (ASTM E1049-85 §5.4.4) and a Welch power spectral
// density. Each counter takes every sample it is given (the summary gives it every
// integration step, the same samples as its extremes) and gives the same result
// whatever the windows the history arrives in: nothing depends on where a window ends.
//
// What is exact and what is binned:
// - LevelCrossings: exact counts (the history is a straight line between samples).
// - Rainflow: the turning points, the counting and the residue are exact (ASTM's
//   three-point rule with the starting point, the residue at the end counted as half
//   cycles), as are the total of cycles and the largest range. The cycles are stored
//   in a range × mean histogram of fixed size: range bins [i·w, (i+1)·w), mean bins
//   [o + k·v, o + (k+1)·v) about a fixed origin o (the channel's static value in a
//   run), w and v powers of two. The edges at a doubled width are edges at the width,
//   so a cycle whose range or mean falls outside doubles that width, merging bin pairs
//   exactly: the counts are those a histogram at the final widths would have had from
//   the start. w is the smallest power of two at which every range fits (so at least
//   the largest range over kRangeBins); v likewise for the means, but no finer than
//   1/64 of the w the first cycle set. The residue stack holds at most `residue` points;
//   a history whose residue would grow past it (a converging series of more turning
//   points, which real load histories end long before) counts the oldest residue range
//   as a half cycle and drops it, as ASTM does with the starting point, and says how
//   often it did (residueOverflows(): 0 means the counts are ASTM's).
// - Welch: exact sums of the periodograms of the complete segments (a trailing part
//   shorter than a segment is not used).
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "taxidyn/common/fftw.hpp"
#include "taxidyn/stream/chunk.hpp"

namespace taxidyn::stream {

// Up- and down-crossings of a set of levels, ASTM E1049 §5.1 with the history taken as
// linear between samples: a crossing of L is a sample interval from x0 ≤ L to x1 > L
// (up) or from x0 > L to x1 ≤ L (down); a sample equal to L is below it, so touching a
// level and turning back is not a crossing. ASTM's level-crossing count is the
// up-crossings of the levels above the reference load and the down-crossings of those
// below it; both are kept for every level.
struct LevelCrossingState {
  bool started = false;
  double last = 0.0;          // the last sample
  std::vector<long> up, down;  // per level
};

class LevelCrossings {
 public:
  explicit LevelCrossings(std::vector<double> levels);
  void add(double x);  // does not allocate
  const std::vector<double>& levels() const { return levels_; }
  long up(size_t k) const { return s_.up[k]; }
  long down(size_t k) const { return s_.down[k]; }
  const LevelCrossingState& state() const { return s_; }
  void restore(const LevelCrossingState& s);  // of a counter with the same levels

 private:
  std::vector<double> levels_;
  LevelCrossingState s_;
};

// One bin of a rainflow histogram: range in [range_low, range_high), mean in
// [mean_low, mean_high), cycles (a half cycle counts 0.5).
struct RainflowBin {
  double range_low = 0, range_high = 0, mean_low = 0, mean_high = 0, cycles = 0;
};

struct RainflowState {
  bool started = false;
  int dir = 0;                 // direction since the last turning point: +1, −1, 0 (none yet)
  double run = 0.0;            // the extreme of the current direction (a turning point to be)
  std::vector<double> stack;   // the residue: turning points not yet counted, oldest first
  bool scaled = false;         // the histogram has its widths (a cycle was counted)
  int range_exponent = 0;      // range bin width w = 2^range_exponent
  int mean_exponent = 0;       // mean bin width v = 2^mean_exponent
  std::vector<double> counts;  // kRangeBins × kMeanBins, row = range bin
  double total = 0.0;          // cycles counted (halves 0.5)
  double max_range = 0.0;      // largest range counted
  long overflows = 0;          // residue ranges counted early (see the file's comment)
};

class Rainflow {
 public:
  static constexpr int kRangeBins = 64;  // range bin i: [i·w, (i+1)·w)
  static constexpr int kMeanBins = 64;   // mean bin j: [o + (j − 32)·v, o + (j − 31)·v)
  static constexpr int kResidue = 4096;  // residue points kept
  // `origin`: o of the mean bins; room for `residue` residue points (≥ 3).
  explicit Rainflow(double origin = 0.0, int residue = kResidue);
  Rainflow(const Rainflow& o);  // with the residue's room reserved again
  Rainflow& operator=(const Rainflow& o);
  Rainflow(Rainflow&&) = default;
  Rainflow& operator=(Rainflow&&) = default;
  void add(double x);  // does not allocate

  // The counts so far with the history ending at the last sample: the residue (the last
  // sample included as a turning point) counted as half cycles (ASTM §5.4.4 step 6).
  // The counter itself is not changed (it can go on); allocates.
  std::vector<RainflowBin> histogram() const;  // bins with cycles, by range then mean
  double totalCycles() const;                  // the same, in all
  double maxRange() const;                     // largest range of those cycles
  double binWidth() const;                     // w of histogram() (0: no cycle)
  double meanBinWidth() const;                 // v of histogram() (0: no cycle)
  double origin() const { return origin_; }
  long residueOverflows() const { return s_.overflows; }
  size_t residueSize() const { return s_.stack.size(); }

  const RainflowState& state() const { return s_; }
  void restore(const RainflowState& s);

 private:
  void push(double p);
  void count(double from, double to, double cycles);
  static int rangeBin(double range, int exponent);
  int meanBin(double mean, int exponent) const;  // k, of [o + k·v, o + (k+1)·v)
  void coarsenRange();
  void coarsenMean();
  Rainflow finished() const;  // a copy, the history ended at the last sample
  int capacity_;
  double origin_;
  RainflowState s_;
  std::vector<double> merged_;  // room for coarsen(), sized once
};

// Everything a Welch estimate knows: a checkpoint saves and restores it as it is.
struct WelchState {
  double dt = 0.0;             // the sample step the frequencies follow
  int fill = 0;                // samples of the segment under way
  long segments = 0;           // complete segments summed
  std::vector<double> buf;     // channels × segment: the samples kept
  std::vector<double> acc;     // channels × bins: Σ |X_k|²
};

// Welch's estimate of the one-sided power spectral density of each channel: segments
// of `segment` samples (even, ≥ 8) overlapping by half, each with its mean removed and
// a periodic Hann window w[n] = ½(1 − cos 2πn/N) applied; P(f_k) = 2 |X_k|² / (fs Σw²)
// (not doubled at k = 0 and k = N/2), averaged over the segments, at f_k = k·fs/N,
// k = 0..N/2, fs = 1/dt. Units: channel unit² / frequency unit. One FFTW plan for the
// segment size, made at construction; add() does not allocate.
class Welch {
 public:
  Welch(int channels, int segment, double dt);
  Welch(const Welch&) = delete;
  Welch& operator=(const Welch&) = delete;

  void add(const double* row);  // one sample of every channel
  int segment() const { return n_; }
  int bins() const { return n_ / 2 + 1; }
  double frequency(int k) const { return k / (n_ * dt_); }
  long segments() const { return segments_; }
  // The density of channel c at f_k (0 before the first complete segment).
  double density(int c, int k) const;
  WelchState state() const;
  void restore(const WelchState& s);  // of an estimate of the same channels and segment

 private:
  void segmentDone();
  int channels_, n_;
  double dt_;
  std::vector<double> window_;
  double window_power_ = 0.0;  // Σ w²
  std::vector<double> buf_;    // channels × n_, each channel's last samples
  int fill_ = 0;
  std::vector<double> acc_;    // channels × bins, Σ |X_k|² over the segments
  long segments_ = 0;
  FftwArray<double> rbuf_;
  FftwArray<fftw_complex> cbuf_;
  FftwPlan plan_;  // on rbuf_ and cbuf_ (destroyed before them)
};

// What the fatigue outputs are made of, per channel of the stream.
struct FatigueOptions {
  bool rainflow = false;
  std::vector<double> rainflow_origins;         // per channel, o of its mean bins (none: 0)
  int psd_segment = 0;                          // samples; 0: no PSD
  std::vector<std::vector<double>> crossings;   // per channel, its levels (empty: none)
  bool crossingsOn() const;
  bool any() const { return rainflow || psd_segment > 0 || crossingsOn(); }
};

// Every counter's state, for a checkpoint: empty vectors for the counters not asked for;
// welch.dt = 0 when no PSD (or none started yet).
struct FatigueState {
  std::vector<RainflowState> rainflow;
  std::vector<LevelCrossingState> crossings;
  WelchState welch;
};

// The counters of every channel, fed a window at a time; their CSV files.
class Fatigue {
 public:
  // dt: the sample step of the windows [time]; 0: the first window's.
  Fatigue(const std::vector<std::string>& names, const FatigueOptions& options, double dt = 0.0);
  void update(const Chunk& chunk);  // every row a sample; does not allocate
  const FatigueOptions& options() const { return opt_; }
  const std::vector<Rainflow>& rainflow() const { return rainflow_; }
  const std::vector<LevelCrossings>& crossings() const { return crossings_; }  // per channel
  const Welch* welch() const { return welch_.get(); }
  FatigueState state() const;
  // Continues from a saved state of the same options; throws std::invalid_argument if it
  // does not fit them.
  void restore(const FatigueState& s);
  // channel,range_low,range_high,mean_low,mean_high,cycles: one row per bin with cycles.
  std::string rainflowCsv() const;
  // channel,level,up,down: one row per level of each channel that has levels.
  std::string crossingsCsv() const;
  // frequency, then one column per channel: the density at each f_k.
  std::string psdCsv() const;

 private:
  std::vector<std::string> names_;
  FatigueOptions opt_;
  std::vector<Rainflow> rainflow_;
  std::vector<LevelCrossings> crossings_;
  std::unique_ptr<Welch> welch_;
};

}  // namespace taxidyn::stream
