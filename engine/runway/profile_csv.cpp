// readProfileCsv: the tabulated-profile file format (distance,elevation rows).
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/text.hpp"
#include "taxidyn/runway/profile.hpp"

namespace taxidyn::runway {

namespace {

constexpr const char* kColumns = "two comma-separated columns distance,elevation";

constexpr std::string_view kBlanks = kLineBlanks;

// Largest magnitude accepted, as for the config's real keys: larger values overflow
// downstream (slopes times speed and tire damping).
constexpr double kMaxMagnitude = 1e50;

// A header is a first line none of whose fields reads as a number.
bool isHeader(const std::vector<std::string_view>& fields) {
  for (std::string_view f : fields) {
    double v;
    if (parseNumber(f, v) != Parsed::NotNumber) return false;
  }
  return true;
}

}  // namespace

TabulatedParams readProfileCsv(const std::string& path) {
  // Refuse directories first: an ifstream opens them without complaint on POSIX.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(path, "", std::string("is a directory; expected a CSV file with ") + kColumns);
  std::ifstream in(path);
  if (!in)
    throw ConfigError(path, "",
                      std::string("cannot be opened for reading; expected a readable CSV file with ") +
                          kColumns);

  TabulatedParams t;
  t.file = path;
  std::string line;
  std::string previous_text;  // distance as written on the last data row
  long line_no = 0;
  bool seen_first = false;
  while (std::getline(in, line)) {
    ++line_no;
    std::string_view body = line;
    if (line_no == 1 && body.starts_with("\xEF\xBB\xBF")) body.remove_prefix(3);  // UTF-8 BOM
    body = trim(body, kBlanks);
    // Blank lines and comments carry no data.
    if (body.empty() || body.front() == '#') continue;

    const auto fields = splitFields(body, kBlanks);
    const bool first = !seen_first;
    seen_first = true;
    if (first && isHeader(fields)) continue;

    const std::string key = "line " + std::to_string(line_no);
    if (fields.size() != 2)
      throw ConfigError(path, key,
                        "found " + std::to_string(fields.size()) + " field" +
                            (fields.size() == 1 ? "" : "s") + "; expected " + kColumns);

    // Both fields must be finite numbers.
    double v[2];
    const char* what[2] = {"distance", "elevation"};
    for (int c = 0; c < 2; ++c) {
      const std::string text = shown(fields[c]);
      switch (parseNumber(fields[c], v[c])) {
        case Parsed::Finite:
          if (std::abs(v[c]) > kMaxMagnitude)
            throw ConfigError(path, key,
                              std::string(what[c]) + " '" + text +
                                  "' is out of range; expected a number of magnitude at most 1e50");
          break;
        case Parsed::NotFinite:
          throw ConfigError(path, key,
                            std::string(what[c]) + " '" + text + "' is not finite; expected a finite number");
        case Parsed::NotNumber:
          throw ConfigError(path, key,
                            std::string(what[c]) + " '" + text + "' is not a number; expected a finite number");
      }
    }

    // The table must advance along the runway.
    if (!t.x.empty() && !(v[0] > t.x.back()))
      throw ConfigError(path, key,
                        "distance " + std::string(fields[0]) + " is not greater than the previous " +
                            previous_text + "; expected strictly increasing distances");
    t.x.push_back(v[0]);
    t.r.push_back(v[1]);
    previous_text = std::string(fields[0]);
  }
  if (in.bad())
    throw ConfigError(path, "", "read failed after line " + std::to_string(line_no) +
                                    "; expected a readable CSV file");

  if (t.x.size() < 2)
    throw ConfigError(path, "",
                      "found " + std::to_string(t.x.size()) + " data row" + (t.x.size() == 1 ? "" : "s") +
                          "; expected at least 2 rows of " + kColumns);
  return t;
}

}  // namespace taxidyn::runway
