#pragma once
// Errors that cross stage boundaries. Each carries what a user needs to fix the
// input or understand the fault; the CLI maps them to exit statuses.
#include <stdexcept>
#include <string>

namespace taxidyn {

// Exit statuses of the command line (documented in README.md).
inline constexpr int kExitOk = 0;
inline constexpr int kExitUsage = 1;      // bad command line
inline constexpr int kExitConfig = 2;     // bad config or input file
inline constexpr int kExitNumerical = 3;  // the model left its valid range during the run
inline constexpr int kExitIo = 4;         // an output file could not be written

// Bad input: names the file, the key path (or line) and what was expected.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string key, std::string what)
      : std::runtime_error(format(file, key, what)),
        file_(std::move(file)),
        key_(std::move(key)),
        detail_(std::move(what)) {}
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  // What was wrong and what was expected, without the file and key.
  const std::string& detail() const { return detail_; }

 private:
  static std::string format(const std::string& file, const std::string& key,
                            const std::string& what) {
    std::string s = file.empty() ? std::string("config") : file;
    if (!key.empty()) s += ": " + key;
    return s + ": " + what;
  }
  std::string file_;
  std::string key_;
  std::string detail_;
};

// The model left its valid range (strut through its air volume, non-finite state):
// names the time, the gear and the offending values.
class NumericalError : public std::runtime_error {
 public:
  NumericalError(double time, std::string gear, const std::string& what)
      : std::runtime_error(format(time, gear, what)), time_(time), gear_(std::move(gear)) {}
  double time() const { return time_; }
  const std::string& gear() const { return gear_; }

 private:
  static std::string format(double time, const std::string& gear, const std::string& what);
  double time_;
  std::string gear_;
};

// An output could not be written completely.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace taxidyn
