#include "taxidyn/stream/sink.hpp"

#include <stdexcept>

namespace taxidyn::stream {

std::unique_ptr<Sink> makeSink(const std::string& path, const std::string& format) {
  const bool f64_name = path.size() >= 4 && path.compare(path.size() - 4, 4, ".f64") == 0;
  if (format == "csv" || (format == "auto" && !f64_name)) return std::make_unique<CsvSink>(path);
  if (format == "f64" || format == "auto") return std::make_unique<F64Sink>(path);
  throw std::invalid_argument("unknown output format '" + format + "'; expected csv, f64 or auto");
}

}  // namespace taxidyn::stream
