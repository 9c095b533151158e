#include <stdexcept>
#include <string>

#include "taxidyn/common/format.hpp"
#include "taxidyn/stream/sink.hpp"

namespace taxidyn::stream {

namespace {

// What writeShortest may use per number: the longest text ("-2.2250738585072014e-308")
// and its scratch, both 24 bytes.
constexpr size_t kNumberChars = 24;

}  // namespace

CsvSink::CsvSink(std::string path) : file_(std::move(path)) {}

CsvSink::~CsvSink() = default;  // the file removes its partial name unless finished or kept

void CsvSink::allocate(size_t columns) {
  columns_ = columns;
  // A whole row always fits behind a buffer that is not yet due for writing.
  cap_ = OutputFile::kBufferBytes + columns * (kNumberChars + 1) + 1;
  buf_ = std::make_unique<char[]>(cap_);
  used_ = 0;
}

void CsvSink::begin(const std::vector<std::string>& names) {
  file_.create();
  rows_ = 0;
  allocate(names.size() + 1);
  std::string header = "time";
  for (const std::string& n : names) {
    header += ',';
    header += n;
  }
  header += '\n';
  file_.write(header.data(), header.size());
}

void CsvSink::resume(const std::vector<std::string>& names, const SinkPosition& pos) {
  file_.reopen(pos.bytes);  // the header is in the file already
  rows_ = pos.rows;
  allocate(names.size() + 1);
}

void CsvSink::write(const Chunk& chunk, int stride) {
  if (static_cast<size_t>(chunk.columns()) + 1 != columns_) {
    throw std::logic_error("CsvSink: a chunk of " + std::to_string(chunk.columns()) +
                           " channels for a file of " + std::to_string(columns_ - 1));
  }
  for (int i = chunk.firstRowOf(stride); i < chunk.rows; i += stride) {
    char* p = buf_.get() + used_;
    p = writeShortest(p, chunk.time(i));
    const double* row = &chunk.data(i, 0);
    for (int c = 0; c < chunk.columns(); ++c) {
      *p++ = ',';
      p = writeShortest(p, row[c]);
    }
    *p++ = '\n';
    used_ = static_cast<size_t>(p - buf_.get());
    ++rows_;
    if (used_ >= OutputFile::kBufferBytes) flush();
  }
}

void CsvSink::flush() {
  file_.write(buf_.get(), used_);
  used_ = 0;
}

SinkPosition CsvSink::flushedPosition() {
  flush();
  file_.flush();
  return {rows_, file_.bytes()};
}

void CsvSink::finish() {
  flush();
  file_.close();
  file_.publish();
}

void CsvSink::abandon() noexcept {
  try {
    flush();
  } catch (...) {
    used_ = 0;  // what could not be written is lost; the partial file holds the rest
  }
  file_.keep();
}

}  // namespace taxidyn::stream
