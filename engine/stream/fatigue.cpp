#include "taxidyn/stream/fatigue.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "taxidyn/common/format.hpp"

namespace taxidyn::stream {

// ---- level crossings -------------------------------------------------------------

LevelCrossings::LevelCrossings(std::vector<double> levels) : levels_(std::move(levels)) {
  s_.up.assign(levels_.size(), 0);
  s_.down.assign(levels_.size(), 0);
}

void LevelCrossings::add(double x) {
  if (s_.started) {
    const double x0 = s_.last;
    for (size_t k = 0; k < levels_.size(); ++k) {
      const double l = levels_[k];
      if (x0 <= l && x > l) ++s_.up[k];
      if (x0 > l && x <= l) ++s_.down[k];
    }
  }
  s_.started = true;
  s_.last = x;
}

void LevelCrossings::restore(const LevelCrossingState& s) {
  if (s.up.size() != levels_.size() || s.down.size() != levels_.size())
    throw std::invalid_argument("LevelCrossings::restore: a state of other levels");
  s_ = s;
}

// ---- rainflow --------------------------------------------------------------------

Rainflow::Rainflow(double origin, int residue) : capacity_(std::max(3, residue)), origin_(origin) {
  s_.stack.reserve(static_cast<size_t>(capacity_));
  s_.counts.assign(static_cast<size_t>(kRangeBins) * kMeanBins, 0.0);
  merged_.assign(s_.counts.size(), 0.0);
}

Rainflow::Rainflow(const Rainflow& o) : capacity_(o.capacity_), origin_(o.origin_), s_(o.s_), merged_(o.merged_) {
  s_.stack.reserve(static_cast<size_t>(capacity_));  // a vector's copy keeps only its size
}

Rainflow& Rainflow::operator=(const Rainflow& o) {
  if (this != &o) {
    capacity_ = o.capacity_;
    origin_ = o.origin_;
    s_ = o.s_;
    merged_ = o.merged_;
    s_.stack.reserve(static_cast<size_t>(capacity_));
  }
  return *this;
}

void Rainflow::add(double x) {
  if (!s_.started) {
    // The first sample is the starting point S, a turning point by definition.
    s_.started = true;
    s_.run = x;
    push(x);
    return;
  }
  if (s_.dir == 0) {
    if (x != s_.run) {
      s_.dir = x > s_.run ? 1 : -1;
      s_.run = x;
    }
  } else if ((s_.dir > 0 && x >= s_.run) || (s_.dir < 0 && x <= s_.run)) {
    s_.run = x;  // on in the same direction (an equal sample: a plateau, no reversal)
  } else {
    push(s_.run);  // reversed: the extreme behind it is a peak or a valley
    s_.dir = -s_.dir;
    s_.run = x;
  }
}

// ASTM E1049-85 §5.4.4: X the latest range, Y the one before it; X ≥ Y counts Y, as a
// half cycle (dropping its first point, the starting point S) if Y contains S — which
// is the oldest point of the stack, so Y contains it exactly when the stack has three
// points — else as a cycle, dropping both of Y's points.
void Rainflow::push(double p) {
  std::vector<double>& s = s_.stack;
  if (s.size() == static_cast<size_t>(capacity_)) {
    // Full (a converging residue of capacity_ points): the oldest range goes as a half
    // cycle, as if the starting point had moved on.
    count(s[0], s[1], 0.5);
    s.erase(s.begin());  // within the reserved room: no allocation
    ++s_.overflows;
  }
  s.push_back(p);
  while (s.size() >= 3) {
    const size_t n = s.size();
    const double x = std::abs(s[n - 1] - s[n - 2]);
    const double y = std::abs(s[n - 2] - s[n - 3]);
    if (x < y) break;
    if (n == 3) {
      count(s[0], s[1], 0.5);
      s[0] = s[1];
      s[1] = s[2];
      s.pop_back();
    } else {
      count(s[n - 3], s[n - 2], 1.0);
      s[n - 3] = s[n - 1];
      s.resize(n - 2);
    }
  }
}

int Rainflow::rangeBin(double range, int e) { return static_cast<int>(std::min(std::floor(std::ldexp(range, -e)), 1e9)); }

int Rainflow::meanBin(double mean, int e) const {
  return static_cast<int>(std::clamp(std::floor(std::ldexp(mean - origin_, -e)), -1e9, 1e9));
}

void Rainflow::count(double from, double to, double cycles) {
  const double range = std::abs(to - from);
  const double mean = 0.5 * (from + to);
  if (!std::isfinite(range) || !std::isfinite(mean)) return;  // the run stops on those anyway
  auto range_fits = [&](int e) { return rangeBin(range, e) < kRangeBins; };
  auto mean_fits = [&](int e) {
    const int k = meanBin(mean, e);
    return k >= -kMeanBins / 2 && k < kMeanBins / 2;
  };
  if (!s_.scaled) {
    // The finest widths at which this cycle fits; the mean's no finer than 1/64 of the
    // range's (a mean at the origin would ask for the finest double).
    int er = range > 0 ? std::ilogb(range / kRangeBins) - 1 : -1074;
    er = std::max(er, -1074);
    while (!range_fits(er)) ++er;
    const double dm = std::abs(mean - origin_);
    int em = dm > 0 ? std::ilogb(dm / (kMeanBins / 2)) - 1 : er - 6;
    em = std::max({em, er - 6, -1074});
    while (!mean_fits(em)) ++em;
    s_.range_exponent = er;
    s_.mean_exponent = em;
    s_.scaled = true;
  }
  while (!range_fits(s_.range_exponent)) coarsenRange();
  while (!mean_fits(s_.mean_exponent)) coarsenMean();
  const int i = rangeBin(range, s_.range_exponent);
  const int j = meanBin(mean, s_.mean_exponent) + kMeanBins / 2;
  s_.counts[static_cast<size_t>(i) * kMeanBins + j] += cycles;
  s_.total += cycles;
  s_.max_range = std::max(s_.max_range, range);
}

// Width doubled: range bin i → ⌊i/2⌋, or mean bin k = j − 32 → ⌊k/2⌋. The edges at
// multiples of 2w are edges at multiples of w, so every cycle lands where it would have
// been counted at the coarser width.
void Rainflow::coarsenRange() {
  std::fill(merged_.begin(), merged_.end(), 0.0);
  for (int i = 0; i < kRangeBins; ++i) {
    for (int j = 0; j < kMeanBins; ++j) merged_[static_cast<size_t>(i / 2) * kMeanBins + j] += s_.counts[static_cast<size_t>(i) * kMeanBins + j];
  }
  s_.counts.swap(merged_);
  ++s_.range_exponent;
}

void Rainflow::coarsenMean() {
  std::fill(merged_.begin(), merged_.end(), 0.0);
  for (int i = 0; i < kRangeBins; ++i) {
    for (int j = 0; j < kMeanBins; ++j) {
      const int k = j - kMeanBins / 2;
      const int k2 = k >= 0 ? k / 2 : -((-k + 1) / 2);  // ⌊k/2⌋
      merged_[static_cast<size_t>(i) * kMeanBins + (k2 + kMeanBins / 2)] += s_.counts[static_cast<size_t>(i) * kMeanBins + j];
    }
  }
  s_.counts.swap(merged_);
  ++s_.mean_exponent;
}

Rainflow Rainflow::finished() const {
  Rainflow f(*this);
  if (f.s_.started && f.s_.dir != 0) f.push(f.s_.run);  // the last sample: a turning point
  std::vector<double> residue;
  residue.swap(f.s_.stack);
  for (size_t i = 0; i + 1 < residue.size(); ++i) f.count(residue[i], residue[i + 1], 0.5);
  return f;
}

std::vector<RainflowBin> Rainflow::histogram() const {
  const Rainflow f = finished();
  std::vector<RainflowBin> out;
  if (!f.s_.scaled) return out;
  const double w = std::ldexp(1.0, f.s_.range_exponent), wm = std::ldexp(1.0, f.s_.mean_exponent);
  for (int i = 0; i < kRangeBins; ++i) {
    for (int j = 0; j < kMeanBins; ++j) {
      const double c = f.s_.counts[static_cast<size_t>(i) * kMeanBins + j];
      if (c == 0.0) continue;
      const int k = j - kMeanBins / 2;
      out.push_back({i * w, (i + 1) * w, origin_ + k * wm, origin_ + (k + 1) * wm, c});
    }
  }
  return out;
}

double Rainflow::totalCycles() const { return finished().s_.total; }
double Rainflow::maxRange() const { return finished().s_.max_range; }

double Rainflow::binWidth() const {
  const Rainflow f = finished();
  return f.s_.scaled ? std::ldexp(1.0, f.s_.range_exponent) : 0.0;
}

double Rainflow::meanBinWidth() const {
  const Rainflow f = finished();
  return f.s_.scaled ? std::ldexp(1.0, f.s_.mean_exponent) : 0.0;
}

void Rainflow::restore(const RainflowState& s) {
  if (s.counts.size() != s_.counts.size() || s.stack.size() > static_cast<size_t>(capacity_))
    throw std::invalid_argument("Rainflow::restore: a state of another histogram or residue size");
  // Copied into the room reserved at construction: add() still never allocates.
  s_.stack.assign(s.stack.begin(), s.stack.end());
  std::copy(s.counts.begin(), s.counts.end(), s_.counts.begin());
  s_.started = s.started;
  s_.dir = s.dir;
  s_.run = s.run;
  s_.scaled = s.scaled;
  s_.range_exponent = s.range_exponent;
  s_.mean_exponent = s.mean_exponent;
  s_.total = s.total;
  s_.max_range = s.max_range;
  s_.overflows = s.overflows;
}

// ---- Welch -----------------------------------------------------------------------

Welch::Welch(int channels, int segment, double dt) : channels_(channels), n_(segment), dt_(dt) {
  if (segment < 8 || segment % 2 != 0) throw std::invalid_argument("Welch: the segment must be even and at least 8");
  if (!(dt > 0)) throw std::invalid_argument("Welch: dt must be positive");
  window_.resize(static_cast<size_t>(n_));
  for (int i = 0; i < n_; ++i) {
    window_[i] = 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * i / n_));
    window_power_ += window_[i] * window_[i];
  }
  buf_.assign(static_cast<size_t>(channels_) * n_, 0.0);
  acc_.assign(static_cast<size_t>(channels_) * bins(), 0.0);
  rbuf_ = fftwArray<double>(n_);
  cbuf_ = fftwArray<fftw_complex>(bins());
  plan_ = fftwPlan(fftw_plan_dft_r2c_1d(n_, rbuf_.get(), cbuf_.get(), FFTW_ESTIMATE), "Welch segment's transform");
}

void Welch::add(const double* row) {
  for (int c = 0; c < channels_; ++c) buf_[static_cast<size_t>(c) * n_ + fill_] = row[c];
  if (++fill_ == n_) segmentDone();
}

void Welch::segmentDone() {
  const int nb = bins(), half = n_ / 2;
  for (int c = 0; c < channels_; ++c) {
    double* x = buf_.data() + static_cast<size_t>(c) * n_;
    double mean = 0;
    for (int i = 0; i < n_; ++i) mean += x[i];
    mean /= n_;
    for (int i = 0; i < n_; ++i) rbuf_[i] = (x[i] - mean) * window_[i];
    fftw_execute_dft_r2c(plan_.get(), rbuf_.get(), cbuf_.get());
    double* a = acc_.data() + static_cast<size_t>(c) * nb;
    for (int k = 0; k < nb; ++k) a[k] += cbuf_[k][0] * cbuf_[k][0] + cbuf_[k][1] * cbuf_[k][1];
    std::copy(x + half, x + n_, x);  // the second half starts the next segment
  }
  fill_ = half;
  ++segments_;
}

double Welch::density(int c, int k) const {
  if (segments_ == 0) return 0.0;
  const double fs = 1.0 / dt_;
  const double one_sided = (k == 0 || k == n_ / 2) ? 1.0 : 2.0;
  return acc_[static_cast<size_t>(c) * bins() + k] * one_sided / (fs * window_power_ * segments_);
}

WelchState Welch::state() const { return {dt_, fill_, segments_, buf_, acc_}; }

void Welch::restore(const WelchState& s) {
  if (s.buf.size() != buf_.size() || s.acc.size() != acc_.size() || s.fill < 0 || s.fill >= n_ || s.segments < 0)
    throw std::invalid_argument("Welch::restore: a state of other channels or another segment");
  std::copy(s.buf.begin(), s.buf.end(), buf_.begin());
  std::copy(s.acc.begin(), s.acc.end(), acc_.begin());
  fill_ = s.fill;
  segments_ = s.segments;
}

// ---- the set ---------------------------------------------------------------------

bool FatigueOptions::crossingsOn() const {
  return std::any_of(crossings.begin(), crossings.end(), [](const auto& v) { return !v.empty(); });
}

Fatigue::Fatigue(const std::vector<std::string>& names, const FatigueOptions& options, double dt)
    : names_(names), opt_(options) {
  const size_t n = names.size();
  opt_.crossings.resize(n);
  if (opt_.rainflow) {
    for (size_t c = 0; c < n; ++c) rainflow_.emplace_back(c < opt_.rainflow_origins.size() ? opt_.rainflow_origins[c] : 0.0);
  }
  if (opt_.crossingsOn()) {
    for (size_t c = 0; c < n; ++c) crossings_.emplace_back(opt_.crossings[c]);
  }
  if (opt_.psd_segment > 0 && dt > 0) welch_ = std::make_unique<Welch>(static_cast<int>(n), opt_.psd_segment, dt);
}

void Fatigue::update(const Chunk& chunk) {
  // Without a step given, the first window's (allocates once, not in the steady state).
  if (opt_.psd_segment > 0 && !welch_ && chunk.rows > 0)
    welch_ = std::make_unique<Welch>(static_cast<int>(names_.size()), opt_.psd_segment, chunk.dt);
  for (int i = 0; i < chunk.rows; ++i) {
    const double* row = chunk.data.data() + static_cast<std::ptrdiff_t>(i) * chunk.columns();
    for (int c = 0; c < static_cast<int>(rainflow_.size()); ++c) rainflow_[c].add(row[c]);
    for (int c = 0; c < static_cast<int>(crossings_.size()); ++c) {
      if (!crossings_[c].levels().empty()) crossings_[c].add(row[c]);
    }
    if (welch_) welch_->add(row);
  }
}

FatigueState Fatigue::state() const {
  FatigueState s;
  for (const Rainflow& r : rainflow_) s.rainflow.push_back(r.state());
  for (const LevelCrossings& c : crossings_) s.crossings.push_back(c.state());
  if (welch_) s.welch = welch_->state();
  return s;
}

void Fatigue::restore(const FatigueState& s) {
  // A checkpoint follows a window, so a PSD's state has its step.
  if (s.rainflow.size() != rainflow_.size() || s.crossings.size() != crossings_.size() ||
      (s.welch.dt > 0) != (opt_.psd_segment > 0))
    throw std::invalid_argument("Fatigue::restore: a state of other fatigue outputs");
  for (size_t c = 0; c < rainflow_.size(); ++c) rainflow_[c].restore(s.rainflow[c]);
  for (size_t c = 0; c < crossings_.size(); ++c) crossings_[c].restore(s.crossings[c]);
  if (s.welch.dt > 0) {
    if (!welch_) welch_ = std::make_unique<Welch>(static_cast<int>(names_.size()), opt_.psd_segment, s.welch.dt);
    welch_->restore(s.welch);
  }
}

std::string Fatigue::rainflowCsv() const {
  std::string out = "channel,range_low,range_high,mean_low,mean_high,cycles\n";
  for (size_t c = 0; c < rainflow_.size(); ++c) {
    for (const RainflowBin& b : rainflow_[c].histogram()) {
      out += names_[c];
      for (double v : {b.range_low, b.range_high, b.mean_low, b.mean_high, b.cycles}) {
        out += ',';
        appendShortest(out, v);
      }
      out += '\n';
    }
  }
  return out;
}

std::string Fatigue::crossingsCsv() const {
  std::string out = "channel,level,up,down\n";
  for (size_t c = 0; c < crossings_.size(); ++c) {
    const LevelCrossings& lc = crossings_[c];
    for (size_t k = 0; k < lc.levels().size(); ++k) {
      out += names_[c];
      out += ',';
      appendShortest(out, lc.levels()[k]);
      out += ',' + std::to_string(lc.up(k)) + ',' + std::to_string(lc.down(k)) + '\n';
    }
  }
  return out;
}

std::string Fatigue::psdCsv() const {
  std::string out = "frequency";
  for (const std::string& name : names_) out += ',' + name;
  out += '\n';
  if (!welch_ || welch_->segments() == 0) return out;
  for (int k = 0; k < welch_->bins(); ++k) {
    appendShortest(out, welch_->frequency(k));
    for (size_t c = 0; c < names_.size(); ++c) {
      out += ',';
      appendShortest(out, welch_->density(static_cast<int>(c), k));
    }
    out += '\n';
  }
  return out;
}

}  // namespace taxidyn::stream
