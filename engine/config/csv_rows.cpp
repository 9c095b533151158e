#include "csv_rows.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/text.hpp"

namespace taxidyn::config {

namespace {

constexpr std::string_view kBlanks = kLineBlanks;

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  for (;;) {
    const std::size_t c = line.find(',');
    out.push_back(trim(line.substr(0, c), kBlanks));
    if (c == std::string_view::npos) return out;
    line.remove_prefix(c + 1);
  }
}

}  // namespace

std::vector<TableReader> readCsvRows(const std::string& path, const std::vector<std::string_view>& text_columns) {
  std::error_code ec;
  const std::string expected = "; expected a readable CSV file with a header row";
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(path, "", "cannot read: it is a directory" + expected);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path, "", std::string("cannot read: ") + std::strerror(errno) + expected);
  std::ostringstream all;
  all << in.rdbuf();
  const std::string text = all.str();
  std::vector<TableReader> rows;
  std::vector<std::string> header;
  std::string_view rest(text);
  for (int line_no = 1; !rest.empty(); ++line_no) {
    const std::size_t nl = rest.find('\n');
    const std::string_view line = trim(rest.substr(0, nl), kBlanks);
    rest.remove_prefix(nl == std::string_view::npos ? rest.size() : nl + 1);
    if (line.empty() || line.front() == '#') continue;
    const std::string where = "line " + std::to_string(line_no);
    const std::vector<std::string_view> cells = split(line);
    if (header.empty()) {
      for (std::string_view c : cells) {
        if (!isIdentifier(c))
          throw ConfigError(path, where, "header cell '" + printable(c) + "'; expected column names (letters, digits, '_')");
        if (std::find(header.begin(), header.end(), c) != header.end())
          throw ConfigError(path, where, "column '" + std::string(c) + "' twice; expected each column once");
        header.emplace_back(c);
      }
      continue;
    }
    if (cells.size() != header.size())
      throw ConfigError(path, where,
                        "got " + std::to_string(cells.size()) + " fields; expected " + std::to_string(header.size()) +
                            " (the header's columns)");
    toml::table row;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const std::string_view c = cells[i];
      if (c.empty()) continue;
      const bool is_text = std::find(text_columns.begin(), text_columns.end(), header[i]) != text_columns.end();
      double v = 0;
      std::string_view num = c.front() == '+' ? c.substr(1) : c;
      const auto r = std::from_chars(num.data(), num.data() + num.size(), v);
      if (!is_text && !num.empty() && r.ptr == num.data() + num.size() && r.ec == std::errc()) {
        row.insert(header[i], v);
      } else {
        row.insert(header[i], std::string(c));
      }
    }
    rows.emplace_back(std::move(row), where, Source{path, {}});
  }
  if (header.empty()) throw ConfigError(path, "", "no header row" + expected);
  return rows;
}

}  // namespace taxidyn::config
