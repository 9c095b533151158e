#include "taxidyn/run/checkpoint.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "taxidyn/common/atomic_file.hpp"
#include "taxidyn/common/error.hpp"
#include "taxidyn/common/output_path.hpp"
#include "taxidyn/common/text.hpp"

namespace taxidyn::run {

namespace {

constexpr char kMagic[8] = {'T', 'X', 'D', 'Y', 'C', 'K', 'P', 'T'};

// Raw little-endian-host serialization of plain values, vectors and matrices.
class Writer {
 public:
  template <class T>
  void put(const T& v) {
    buf_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void matrix(const Eigen::Ref<const Eigen::MatrixXd>& m) {
    put<std::int64_t>(m.rows());
    put<std::int64_t>(m.cols());
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      for (Eigen::Index i = 0; i < m.rows(); ++i) put(m(i, j));
  }
  void text(const std::string& s) {
    put<std::int64_t>(static_cast<std::int64_t>(s.size()));
    buf_ += s;
  }
  const std::string& bytes() const { return buf_; }

 private:
  std::string buf_;
};

class Reader {
 public:
  Reader(const std::string& b, const std::string& path) : b_(b), path_(path) {}
  template <class T>
  T get() {
    T v;
    if (at_ + sizeof v > b_.size()) damaged();
    std::memcpy(&v, b_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  Eigen::MatrixXd matrix() {
    const auto r = get<std::int64_t>(), c = get<std::int64_t>();
    if (r < 0 || c < 0 || r * c > static_cast<std::int64_t>(b_.size())) damaged();
    Eigen::MatrixXd m(r, c);
    for (Eigen::Index j = 0; j < c; ++j)
      for (Eigen::Index i = 0; i < r; ++i) m(i, j) = get<double>();
    return m;
  }
  std::string text() {
    const auto n = get<std::int64_t>();
    if (n < 0 || static_cast<std::uint64_t>(n) > b_.size() - at_) damaged();
    std::string s = b_.substr(at_, static_cast<size_t>(n));
    at_ += static_cast<size_t>(n);
    return s;
  }
  bool atEnd() const { return at_ == b_.size(); }
  [[noreturn]] void damaged() const {
    throw ConfigError(path_, "", "damaged checkpoint (truncated or corrupt); expected a complete taxidyn checkpoint");
  }

 private:
  const std::string& b_;
  const std::string& path_;
  size_t at_ = 0;
};

void putStats(Writer& w, const std::vector<stream::ChannelStats>& stats) {
  w.put<std::int64_t>(static_cast<std::int64_t>(stats.size()));
  for (const stream::ChannelStats& c : stats) {
    w.put(c.static_value);
    w.put(c.min);
    w.put(c.max);
    w.put(c.t_min);
    w.put(c.t_max);
  }
}

void putExceedance(Writer& w, const stream::Exceedance& e) {
  w.put<std::int32_t>(e.sign);
  for (double v : {e.t_start, e.t_end, e.x_start, e.x_end, e.peak, e.t_peak, e.x_peak}) w.put(v);
}

void putValues(Writer& w, const std::vector<double>& v) {
  w.put<std::int64_t>(static_cast<std::int64_t>(v.size()));
  for (double x : v) w.put(x);
}

// A count of items that follow: refused when negative or beyond what the payload can hold.
size_t count(Reader& r, size_t payload) {
  const auto n = r.get<std::int64_t>();
  if (n < 0 || static_cast<std::uint64_t>(n) > payload) r.damaged();
  return static_cast<size_t>(n);
}

std::vector<stream::ChannelStats> getStats(Reader& r, size_t payload) {
  std::vector<stream::ChannelStats> stats(count(r, payload));
  for (stream::ChannelStats& c : stats) {
    c.static_value = r.get<double>();
    c.min = r.get<double>();
    c.max = r.get<double>();
    c.t_min = r.get<double>();
    c.t_max = r.get<double>();
  }
  return stats;
}

std::vector<double> getValues(Reader& r, size_t payload) {
  std::vector<double> v(count(r, payload));
  for (double& x : v) x = r.get<double>();
  return v;
}

stream::Exceedance getExceedance(Reader& r) {
  stream::Exceedance e;
  e.sign = r.get<std::int32_t>();
  for (double* v : {&e.t_start, &e.t_end, &e.x_start, &e.x_end, &e.peak, &e.t_peak, &e.x_peak}) *v = r.get<double>();
  return e;
}

}  // namespace

std::uint64_t configHash(const std::string& config_path, const std::vector<std::string>& overrides) {
  std::ifstream f(config_path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  const std::string text = s.str();
  std::uint64_t h = fnv1a(text.data(), text.size());
  for (const std::string& o : overrides) {
    h = fnv1a("\0", 1, h);
    h = fnv1a(o.data(), o.size(), h);
  }
  return h;
}

namespace {

void putTimeHistory(Writer& w, const timehist::TimeHistoryState& th) {
  w.put<std::int64_t>(th.step);
  w.matrix(th.x);
  w.put(th.t0);
  w.put(th.h);
  w.put(th.h_next);
  w.put<std::uint8_t>(th.fsal);
  w.matrix(th.x0);
  w.matrix(th.k);
  for (long c : {th.rhs_evaluations, th.split_steps, th.accepted_steps, th.rejected_steps}) w.put<std::int64_t>(c);
}

timehist::TimeHistoryState getTimeHistory(Reader& r) {
  timehist::TimeHistoryState th;
  th.step = r.get<std::int64_t>();
  th.x = r.matrix();
  th.t0 = r.get<double>();
  th.h = r.get<double>();
  th.h_next = r.get<double>();
  th.fsal = r.get<std::uint8_t>() != 0;
  th.x0 = r.matrix();
  th.k = r.matrix();
  for (long* c : {&th.rhs_evaluations, &th.split_steps, &th.accepted_steps, &th.rejected_steps})
    *c = static_cast<long>(r.get<std::int64_t>());
  return th;
}

void putRainflow(Writer& w, const stream::RainflowState& s) {
  w.put<std::uint8_t>(s.started);
  w.put<std::int32_t>(s.dir);
  w.put(s.run);
  putValues(w, s.stack);
  w.put<std::uint8_t>(s.scaled);
  w.put<std::int32_t>(s.range_exponent);
  w.put<std::int32_t>(s.mean_exponent);
  putValues(w, s.counts);
  w.put(s.total);
  w.put(s.max_range);
  w.put<std::int64_t>(s.overflows);
}

stream::RainflowState getRainflow(Reader& r, size_t size) {
  stream::RainflowState s;
  s.started = r.get<std::uint8_t>() != 0;
  s.dir = r.get<std::int32_t>();
  s.run = r.get<double>();
  s.stack = getValues(r, size);
  s.scaled = r.get<std::uint8_t>() != 0;
  s.range_exponent = r.get<std::int32_t>();
  s.mean_exponent = r.get<std::int32_t>();
  s.counts = getValues(r, size);
  s.total = r.get<double>();
  s.max_range = r.get<double>();
  s.overflows = static_cast<long>(r.get<std::int64_t>());
  if (s.dir < -1 || s.dir > 1 || s.overflows < 0) r.damaged();
  return s;
}

void putCounts(Writer& w, const std::vector<long>& v) {
  w.put<std::int64_t>(static_cast<std::int64_t>(v.size()));
  for (long x : v) w.put<std::int64_t>(x);
}

std::vector<long> getCounts(Reader& r, size_t size) {
  std::vector<long> v(count(r, size));
  for (long& x : v) x = static_cast<long>(r.get<std::int64_t>());
  return v;
}

void putFatigue(Writer& w, const stream::FatigueState& f) {
  w.put<std::int64_t>(static_cast<std::int64_t>(f.rainflow.size()));
  for (const stream::RainflowState& s : f.rainflow) putRainflow(w, s);
  w.put<std::int64_t>(static_cast<std::int64_t>(f.crossings.size()));
  for (const stream::LevelCrossingState& s : f.crossings) {
    w.put<std::uint8_t>(s.started);
    w.put(s.last);
    putCounts(w, s.up);
    putCounts(w, s.down);
  }
  w.put(f.welch.dt);
  w.put<std::int64_t>(f.welch.fill);
  w.put<std::int64_t>(f.welch.segments);
  putValues(w, f.welch.buf);
  putValues(w, f.welch.acc);
}

stream::FatigueState getFatigue(Reader& r, size_t size) {
  stream::FatigueState f;
  f.rainflow.resize(count(r, size));
  for (stream::RainflowState& s : f.rainflow) s = getRainflow(r, size);
  f.crossings.resize(count(r, size));
  for (stream::LevelCrossingState& s : f.crossings) {
    s.started = r.get<std::uint8_t>() != 0;
    s.last = r.get<double>();
    s.up = getCounts(r, size);
    s.down = getCounts(r, size);
  }
  f.welch.dt = r.get<double>();
  const auto fill = r.get<std::int64_t>();
  if (fill < 0 || fill > (1 << 24)) r.damaged();
  f.welch.fill = static_cast<int>(fill);
  f.welch.segments = static_cast<long>(r.get<std::int64_t>());
  f.welch.buf = getValues(r, size);
  f.welch.acc = getValues(r, size);
  return f;
}

}  // namespace

void writeCheckpoint(const std::string& path, const Checkpoint& cp) {
  Writer w;
  putTimeHistory(w, cp.state.th);
  const synth::SynthState& sy = cp.state.synth;
  w.put<std::int64_t>(sy.step);
  w.matrix(sy.x);
  w.matrix(sy.f);
  w.matrix(sy.tail);
  const CouplingState& cs = cp.state.coupling;
  w.put<std::int64_t>(cs.hi.step);
  w.matrix(cs.hi.x);
  w.matrix(cs.hi.u);
  w.matrix(cs.u_before);
  putTimeHistory(w, cs.shadow);
  putValues(w, cs.decoupling);
  w.put(cs.failed_at);
  for (long c : {cs.windows, cs.iterations, cs.most_iterations, cs.unconverged, cs.last_passes})
    w.put<std::int64_t>(c);
  putStats(w, cp.stats);
  w.put<std::int64_t>(cp.samples);
  w.put<std::int64_t>(static_cast<std::int64_t>(cp.events.size()));
  for (const stream::EventCount& e : cp.events) {
    w.text(e.gear);
    w.text(e.kind);
    w.put<std::int64_t>(e.count);
  }
  w.put<std::int64_t>(static_cast<std::int64_t>(cp.ride.size()));
  for (const stream::ExceedanceState& e : cp.ride) {
    w.put<std::int64_t>(e.count_above);
    w.put<std::int64_t>(e.count_below);
    w.put(e.time_closed);
    w.put<std::int64_t>(static_cast<std::int64_t>(e.listed.size()));
    for (const stream::Exceedance& x : e.listed) putExceedance(w, x);
    w.put<std::int32_t>(e.in);
    putExceedance(w, e.current);
    w.put<std::uint8_t>(e.started);
    w.put(e.t_last);
    w.put(e.a_last);
  }
  putStats(w, cp.tires);
  const stream::CorrelatedRows& co = cp.correlated;
  w.put<std::int64_t>(co.channels);
  w.put<std::int64_t>(co.gears);
  for (const std::vector<double>* v : {&co.at_min, &co.at_max, &co.x_at_min, &co.x_at_max}) putValues(w, *v);
  putFatigue(w, cp.fatigue);
  w.put<std::int64_t>(static_cast<std::int64_t>(cp.sinks.size()));
  for (const stream::SinkPosition& p : cp.sinks) {
    w.put<std::int64_t>(p.rows);
    w.put<std::int64_t>(p.bytes);
  }
  // Header: magic, version, config hash, payload size and hash.
  Writer head;
  for (char c : kMagic) head.put(c);
  head.put(kCheckpointVersion);
  head.put(cp.config_hash);
  head.put<std::uint64_t>(w.bytes().size());
  head.put(fnv1a(w.bytes().data(), w.bytes().size()));

  writeFileAtomically(path, {std::string_view(head.bytes().data(), head.bytes().size()),
                             std::string_view(w.bytes().data(), w.bytes().size())},
                      "the checkpoint", SpecialFiles::Refuse);
}

void checkCheckpointPath(const std::string& path, const std::string& option) {
  const PathInfo p = inspectPath(path);
  if (p.replaceable()) return;  // missing when reading: readCheckpoint says it cannot be read
  const bool reading = option == "--resume";
  throw ConfigError(path, option,
                    p.describe() + (reading ? "; expected a checkpoint file that --checkpoint wrote"
                                            : "; expected a regular file or a new path (a checkpoint is replaced "
                                              "by renaming and removed when the run completes)"));
}

Checkpoint readCheckpoint(const std::string& path, std::uint64_t expected_hash) {
  checkCheckpointPath(path, "--resume");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError(path, "", "cannot read the checkpoint: " + std::string(std::strerror(errno)));
  std::stringstream s;
  s << f.rdbuf();
  const std::string all = s.str();
  Reader head(all, path);
  for (char c : kMagic) {
    if (head.get<char>() != c) throw ConfigError(path, "", "not a taxidyn checkpoint");
  }
  const auto version = head.get<std::uint32_t>();
  if (version != kCheckpointVersion) {
    throw ConfigError(path, "", "checkpoint format version " + std::to_string(version) +
                                    "; expected version " + std::to_string(kCheckpointVersion));
  }
  Checkpoint cp;
  cp.config_hash = head.get<std::uint64_t>();
  if (cp.config_hash != expected_hash) {
    throw ConfigError(path, "", "checkpoint of another config (or other --set overrides); "
                                "expected one written by this config");
  }
  const auto size = head.get<std::uint64_t>();
  const auto hash = head.get<std::uint64_t>();
  const size_t header = sizeof kMagic + sizeof(std::uint32_t) + 3 * sizeof(std::uint64_t);
  if (all.size() != header + size) head.damaged();
  const std::string payload = all.substr(header);
  if (fnv1a(payload.data(), payload.size()) != hash) head.damaged();

  Reader r(payload, path);
  cp.state.th = getTimeHistory(r);
  synth::SynthState& sy = cp.state.synth;
  sy.step = r.get<std::int64_t>();
  sy.x = r.matrix();
  sy.f = r.matrix();
  sy.tail = r.matrix();
  CouplingState& cs = cp.state.coupling;
  cs.hi.step = r.get<std::int64_t>();
  cs.hi.x = r.matrix();
  cs.hi.u = r.matrix();
  cs.u_before = r.matrix();
  cs.shadow = getTimeHistory(r);
  cs.decoupling = getValues(r, payload.size());
  cs.failed_at = r.get<double>();
  for (long* c : {&cs.windows, &cs.iterations, &cs.most_iterations, &cs.unconverged, &cs.last_passes})
    *c = static_cast<long>(r.get<std::int64_t>());
  cp.stats = getStats(r, payload.size());
  cp.samples = r.get<std::int64_t>();
  const auto events = r.get<std::int64_t>();
  if (events < 0 || static_cast<std::uint64_t>(events) > payload.size()) r.damaged();
  cp.events.resize(static_cast<size_t>(events));
  for (stream::EventCount& e : cp.events) {
    e.gear = r.text();
    e.kind = r.text();
    e.count = r.get<std::int64_t>();
  }
  cp.ride.resize(count(r, payload.size()));
  for (stream::ExceedanceState& e : cp.ride) {
    e.count_above = r.get<std::int64_t>();
    e.count_below = r.get<std::int64_t>();
    e.time_closed = r.get<double>();
    e.listed.resize(count(r, payload.size()));
    for (stream::Exceedance& x : e.listed) x = getExceedance(r);
    e.in = r.get<std::int32_t>();
    e.current = getExceedance(r);
    e.started = r.get<std::uint8_t>() != 0;
    e.t_last = r.get<double>();
    e.a_last = r.get<double>();
    if (e.in < -1 || e.in > 1 || e.count_above < 0 || e.count_below < 0) r.damaged();
  }
  cp.tires = getStats(r, payload.size());
  stream::CorrelatedRows& co = cp.correlated;
  const size_t channels = count(r, payload.size()), gears = count(r, payload.size());
  if (channels > 1u << 20 || gears > 1u << 20) r.damaged();
  co.channels = static_cast<int>(channels);
  co.gears = static_cast<int>(gears);
  for (std::vector<double>* v : {&co.at_min, &co.at_max, &co.x_at_min, &co.x_at_max}) *v = getValues(r, payload.size());
  if (!co.fits(co.channels, co.gears)) r.damaged();
  cp.fatigue = getFatigue(r, payload.size());
  cp.sinks.resize(static_cast<size_t>(r.get<std::int64_t>()));
  for (stream::SinkPosition& p : cp.sinks) {
    p.rows = r.get<std::int64_t>();
    p.bytes = r.get<std::int64_t>();
  }
  if (!r.atEnd()) r.damaged();
  return cp;
}

}  // namespace taxidyn::run
