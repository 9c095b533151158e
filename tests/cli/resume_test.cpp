// Runs that survive: numerical faults, signals, checkpoints, resume after SIGKILL.
#include <gtest/gtest.h>
#include <signal.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/cli_helpers.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using taxidyn::testing::slurp;

std::string reference() { return taxidyn::testing::referenceConfigFile(); }

using taxidyn::testing::startTaxidyn;
using taxidyn::testing::waitExit;

fs::path scratch() { return taxidyn::testing::scratchDir("taxidyn_resume_"); }


int run(const std::vector<std::string>& args, const fs::path& dir) { return waitExit(startTaxidyn(args, dir)); }

std::vector<std::string> longRun(const fs::path& out, const std::vector<std::string>& more = {},
                                 const std::vector<std::string>& sets = {"motion.duration=60"}) {
  std::vector<std::string> a{"run", reference(), "-q", "-o", out.string()};
  for (const std::string& s : sets) a.insert(a.end(), {"--set", s});
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

// Starts taxidyn with `args` (output to files in `dir`), sends it SIGTERM after `after`
// and returns its exit status: 143 when it stopped as asked (writing its checkpoint if
// `args` name one).
int stoppedWithCheckpoint(const std::vector<std::string>& args, const fs::path& dir,
                          std::chrono::milliseconds after = std::chrono::milliseconds(200)) {
  const pid_t pid = startTaxidyn(args, dir);
  std::this_thread::sleep_for(after);
  kill(pid, SIGTERM);
  return waitExit(pid);
}

// The same, with `after` counted from when the run has begun writing `out` (its
// `.partial` is not empty), so that a slow start (a sanitizer build, a loaded machine)
// does not stop it before its first window; returns the exit status (0 if it finished
// first).
int stoppedAfterOutput(const std::vector<std::string>& args, const fs::path& dir, const fs::path& out,
                       std::chrono::milliseconds after) {
  const pid_t pid = startTaxidyn(args, dir);
  const fs::path partial = out.string() + ".partial";
  for (int i = 0; i < 12000; ++i) {  // at most a minute
    std::error_code ec;
    if (fs::exists(partial, ec) && fs::file_size(partial, ec) > 0) break;
    int st = 0;
    if (waitpid(pid, &st, WNOHANG) == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(after);
  kill(pid, SIGTERM);
  return waitExit(pid);
}

// Waits until the run `pid` has written its checkpoint `ck`, freezes it (SIGSTOP) and,
// if the checkpoint is still there (a run that completes removes it first), kills it
// (SIGKILL) and returns true. False if the run ended first (too quick to be caught, or
// it failed). Polls every millisecond, for a minute at most.
bool killedHoldingACheckpoint(pid_t pid, const fs::path& ck) {
  for (int i = 0; i < 60000; ++i) {
    int st = 0;
    if (waitpid(pid, &st, WNOHANG) == pid) return false;
    std::error_code ec;
    if (fs::exists(ck, ec)) {
      kill(pid, SIGSTOP);
      if (fs::exists(ck, ec)) {
        kill(pid, SIGKILL);
        return waitExit(pid) == 128 + SIGKILL;
      }
      kill(pid, SIGCONT);  // completing: it removed the checkpoint just now
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  kill(pid, SIGKILL);
  waitExit(pid);
  return false;
}

}  // namespace

TEST(Survive, NumericalFaultKeepsTheCompleteWindowsAndMarksTheRunIncomplete) {
  const fs::path d = scratch();
  const fs::path out = d / "u.csv";
  // RK4 beyond its stability limit (26 modes at dt = 0.004): the nose strut runs through its air.
  const int rc = run({"run", reference(), "-q", "--set", "analysis.integrator=rk4", "--set", "analysis.method=time-history",
                      "--set", "analysis.th_modes=26", "--set", "analysis.dt=0.004", "--set", "analysis.output_dt=0.004",
                      "--set", "analysis.window=64", "-o", out.string(), "--summary", (d / "u.json").string()},
                     d);
  EXPECT_EQ(rc, 3);
  EXPECT_FALSE(fs::exists(out)) << "nothing claims success";
  const std::string partial = slurp(d / "u.csv.partial");
  std::istringstream rows(partial);
  std::string line;
  std::getline(rows, line);
  long n = 0;
  double t_last = -1;
  while (std::getline(rows, line)) {
    ++n;
    t_last = std::stod(line.substr(0, line.find(',')));
    EXPECT_EQ(line.find("nan"), std::string::npos);
  }
  EXPECT_GT(n, 0);
  EXPECT_EQ(n % 64, 0) << "whole windows only";
  const std::string summary = slurp(d / "u.json");
  EXPECT_NE(summary.find("\"complete\": false"), std::string::npos) << summary;
  EXPECT_NE(summary.find("numerical fault at t = "), std::string::npos) << summary;
  std::ostringstream vu;
  vu << "\"valid_until\": " << t_last;
  EXPECT_NE(summary.find(vu.str()), std::string::npos) << summary;
  const std::string err = slurp(d / "stderr");
  EXPECT_NE(err.find("gear 'nose'"), std::string::npos) << err;
}

TEST(Survive, SignalsStopAtAWindowBoundaryWithACheckpointAndResumeIdentically) {
  const fs::path d = scratch();
  ASSERT_EQ(run(longRun(d / "ref.csv", {"--set", "motion.duration=600"}), d), 0);
  for (int sig : {SIGINT, SIGTERM}) {
    const fs::path out = d / ("s" + std::to_string(sig) + ".csv"), ck = d / "ck";
    const pid_t pid = startTaxidyn(longRun(out, {"--set", "motion.duration=600", "--checkpoint", ck.string(),
                                          "--summary", (d / "s.json").string()}),
                            d);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    kill(pid, sig);
    EXPECT_EQ(waitExit(pid), sig == SIGINT ? 130 : 143);
    ASSERT_TRUE(fs::exists(ck)) << "a checkpoint at the stop";
    EXPECT_TRUE(fs::exists(out.string() + ".partial"));
    EXPECT_NE(slurp(d / "s.json").find("\"complete\": false"), std::string::npos);
    ASSERT_EQ(run(longRun(out, {"--set", "motion.duration=600", "--resume", ck.string()}), d), 0) << slurp(d / "stderr");
    EXPECT_TRUE(slurp(out) == slurp(d / "ref.csv")) << "signal " << sig;
  }
}

// The "channels" object of a summary (its extremes), without the run facts.
std::string summaryChannels(const fs::path& p) {
  const std::string s = slurp(p);
  const size_t at = s.find("\"channels\"");
  return at == std::string::npos ? std::string() : s.substr(at);
}

TEST(Survive, ASummaryResumedFromItsCheckpointHasTheExtremesOfTheWholeRun) {
  const fs::path d = scratch();
  const std::vector<std::string> dur{"--set", "motion.duration=600"};
  std::vector<std::string> ref_args = dur;
  ref_args.insert(ref_args.end(), {"--summary", (d / "ref.json").string()});
  ASSERT_EQ(run(longRun(d / "ref.csv", ref_args), d), 0);
  const fs::path out = d / "s.csv", ck = d / "ck", js = d / "s.json";
  std::vector<std::string> args = dur;
  args.insert(args.end(), {"--summary", js.string(), "--checkpoint", ck.string()});
  ASSERT_EQ(stoppedWithCheckpoint(longRun(out, args), d, std::chrono::milliseconds(300)), 143);
  args.insert(args.end(), {"--resume", ck.string()});
  ASSERT_EQ(run(longRun(out, args), d), 0) << slurp(d / "stderr");
  EXPECT_TRUE(slurp(out) == slurp(d / "ref.csv"));
  EXPECT_FALSE(summaryChannels(d / "ref.json").empty());
  EXPECT_EQ(summaryChannels(js), summaryChannels(d / "ref.json"));
}

TEST(Survive, FatigueAndSpectraResumedFromTheirCheckpointAreTheWholeRunsByteForByte) {
  // Rainflow, level crossings and the PSD of a long run stopped by a signal (a residue,
  // a PSD segment and a level's side under way) and resumed: their files are the
  // uninterrupted run's, byte for byte.
  const fs::path d = scratch();
  const fs::path cfg = d / "fatigue.toml";
  std::ofstream(cfg) << slurp(reference()) << "\n[output.crossings]\n\"main.tire_force\" = [40000.0, 40497.142857142855]\n";
  auto args = [&](const fs::path& out, const fs::path& json, std::vector<std::string> more) {
    std::vector<std::string> a{"run", cfg.string(), "-q", "--set", "motion.duration=600", "--set", "output.rainflow=true",
                               "--set", "output.psd=true", "-o", out.string(), "--summary", json.string()};
    a.insert(a.end(), more.begin(), more.end());
    return a;
  };
  ASSERT_EQ(run(args(d / "ref.csv", d / "ref.json", {}), d), 0) << slurp(d / "stderr");
  const fs::path out = d / "s.csv", ck = d / "ck", js = d / "s.json";
  const int rc = stoppedAfterOutput(args(out, js, {"--checkpoint", ck.string()}), d, out, std::chrono::milliseconds(200));
  if (rc == 0) GTEST_SKIP() << "the run finished before the signal: nothing to resume";
  ASSERT_EQ(rc, 143) << slurp(d / "stderr");
  ASSERT_EQ(run(args(out, js, {"--resume", ck.string()}), d), 0) << slurp(d / "stderr");
  for (const char* ext : {".rainflow.csv", ".crossings.csv", ".psd.csv"}) {
    SCOPED_TRACE(ext);
    const std::string want = slurp(d / ("ref.json" + std::string(ext)));
    EXPECT_GT(taxidyn::testing::lines(want), 1);
    EXPECT_TRUE(slurp(d / ("s.json" + std::string(ext))) == want);
  }
  EXPECT_TRUE(slurp(out) == slurp(d / "ref.csv"));
}

TEST(Survive, ResumeWithASummaryRefusesACheckpointWrittenWithoutOne) {
  // Without --summary a run computes only its output rows: the extremes of the samples
  // before the checkpoint are not known, and a summary must not pretend they are.
  const fs::path d = scratch();
  const fs::path ck = d / "ck";
  ASSERT_EQ(stoppedWithCheckpoint(longRun(d / "a.csv", {"--set", "motion.duration=600", "--checkpoint", ck.string()}), d),
            143);
  EXPECT_EQ(run(longRun(d / "a.csv", {"--set", "motion.duration=600", "--summary", (d / "a.json").string(),
                                       "--resume", ck.string()}),
                d),
            2);
  EXPECT_NE(slurp(d / "stderr").find("without --summary"), std::string::npos) << slurp(d / "stderr");
  EXPECT_FALSE(fs::exists(d / "a.json"));
}

TEST(Survive, ResumeRefusesACheckpointOfAnotherConfigOrADamagedOne) {
  const fs::path d = scratch();
  const fs::path ck = d / "ck";
  ASSERT_EQ(stoppedWithCheckpoint(longRun(d / "a.csv", {"--set", "motion.duration=600", "--checkpoint", ck.string()}), d),
            143);
  EXPECT_EQ(run(longRun(d / "a.csv", {"--set", "motion.duration=600", "--set", "motion.speed=600.0", "--resume", ck.string()}), d), 2);
  EXPECT_NE(slurp(d / "stderr").find("another config"), std::string::npos) << slurp(d / "stderr");
  // Cut the checkpoint short: it must be refused, not misread.
  const std::string bytes = slurp(ck);
  std::ofstream(d / "cut", std::ios::binary) << bytes.substr(0, bytes.size() - 9);
  EXPECT_EQ(run(longRun(d / "a.csv", {"--set", "motion.duration=600", "--resume", (d / "cut").string()}), d), 2);
  EXPECT_NE(slurp(d / "stderr").find("damaged"), std::string::npos) << slurp(d / "stderr");
}

TEST(Survive, ResumeRefusesACheckpointOfTheFormerFormatVersion) {
  // Version 8 had no inputs of the iterative hybrid's before the last window's last
  // sample (from which its next causal first pass extrapolates); version 7 no pass count
  // of its last iteration window (which decides its next first pass); version 6 no fatigue counters (output.rainflow,
  // output.psd, output.crossings); version 5 no coupling state (the iterative hybrid's higher modes, the hybrid's
  // decoupling estimate): their runs could not be continued. The version is the 4 bytes after the 8 of the magic; the
  // payload's hash does not cover it.
  const fs::path d = scratch();
  const fs::path ck = d / "ck";
  ASSERT_EQ(stoppedWithCheckpoint(longRun(d / "a.csv", {"--set", "motion.duration=600", "--checkpoint", ck.string(),
                                                         "--summary", (d / "a.json").string()}),
                                  d),
            143);
  std::string bytes = slurp(ck);
  ASSERT_GT(bytes.size(), 12u);
  const std::uint32_t v9 = 9, v8 = 8;
  ASSERT_EQ(std::memcmp(bytes.data() + 8, &v9, 4), 0) << "version 9 written";
  std::memcpy(bytes.data() + 8, &v8, 4);
  std::ofstream(d / "v3", std::ios::binary) << bytes;
  EXPECT_EQ(run(longRun(d / "a.csv", {"--set", "motion.duration=600", "--summary", (d / "a.json").string(), "--resume",
                                       (d / "v3").string()}),
                d),
            2);
  EXPECT_NE(slurp(d / "stderr").find("checkpoint format version 8; expected version 9"), std::string::npos)
      << slurp(d / "stderr");
}

// A summary without what depends on the process that wrote it: the run facts
// (wall_seconds, peak_rss_bytes, host). The integrator's work counters are the whole
// run's (the checkpoint carries them), so they must match too.
std::string summaryWithoutRunFacts(const fs::path& p) {
  std::istringstream in(slurp(p));
  std::string out, line;
  while (std::getline(in, line)) {
    bool fact = false;
    for (const char* key : {"wall_seconds", "peak_rss_bytes", "host"})
      fact = fact || line.rfind(std::string("  \"") + key + "\": ", 0) == 0;
    if (!fact) out += line + "\n";
  }
  return out;
}

// The output format (by the file's extension), the method, how many trials, and how
// long a run (the iterative hybrid's passes cost several times the plain hybrid's).
struct KillCase {
  const char* ext;
  const char* method;
  int trials;
  const char* duration;
};

class SurviveKill : public ::testing::TestWithParam<KillCase> {};

TEST_P(SurviveKill, KilledAtRandomMomentsAndResumedIsByteIdentical) {
  const std::string ext = GetParam().ext;
  const int trials = GetParam().trials;
  const std::vector<std::string> sets{std::string("motion.duration=") + GetParam().duration,
                                      std::string("analysis.method=") + GetParam().method};
  const fs::path d = scratch();
  // With a summary: its extremes and correlated rows cross every checkpoint too.
  ASSERT_EQ(run(longRun(d / ("ref." + ext), {"--summary", (d / "ref.json").string()}, sets), d), 0);
  const std::string ref = slurp(d / ("ref." + ext));
  const std::string ref_summary = summaryWithoutRunFacts(d / "ref.json");
  ASSERT_NE(ref_summary.find("\"at_max\": {\"x\": {\"nose\": "), std::string::npos) << ref_summary;
  std::mt19937 rng(2026);
  std::uniform_int_distribution<int> delay_us(0, 200000);
  int resumed = 0;
  for (int trial = 0; trial < trials; ++trial) {
    const fs::path out = d / ("k." + ext), ck = d / "ck", js = d / "k.json";
    const std::vector<std::string> ckargs{"--checkpoint", ck.string(), "--checkpoint-every", "0", "--summary",
                                          js.string()};
    // The first kill at a point that does not depend on the machine's speed: once the
    // run has written a checkpoint (frozen by SIGSTOP, then killed), so every trial
    // resumes from one at least once. A run too quick to be caught is started again.
    pid_t pid = -1;
    bool caught = false;
    for (int attempt = 0; attempt < 5 && !caught; ++attempt) {
      fs::remove(out);
      fs::remove(ck);
      fs::remove(js);
      pid = startTaxidyn(longRun(out, ckargs, sets), d);
      caught = killedHoldingACheckpoint(pid, ck);
    }
    ASSERT_TRUE(caught) << ext << " trial " << trial << ": no run was caught holding a checkpoint";
    // Then killed again at random moments (before its first checkpoint or after), up to
    // three kills in all, resumed (or started again if no checkpoint yet) until a run completes.
    for (int kills = 1;; ++kills) {
      std::vector<std::string> args = ckargs;
      if (fs::exists(ck)) {
        args.insert(args.end(), {"--resume", ck.string()});
        ++resumed;
      }
      pid = startTaxidyn(longRun(out, args, sets), d);
      std::this_thread::sleep_for(std::chrono::microseconds(delay_us(rng)));
      if (kills < 3) kill(pid, SIGKILL);
      const int rc = waitExit(pid);
      if (rc == 0) break;
      ASSERT_EQ(rc, 128 + SIGKILL) << ext << " trial " << trial << ": " << slurp(d / "stderr");
    }
    ASSERT_TRUE(slurp(out) == ref) << ext << " trial " << trial << ": " << slurp(d / "stderr");
    EXPECT_EQ(summaryWithoutRunFacts(js), ref_summary) << ext << " trial " << trial;
    EXPECT_FALSE(fs::exists(ck)) << "a complete run removes its checkpoint";
  }
  std::printf("%s, %s: %d trials, %d resumes from a checkpoint, every output and summary byte-identical\n",
              ext.c_str(), GetParam().method, trials, resumed);
  EXPECT_GE(resumed, trials) << "every trial resumes from its first kill's checkpoint";
}

INSTANTIATE_TEST_SUITE_P(Formats, SurviveKill,
                         ::testing::Values(KillCase{"csv", "hybrid", 20, "60"}, KillCase{"f64", "hybrid", 20, "60"},
                                           KillCase{"csv", "iterative", 10, "15"},
                                           KillCase{"f64", "iterative", 10, "15"}),
                         [](const ::testing::TestParamInfo<KillCase>& i) {
                           return std::string(i.param.ext) + "_" + i.param.method;
                         });

TEST(Survive, ASummaryStoppedWhileAnExceedanceIsUnderWayResumesToTheWholeRunsRideStatistics) {
  // The reference with a pilot and a cg point (accelerations in g) over 70 cosine bumps
  // (400 in long, 1 in high, every 1000 in) and a ride threshold of 0.05 g: beyond it
  // half the time or more, so a stop most often falls inside an exceedance, which the
  // stopped run's summary shows as "open" (it is written from the checkpoint's state).
  // Stopped, then resumed from the checkpoint: the summary's channels, ride statistics
  // and load factors are the uninterrupted run's, byte for byte. Tried up to 8 times
  // until one stop is inside an exceedance.
  const fs::path d = scratch();
  std::string text = slurp(reference()) + "\n[point.pilot]\nx = 100.0\ndx = -40.0\nquantities = [\"acc_g\"]\n" +
                     "\n[point.cg]\nx = 600.0\nquantities = [\"acc_g\"]\n";
  for (int k = 0; k < 70; ++k)
    text += "\n[runway.b" + std::to_string(k) + "]\ntype = \"cosine\"\nstart = " + std::to_string(1000 + 1000 * k) +
            ".0\nlength = 400.0\nheight = 1.0\n";
  const fs::path cfg = d / "bumps.toml";
  std::ofstream(cfg) << text;
  auto args = [&](const fs::path& out, const fs::path& json, std::vector<std::string> more) {
    std::vector<std::string> a{"run", cfg.string(), "-q", "--set", "motion.duration=120.0", "--set",
                               "output.ride_threshold=0.05", "-o", out.string(), "--summary", json.string()};
    a.insert(a.end(), more.begin(), more.end());
    return a;
  };
  ASSERT_EQ(run(args(d / "ref.csv", d / "ref.json", {}), d), 0) << slurp(d / "stderr");
  const std::string ref = summaryChannels(d / "ref.json");
  ASSERT_NE(ref.find("\"pilot.acc_g\": {\"min\""), std::string::npos) << ref;
  bool inside = false;
  for (int trial = 0; trial < 8 && !inside; ++trial) {
    const fs::path out = d / "s.csv", ck = d / "ck", js = d / "s.json";
    fs::remove(ck);
    const int rc = stoppedAfterOutput(args(out, js, {"--checkpoint", ck.string()}), d, out,
                                      std::chrono::milliseconds(20 + 40 * trial));
    if (rc == 0) continue;  // finished before the signal (a fast machine): nothing to resume
    ASSERT_EQ(rc, 143) << slurp(d / "stderr");
    const std::string stopped = slurp(js);
    ASSERT_NE(stopped.find("\"complete\": false"), std::string::npos);
    inside = stopped.find("\"open\": true") != std::string::npos;
    ASSERT_EQ(run(args(out, js, {"--resume", ck.string()}), d), 0) << slurp(d / "stderr");
    EXPECT_EQ(summaryChannels(js), ref) << "trial " << trial;
    EXPECT_TRUE(slurp(out) == slurp(d / "ref.csv")) << "trial " << trial;
    std::printf("trial %d: stopped %s an exceedance, resumed byte-identical\n", trial, inside ? "inside" : "outside");
  }
  EXPECT_TRUE(inside) << "no stop fell inside an exceedance in 8 trials";
}
