#pragma once
// The run configuration: TOML → parameter structs, every key validated. The only
// parser of configs in the engine.
#include <string>
#include <string_view>
#include <vector>

#include "taxidyn/gear/gear.hpp"
#include "taxidyn/loads/channels.hpp"
#include "taxidyn/runway/profile.hpp"
#include "taxidyn/structure/beam.hpp"
#include "taxidyn/structure/fe_import.hpp"
#include "taxidyn/structure/request.hpp"
#include "taxidyn/structure/stick.hpp"
#include "taxidyn/timehist/events.hpp"
#include "taxidyn/timehist/lift.hpp"
#include "taxidyn/timehist/motion.hpp"

namespace taxidyn::config {

// The direct time history; the hybrid (time history of few modes, synthesis of many);
// the iterative hybrid (the same, the time history seeing the synthesis's higher modes
// at the gear attachments, per window until the strut forces agree).
enum class Method { TimeHistory, Hybrid, Iterative };  // "time-history", "hybrid", "iterative"
const char* methodName(Method m);

// Scheme of the time history: fixed-step RK4 at dt, or adaptive Dormand–Prince 5(4).
enum class Integrator { Rk4, Dopri5 };  // "rk4", "dopri5"
const char* integratorName(Integrator i);

// Backend of the hybrid's synthesis; Auto picks the faster for the model at hand.
enum class SynthChoice { Auto, Fft, Recurrence, Split };  // "auto", "fft", "recurrence", "split"
const char* synthChoiceName(SynthChoice s);

struct AnalysisParams {
  Method method = Method::Hybrid;
  int th_modes = 8;         // modes in the nonlinear time history [-]
  int fd_modes = 14;        // modes in the linear synthesis (hybrid) [-]
  double dt = 0.00025;      // integration step [time]
  double output_dt = 0.002; // output step, a whole multiple of dt [time]
  int output_stride = 8;    // output_dt / dt, derived [-]
  double fd_dt = 0.00025;   // synthesis step (hybrid), a whole multiple of dt [time]
  int fd_stride = 1;        // fd_dt / dt, derived [-]
  int window = 0;           // samples per window / chunk [-], ≥ 16; 0: by backend (run::Simulation)
  SynthChoice synth = SynthChoice::Auto;  // synthesis backend of the hybrid
  Integrator integrator = Integrator::Dopri5;  // scheme of the time history
  double tolerance = 0;     // dopri5: relative local error per step [-]; 0: by method (run::Simulation)
  double response_bound = 1e12;  // sanity bound on |every output value|; beyond it the run stops (exit 3)
  std::vector<timehist::EventKind> stop_on;  // events that end the run (exit 3), in EventKind order; default none
  // Iterative hybrid: a window is done when no strut force changed by more than
  // iteration_tolerance × the gear's static strut force in the last iteration [-].
  // 1e-6: ten times the floor that the time history's own error (dopri5 at 1e-8) puts
  // under the change between passes on a rough runway with many modes (1.5–3.7e-7 on the
  // 1202-mode beam over ISO 8608 class C), and below it the answer does not move (the
  // reference's 8/14 is 5.3e-6 of range from direct-14 from 1e-6 on: the hold's error).
  double iteration_tolerance = 1e-6;
  int max_iterations = 30;   // iterations per window before the run stops (or warns) [-]
  // Samples per iteration window (the passes converge window by window; at most the
  // synthesis window, which it is cut into) [-]. 24: the shorter the span, the fewer
  // passes (its first input is off by less), the longer, the less each window's start
  // costs (a step cut at its end, a fresh first stage); 16–24 is the fastest on the
  // moonshot's 1202-mode beam (its quick sweep: 3.36 → 3.26 passes a window and −2.4 %
  // against 32; 32 was −9 % against 128) and on ISO 8608 class C (2.62 → 2.48 passes,
  // −2.5 % against 32). Since the C² ISO 8608 profile 16 is (the moonshot's cases at
  // 20, 40, 60 and 160 kn: 3–5 % less time than at 24; 2.82 → 2.64 passes a window on
  // its quick sweep; the reference and ISO 8608 class C the same time).
  int iteration_window = 16;
  // Passes whose inputs and strut forces Anderson's acceleration mixes into the next
  // pass's input (0: each pass takes the last one's strut forces) [-].
  int anderson_depth = 5;
  // Dopri5's tolerance in each iteration window's first pass, which only leads the input
  // towards the fixed point (its held input is off by ~1e-2 of the static strut force)
  // and never ends a window; 0: 100 × the tolerance in use (run::Simulation) [-].
  double first_pass_tolerance = 0;
  // The early passes see the exact higher modes through the cubic Hermite interpolant of
  // their sample states (with many of them: run::Simulation) [-].
  bool cheap_passes = true;
  // That first pass causal: the higher modes see each sample's strut forces as the pass
  // makes them (iteration windows of at most 64 samples: synth::HigherModes::follow) [-].
  bool causal_first_pass = true;
  bool stop_unconverged = true;  // nonconvergence = "stop" (exit 3) or "warn" (go on, counted)
  // Hybrid: run the first correction of the iterative method beside it and report its
  // size per gear (the decoupling estimate) [-].
  bool decoupling_estimate = true;
  // Iterative and the decoupling estimate: the higher modes above this frequency
  // [cycles/time] enter the coupling by their static flexibility; 0: the sample grid's
  // Nyquist frequency 1/(2·dt) (synth::HigherModes).
  double quasi_static_above = 0;
  // Whether the loads come from the synthesis (hybrid, iterative).
  bool synthesizes() const { return method != Method::TimeHistory; }
};

// Kind of [structure]: the reference's uniform beam, a stick model, or modes known at
// grids: a neutral modal file (taxidyn modes --save), CalculiX or Nastran results.
enum class StructureType { Beam, Stick, Modal, Calculix, Nastran };  // "beam", "stick", "modal", "calculix", "nastran"

// An imported structure's files and options (paths resolved against the config's folder).
struct ImportParams {
  std::string file;        // modal: the model's TOML; calculix: the .frd; nastran: the punch file
  std::string dat, inp;    // calculix: eigenvalues (.dat) and deck (.inp, for masses); "" if not given
  std::string bulk;        // nastran: the bulk data deck (GRID, CONM2)
  bool use_mass_table = false;                       // masses_file given: it replaces the deck's masses
  std::vector<structure::fe::PointMass> mass_table;  // its rows
  int modes = 0;           // flexible modes to keep; 0: all
  double rigid_below = 0.05;  // the solver's rigid modes are below this [Hz]
};

// [units] (optional): the config's length unit, declared only so that inputs given in
// other units (profile columns, ISO 8608's SI definition, speeds in knots) can be
// converted when read. Time is then in seconds. The engine itself is unit-agnostic.
struct Units {
  std::string length;       // "m", "mm", "cm", "km", "in", "ft"; "" if not declared
  double micrometres = 0;   // micrometres per config length unit; 0 if not declared
  std::string force;        // "N", "kN", "lbf", "kip": a label for the outputs; "" if not declared
  bool declared() const { return micrometres > 0; }
  // A channel's unit: its dimension expression ("force*length", "length/time^2", "g")
  // with the declared names put in ("lbf*in", "in/s^2"; time is in seconds when the
  // length is declared); the dimension words where nothing is declared.
  std::string name(std::string_view dimension) const;
};

struct RunConfig {
  std::string file;                                  // path the config was read from
  Units units;                                       // [units]
  StructureType structure_type = StructureType::Beam;
  structure::BeamParams beam;                        // [structure] of type "beam" and top-level gravity
  structure::StickParams stick;                      // the structure as a stick model (a beam's too); an
                                                     // imported one's grids as its nodes, without elements
  ImportParams imported;                             // [structure] of type modal, calculix, nastran
  std::vector<gear::GearParams> gears;               // [gear.<name>], sorted fore to aft (x, then y)
  std::vector<runway::NamedFeature> runway;          // [runway.<name>]
  timehist::MotionParams motion;                     // [motion]
  timehist::LiftParams lift;                         // [lift]
  AnalysisParams analysis;                           // [analysis]
  std::vector<structure::CutParams> cuts;            // [cut.<name>]; a beam's sorted by node, fore before aft
  std::vector<structure::PointParams> points;        // output nodes, then [point.<name>]
  loads::OutputParams output;                        // [output]

  bool importedStructure() const { return structure_type >= StructureType::Modal; }
  // What the run asks of the modal model: gear nodes (then the lift's other nodes), cuts, points.
  structure::ModelRequest request() const;
};

// Reads and validates `path`, applying `overrides` ("dotted.key=VALUE", VALUE in
// TOML syntax or a bare string) first. Throws ConfigError naming the file, the key
// path, the value and what was expected.
RunConfig loadConfig(const std::string& path, const std::vector<std::string>& overrides = {});

// The same from TOML text (`name` is used in messages as the file name).
RunConfig parseConfig(const std::string& toml_text, const std::string& name,
                      const std::vector<std::string>& overrides = {});

}  // namespace taxidyn::config
