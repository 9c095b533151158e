#pragma once
// Sinks: where channel chunks go. A virtual edge of the engine.
#include <cstdio>
#include <string>
#include <vector>

#include "taxidyn/stream/chunk.hpp"

namespace taxidyn::stream {

// How far a sink has got: what a checkpoint records to resume it.
struct SinkPosition {
  long rows = 0;   // data rows written [-]
  long bytes = 0;  // bytes of the output file (header and sidecar excluded for f64) [-]
};

// A file sink writes to "<path>.partial" while the run goes on and renames it to
// <path> only when complete (finish); a run that stops early leaves the .partial file
// holding every window written so far (abandon), which a resumed run continues.
class Sink {
 public:
  virtual ~Sink() = default;
  // Called once before the first chunk with the channel names.
  virtual void begin(const std::vector<std::string>& names) = 0;
  // Rows of `chunk` whose step is a multiple of `stride` are written.
  virtual void write(const Chunk& chunk, int stride) = 0;
  // Completes the output; throws IoError if it could not be written in full.
  virtual void finish() = 0;
  // The run stops early: flush what was written and leave it under the .partial name,
  // marked incomplete where the format has a place for it. Never throws.
  virtual void abandon() noexcept = 0;
  // Everything written so far is flushed to the file; its position.
  virtual SinkPosition flushedPosition() = 0;
  // Instead of begin(): reopen the .partial file, cut it to `pos`, and go on from there.
  // Throws IoError if the file is missing or shorter than `pos`.
  virtual void resume(const std::vector<std::string>& names, const SinkPosition& pos) = 0;
};

// CSV: header "time,<channel>...", one row per output sample, shortest round-trip
// numbers; "-" writes to standard output (which cannot be resumed).
class CsvSink : public Sink {
 public:
  explicit CsvSink(std::string path);
  ~CsvSink() override;  // unfinished and not abandoned: the partial file is removed
  void begin(const std::vector<std::string>& names) override;
  void write(const Chunk& chunk, int stride) override;
  void finish() override;
  void abandon() noexcept override;
  SinkPosition flushedPosition() override;
  void resume(const std::vector<std::string>& names, const SinkPosition& pos) override;
  const std::string& partialPath() const { return partial_; }

 private:
  void flush();
  std::string where() const;
  std::string path_, partial_;
  std::FILE* f_ = nullptr;
  std::string buf_;  // text of rows not yet written
  SinkPosition pos_;  // rows and bytes handed to the file
  bool done_ = false;  // finished or abandoned
};

}  // namespace taxidyn::stream
