#pragma once
// Sinks: where channel chunks go. A virtual edge of the engine.
#include <cstdio>
#include <string>
#include <vector>

#include "taxidyn/stream/chunk.hpp"

namespace taxidyn::stream {

class Sink {
 public:
  virtual ~Sink() = default;
  // Called once before the first chunk with the channel names.
  virtual void begin(const std::vector<std::string>& names) = 0;
  // Rows of `chunk` whose step is a multiple of `stride` are written.
  virtual void write(const Chunk& chunk, int stride) = 0;
  // Completes the output; throws IoError if it could not be written in full.
  virtual void finish() = 0;
};

// CSV: header "time,<channel>...", one row per output sample, shortest round-trip
// numbers. A file is written under a temporary name and renamed when complete;
// "-" writes to standard output.
class CsvSink : public Sink {
 public:
  explicit CsvSink(std::string path);
  ~CsvSink() override;
  void begin(const std::vector<std::string>& names) override;
  void write(const Chunk& chunk, int stride) override;
  void finish() override;

 private:
  void flush();
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
  std::string buf_;  // text of rows not yet written
  bool finished_ = false;
};

}  // namespace taxidyn::stream
