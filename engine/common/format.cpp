#include "taxidyn/common/format.hpp"

#include <charconv>

namespace taxidyn {

void appendShortest(std::string& out, double v) {
  char buf[32];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

std::string shortest(double v) {
  std::string s;
  appendShortest(s, v);
  return s;
}

}  // namespace taxidyn
