// libFuzzer target: the tabulated-profile reader on an arbitrary file. The input is
// written to a scratch file and read by readProfileCsv, which must either return a
// table or throw ConfigError; a table it returns is then built into a runway Profile
// (which may throw ConfigError too) and queried. Any other exception, a crash, a hang
// or a sanitizer report is a finding.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>

#include "fuzz_support.hpp"
#include "taxidyn/common/error.hpp"
#include "taxidyn/runway/profile.hpp"

namespace {

// The scratch file (in memory when there is /dev/shm).
const std::string& scratchPath() {
  static const std::string path = fuzz_support::scratch("profile", "input.csv").string();
  return path;
}

using fuzz_support::finding;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = scratchPath();
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) finding("cannot write the scratch file");
    if (size && std::fwrite(data, 1, size, f) != size) finding("short write to the scratch file");
    std::fclose(f);
  }
  try {
    taxidyn::runway::TabulatedParams t = taxidyn::runway::readProfileCsv(path);
    // What the reader promises: at least two finite, strictly increasing points.
    if (t.x.size() < 2 || t.x.size() != t.r.size()) finding("fewer than 2 points or unequal columns");
    for (std::size_t i = 0; i < t.x.size(); ++i) {
      if (!std::isfinite(t.x[i]) || !std::isfinite(t.r[i])) finding("non-finite point accepted");
      if (i > 0 && !(t.x[i] > t.x[i - 1])) finding("non-increasing distances accepted");
    }
    const taxidyn::runway::Profile profile({{"fuzz", t}});
    // Walk the breakpoints: every one is a table point, heights are finite.
    double x = -std::numeric_limits<double>::infinity();
    std::size_t breaks = 0;
    for (double next = profile.nextBreak(x); next != taxidyn::runway::kNoBreak;
         next = profile.nextBreak(next)) {
      if (!(next > x)) finding("nextBreak does not advance");
      const taxidyn::runway::ProfileSample s = profile.eval(next);
      if (!std::isfinite(s.height) || !std::isfinite(s.slope)) finding("non-finite profile sample");
      x = next;
      if (++breaks > t.x.size()) finding("more breakpoints than table points");
    }
    if (breaks != t.x.size()) finding("a table point is not a breakpoint");
  } catch (const taxidyn::ConfigError& e) {
    // Messages are one line of printable text (input bytes are escaped, not echoed raw).
    if (!fuzz_support::printable(e.what())) {
      std::fprintf(stderr, "message: %s\n", e.what());
      finding("ConfigError with a control character");
    }
  }
  std::remove(path.c_str());  // leave nothing behind
  return 0;
}
