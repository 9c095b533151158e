#include "taxidyn/structure/beam.hpp"

#include <string>

namespace taxidyn::structure {

StickParams beamStick(const BeamParams& p) {
  StickParams s;
  const double le = p.length / p.elements;
  const double mbar = p.weight / (p.gravity * p.length);  // [mass/length]
  for (int k = 0; k <= p.elements; ++k) s.nodes.push_back({std::to_string(k + 1), k * le, 0.0});
  for (int e = 0; e < p.elements; ++e) s.elements.push_back({std::to_string(e + 1), e, e + 1, p.ei, mbar, 0.0, 0.0});
  s.damping = p.damping;
  s.gravity = p.gravity;
  return s;
}

}  // namespace taxidyn::structure
