#include "taxidyn/common/format.hpp"

#include <charconv>

namespace taxidyn {

char* writeShortest(char* p, double v) noexcept { return std::to_chars(p, p + 32, v).ptr; }

void appendShortest(std::string& out, double v) {
  char buf[32];
  out.append(buf, writeShortest(buf, v));
}

std::string shortest(double v) {
  std::string s;
  appendShortest(s, v);
  return s;
}

}  // namespace taxidyn
