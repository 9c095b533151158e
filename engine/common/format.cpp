#include "taxidyn/common/format.hpp"

namespace taxidyn {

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
