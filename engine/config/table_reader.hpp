#pragma once
// Validating reader of one TOML table, internal to the config stage. Each rule on a
// key is written once here; every error names the file, the key path, the value seen
// and what was expected; keys that no reader asked for are rejected.
#include <toml++/toml.h>

#include <cstddef>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace taxidyn::config {

// What messages about one config name: its file, and notes on the keys that were
// set on the command line.
struct Source {
  std::string file;                          // file name used in messages
  std::map<std::string, std::string> notes;  // key path → text appended to its errors
};

// Allowed sign of a real-valued key.
enum class Sign { Any, Positive, NonNegative };

// The rule of a real-valued key: its sign and its unit (for the message).
struct Quantity {
  Sign sign = Sign::Any;
  const char* unit = "";  // e.g. "force/length"; "" when dimensionless
};

// Largest magnitude accepted for a real key: larger values overflow downstream.
inline constexpr double kMaxMagnitude = 1e50;  // room for any unit system (EI in N·mm² is ~1e17); 1e308 overflows downstream
// Upper bound of integer keys without one of their own.
inline constexpr int kNoLimit = std::numeric_limits<int>::max();

// Key path of `key` inside the table at `parent` ("" for the root); keys that are
// not bare TOML keys are quoted.
std::string joinKey(std::string_view parent, std::string_view key);
// A float as TOML text that reads back as the same double: shortest round trip (plain
// digits while short), with ".0" where it would read as an integer; nan, inf, -inf.
std::string floatText(double v);
// How a value is shown after "got": 12, 12.0, "text", nan, a table.
std::string describe(const toml::node& node);
// `text` with control characters escaped (\n, \t, \xNN), so that a message quoting
// input stays one line.
std::string printable(std::string_view text);
// True for [A-Za-z_][A-Za-z0-9_]*, the names that can prefix a channel.
bool isIdentifier(std::string_view name);

// The text of a config file; ConfigError naming it when it cannot be read.
std::string readConfigFile(const std::string& path);
// A TOML text parsed; a syntax error (or a code point toml++ cannot take safely) as
// ConfigError naming `name`, the line and the column.
toml::table parseToml(const std::string& toml_text, const std::string& name);

class TableReader {
 public:
  TableReader(const toml::table& table, std::string path, const Source& source);
  // Adopts `table` and `source` (a row built from a CSV file): the reader keeps them alive.
  TableReader(toml::table&& table, std::string path, Source source);

  const std::string& path() const { return path_; }
  // Keys of the table in its (sorted) order, for tables of named subtables.
  std::vector<std::string> keys() const;
  // Marks `key` as known and says whether it is present.
  bool has(std::string_view key);
  // "got" text of a key's value, or of the default used when it is absent.
  std::string seen(std::string_view key, double fallback) const;

  // Real keys accept TOML integers and floats; finite, |v| ≤ kMaxMagnitude, signed as asked.
  double real(std::string_view key, Quantity q);
  double real(std::string_view key, Quantity q, double fallback);
  // Integer keys accept only integers, lo ≤ v ≤ hi; `what` names the quantity ("a node number").
  int integer(std::string_view key, int lo, int hi, std::string_view what);
  int integer(std::string_view key, int lo, int hi, std::string_view what, int fallback);
  std::string text(std::string_view key);
  bool boolean(std::string_view key, bool fallback);
  // Index in `options` of the string at `key`.
  std::size_t choice(std::string_view key, const std::vector<std::string_view>& options);
  std::size_t choice(std::string_view key, const std::vector<std::string_view>& options,
                     std::size_t fallback);
  // An array of numbers, each by the rules of `q` (absent: empty).
  std::vector<double> reals(std::string_view key, Quantity q);
  // Arrays without repeats: of integers lo..hi, of strings from `options` (as indices).
  std::vector<int> integers(std::string_view key, int lo, int hi, std::string_view what,
                            std::vector<int> fallback);
  std::vector<std::size_t> choices(std::string_view key, const std::vector<std::string_view>& options,
                                   std::vector<std::size_t> fallback);
  // Subtables; `what` describes the expected content for the messages. An absent
  // optional table reads as an empty one, so its keys take their defaults.
  TableReader table(std::string_view key, std::string_view what);
  TableReader optionalTable(std::string_view key, std::string_view what);
  // An array of tables (absent: empty), each read at path key[i].
  std::vector<TableReader> tables(std::string_view key, std::string_view what);
  // Values as --set takes them (TOML text: 600.0, "soft", true, [1, 2]). An array's
  // items (absent: empty), each a scalar or an array of scalars; a table of overrides
  // (absent: empty), its keys dotted paths (nested tables joined by dots), in the
  // table's (sorted) key order.
  std::vector<std::string> valueTexts(std::string_view key);
  // An array of strings (absent: empty).
  std::vector<std::string> texts(std::string_view key, std::string_view what);
  std::vector<std::pair<std::string, std::string>> overrideTable(std::string_view key);
  // Whether the key's value is a string (the key is not marked as known).
  bool isText(std::string_view key) const;

  // Throws ConfigError for `key` ("" = this table): "got <got>; expected <expected>".
  [[noreturn]] void fail(std::string_view key, std::string_view got, std::string_view expected) const;
  // Throws ConfigError for a missing required key, hinting at a likely misspelling.
  [[noreturn]] void missing(std::string_view key, std::string_view expected) const;
  // The same for item i of the array at `key` (its path key[i]).
  [[noreturn]] void failItem(std::string_view key, std::size_t i, std::string_view got, std::string_view expected) const;
  // Rejects every key of the table that no reader call asked for.
  void finish() const;

 private:
  const toml::node* take(std::string_view key);
  const toml::table* subtable(std::string_view key, std::string_view what);
  [[noreturn]] void raise(const std::string& key_path, const std::string& message) const;
  [[noreturn]] void wrongType(std::string_view key, const toml::node& node, std::string_view expected) const;
  double checkedReal(std::string_view key, const toml::node& node, Quantity q) const;
  int checkedInteger(const std::string& key_path, const toml::node& node, int lo, int hi,
                     std::string_view what) const;

  std::shared_ptr<const toml::table> owned_;
  std::shared_ptr<const Source> owned_source_;
  const toml::table& table_;
  std::string path_;  // key path of this table, "" for the root
  const Source& source_;
  std::vector<std::string> known_;  // keys asked for, in the order asked
};

}  // namespace taxidyn::config
