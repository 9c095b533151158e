#pragma once
// Modal model of the free-free beam (spec §1): the only view of the structure that
// the dynamic stages use.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "taxidyn/structure/beam.hpp"

namespace taxidyn::structure {

enum class ModeKind { Bounce, Pitch, Flexible };

const char* modeKindName(ModeKind k);

struct ModalModel {
  Beam beam;                    // the FE model the modes belong to
  std::vector<ModeKind> kind;   // per mode
  Eigen::VectorXd omega;        // circular frequency [rad/time]; 0 for rigid modes
  Eigen::VectorXd zeta;         // modal damping ratio [-]
  Eigen::VectorXd gen_mass;     // φᵀMφ [mass] (total mass, pitch inertia, 1 for flexible)
  Eigen::MatrixXd phi;          // mode shapes, dofs × modes
  Eigen::VectorXd grav_force;   // φᵀ P_grav per mode [force]

  int modes() const { return static_cast<int>(omega.size()); }
  // Row of w at a node: mode-shape values [length per modal unit].
  Eigen::RowVectorXd wRow(int node) const { return phi.row(beam.wDof(node)); }
  // The first p modes (the spec's "p modes").
  ModalModel truncated(int p) const;
};

// Builds all 2N modes: constructed rigid modes, then flexible modes from the
// generalized eigenproblem, unit generalized mass, sign rule, ascending frequency.
ModalModel buildModalModel(const Beam& beam);

}  // namespace taxidyn::structure
