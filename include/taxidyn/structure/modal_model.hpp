#pragma once
// The modal model: the only view of the structure that the dynamic stages have.
// Data only: frequencies, damping, generalized masses, which modes are rigid, the
// mode-shape rows at the gear attachments and, per output channel, a linear
// recovery map y = A_q·q + A_v·q̇ + A_a·q̈ + A_f·F_s + c. Producers: the stick
// builder (and the beam through it); nothing downstream knows how it was made.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "taxidyn/structure/request.hpp"
#include "taxidyn/structure/stick.hpp"

namespace taxidyn::structure {

enum class ModeKind { Bounce, Pitch, Roll, Flexible };
const char* modeKindName(ModeKind k);

struct ModalModel {
  std::vector<ModeKind> kind;   // per mode
  std::vector<int> rigid;       // indices of the rigid-body modes (ω = 0, undamped)
  Eigen::VectorXd omega;        // circular frequency [rad/time]; 0 for rigid modes
  Eigen::VectorXd zeta;         // modal damping ratio [-]
  Eigen::VectorXd gen_mass;     // φᵀMφ of the whole aircraft [mass] (total mass, inertias, 1 for flexible)
  Eigen::VectorXd applied;      // φᵀ P_grav of the whole aircraft per mode [force]
  double gravity = 0;           // [length/time²]
  double weight = 0;            // sprung weight of the whole aircraft [force]

  // Gears (inputs): w at each attachment (gears × modes) and how many physical
  // gears each stands for (2 off the plane of a half-model): modal force φ·count·F.
  Eigen::MatrixXd gear_rows;
  std::vector<double> gear_count;
  // Lift (docs/model.md §5.3), an input after the gears: the modal force per unit of the
  // whole lift, Σ_n f_n·φ(n) over its nodes and fractions (modes; empty: no lift), and
  // each channel's direct term per unit lift (channels: fs, the lift on the free body).
  Eigen::VectorXd lift_row;
  Eigen::VectorXd map_l;

  // Output channels (channels × modes, channels × gears, channels).
  std::vector<std::string> channel_names, channel_units;
  Eigen::MatrixXd map_q, map_v, map_a, map_f;
  Eigen::VectorXd map_c;

  int modes() const { return static_cast<int>(omega.size()); }
  int gears() const { return static_cast<int>(gear_rows.rows()); }
  bool hasLift() const { return lift_row.size() > 0; }
  int channels() const { return static_cast<int>(channel_names.size()); }
  bool isRigid(int j) const { return kind[j] != ModeKind::Flexible; }
  // Indices of the flexible modes, ascending.
  std::vector<int> flexible() const;
  // Modal force per unit strut force of gear g: count·φ(g) [per mode].
  Eigen::VectorXd participation(int g) const { return gear_count[g] * gear_rows.row(g).transpose(); }
  // The first p modes (the spec's "p modes"): every row and map cut to them.
  ModalModel truncated(int p) const;
  // The lift made an input: the producer built rows and maps for the lift's nodes as
  // inputs (a node with a gear shares the gear's input; the others are the last
  // `extra` inputs); `weight[i]` is the force at input i per unit lift, f_n/count_n (a
  // half-model's off-plane node stands for two), 0 for a gear without lift. Folds them
  // into lift_row and map_l and removes the extra inputs, so that gears() counts gears.
  void foldLiftInputs(int extra, const std::vector<double>& weight);
  // The terms of a force-summation channel c as channels of their own, inserted after
  // it: <name>.gear (A_f·F, the gears' forces on the free body), .inertia (A_a·q̈, its
  // inertial forces), .damping (A_v·q̇, the modal damping forces at its DOFs), .weight
  // (c, its weight) and, with a lift, .lift (its share of the lift). They sum to the
  // channel; any producer's fs channel splits so, since these are its map's blocks.
  void addForceComponents(int c);
};

// How the flexible modes are solved for: every one by the dense generalized
// eigensolver (Eigen); the lowest by shift-invert Lanczos on the sparse matrices
// (Spectra: memory and time grow with DOFs × modes, not DOFs³), the higher of them then
// refined relative to their own eigenvalue (Lanczos alone loses accuracy with the mode's
// rank, ~ε·λ/λ_1: inverse iteration with a sparse LDLᵀ of K − σM a group of modes); or
// the lowest by bisection and inverse iteration on the matrices in node order when
// those are banded (band_eigen.hpp: O(DOFs·kd²) a mode). Auto, for kSparseDofs DOFs or
// more: banded when the node-ordered bandwidth is at most kBandMax, however few modes
// are wanted, else sparse when only a few of many are wanted (count ≤ DOFs / 4), else
// dense; below kSparseDofs dense.
enum class EigenSolver { Auto, Dense, Sparse, Banded };
// "auto", "dense", "sparse", "banded".
const char* eigenSolverName(EigenSolver how);

// Mode shapes of the whole structure (dofs × modes): constructed rigid modes
// (bounce, pitch, roll when the model has b and is not a half-model), then flexible
// modes of the generalized eigenproblem at unit generalized mass, ascending
// frequency, sign rule (w at the first node with |w| > 1e-9·max|w| positive).
struct ModeShapes {
  std::vector<ModeKind> kind;
  Eigen::VectorXd omega, gen_mass;  // gen_mass of the whole aircraft (× symmetry factor)
  Eigen::MatrixXd phi;
  EigenSolver solver = EigenSolver::Dense;  // the one that solved them (never Auto)
};
inline constexpr int kSparseDofs = StickModel::kDenseDofs + 1;
inline constexpr int kBandMax = 16;
// The bandwidth of the model's K and M with the DOFs in node order (w, a, b of node 1,
// then of node 2, …), and that order (position → global DOF).
int nodeOrderBandwidth(const StickModel& s, std::vector<int>* order = nullptr);
// count: the modes wanted, rigid ones included (0: all). The dense solver returns all of
// them whatever count; the sparse one the lowest count (≥ the rigid modes + 1, < DOFs);
// the banded one the lowest count (all for 0).
ModeShapes solveModes(const StickModel& s, int count = 0, EigenSolver how = EigenSolver::Auto);

// The modal model of a stick model for the rows and channels a run requests.
ModalModel buildModalModel(const StickModel& s, const ModeShapes& shapes, const ModelRequest& req);

// The exact load of a cut from the total nodal displacements u and accelerations ü
// (all DOFs): the cut element's end forces f_e = k_e·u_e + m_e·(ü_e + g_e) taken with
// the signs of the cut (the reference md and fs are measured against).
double exactCutLoad(const StickModel& s, const CutParams& cut, const Eigen::VectorXd& u, const Eigen::VectorXd& udd);

}  // namespace taxidyn::structure
