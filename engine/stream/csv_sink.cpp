#include <cerrno>
#include <cstring>
#include <unistd.h>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/stream/sink.hpp"

namespace taxidyn::stream {

namespace {
constexpr size_t kFlushBytes = 1 << 16;
}

CsvSink::CsvSink(std::string path) : path_(std::move(path)) {
  if (path_ != "-") partial_ = path_ + ".partial";
  buf_.reserve(2 * kFlushBytes);
}

CsvSink::~CsvSink() {
  if (f_ && f_ != stdout) std::fclose(f_);
  // Neither finished nor abandoned: an error stopped the run; leave nothing behind.
  if (!done_ && !partial_.empty() && f_) std::remove(partial_.c_str());
}

std::string CsvSink::where() const { return partial_.empty() ? "standard output" : path_; }

void CsvSink::begin(const std::vector<std::string>& names) {
  if (partial_.empty()) {
    f_ = stdout;
  } else {
    f_ = std::fopen(partial_.c_str(), "wb");
    if (!f_) throw IoError(partial_ + ": cannot open for writing: " + std::strerror(errno));
  }
  buf_ += "time";
  for (const std::string& n : names) {
    buf_ += ',';
    buf_ += n;
  }
  buf_ += '\n';
}

void CsvSink::resume(const std::vector<std::string>& names, const SinkPosition& pos) {
  (void)names;
  if (partial_.empty()) throw IoError("standard output: a run writing to stdout cannot be resumed");
  f_ = std::fopen(partial_.c_str(), "r+b");
  if (!f_) throw IoError(partial_ + ": cannot reopen to resume: " + std::strerror(errno));
  // Cut what was written after the checkpoint, then append from there.
  if (std::fseek(f_, 0, SEEK_END) != 0 || std::ftell(f_) < pos.bytes ||
      ::ftruncate(::fileno(f_), pos.bytes) != 0 || std::fseek(f_, pos.bytes, SEEK_SET) != 0) {
    throw IoError(partial_ + ": shorter than the checkpoint says (" + std::to_string(pos.bytes) +
                  " bytes), or cannot be cut to it");
  }
  pos_ = pos;
}

void CsvSink::write(const Chunk& chunk, int stride) {
  for (int i = 0; i < chunk.rows; ++i) {
    const long step = chunk.first_step + i;
    if (step % stride != 0) continue;
    appendShortest(buf_, chunk.time(i));
    for (int c = 0; c < chunk.columns(); ++c) {
      buf_ += ',';
      appendShortest(buf_, chunk.data(i, c));
    }
    buf_ += '\n';
    ++pos_.rows;
    if (buf_.size() >= kFlushBytes) flush();
  }
}

void CsvSink::flush() {
  if (!buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size()) {
    throw IoError(where() + ": write failed: " + std::strerror(errno));
  }
  pos_.bytes += static_cast<long>(buf_.size());
  buf_.clear();
}

SinkPosition CsvSink::flushedPosition() {
  flush();
  if (std::fflush(f_) != 0) throw IoError(where() + ": write failed: " + std::strerror(errno));
  return pos_;
}

void CsvSink::finish() {
  flushedPosition();
  done_ = true;
  if (f_ == stdout) return;
  std::FILE* f = f_;
  f_ = nullptr;
  if (std::fclose(f) != 0) {
    std::remove(partial_.c_str());
    throw IoError(where() + ": close failed: " + std::strerror(errno));
  }
  if (std::rename(partial_.c_str(), path_.c_str()) != 0) {
    std::remove(partial_.c_str());
    throw IoError(where() + ": cannot rename the completed file: " + std::strerror(errno));
  }
}

void CsvSink::abandon() noexcept {
  done_ = true;
  if (!f_) return;
  try {
    flushedPosition();
  } catch (const IoError&) {
  }
  if (f_ != stdout) std::fclose(f_);
  f_ = nullptr;
}

}  // namespace taxidyn::stream
