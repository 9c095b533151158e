#include "taxidyn/common/format.hpp"
#include "taxidyn/stream/sink.hpp"

namespace taxidyn::stream {

CsvSink::CsvSink(std::string path) : file_(std::move(path)) {
  buf_.reserve(2 * OutputFile::kBufferBytes);
}

CsvSink::~CsvSink() = default;  // the file removes its partial name unless finished or kept

void CsvSink::begin(const std::vector<std::string>& names) {
  file_.create();
  rows_ = 0;
  buf_ += "time";
  for (const std::string& n : names) {
    buf_ += ',';
    buf_ += n;
  }
  buf_ += '\n';
}

void CsvSink::resume(const std::vector<std::string>& names, const SinkPosition& pos) {
  (void)names;  // the header is in the file already
  file_.reopen(pos.bytes);
  rows_ = pos.rows;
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
    ++rows_;
    if (buf_.size() >= OutputFile::kBufferBytes) flush();
  }
}

void CsvSink::flush() {
  file_.write(buf_.data(), buf_.size());
  buf_.clear();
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
    buf_.clear();  // what could not be written is lost; the partial file holds the rest
  }
  file_.keep();
}

}  // namespace taxidyn::stream
