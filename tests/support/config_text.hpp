#pragma once
// Configs made from others in the tests: a config's text without its structure (for a
// twin run from a saved or imported model), and a file written whole.
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

namespace taxidyn::testing {

// The config text without its [structure] (and subtables), cuts and points, and
// without node outputs: what a saved model carries as channels, or what an imported
// one names anew.
inline std::string withoutStructure(const std::string& text) {
  std::istringstream in(text);
  std::string line, out;
  bool skip = false;
  const std::regex header(R"(^\s*\[\[?([A-Za-z0-9_.]+)\]?\])");
  const std::regex nodes(R"(^\s*(displacement_nodes|acceleration_nodes)\s*=)");
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_search(line, m, header)) {
      const std::string name = m[1];
      skip = name == "structure" || name.rfind("structure.", 0) == 0 || name.rfind("cut", 0) == 0 ||
             name.rfind("point", 0) == 0;
    }
    if (skip || std::regex_search(line, nodes)) continue;
    out += line + "\n";
  }
  return out;
}

// `text` with its first `from` replaced by `to` (unchanged if absent).
inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

inline void writeText(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

}  // namespace taxidyn::testing
