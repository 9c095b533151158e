#include "taxidyn/config/config.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include "overrides.hpp"
#include "table_reader.hpp"
#include "toml_guard.hpp"
#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"

namespace taxidyn::config {

namespace {

namespace fs = std::filesystem;

// Rules of the real-valued keys, by the quantity they carry.
constexpr Quantity kPositiveLength{Sign::Positive, "length"};
constexpr Quantity kLengthAtLeast0{Sign::NonNegative, "length"};
constexpr Quantity kPosition{Sign::Any, "length"};
constexpr Quantity kHeight{Sign::Any, "length"};
constexpr Quantity kPositiveTime{Sign::Positive, "time"};

// Largest sample count duration/dt (it must fit the integer step counters downstream).
constexpr double kMaxSteps = 1e12;
// Largest window: the synthesis sizes its buffers and FFTs (2·window) from it.
constexpr int kMaxWindow = 1 << 20;

constexpr const char* kNameRule =
    "a name of letters, digits and '_', not starting with a digit (it becomes a channel prefix)";

// A node given as `node` (1-based) or `x`: 0-based index and the key it came from.
struct NodeRef {
  int node;
  std::string key;
};

// A derived value for a hint, rounded so that 9·0.00025 reads 0.00225.
std::string roundedText(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

std::string nodePositionText(const structure::BeamParams& beam, int k) {
  return roundedText(beam.length * k / beam.elements) + " (node " + std::to_string(k + 1) + ")";
}

// x must be a node position x_k = length·k/elements (0-based k) within 1e-9·length.
int nodeAtX(TableReader& r, const structure::BeamParams& beam) {
  const double x = r.real("x", kPosition);
  const double le = beam.length / beam.elements;
  const double k = std::round(x / le);
  if (k >= 0 && k <= beam.elements && std::abs(x - beam.length * k / beam.elements) <= 1e-9 * beam.length)
    return static_cast<int>(k);
  // Name the node positions on either side (or the end nearest an x off the beam);
  // the clamp also maps a NaN ratio (element length underflowed to 0) to node 1.
  const auto onBeam = [&](double u) { return u >= beam.elements ? beam.elements : u > 0 ? int(u) : 0; };
  const int lo = onBeam(std::floor(x / le));
  const int hi = onBeam(std::ceil(x / le));
  std::string expected = "a node position between 0 and " + shortest(beam.length) + ", a multiple of " +
                         roundedText(le) + " [length]; nearest ";
  expected += lo == hi ? "is " + nodePositionText(beam, lo)
                       : "are " + nodePositionText(beam, lo) + " and " + nodePositionText(beam, hi);
  r.fail("x", r.seen("x", x), expected);
}

NodeRef readNode(TableReader& r, const structure::BeamParams& beam) {
  const int nodes = beam.elements + 1;
  const bool by_node = r.has("node");
  const bool by_x = r.has("x");
  if (by_node && by_x) r.fail("", "both node and x", "exactly one of node or x");
  if (by_x) return {nodeAtX(r, beam), "x"};
  if (!by_node)
    r.missing("node",
              "a node number, an integer 1.." + std::to_string(nodes) + " (or x, a node position [length])");
  return {r.integer("node", 1, nodes, "a node number") - 1, "node"};
}

// Calls read(name, table) for every named subtable of `group` ([gear.<name>] …).
template <class Read>
void forEachNamed(TableReader& group, std::string_view what, Read read) {
  for (const std::string& name : group.keys()) {
    if (!isIdentifier(name)) group.fail(name, "the name '" + printable(name) + "'", kNameRule);
    TableReader item = group.table(name, what);
    read(name, item);
    item.finish();
  }
  group.finish();
}

structure::BeamParams readStructure(TableReader& root) {
  structure::BeamParams b;
  b.gravity = root.real("gravity", {Sign::Positive, "length/time^2"});
  TableReader r = root.table("structure", "a table [structure]");
  b.elements = r.integer("elements", 1, 5000, "a number of beam elements");
  b.length = r.real("length", kPositiveLength);
  b.weight = r.real("weight", {Sign::Positive, "force"});
  b.ei = r.real("ei", {Sign::Positive, "force*length^2"});
  b.damping = r.real("damping", {Sign::NonNegative, ""}, b.damping);
  if (b.damping >= 1) r.fail("damping", r.seen("damping", b.damping), "a damping ratio 0 <= zeta < 1");
  r.finish();
  return b;
}

gear::GearParams readGear(TableReader& r, const std::string& name, int node) {
  gear::GearParams g;
  g.name = name;
  g.node = node;
  g.unsprung_weight = r.real("unsprung_weight", {Sign::Positive, "force"});
  g.tire_stiffness = r.real("tire_stiffness", {Sign::Positive, "force/length"});
  g.tire_damping = r.real("tire_damping", {Sign::NonNegative, "force*time/length"});
  g.piston_area = r.real("piston_area", {Sign::Positive, "length^2"});
  g.air_volume = r.real("air_volume", {Sign::Positive, "length^3"});
  g.air_pressure = r.real("air_pressure", {Sign::Positive, "force/length^2"});
  g.polytropic = r.real("polytropic_exponent", {Sign::Positive, ""});
  g.stroke_max = r.real("stroke", kPositiveLength);
  g.orifice_compression = r.real("orifice_compression", {Sign::NonNegative, "force*time^2/length^2"});
  g.orifice_extension = r.real("orifice_extension", {Sign::NonNegative, "force*time^2/length^2"});
  g.friction = r.real("friction", {Sign::NonNegative, "force"});
  g.friction_speed = r.real("friction_speed", {Sign::Positive, "length/time"});
  g.stop_stiffness = r.real("stop_stiffness", {Sign::Positive, "force/length"});
  return g;
}

std::vector<gear::GearParams> readGears(TableReader& root, const structure::BeamParams& beam) {
  TableReader group = root.table("gear", "a table of gears, [gear.<name>]");
  if (group.keys().empty()) root.fail("gear", "an empty table", "at least one [gear.<name>] table");
  std::vector<gear::GearParams> gears;
  std::map<int, std::string> owner;  // node → gear attached there
  forEachNamed(group, "a table [gear.<name>] of gear parameters",
               [&](const std::string& name, TableReader& r) {
                 const NodeRef at = readNode(r, beam);
                 if (auto it = owner.find(at.node); it != owner.end())
                   r.fail(at.key, r.seen(at.key, 0),
                          "a node free of other gears (gear." + it->second + " is at node " +
                              std::to_string(at.node + 1) + ")");
                 owner[at.node] = name;
                 gears.push_back(readGear(r, name, at.node));
               });
  // Fore to aft: the order of the gear channels.
  std::sort(gears.begin(), gears.end(), [](const auto& a, const auto& b) { return a.node < b.node; });
  return gears;
}

runway::TabulatedParams readTable(TableReader& r, const fs::path& dir, const std::string& config) {
  const std::string file = r.text("file");
  if (file.empty()) r.fail("file", "\"\"", "the path of a CSV file");
  if (printable(file) != file) r.fail("file", r.seen("file", 0), "a path without control characters");
  // Relative paths are relative to the config, so a config and its data move together.
  const fs::path p(file);
  runway::TabulatedParams t;
  try {
    t = runway::readProfileCsv((p.is_absolute() ? p : dir / p).string());
  } catch (const ConfigError& e) {
    // The CSV's file and line, and which key of which config asked for it.
    throw ConfigError(e.file(), e.key(), e.detail() + " (" + joinKey(r.path(), "file") + " in " + config + ")");
  }
  t.scale = r.real("scale", {Sign::Any, ""}, 1.0);
  t.offset = r.real("offset", kPosition, 0.0);
  return t;
}

runway::FeatureParams readFeature(TableReader& r, const fs::path& dir, const std::string& config) {
  enum Type { kAm2, kRamp, kStep, kCosine, kTable };
  switch (r.choice("type", {"am2", "ramp", "step", "cosine", "table"})) {
    case kAm2: {
      runway::Am2MatParams p;
      p.start = r.real("start", kPosition);
      p.length = r.real("length", kPositiveLength);
      p.ramp = r.real("ramp", kPositiveLength);
      if (2 * p.ramp > p.length)
        r.fail("ramp", r.seen("ramp", p.ramp),
               "at most half the length, " + shortest(p.length / 2) + " [length]");
      p.height = r.real("height", kHeight);
      return p;
    }
    case kRamp:
      return runway::RampParams{r.real("start", kPosition), r.real("length", kLengthAtLeast0),
                                r.real("height", kHeight)};
    case kStep:
      return runway::RampParams{r.real("start", kPosition), 0.0, r.real("height", kHeight)};
    case kCosine:
      return runway::CosineBumpParams{r.real("start", kPosition), r.real("length", kPositiveLength),
                                      r.real("height", kHeight)};
    default:
      return readTable(r, dir, config);
  }
}

std::vector<runway::NamedFeature> readRunway(TableReader& root, const fs::path& dir, const std::string& file) {
  std::vector<runway::NamedFeature> features;
  TableReader group = root.optionalTable("runway", "a table of runway features, [runway.<name>]");
  forEachNamed(group, "a table [runway.<name>] of a runway feature",
               [&](const std::string& name, TableReader& r) {
                 features.push_back({name, readFeature(r, dir, file)});
                 // Build the feature now: its own checks (a bump too short to resolve at its
                 // start, a table slope that overflows) then name this file, not none.
                 try {
                   runway::Profile({features.back()});
                 } catch (const ConfigError& e) {
                   if (!e.file().empty()) throw;
                   throw ConfigError(file, e.key(), e.detail());
                 }
               });
  return features;
}

timehist::MotionParams readMotion(TableReader& root) {
  TableReader r = root.table("motion", "a table [motion]");
  timehist::MotionParams m;
  m.speed = r.real("speed", {Sign::Positive, "length/time"});
  m.duration = r.real("duration", kPositiveTime);
  m.start = r.real("start", kPosition, m.start);
  r.finish();
  return m;
}

// `key` must be a whole multiple of `base_key`: r = value/base, |r − round(r)| ≤ 1e-9·r.
int wholeMultiple(TableReader& r, const char* key, double value, const char* base_key, double base) {
  const double ratio = value / base;
  const double whole = std::round(ratio);
  if (std::abs(ratio - whole) > 1e-9 * ratio) {
    r.fail(key, r.seen(key, value),
           std::string("a whole multiple of ") + base_key + " = " + shortest(base) + " [time]; nearest are " +
               roundedText(std::floor(ratio) * base) + " and " + roundedText(std::ceil(ratio) * base));
  }
  if (whole > kNoLimit)
    r.fail(key, r.seen(key, value), "at most " + std::to_string(kNoLimit) + " times " + base_key);
  return static_cast<int>(whole);
}

AnalysisParams readAnalysis(TableReader& root, const structure::BeamParams& beam,
                            const timehist::MotionParams& motion) {
  AnalysisParams a;
  TableReader r = root.optionalTable("analysis", "a table [analysis]");
  const Method methods[] = {Method::TimeHistory, Method::Hybrid};
  a.method = methods[r.choice("method", {methodName(methods[0]), methodName(methods[1])},
                              a.method == methods[0] ? 0 : 1)];
  const int dofs = 2 * (beam.elements + 1);
  a.th_modes = r.integer("th_modes", 2, dofs, "a mode count", a.th_modes);
  a.fd_modes = r.integer("fd_modes", 2, dofs, "a mode count", a.fd_modes);
  a.dt = r.real("dt", kPositiveTime, a.dt);
  if (a.dt > motion.duration)
    r.fail("dt", r.seen("dt", a.dt), "at most motion.duration = " + shortest(motion.duration) + " [time]");
  // The sample count duration/dt is an integer downstream: keep it representable.
  if (motion.duration / a.dt > kMaxSteps)
    r.fail("dt", r.seen("dt", a.dt),
           "at least motion.duration / 1e12 = " + roundedText(motion.duration / kMaxSteps) +
               " [time] (at most 1e12 steps)");
  a.output_dt = r.real("output_dt", kPositiveTime, a.output_dt);
  if (a.output_dt < a.dt)
    r.fail("output_dt", r.seen("output_dt", a.output_dt), "at least dt = " + shortest(a.dt) + " [time]");
  a.output_stride = wholeMultiple(r, "output_dt", a.output_dt, "dt", a.dt);
  // The synthesis step: the time history's by default, or a whole multiple of it.
  a.fd_dt = r.real("fd_dt", kPositiveTime, a.dt);
  if (a.fd_dt < a.dt)
    r.fail("fd_dt", r.seen("fd_dt", a.fd_dt), "at least dt = " + shortest(a.dt) + " [time]");
  a.fd_stride = wholeMultiple(r, "fd_dt", a.fd_dt, "dt", a.dt);
  if (a.output_stride % a.fd_stride != 0)
    r.fail("output_dt", r.seen("output_dt", a.output_dt),
           "a whole multiple of fd_dt = " + shortest(a.fd_dt) + " [time]");
  if (r.has("window")) a.window = r.integer("window", 16, kMaxWindow, "a window length in samples");
  const SynthChoice synths[] = {SynthChoice::Auto, SynthChoice::Fft, SynthChoice::Recurrence};
  a.synth = synths[r.choice("synth", {synthChoiceName(synths[0]), synthChoiceName(synths[1]),
                                      synthChoiceName(synths[2])}, 0)];
  const Integrator integrators[] = {Integrator::Rk4, Integrator::Dopri5};
  a.integrator = integrators[r.choice("integrator", {integratorName(integrators[0]), integratorName(integrators[1])},
                                      a.integrator == Integrator::Rk4 ? 0 : 1)];
  if (r.has("tolerance")) {
    a.tolerance = r.real("tolerance", {Sign::Positive, "-"}, a.tolerance);
    if (a.tolerance >= 1e-2 || a.tolerance < 1e-14)
      r.fail("tolerance", r.seen("tolerance", a.tolerance),
             "a relative tolerance 1e-14 <= tolerance < 1e-2 (tighter is below double precision)");
  }
  a.response_bound = r.real("response_bound", {Sign::Positive, "output units"}, a.response_bound);
  r.finish();
  return a;
}

std::vector<loads::CutParams> readCuts(TableReader& root, const structure::BeamParams& beam) {
  std::vector<loads::CutParams> cuts;
  TableReader group = root.optionalTable("cut", "a table of cuts, [cut.<name>]");
  forEachNamed(group, "a table [cut.<name>] with node or x, side and load",
               [&](const std::string& name, TableReader& r) {
                 loads::CutParams c;
                 c.name = name;
                 c.node = readNode(r, beam).node;
                 const loads::CutSide sides[] = {loads::CutSide::Fore, loads::CutSide::Aft};
                 const loads::CutLoad kinds[] = {loads::CutLoad::Shear, loads::CutLoad::Moment};
                 c.side = sides[r.choice("side", {"fore", "aft"})];
                 c.load = kinds[r.choice("load", {"shear", "moment"})];
                 // A cut must have structure on both sides.
                 if (c.side == loads::CutSide::Fore && c.node == 0)
                   r.fail("side", "\"fore\" at node 1", "\"aft\": there is no structure fore of node 1");
                 if (c.side == loads::CutSide::Aft && c.node == beam.elements)
                   r.fail("side", "\"aft\" at node " + std::to_string(c.node + 1),
                          "\"fore\": there is no structure aft of the last node");
                 cuts.push_back(c);
               });
  // By node, fore before aft, then name: the order of the cut channels.
  std::sort(cuts.begin(), cuts.end(), [](const auto& a, const auto& b) {
    return std::tie(a.node, a.side, a.name) < std::tie(b.node, b.side, b.name);
  });
  return cuts;
}

// Node lists: 1-based in the config, 0-based and ascending in the parameters.
std::vector<int> readNodes(TableReader& r, std::string_view key, int nodes) {
  std::vector<int> out = r.integers(key, 1, nodes, "a node number", {});
  for (int& n : out) --n;
  std::sort(out.begin(), out.end());
  return out;
}

// A list of enum values named by `name`, without repeats, returned in the order of
// `all` (the channel order) whatever order the config lists them in.
template <class Enum>
std::vector<Enum> readEnumList(TableReader& r, std::string_view key, const std::vector<Enum>& all,
                               const char* (*name)(Enum), const std::vector<Enum>& fallback) {
  std::vector<std::string_view> options;
  for (Enum e : all) options.push_back(name(e));
  std::vector<std::size_t> picked;
  for (Enum e : fallback) picked.push_back(std::find(all.begin(), all.end(), e) - all.begin());
  picked = r.choices(key, options, picked);
  std::sort(picked.begin(), picked.end());
  std::vector<Enum> out;
  for (std::size_t i : picked) out.push_back(all[i]);
  return out;
}

loads::OutputParams readOutput(TableReader& root, const structure::BeamParams& beam) {
  using loads::GearQuantity, loads::Recovery;
  loads::OutputParams o;
  TableReader r = root.optionalTable("output", "a table [output]");
  // Names come from the channel definitions so that they live in one place.
  o.gear_channels = readEnumList(
      r, "gear_channels",
      {GearQuantity::StrutForce, GearQuantity::TireForce, GearQuantity::Stroke, GearQuantity::StrokeRate},
      loads::gearQuantityName, o.gear_channels);
  o.recovery = readEnumList(r, "recovery", {Recovery::ModeDisplacement, Recovery::ForceSummation},
                            loads::recoveryName, o.recovery);
  o.displacement_nodes = readNodes(r, "displacement_nodes", beam.elements + 1);
  o.acceleration_nodes = readNodes(r, "acceleration_nodes", beam.elements + 1);
  r.finish();
  return o;
}

RunConfig validate(const toml::table& table, const Source& source) {
  TableReader root(table, "", source);
  RunConfig c;
  c.file = source.file;
  // Structure first: node ranges and mode counts depend on it.
  c.beam = readStructure(root);
  c.gears = readGears(root, c.beam);
  c.runway = readRunway(root, fs::path(source.file).parent_path(), source.file);
  c.motion = readMotion(root);
  c.analysis = readAnalysis(root, c.beam, c.motion);
  c.cuts = readCuts(root, c.beam);
  c.output = readOutput(root, c.beam);
  root.finish();
  return c;
}

std::string readFile(const std::string& path) {
  // An ifstream opens a directory without complaint on POSIX: refuse it first.
  std::error_code ec;
  const std::string expected = "; expected a readable TOML config file";
  if (fs::is_directory(path, ec)) throw ConfigError(path, "", "cannot read: it is a directory" + expected);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path, "", std::string("cannot read: ") + std::strerror(errno) + expected);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError(path, "", std::string("cannot read: ") + std::strerror(errno) + expected);
  return text.str();
}

}  // namespace

const char* methodName(Method m) { return m == Method::Hybrid ? "hybrid" : "time-history"; }

const char* integratorName(Integrator i) { return i == Integrator::Rk4 ? "rk4" : "dopri5"; }

const char* synthChoiceName(SynthChoice s) {
  switch (s) {
    case SynthChoice::Fft: return "fft";
    case SynthChoice::Recurrence: return "recurrence";
    case SynthChoice::Auto: break;
  }
  return "auto";
}

RunConfig parseConfig(const std::string& toml_text, const std::string& name,
                      const std::vector<std::string>& overrides) {
  const auto syntaxError = [&](const toml::parse_error& e) {
    const auto& at = e.source().begin;
    return ConfigError(name, "line " + std::to_string(at.line) + ", column " + std::to_string(at.column),
                       printable(e.description()));  // toml++ quotes what it saw raw: "saw 'f\n'"
  };
  // Code points toml++ 3.3 cannot classify safely never reach it (see toml_guard.hpp).
  if (const auto bad = findUnsafeCodePoint(toml_text)) {
    // A syntax error before it is the one to report: parse the text with that code point
    // replaced by a control character, which is an error wherever it stands, so that the
    // parser stops there at the latest.
    std::string stopped = toml_text.substr(0, bad->offset) + '\x01';
    try {
      (void)toml::parse(stopped, std::string_view(name));
    } catch (const toml::parse_error& e) {
      const auto& at = e.source().begin;
      if (at.line < static_cast<unsigned>(bad->line) ||
          (at.line == static_cast<unsigned>(bad->line) && at.column < static_cast<unsigned>(bad->column)))
        throw syntaxError(e);
    }
    char cp[16];
    std::snprintf(cp, sizeof cp, "U+%04X", static_cast<unsigned>(bad->code_point));
    const std::string where = bad->in_string ? " after a backslash in a multi-line string"
                                             : " outside a string or comment";
    const std::string expected = bad->in_string
                                     ? "an ASCII character there (or a \\uXXXX escape)"
                                     : "ASCII keys and values (other characters go in quoted strings)";
    throw ConfigError(name, "line " + std::to_string(bad->line) + ", column " + std::to_string(bad->column),
                      std::string("character ") + cp + where + "; expected " + expected);
  }
  toml::table root;
  try {
    root = toml::parse(toml_text, std::string_view(name));
  } catch (const toml::parse_error& e) {
    throw syntaxError(e);
  }
  Source source{name, {}};
  applyOverrides(root, overrides, source);
  return validate(root, source);
}

RunConfig loadConfig(const std::string& path, const std::vector<std::string>& overrides) {
  return parseConfig(readFile(path), path, overrides);
}

}  // namespace taxidyn::config
