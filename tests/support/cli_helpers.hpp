#pragma once
// Shared helpers of the tests that run the taxidyn command or write files: whole-file
// reads, a scratch directory per test, the command run with its output captured, and
// the file-system fixtures of the write-error tests.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace taxidyn::testing {

// configs/reference-beam-am2.toml of the source tree. A path join, not string + literal:
// GCC 12's -Wstringop-overread misreads the latter once inlined (a false positive).
inline std::string referenceConfigFile() {
  return (std::filesystem::path(TAXIDYN_SOURCE_DIR) / "configs" / "reference-beam-am2.toml").string();
}

// A file of the source tree by its path relative to the top (a path join, as above).
inline std::string sourceFile(const std::string& rel) { return (std::filesystem::path(TAXIDYN_SOURCE_DIR) / rel).string(); }

// The whole file, byte for byte (binary mode: no newline translation); "" if unreadable.
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The running test's own directory under ::testing::TempDir(): `prefix` followed by
// "<suite>_<test>" ('/' of parameterized names replaced by '_'). Emptied at the first
// call of each test, so nothing is left from an earlier run of the same test; later
// calls in the same test return it with what the test put in it. Always exists.
inline std::filesystem::path scratchDir(const std::string& prefix) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "_" + info->name();
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  const std::filesystem::path d = std::filesystem::path(::testing::TempDir()) / (prefix + name);
  static std::string last;  // the directory emptied last: once per test, at its first call
  if (d.string() != last) std::filesystem::remove_all(d);
  last = d.string();
  std::filesystem::create_directories(d);
  return d;
}

// The number of newlines in `s`.
inline int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// What a run of the taxidyn command left.
struct Result {
  int status;       // exit status (-1 if it did not exit)
  std::string out;  // stdout
  std::string err;  // stderr
};

// Runs `taxidyn <args>` through the shell, its stdout and stderr captured in files
// `capture`/stdout and `capture`/stderr.
inline Result runTaxidyn(const std::filesystem::path& capture, const std::string& args) {
  const std::string cmd = std::string(TAXIDYN_BINARY) + " " + args + " >'" + (capture / "stdout").string() +
                          "' 2>'" + (capture / "stderr").string() + "'";
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(capture / "stdout"), slurp(capture / "stderr")};
}

inline bool isCharDevice(const std::filesystem::path& p) {
  struct stat s {};
  return ::stat(p.c_str(), &s) == 0 && S_ISCHR(s.st_mode);
}

// A small tmpfs mounted on `dir` (needs root; check ok() and skip the test otherwise):
// ENOSPC from a real file system.
class SmallTmpfs {
 public:
  SmallTmpfs(const std::filesystem::path& dir, const char* size) : dir_(dir) {
    std::filesystem::create_directories(dir_);
    ok_ = ::mount("tmpfs", dir_.c_str(), "tmpfs", 0, (std::string("size=") + size).c_str()) == 0;
  }
  ~SmallTmpfs() {
    if (ok_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  SmallTmpfs(const SmallTmpfs&) = delete;
  SmallTmpfs& operator=(const SmallTmpfs&) = delete;
  bool ok() const { return ok_; }

 private:
  std::filesystem::path dir_;
  bool ok_ = false;
};

}  // namespace taxidyn::testing
