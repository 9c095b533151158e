#pragma once
// Output channel definitions: cuts (shear or moment just fore/aft of a node, by
// mode displacement `md` and force summation `fs`) and nodal outputs (spec §6).
#include <string>
#include <vector>

namespace taxidyn::loads {

enum class CutSide { Fore, Aft };     // just fore of the node (aft end of element node-1), or just aft
enum class CutLoad { Shear, Moment };
enum class Recovery { ModeDisplacement, ForceSummation };  // "md", "fs"

const char* recoveryName(Recovery r);  // "md" / "fs"

struct CutParams {
  std::string name;  // channel prefix, e.g. "M4_aft"
  int node = 0;      // beam node (0-based)
  CutSide side = CutSide::Aft;
  CutLoad load = CutLoad::Moment;
};

// Per-gear quantities that can be output, in this order when several are asked.
enum class GearQuantity { StrutForce, TireForce, Stroke, StrokeRate };
const char* gearQuantityName(GearQuantity q);  // "strut_force", "tire_force", "stroke", "stroke_rate"

struct OutputParams {
  std::vector<GearQuantity> gear_channels{GearQuantity::StrutForce, GearQuantity::TireForce,
                                          GearQuantity::Stroke};
  std::vector<Recovery> recovery{Recovery::ModeDisplacement, Recovery::ForceSummation};
  std::vector<int> displacement_nodes;  // nodal w outputs (0-based nodes), channel "node<k>.w"
  std::vector<int> acceleration_nodes;  // nodal ẅ outputs, channel "node<k>.acc" (k 1-based)
};

}  // namespace taxidyn::loads
