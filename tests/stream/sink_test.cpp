// Sinks: the partial name until finish, abandon and resume, byte-exact continuation,
// the f64 layout and its sidecar, write errors (full device, file size limit, full
// file system) and no allocation per write.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "support/alloc_counts.hpp"  // the counting operator new: support/alloc_counter.cpp
#include "support/cli_helpers.hpp"
#include "support/special_files.hpp"
#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/stream/sink.hpp"

namespace {

using namespace taxidyn;
// Counts operator new while armed (the steady-state tests).
using taxidyn::testing::g_count;
using taxidyn::testing::g_news;
using taxidyn::testing::isCharDevice;
using taxidyn::testing::slurp;
using taxidyn::testing::SmallTmpfs;
using stream::Chunk;
using stream::Sink;
using stream::SinkPosition;
namespace fs = std::filesystem;

constexpr double kDt = 0.0005;  // sample step of the test chunks [time]

fs::path scratch() { return taxidyn::testing::scratchDir("taxidyn_sink_"); }

std::vector<std::string> names(int channels) {
  std::vector<std::string> n;
  for (int c = 0; c < channels; ++c) n.push_back("ch" + std::to_string(c) + ".force");
  return n;
}

// Rows first_step .. first_step + rows − 1 of a smooth signal with untidy decimals.
Chunk chunkAt(long first_step, int rows, int channels, int capacity = 0) {
  Chunk ch(capacity > 0 ? capacity : rows, channels, kDt);
  ch.first_step = first_step;
  ch.rows = rows;
  for (int i = 0; i < rows; ++i) {
    for (int c = 0; c < channels; ++c) {
      ch.data(i, c) = 1e4 * std::sin(0.013 * static_cast<double>(first_step + i) + c) / 3.0 + c;
    }
  }
  return ch;
}

std::vector<double> readF64(const fs::path& p) {
  const std::string b = slurp(p);
  std::vector<double> v(b.size() / 8);
  for (size_t i = 0; i < v.size(); ++i) {
    std::uint64_t u = 0;
    for (int k = 7; k >= 0; --k) u = (u << 8) | static_cast<unsigned char>(b[8 * i + k]);  // little-endian
    std::memcpy(&v[i], &u, 8);
  }
  return v;
}

// Both formats, through the factory.
class SinkFormat : public ::testing::TestWithParam<std::string> {
 protected:
  fs::path out() const { return scratch() / (GetParam() == "f64" ? "o.f64" : "o.csv"); }
  std::unique_ptr<Sink> make(const fs::path& p) const { return stream::makeSink(p.string(), GetParam()); }
  // A run to `p` that wrote `c` (every `stride`-th row) and was abandoned: its position.
  SinkPosition abandonedAfter(const fs::path& p, const Chunk& c, int stride) const {
    auto s = make(p);
    s->begin(names(2));
    s->write(c, stride);
    const SinkPosition pos = s->flushedPosition();
    s->abandon();
    return pos;
  }
  bool f64() const { return GetParam() == "f64"; }
};

TEST_P(SinkFormat, FinishRenamesThePartialFileToThePath) {
  const fs::path p = out();
  auto s = make(p);
  s->begin(names(3));
  s->write(chunkAt(0, 50, 3), 1);
  EXPECT_TRUE(fs::exists(p.string() + ".partial"));
  EXPECT_FALSE(fs::exists(p));
  s->finish();
  EXPECT_TRUE(fs::exists(p));
  EXPECT_FALSE(fs::exists(p.string() + ".partial"));
  if (f64()) {
    EXPECT_EQ(fs::file_size(p), 50u * 4 * 8);
    EXPECT_TRUE(fs::exists(p.string() + ".json"));
    EXPECT_FALSE(fs::exists(p.string() + ".json.partial"));
    EXPECT_FALSE(fs::exists(p.string() + ".partial.json"));
  }
  s.reset();
  EXPECT_TRUE(fs::exists(p)) << "a finished file survives its sink";
}

TEST_P(SinkFormat, AbandonKeepsThePartialFileWithEveryRow) {
  const fs::path p = out();
  auto s = make(p);
  s->begin(names(2));
  s->write(chunkAt(0, 40, 2), 1);
  s->abandon();
  s.reset();
  EXPECT_FALSE(fs::exists(p));
  ASSERT_TRUE(fs::exists(p.string() + ".partial"));
  if (f64()) {
    EXPECT_EQ(fs::file_size(p.string() + ".partial"), 40u * 3 * 8);
    EXPECT_FALSE(fs::exists(p.string() + ".json")) << "the sidecar of a finished file only";
    const std::string side = slurp(p.string() + ".partial.json");
    EXPECT_NE(side.find("\"complete\": false"), std::string::npos) << side;
    EXPECT_NE(side.find("\"rows\": 40,"), std::string::npos) << side;
    EXPECT_NE(side.find("\"data\": \"o.f64.partial\""), std::string::npos) << side;
  } else {
    const std::string text = slurp(p.string() + ".partial");
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 41);
  }
}

TEST_P(SinkFormat, DestroyedUnfinishedLeavesNothing) {
  const fs::path p = out();
  {
    auto s = make(p);
    s->begin(names(2));
    s->write(chunkAt(0, 40, 2), 1);
  }  // an error unwinds past the sink
  EXPECT_TRUE(fs::is_empty(p.parent_path()));
}

// A run stopped after A and resumed from the checkpoint writes the same bytes as one that
// ran straight through, even with rows written after the checkpoint before it stopped.
TEST_P(SinkFormat, ResumeCutsToThePositionAndContinuesByteIdentically) {
  // The same name in two directories, so the f64 sidecars compare byte for byte too.
  fs::create_directories(scratch() / "straight");
  fs::create_directories(scratch() / "resumed");
  const fs::path straight = scratch() / "straight" / out().filename();
  const fs::path resumed = scratch() / "resumed" / out().filename();
  const Chunk a = chunkAt(0, 700, 5, 1024);
  const Chunk b = chunkAt(700, 900, 5, 1024);  // spans a buffer flush
  const Chunk late = chunkAt(1600, 50, 5);
  {
    auto s = make(straight);
    s->begin(names(5));
    s->write(a, 1);
    s->write(b, 1);
    s->finish();
  }
  SinkPosition pos;
  {
    auto s = make(resumed);
    s->begin(names(5));
    s->write(a, 1);
    pos = s->flushedPosition();
    s->write(late, 1);  // after the checkpoint: must be cut
    s->abandon();
  }
  EXPECT_EQ(pos.rows, 700);
  EXPECT_GT(static_cast<long>(fs::file_size(resumed.string() + ".partial")), pos.bytes);
  {
    auto s = make(resumed);
    s->resume(names(5), pos);
    s->write(b, 1);
    s->finish();
  }
  ASSERT_TRUE(fs::exists(resumed));
  EXPECT_TRUE(slurp(resumed) == slurp(straight)) << "resumed output differs from the straight run";
  if (f64()) {
    EXPECT_EQ(slurp(resumed.string() + ".json"), slurp(straight.string() + ".json"));
    EXPECT_FALSE(fs::exists(resumed.string() + ".partial.json")) << "the abandoned run's sidecar is gone";
  }
}

// Resumed and abandoned again before any new row: the sidecar still knows the step.
TEST_P(SinkFormat, ResumeThenAbandonKeepsTheRows) {
  const fs::path p = out();
  const SinkPosition pos = abandonedAfter(p, chunkAt(0, 30, 2), 2);
  EXPECT_EQ(pos.rows, 15);
  const std::string before = slurp(p.string() + ".partial");
  {
    auto s = make(p);
    s->resume(names(2), pos);
    s->abandon();
  }
  EXPECT_EQ(slurp(p.string() + ".partial"), before);
  if (f64()) {
    const std::string side = slurp(p.string() + ".partial.json");
    EXPECT_NE(side.find("\"dt\": 0.001,"), std::string::npos) << side;
    EXPECT_NE(side.find("\"rows\": 15,"), std::string::npos) << side;
  }
}

TEST_P(SinkFormat, ResumeFailsOnAMissingPartialFile) {
  auto s = make(out());
  EXPECT_THROW(s->resume(names(2), {10, f64() ? 240 : 300}), IoError);
}

TEST_P(SinkFormat, ResumeFailsOnAShortPartialFileAndLeavesIt) {
  const fs::path p = out();
  const SinkPosition pos = abandonedAfter(p, chunkAt(0, 20, 2), 1);
  fs::resize_file(p.string() + ".partial", static_cast<std::uintmax_t>(pos.bytes / 2));
  {
    auto s = make(p);
    try {
      s->resume(names(2), pos);
      ADD_FAILURE() << "resume of a short file succeeded";
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(p.string() + ".partial"), std::string::npos) << e.what();
    }
  }
  ASSERT_TRUE(fs::exists(p.string() + ".partial")) << "a failed resume must not delete what it could not resume";
  EXPECT_EQ(static_cast<long>(fs::file_size(p.string() + ".partial")), pos.bytes / 2);
}

TEST_P(SinkFormat, StandardOutputCannotBeResumed) {
  auto s = stream::makeSink("-", GetParam());
  try {
    s->resume(names(2), {0, 0});
    ADD_FAILURE() << "resumed standard output";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("standard output"), std::string::npos) << e.what();
  }
}

// A path naming a device is written in place: renaming a finished file onto it would
// replace the device (root writing -o /dev/null).
TEST_P(SinkFormat, DeviceIsWrittenInPlaceNeverReplaced) {
  const fs::path node = scratch() / "null-node", link = scratch() / "null";
  if (!taxidyn::testing::makeCharDevice(node)) GTEST_SKIP() << "cannot make a null device (mknod needs root)";
  fs::create_symlink(node, link);
  auto s = make(link);
  s->begin(names(2));
  s->write(chunkAt(0, 5000, 2), 1);
  s->finish();
  s.reset();
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_TRUE(isCharDevice(link));
  EXPECT_FALSE(fs::exists(link.string() + ".partial"));
  EXPECT_FALSE(fs::exists(link.string() + ".json"));
  auto again = make(link);
  EXPECT_THROW(again->resume(names(2), {0, 0}), IoError);
}

// /dev/full: every write fails with ENOSPC. Through a path naming it, the first flush fails.
TEST_P(SinkFormat, FullDeviceFailsAtWriteNamingThePath) {
  const fs::path node = scratch() / "full-node", link = scratch() / "full";
  if (!taxidyn::testing::makeFullDevice(node)) GTEST_SKIP() << "cannot make a full device (mknod needs root)";
  fs::create_symlink(node, link);
  auto s = make(link);
  s->begin(names(4));
  try {
    for (int k = 0; k < 100; ++k) s->write(chunkAt(1000L * k, 1000, 4), 1);
    ADD_FAILURE() << "writes to a full device succeeded";
  } catch (const IoError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(link.string()), std::string::npos) << m;
    EXPECT_NE(m.find(std::strerror(ENOSPC)), std::string::npos) << m;
  }
  s.reset();
  EXPECT_TRUE(isCharDevice(node));
  EXPECT_TRUE(fs::is_symlink(link));
}

// RLIMIT_FSIZE with SIGXFSZ ignored: writes past the limit fail with EFBIG, no root needed.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit r = saved_;
    r.rlim_cur = bytes;
    ok_ = setrlimit(RLIMIT_FSIZE, &r) == 0;
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, old_handler_);
  }
  bool ok() const { return ok_; }

 private:
  rlimit saved_{};
  void (*old_handler_)(int) = SIG_DFL;
  bool ok_ = false;
};

// Output small enough to stay buffered: the error surfaces at finish, never silently.
// (A file size limit, not a link to /dev/full under the partial name: the partial name
// must hold nothing or a regular file, and a link there is refused.)
TEST_P(SinkFormat, WriteErrorFailsAtFinishForASmallOutput) {
  const fs::path p = out();
  std::string message;
  {
    auto s = make(p);
    s->begin(names(2));
    s->write(chunkAt(0, 3, 2), 1);  // about 70 bytes, all in the sink's buffer
    FileSizeLimit limit(16);
    ASSERT_TRUE(limit.ok());
    try {
      s->finish();
      ADD_FAILURE() << "finish past the file size limit succeeded";
    } catch (const IoError& e) {
      message = e.what();
    }
  }
  EXPECT_NE(message.find(p.string()), std::string::npos) << message;
  EXPECT_NE(message.find(std::strerror(EFBIG)), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(p));
  EXPECT_FALSE(fs::exists(p.string() + ".partial")) << "the partial name is removed after an I/O failure";
}

TEST_P(SinkFormat, FileSizeLimitFailsWithEfbigAndLeavesNothing) {
  const fs::path p = out();
  std::string message;
  {
    auto s = make(p);
    s->begin(names(4));
    FileSizeLimit limit(100000);
    ASSERT_TRUE(limit.ok());
    try {
      for (int k = 0; k < 100; ++k) s->write(chunkAt(1000L * k, 1000, 4), 1);
      s->finish();
    } catch (const IoError& e) {
      message = e.what();
    }
  }
  EXPECT_NE(message.find(p.string()), std::string::npos) << message;
  EXPECT_NE(message.find(std::strerror(EFBIG)), std::string::npos) << message;
  EXPECT_TRUE(fs::is_empty(p.parent_path())) << "no final, partial or sidecar file after an I/O failure";
}

TEST_P(SinkFormat, FullFileSystemFailsWithEnospcAndLeavesNothing) {
  const fs::path dir = scratch() / "mnt";
  SmallTmpfs tmpfs(dir, "64k");
  if (!tmpfs.ok()) GTEST_SKIP() << "cannot mount a tmpfs here: " << std::strerror(errno);
  const fs::path p = dir / out().filename();
  std::string message;
  {
    auto s = make(p);
    s->begin(names(4));
    try {
      for (int k = 0; k < 100; ++k) s->write(chunkAt(1000L * k, 1000, 4), 1);
      s->finish();
    } catch (const IoError& e) {
      message = e.what();
    }
  }
  EXPECT_NE(message.find(p.string()), std::string::npos) << message;
  EXPECT_NE(message.find(std::strerror(ENOSPC)), std::string::npos) << message;
  EXPECT_TRUE(fs::is_empty(dir)) << "no final, partial or sidecar file after an I/O failure";
}

INSTANTIATE_TEST_SUITE_P(Formats, SinkFormat, ::testing::Values("csv", "f64"),
                         [](const auto& info) { return info.param; });

// ---- f64 specifics ----

TEST(F64Sink, RowsAreTimeThenChannelsAsLittleEndianFloat64) {
  const fs::path p = scratch() / "o.f64";
  stream::F64Sink s(p.string());
  s.begin(names(3));
  const Chunk a = chunkAt(0, 10, 3), b = chunkAt(10, 7, 3);
  s.write(a, 1);
  s.write(b, 1);
  s.finish();
  const std::vector<double> v = readF64(p);
  ASSERT_EQ(v.size(), 17u * 4);
  for (int r = 0; r < 17; ++r) {
    const Chunk& c = r < 10 ? a : b;
    const int i = r < 10 ? r : r - 10;
    EXPECT_EQ(v[4 * r], c.time(i));
    for (int k = 0; k < 3; ++k) EXPECT_EQ(v[4 * r + 1 + k], c.data(i, k)) << r << " " << k;
  }
  // t = 1.0 is 3ff0000000000000: its bytes in the file, low first.
  const fs::path one = scratch() / "one.f64";
  stream::F64Sink t(one.string());
  t.begin({});
  Chunk c(1, 0, 1.0);
  c.first_step = 1;
  c.rows = 1;
  t.write(c, 1);
  t.finish();
  EXPECT_EQ(slurp(one), std::string("\x00\x00\x00\x00\x00\x00\xf0\x3f", 8));
}

TEST(F64Sink, SidecarGivesChannelsUnitsStepRowsAndColumns) {
  const fs::path p = scratch() / "o.f64";
  stream::F64Sink s(p.string());
  s.setUnits({"lbf", "in", "lbf*in"});
  s.begin({"nose.strut_force", "nose.stroke", "M4_aft.md"});
  s.write(chunkAt(0, 101, 3), 4);  // steps 0, 4, ..., 100
  s.finish();
  const std::string j = slurp(p.string() + ".json");
  EXPECT_NE(j.find("\"format\": \"f64le\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"data\": \"o.f64\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"complete\": true"), std::string::npos) << j;
  EXPECT_NE(j.find("\"rows\": 26,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"columns\": 4,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"dt\": 0.002,"), std::string::npos) << j;  // chunk dt × stride
  EXPECT_NE(j.find("\"channels\": [\"nose.strut_force\", \"nose.stroke\", \"M4_aft.md\"]"), std::string::npos) << j;
  EXPECT_NE(j.find("\"units\": [\"lbf\", \"in\", \"lbf*in\"]"), std::string::npos) << j;
  EXPECT_EQ(fs::file_size(p), 26u * 4 * 8);
}

TEST(F64Sink, NoUnitsNoUnitsKeyAndNoRowsNullStep) {
  const fs::path p = scratch() / "o.f64";
  stream::F64Sink s(p.string());
  s.begin(names(2));
  s.finish();
  const std::string j = slurp(p.string() + ".json");
  EXPECT_EQ(j.find("\"units\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"dt\": null,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"rows\": 0,"), std::string::npos) << j;
  EXPECT_EQ(fs::file_size(p), 0u);
}

TEST(F64Sink, UnitsMustMatchTheChannels) {
  stream::F64Sink s((scratch() / "o.f64").string());
  s.setUnits({"lbf"});
  EXPECT_THROW(s.begin(names(2)), std::invalid_argument);
}

TEST(F64Sink, ResumeRejectsAPositionThatIsNotWholeRows) {
  const fs::path p = scratch() / "o.f64";
  SinkPosition pos;
  {
    stream::F64Sink s(p.string());
    s.begin(names(2));
    s.write(chunkAt(0, 20, 2), 1);
    pos = s.flushedPosition();
    s.abandon();
  }
  EXPECT_EQ(pos.bytes, 20 * 3 * 8);
  stream::F64Sink s(p.string());
  EXPECT_THROW(s.resume(names(2), {pos.rows, pos.bytes - 8}), IoError);
  EXPECT_EQ(static_cast<long>(fs::file_size(p.string() + ".partial")), pos.bytes) << "not cut";
}

TEST(F64Sink, BeginClearsAStaleAbandonedSidecar) {
  const fs::path p = scratch() / "o.f64";
  {
    stream::F64Sink s(p.string());
    s.begin(names(1));
    s.write(chunkAt(0, 5, 1), 1);
    s.abandon();
  }
  ASSERT_TRUE(fs::exists(p.string() + ".partial.json"));
  stream::F64Sink s(p.string());
  s.begin(names(1));
  EXPECT_FALSE(fs::exists(p.string() + ".partial.json"));
}

// The data fits the file system, its sidecar does not: neither appears.
TEST(F64Sink, SidecarThatCannotBeWrittenFailsTheFinishAndLeavesNothing) {
  const fs::path dir = scratch() / "mnt";
  SmallTmpfs tmpfs(dir, "64k");
  if (!tmpfs.ok()) GTEST_SKIP() << "cannot mount a tmpfs here: " << std::strerror(errno);
  const fs::path p = dir / "o.f64";
  std::string message;
  {
    stream::F64Sink s(p.string());
    s.begin(names(1));
    s.write(chunkAt(0, 4096, 1), 1);  // 4096 rows × 16 bytes: the whole 64 KiB
    try {
      s.finish();
    } catch (const IoError& e) {
      message = e.what();
    }
  }
  EXPECT_NE(message.find(p.string() + ".json"), std::string::npos) << message;
  EXPECT_TRUE(fs::is_empty(dir));
}

// ---- factory ----

TEST(MakeSink, AutoPicksF64ByTheExtension) {
  EXPECT_NE(dynamic_cast<stream::F64Sink*>(stream::makeSink("x/out.f64", "auto").get()), nullptr);
  EXPECT_NE(dynamic_cast<stream::CsvSink*>(stream::makeSink("x/out.csv", "auto").get()), nullptr);
  EXPECT_NE(dynamic_cast<stream::CsvSink*>(stream::makeSink("-", "auto").get()), nullptr);
  EXPECT_NE(dynamic_cast<stream::CsvSink*>(stream::makeSink("f64", "auto").get()), nullptr);
  EXPECT_NE(dynamic_cast<stream::F64Sink*>(stream::makeSink("x/out.csv", "f64").get()), nullptr);
  EXPECT_NE(dynamic_cast<stream::CsvSink*>(stream::makeSink("x/out.f64", "csv").get()), nullptr);
  EXPECT_THROW(stream::makeSink("x/out.csv", "parquet"), std::invalid_argument);
}

// ---- steady state ----

TEST_P(SinkFormat, WritesDoNotAllocateInTheSteadyState) {
  auto s = make(out());
  s->begin(names(12));
  Chunk c = chunkAt(0, 1024, 12);
  s->write(c, 1);
  long news = 0;
  g_news = 0;
  g_count = true;
  for (int k = 1; k <= 60; ++k) {  // ~7 MB of CSV, ~6 MB of f64: many flushes
    c.first_step = 1024L * k;
    s->write(c, 1);
  }
  g_count = false;
  news = g_news.load();
  EXPECT_EQ(news, 0);
  s->finish();
}

}  // namespace

TEST(ChunkTime, IsTheDoubleNearestTheTrueSampleTime) {
  // dt = 0.00025 s is not a binary fraction: n·dt drifts off the true time n/4000 by an
  // ulp or so and prints as 0.018000000000000002. The rows carry n/4000 correctly
  // rounded, which prints as 0.018. A step that does not divide the unit stays n·dt.
  stream::Chunk c(8, 1, 0.00025);
  int long_prints = 0;
  for (long n = 0; n <= 40000; n += 8) {
    c.first_step = n;
    EXPECT_EQ(c.time(0), static_cast<double>(n) / 4000.0) << n;
    long_prints += shortest(c.time(0)).size() > 6;  // t < 10 s at 0.002 s: at most "9.998"
  }
  EXPECT_EQ(long_prints, 0);
  stream::Chunk odd(8, 1, 0.0003);
  odd.first_step = 7;
  EXPECT_EQ(odd.time(3), 10 * 0.0003);
}
