// Peak memory of a fine model's whole run (issue 16): the 600-element beam with all 1202
// modes in the synthesis and 26 channels, 10 s over the mat, stays under the 64 MB that
// constrained machines are promised (the summary's peak_rss_bytes, the process's own
// getrusage maximum). Not under AddressSanitizer, whose shadow memory is most of it.
#include <gtest/gtest.h>

#include <string>

#include "support/cli_helpers.hpp"

namespace fs = std::filesystem;
using taxidyn::testing::runTaxidyn;
using taxidyn::testing::slurp;

TEST(Memory, TheAllModesBeam600RunStaysUnder64MB) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer's shadow memory";
#endif
  const fs::path d = taxidyn::testing::scratchDir("taxidyn_memory_");
  const auto r = runTaxidyn(d, "run '" + taxidyn::testing::sourceFile("configs/beam600-20ch.toml") + "' -q -o '" +
                                   (d / "o.csv").string() + "' --summary '" + (d / "s.json").string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string s = slurp(d / "s.json");
  const auto at = s.find("\"peak_rss_bytes\": ");
  ASSERT_NE(at, std::string::npos);
  const long rss = std::stol(s.substr(at + 18));
  std::printf("beam600, 1202 modes, 10 s: peak RSS %.1f MB\n", rss / 1e6);
  EXPECT_GT(rss, 1000000L);  // a measurement, not a missing one
  EXPECT_LT(rss, 64000000L);
  fs::remove_all(d);
}
