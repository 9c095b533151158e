// The bad-input corpus (tests/corpus/): every broken config or profile is rejected by
// `run`, `check` and `static` with exit status 2, one line on stderr naming the file,
// the key or line and what was expected, nothing on stdout and no output file left.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "support/cli_helpers.hpp"

namespace {

namespace fs = std::filesystem;
using taxidyn::testing::Result;
using taxidyn::testing::runTaxidyn;
using taxidyn::testing::slurp;

const fs::path kCorpus = fs::path(TAXIDYN_SOURCE_DIR) / "tests" / "corpus";

// One row of tests/corpus/expected.tsv.
struct Case {
  std::string file;      // path under tests/corpus given to the CLI
  std::string names;     // path fragment the message must contain; "-" = the case path
  std::string key;       // key path or "line N" the message must contain ("" = none)
  std::string expected;  // phrase of what was expected
};

std::vector<std::string> splitTabs(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  for (std::string f; std::getline(s, f, '\t');) out.push_back(f);
  if (!line.empty() && line.back() == '\t') out.emplace_back();
  return out;
}

std::vector<Case> readManifest() {
  std::vector<Case> cases;
  std::ifstream in(kCorpus / "expected.tsv");
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line.front() == '#') continue;
    const std::vector<std::string> f = splitTabs(line);
    if (f.size() != 4) {
      // A malformed row becomes a case that fails with the row in its message.
      cases.push_back({"malformed manifest row: " + line, "", "", ""});
      continue;
    }
    cases.push_back({f[0], f[1], f[2], f[3]});
  }
  return cases;
}

std::string testName(const std::string& file) {
  std::string n = fs::path(file).stem().string();
  std::replace_if(n.begin(), n.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
  return "c" + n;
}

std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  return out;
}

// One case: `run`, `check` and `static` each reject it as the manifest says.
void expectRejected(const Case& c) {
  SCOPED_TRACE(c.file);
  ASSERT_FALSE(c.file.starts_with("malformed")) << c.file;
  const fs::path config = kCorpus / c.file;
  const std::string named = c.names == "-" ? config.string() : c.names;

  const fs::path scratch = fs::path(::testing::TempDir()) / ("taxidyn_corpus_" + testName(c.file));
  fs::remove_all(scratch);
  const fs::path outputs = scratch / "outputs";  // must stay empty
  fs::create_directories(outputs);
  const std::string csv = (outputs / "loads.csv").string();
  const std::string summary = (outputs / "summary.json").string();

  const std::vector<std::string> commands = {
      "run '" + config.string() + "' -o '" + csv + "' --summary '" + summary + "'",
      "check '" + config.string() + "'",
      "static '" + config.string() + "'",
  };
  for (const std::string& command : commands) {
    SCOPED_TRACE(command);
    const Result r = runTaxidyn(scratch, command);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(r.out, "") << "stdout carries data only";
    // Exactly one line: a single newline, at the end.
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(!r.err.empty() && r.err.back() == '\n') << r.err;
    // Input quoted back is escaped: no control characters but the final newline.
    EXPECT_TRUE(std::none_of(r.err.begin(), r.err.end() - (r.err.empty() ? 0 : 1), [](char ch) {
      return static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f;
    })) << r.err;
    EXPECT_NE(r.err.find(named), std::string::npos) << "file " << named << " not named: " << r.err;
    EXPECT_NE(r.err.find(c.key), std::string::npos) << "key '" << c.key << "' not named: " << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << "'" << c.expected << "' not said: " << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
    EXPECT_EQ(entries(outputs), std::vector<std::string>{}) << "an output file was left behind";
  }
  fs::remove_all(scratch);
}

// All cases in one test: the manifest is read when the test runs, so a case added to
// it runs without rebuilding (ctest's list of tests is fixed at build time).
TEST(Corpus, EveryBadInputIsRejectedWithStatusTwoAndOneLineNamingFileKeyAndExpectation) {
  const std::vector<Case> cases = readManifest();
  ASSERT_FALSE(cases.empty()) << "no cases in " << (kCorpus / "expected.tsv");
  for (const Case& c : cases) expectRejected(c);
}

TEST(Corpus, ManifestHasAtLeastFortyCasesAndListsEveryConfigAndProfile) {
  const std::vector<Case> cases = readManifest();
  EXPECT_GE(cases.size(), 40u);
  std::set<std::string> listed;
  for (const Case& c : cases) {
    EXPECT_TRUE(listed.insert(c.file).second) << "listed twice: " << c.file;
  }
  for (const std::string& name : entries(kCorpus / "configs")) {
    EXPECT_TRUE(listed.count("configs/" + name)) << "configs/" << name << " has no row in expected.tsv";
  }
  // Every profile and structure table is used by some case or by a valid config.
  std::string all_configs = slurp(kCorpus / "valid" / "table.toml") + slurp(kCorpus / "valid" / "stick-tables.toml");
  for (const std::string& name : entries(kCorpus / "configs")) {
    if (fs::is_regular_file(kCorpus / "configs" / name)) all_configs += slurp(kCorpus / "configs" / name);
  }
  for (const char* dir : {"profiles", "tables"}) {
    for (const std::string& name : entries(kCorpus / dir)) {
      EXPECT_NE(all_configs.find("../" + std::string(dir) + "/" + name), std::string::npos)
          << dir << "/" << name << " is unused";
    }
  }
}

TEST(Corpus, TheBaseConfigsAreValid) {
  // Each case is an edit of valid/base.toml (the stick cases of valid/stick.toml, their
  // CSV tables of valid/stick-tables.toml's, the import cases of valid/ccx.toml): it
  // must fail for that edit alone.
  const fs::path scratch = fs::path(::testing::TempDir()) / "taxidyn_corpus_valid";
  fs::create_directories(scratch);
  for (const char* name : {"base.toml", "table.toml", "stick.toml", "stick-tables.toml", "ccx.toml"}) {
    const Result r = runTaxidyn(scratch, "check -q '" + (kCorpus / "valid" / name).string() + "'");
    EXPECT_EQ(r.status, 0) << name << ": " << r.err;
    EXPECT_EQ(r.err, "") << name;
  }
}

}  // namespace
