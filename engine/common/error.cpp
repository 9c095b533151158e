#include "taxidyn/common/error.hpp"

#include "taxidyn/common/format.hpp"

namespace taxidyn {

std::string NumericalError::format(double time, const std::string& gear, const std::string& what) {
  std::string s = "numerical fault at t = " + shortest(time);
  if (!gear.empty()) s += ", gear '" + gear + "'";
  return s + ": " + what;
}

}  // namespace taxidyn
