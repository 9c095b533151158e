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

#include <toml++/toml.h>

#include "taxidyn/common/error.hpp"
#include "taxidyn/config/config.hpp"
#include "toml_guard.hpp"  // engine/config, internal

namespace {

// The code points for which toml++ 3.3's is_non_ascii_horizontal_whitespace reaches
// its unreachable default (see engine/config/toml_guard.hpp). They are not whitespace.
bool risky(char32_t c) {
  if (c < 0xA0 || c > 0xFEFF) return false;
  const auto idx = (static_cast<std::uint64_t>(c) - 0xA0) / 0x3FA;
  if ((1ull << idx) & 0x7FFFFFFFFFFFF75Eull) return false;
  if (c == 0xA0 || c == 0x3000 || c == 0xFEFF) return false;
  return idx != 5 && idx != 7;
}

// `text` with every risky code point replaced by U+E000, which toml++ classifies the same
// way (not whitespace, not a key character) without undefined behaviour.
std::string withoutRisky(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size();) {
    const auto b0 = static_cast<unsigned char>(text[i]);
    if (b0 >= 0xC2 && b0 <= 0xDF && i + 1 < text.size() &&
        (static_cast<unsigned char>(text[i + 1]) & 0xC0) == 0x80) {
      const char32_t c = (char32_t(b0 & 0x1F) << 6) | (static_cast<unsigned char>(text[i + 1]) & 0x3F);
      if (risky(c)) {
        out += "\xEE\x80\x80";
        i += 2;
        continue;
      }
    } else if (b0 >= 0xE0 && b0 <= 0xEF && i + 2 < text.size() &&
               (static_cast<unsigned char>(text[i + 1]) & 0xC0) == 0x80 &&
               (static_cast<unsigned char>(text[i + 2]) & 0xC0) == 0x80) {
      const char32_t c = (char32_t(b0 & 0x0F) << 12) |
                         (char32_t(static_cast<unsigned char>(text[i + 1]) & 0x3F) << 6) |
                         (static_cast<unsigned char>(text[i + 2]) & 0x3F);
      if (c >= 0x800 && !(c >= 0xD800 && c <= 0xDFFF) && risky(c)) {
        out += "\xEE\x80\x80";
        i += 3;
        continue;
      }
    }
    out += text[i++];
  }
  return out;
}

// The guard must not refuse valid TOML (outside its documented case, a non-ASCII
// character after a backslash in a multi-line string): parse the text with the risky code
// points neutralised; if that parses, the guard's refusal was a false positive.
void checkGuard(const std::string& text) {
  const auto bad = taxidyn::config::findUnsafeCodePoint(text);
  if (!bad || bad->in_string) return;
  try {
    (void)toml::parse(withoutRisky(text));
  } catch (const toml::parse_error&) {
    return;  // invalid TOML anyway
  }
  std::fprintf(stderr, "guard refused valid TOML at line %d, column %d (U+%04X)\n", bad->line, bad->column,
               static_cast<unsigned>(bad->code_point));
  std::abort();
}

}  // namespace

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
  checkGuard(text);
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
