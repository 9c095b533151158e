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
  if (path_ == "-") {
    f_ = stdout;
  } else {
    tmp_ = path_ + ".tmp." + std::to_string(::getpid());
    f_ = std::fopen(tmp_.c_str(), "wb");
    if (!f_) throw IoError(path_ + ": cannot open for writing: " + std::strerror(errno));
  }
  buf_.reserve(2 * kFlushBytes);
}

CsvSink::~CsvSink() {
  // An unfinished file is removed: a partial table must not look complete.
  if (f_ && f_ != stdout) {
    std::fclose(f_);
    if (!finished_) std::remove(tmp_.c_str());
  }
}

void CsvSink::begin(const std::vector<std::string>& names) {
  buf_ += "time";
  for (const std::string& n : names) {
    buf_ += ',';
    buf_ += n;
  }
  buf_ += '\n';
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
    if (buf_.size() >= kFlushBytes) flush();
  }
}

void CsvSink::flush() {
  if (!buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size()) {
    throw IoError((f_ == stdout ? std::string("standard output") : path_) +
                  ": write failed: " + std::strerror(errno));
  }
  buf_.clear();
}

void CsvSink::finish() {
  flush();
  const std::string where = f_ == stdout ? std::string("standard output") : path_;
  if (std::fflush(f_) != 0) throw IoError(where + ": write failed: " + std::strerror(errno));
  if (f_ == stdout) {
    finished_ = true;
    return;
  }
  std::FILE* f = f_;
  f_ = nullptr;
  if (std::fclose(f) != 0) {
    std::remove(tmp_.c_str());
    throw IoError(where + ": close failed: " + std::strerror(errno));
  }
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    std::remove(tmp_.c_str());
    throw IoError(where + ": cannot rename the completed file: " + std::strerror(errno));
  }
  finished_ = true;
}

}  // namespace taxidyn::stream
