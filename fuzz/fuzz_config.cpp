// libFuzzer target: the config loader on arbitrary text. parseConfig must either return
// a config or throw ConfigError; any other exception, a crash, a hang or a sanitizer
// report is a finding.
//
// Lines of the input that start with "#set " (TOML comments, so the text parses the
// same) are also passed as --set overrides, which fuzzes the override path too.
// Relative profile paths resolve against the profile seed corpus (FUZZ_DATA_DIR), so
// `file = "bump.csv"` reaches the CSV reader.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "taxidyn/common/error.hpp"
#include "taxidyn/config/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  for (std::size_t from = 0; from < text.size();) {
    std::size_t end = text.find('\n', from);
    if (end == std::string::npos) end = text.size();
    const std::string_view line = std::string_view(text).substr(from, end - from);
    if (line.starts_with("#set ")) overrides.emplace_back(line.substr(5));
    from = end + 1;
  }
  try {
    const taxidyn::config::RunConfig c =
        taxidyn::config::parseConfig(text, FUZZ_DATA_DIR "/fuzz-input.toml", overrides);
    // What validation promises downstream.
    if (c.gears.empty() || c.analysis.dt <= 0 || c.analysis.output_stride < 1 || c.analysis.fd_stride < 1 ||
        (c.analysis.window != 0 && c.analysis.window < 16) || c.beam.elements < 1) {  // window 0: by backend
      std::fprintf(stderr, "validation let an invalid config through\n");
      std::abort();
    }
  } catch (const taxidyn::ConfigError& e) {
    // Messages are one line of printable text (input bytes are escaped, not echoed raw).
    for (const char ch : std::string_view(e.what())) {
      const auto u = static_cast<unsigned char>(ch);
      if (u < 0x20 || u == 0x7f) {
        std::fprintf(stderr, "ConfigError with control character 0x%02x: %s\n", u, e.what());
        std::abort();
      }
    }
  }
  return 0;
}
