#include "taxidyn/config/config.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <tuple>
#include <unordered_map>
#include <unordered_set>

#include "csv_rows.hpp"
#include "overrides.hpp"
#include "table_reader.hpp"
#include "toml_guard.hpp"
#include "units.hpp"
#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/import/calculix.hpp"
#include "taxidyn/import/fe_importer.hpp"
#include "taxidyn/import/modal_file.hpp"
#include "taxidyn/import/nastran.hpp"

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

// Node names → indices, built once per model (references are looked up by name).
class NodeIndex {
 public:
  explicit NodeIndex(const structure::StickParams& s) {
    for (size_t i = 0; i < s.nodes.size(); ++i) index_.emplace(s.nodes[i].name, static_cast<int>(i));
  }
  int find(const std::string& name) const {
    const auto it = index_.find(name);
    return it == index_.end() ? -1 : it->second;
  }

 private:
  std::unordered_map<std::string, int> index_;
};

// What references to nodes and elements resolve against.
struct Structure {
  StructureType type;
  const structure::BeamParams& beam;
  const structure::StickParams& stick;
  NodeIndex index{stick};
};

// The nodes nearest (x, y), for a hint.
std::string nearestNodeText(const structure::StickParams& s, double x, double y) {
  int best = 0;
  for (size_t i = 1; i < s.nodes.size(); ++i) {
    if (std::hypot(s.nodes[i].x - x, s.nodes[i].y - y) < std::hypot(s.nodes[best].x - x, s.nodes[best].y - y))
      best = static_cast<int>(i);
  }
  const auto& n = s.nodes[best];
  return "the nearest is " + n.name + " at (" + shortest(n.x) + ", " + shortest(n.y) + ")";
}

// A node of a stick model by `key` (its name, or its 1-based number) or by x and y
// (which must fall on a node within 1e-9 of the model's size).
NodeRef readStickNode(TableReader& r, const structure::StickParams& s, const NodeIndex& index,
                      const std::string& key = "node") {
  const int n = static_cast<int>(s.nodes.size());
  const bool by_node = r.has(key);
  const bool by_x = key == "node" && (r.has("x") || r.has("y"));
  if (by_node && by_x) r.fail("", "both node and x/y", "exactly one of node or x (with y)");
  if (by_x) {
    const double x = r.real("x", kPosition, 0.0), y = r.real("y", kPosition, 0.0);
    double size = 0;
    for (const auto& a : s.nodes) size = std::max({size, std::abs(a.x), std::abs(a.y)});
    for (int i = 0; i < n; ++i) {
      if (std::hypot(s.nodes[i].x - x, s.nodes[i].y - y) <= 1e-9 * size) return {i, "x"};
    }
    r.fail("x", "(" + shortest(x) + ", " + shortest(y) + ")", "the position of a node; " + nearestNodeText(s, x, y));
  }
  if (!by_node) r.missing(key, "a node name (or its number 1.." + std::to_string(n) + ", or x and y)");
  if (r.isText(key)) {
    const std::string name = r.text(key);
    const int i = index.find(name);
    if (i < 0) r.fail(key, "\"" + printable(name) + "\"", "the name of a node in structure.nodes");
    return {i, key};
  }
  return {r.integer(key, 1, n, "a node number") - 1, key};
}

NodeRef readNode(TableReader& r, const Structure& st) {
  if (st.type >= StructureType::Modal && r.has("grid")) {
    // An imported model's grid by its id (a number or, in a saved model, a name).
    const std::string id = r.isText("grid") ? r.text("grid")
                                             : std::to_string(r.integer("grid", std::numeric_limits<int>::min(),
                                                                        std::numeric_limits<int>::max(), "a grid id"));
    const int i = st.index.find(id);
    if (i < 0) r.fail("grid", "\"" + printable(id) + "\"", "a grid of the model (" + nearestNodeText(st.stick, 0, 0) + " to the origin)");
    return {i, "grid"};
  }
  if (st.type != StructureType::Beam) return readStickNode(r, st.stick, st.index);
  const structure::BeamParams& beam = st.beam;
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

structure::BeamParams readBeam(TableReader& r, double gravity) {
  structure::BeamParams b;
  b.gravity = gravity;
  b.elements = r.integer("elements", 1, 5000, "a number of beam elements");
  b.length = r.real("length", kPositiveLength);
  b.weight = r.real("weight", {Sign::Positive, "force"});
  b.ei = r.real("ei", {Sign::Positive, "force*length^2"});
  return b;
}

// An entry's name: an identifier, unique among its kind.
std::string readName(TableReader& r, std::unordered_set<std::string>& taken, const char* kind) {
  const std::string name = r.text("name");
  if (!isIdentifier(name)) r.fail("name", "\"" + printable(name) + "\"", kNameRule);
  if (!taken.insert(name).second)
    r.fail("name", "\"" + name + "\" again", std::string("a name no other ") + kind + " has");
  return name;
}

// The entries of a stick table: inline (an array of tables at `key`) or from the CSV
// file at `key`_file, relative to the config.
std::vector<TableReader> stickRows(TableReader& r, const std::string& key, const fs::path& dir,
                                   const std::vector<std::string_view>& text_columns, bool required) {
  const std::string file_key = key + "_file";
  const bool inline_rows = r.has(key), from_file = r.has(file_key);
  if (inline_rows && from_file) r.fail(key, "both " + key + " and " + file_key, "one of them");
  if (from_file) {
    const std::string file = r.text(file_key);
    if (file.empty() || printable(file) != file) r.fail(file_key, r.seen(file_key, 0), "the path of a CSV file");
    const fs::path p(file);
    return readCsvRows((p.is_absolute() ? p : dir / p).string(), text_columns);
  }
  if (!inline_rows) {
    if (required) r.missing(key, "an array of tables [[" + joinKey(r.path(), key) + "]] (or " + file_key + ", a CSV file)");
    return {};
  }
  return r.tables(key, "a table of a " + key.substr(0, key.size() - 1));
}

struct Section {
  double ei = -1, weight_per_length = -1, gj = 0, polar_inertia = 0;
};

constexpr Quantity kStiffness{Sign::Positive, "force*length^2"};
constexpr Quantity kStiffnessAtLeast0{Sign::NonNegative, "force*length^2"};
constexpr Quantity kWeightPerLength{Sign::NonNegative, "force/length"};
constexpr Quantity kPolarInertia{Sign::NonNegative, "mass*length"};
constexpr Quantity kRotaryInertia{Sign::NonNegative, "mass*length^2"};

Section readSection(TableReader& r, const Section& base) {
  Section s = base;
  if (base.ei < 0) {
    s.ei = r.real("ei", kStiffness);
    s.weight_per_length = r.real("weight_per_length", kWeightPerLength);
  } else {
    s.ei = r.real("ei", kStiffness, base.ei);
    s.weight_per_length = r.real("weight_per_length", kWeightPerLength, base.weight_per_length);
  }
  s.gj = r.real("gj", kStiffnessAtLeast0, base.gj);
  s.polar_inertia = r.real("polar_inertia", kPolarInertia, base.polar_inertia);
  return s;
}

structure::StickParams readStick(TableReader& r, double gravity, const fs::path& dir) {
  structure::StickParams s;
  s.gravity = gravity;
  s.symmetric = r.boolean("symmetric", false);
  std::unordered_set<std::string> names;
  for (TableReader& row : stickRows(r, "nodes", dir, {"name"}, true)) {
    structure::StickNode nd;
    nd.name = readName(row, names, "node");
    nd.x = row.real("x", kPosition);
    nd.y = row.real("y", kPosition, 0.0);
    if (s.symmetric && nd.y < 0)
      row.fail("y", row.seen("y", nd.y), "y >= 0 in a symmetric half-model (structure.symmetric = true)");
    row.finish();
    s.nodes.push_back(nd);
  }
  if (s.nodes.size() < 2) r.fail("nodes", std::to_string(s.nodes.size()) + " nodes", "at least 2 nodes");
  const NodeIndex index(s);
  // Named sections that elements may share (piecewise-constant spans).
  std::map<std::string, Section> sections;
  TableReader group = r.optionalTable("sections", "a table of sections, [structure.sections.<name>]");
  forEachNamed(group, "a table [structure.sections.<name>] with ei, weight_per_length, gj, polar_inertia",
               [&](const std::string& name, TableReader& t) { sections[name] = readSection(t, Section{}); });
  names.clear();
  for (TableReader& row : stickRows(r, "elements", dir, {"name", "from", "to", "section"}, true)) {
    structure::StickElement el;
    el.name = readName(row, names, "element");
    el.a = readStickNode(row, s, index, "from").node;
    el.b = readStickNode(row, s, index, "to").node;
    if (el.a == el.b) row.fail("to", "\"" + s.nodes[el.b].name + "\" (also from)", "a node other than from");
    Section base;
    if (row.has("section")) {
      const std::string sec = row.text("section");
      auto it = sections.find(sec);
      if (it == sections.end()) row.fail("section", "\"" + printable(sec) + "\"", "the name of a [structure.sections.<name>] table");
      base = it->second;
    }
    const Section sec = readSection(row, base);
    el.ei = sec.ei;
    el.mass_per_length = sec.weight_per_length / gravity;
    el.gj = sec.gj;
    el.polar_inertia = sec.polar_inertia;
    row.finish();
    s.elements.push_back(el);
  }
  if (s.elements.empty()) r.fail("elements", "no elements", "at least one element");
  names.clear();
  for (TableReader& row : stickRows(r, "masses", dir, {"name", "node"}, false)) {
    structure::LumpedMass m;
    m.name = readName(row, names, "mass");
    m.node = readStickNode(row, s, index, "node").node;
    m.mass = row.real("weight", {Sign::Positive, "force"}) / gravity;
    m.dx = row.real("dx", kPosition, 0.0);
    m.dy = row.real("dy", kPosition, 0.0);
    m.jy = row.real("jy", kRotaryInertia, 0.0);
    m.jx = row.real("jx", kRotaryInertia, 0.0);
    if (s.symmetric && s.nodes[m.node].y == 0 && m.dy != 0)
      row.fail("dy", row.seen("dy", m.dy), "dy = 0 on the plane of symmetry of a half-model");
    row.finish();
    s.masses.push_back(m);
  }
  return s;
}

// A file key of [structure]: a path, relative to the config's folder.
std::string readPath(TableReader& r, const char* key, const fs::path& dir, bool required) {
  if (!r.has(key)) {
    if (required) r.missing(key, "the path of a file");
    return "";
  }
  const std::string file = r.text(key);
  if (file.empty() || printable(file) != file) r.fail(key, r.seen(key, 0), "the path of a file");
  const fs::path p(file);
  return (p.is_absolute() ? p : dir / p).string();
}

// [structure] of an imported type: its files and options; its grids become the
// nodes that gears, cuts and points refer to.
void readImported(TableReader& r, RunConfig& c, const fs::path& dir) {
  ImportParams& ip = c.imported;
  using Reader = std::function<void(structure::fe::ImportSink&)>;
  Reader read;
  switch (c.structure_type) {
    case StructureType::Modal:
      ip.file = readPath(r, "file", dir, true);
      break;
    case StructureType::Calculix:
      ip.file = readPath(r, "frd", dir, true);
      ip.dat = readPath(r, "dat", dir, false);
      ip.inp = readPath(r, "inp", dir, false);
      read = [files = import::CalculixFiles{ip.file, ip.dat, ip.inp}](structure::fe::ImportSink& s) { import::readCalculix(files, s); };
      break;
    default:
      ip.file = readPath(r, "punch", dir, true);
      ip.bulk = readPath(r, "bulk", dir, true);
      read = [files = import::NastranFiles{ip.file, ip.bulk}](structure::fe::ImportSink& s) { import::readNastran(files, s); };
      break;
  }
  if (c.structure_type != StructureType::Modal) {
    ip.modes = r.has("modes") ? r.integer("modes", 1, 1 << 20, "a count of flexible modes to keep") : 0;
    ip.rigid_below = r.real("rigid_below", {Sign::Positive, "Hz"}, ip.rigid_below);
    if (r.has("masses_file")) {
      ip.use_mass_table = true;
      const std::string file = readPath(r, "masses_file", dir, true);
      for (TableReader& row : readCsvRows(file, {})) {
        structure::fe::PointMass m;
        m.grid = row.integer("grid", 0, std::numeric_limits<int>::max(), "a grid id");
        m.mass = row.real("mass", {Sign::NonNegative, "mass"});
        m.dx = row.real("dx", kPosition, 0.0);
        m.dy = row.real("dy", kPosition, 0.0);
        m.iyy = row.real("jy", kRotaryInertia, 0.0);
        m.ixx = row.real("jx", kRotaryInertia, 0.0);
        row.finish();
        ip.mass_table.push_back(m);
      }
    }
  }
  // The grids, for references by name (the grid id) or position.
  if (c.structure_type == StructureType::Modal) {
    const import::ModalFile f = import::readModalHeader(ip.file);
    for (const auto& g : f.grids.grids) c.stick.nodes.push_back({g.name, g.x, g.y});
    c.stick.symmetric = f.grids.symmetric;
  } else {
    for (const auto& g : import::readMesh(read).grids) c.stick.nodes.push_back({std::to_string(g.id), g.x, g.y});
  }
}

// [structure]: its type and the stick model it is (a beam's included), or the files
// of an imported one.
void readStructure(TableReader& root, RunConfig& c, const fs::path& dir) {
  const double gravity = root.real("gravity", {Sign::Positive, "length/time^2"});
  TableReader r = root.table("structure", "a table [structure]");
  const StructureType types[] = {StructureType::Beam, StructureType::Stick, StructureType::Modal,
                                 StructureType::Calculix, StructureType::Nastran};
  c.structure_type = types[r.choice("type", {"beam", "stick", "modal", "calculix", "nastran"}, 0)];
  if (c.structure_type == StructureType::Beam) {
    c.beam = readBeam(r, gravity);
  } else if (c.structure_type == StructureType::Stick) {
    c.stick = readStick(r, gravity, dir);
  } else {
    readImported(r, c, dir);
  }
  // A saved model has its damping per mode (edit the file to change it).
  const double damping = c.structure_type == StructureType::Modal
                             ? c.beam.damping
                             : r.real("damping", {Sign::NonNegative, ""}, c.beam.damping);
  if (damping >= 1) r.fail("damping", r.seen("damping", damping), "a damping ratio 0 <= zeta < 1");
  r.finish();
  c.beam.damping = damping;
  c.beam.gravity = gravity;
  if (c.structure_type == StructureType::Beam) c.stick = structure::beamStick(c.beam);
  c.stick.damping = damping;
  c.stick.gravity = gravity;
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

std::vector<gear::GearParams> readGears(TableReader& root, const Structure& st) {
  TableReader group = root.table("gear", "a table of gears, [gear.<name>]");
  if (group.keys().empty()) root.fail("gear", "an empty table", "at least one [gear.<name>] table");
  std::vector<gear::GearParams> gears;
  std::map<int, std::string> owner;  // node → gear attached there
  forEachNamed(group, "a table [gear.<name>] of gear parameters",
               [&](const std::string& name, TableReader& r) {
                 const NodeRef at = readNode(r, st);
                 if (auto it = owner.find(at.node); it != owner.end())
                   r.fail(at.key, r.seen(at.key, 0),
                          "a node free of other gears (gear." + it->second + " is at node " +
                              st.stick.nodes[at.node].name + ")");
                 owner[at.node] = name;
                 gears.push_back(readGear(r, name, at.node));
                 gears.back().x = st.stick.nodes[at.node].x;
                 gears.back().y = st.stick.nodes[at.node].y;
               });
  // Fore to aft, then left to right: the order of the gear channels.
  std::sort(gears.begin(), gears.end(),
            [](const auto& a, const auto& b) { return std::tie(a.x, a.y, a.name) < std::tie(b.x, b.y, b.name); });
  return gears;
}

runway::TabulatedParams readTable(TableReader& r, const fs::path& dir, const std::string& config, const Units& units) {
  const std::string file = r.text("file");
  if (file.empty()) r.fail("file", "\"\"", "the path of a CSV file");
  if (printable(file) != file) r.fail("file", r.seen("file", 0), "a path without control characters");
  // Relative paths are relative to the config, so a config and its data move together.
  const fs::path p(file);
  runway::TabulatedParams t;
  t.file = (p.is_absolute() ? p : dir / p).string();
  // How the file is laid out (docs/runway-measured.md).
  runway::ProfileLayout& lay = t.layout;
  lay.format = r.choice("format", {"csv", "columns"}, 0) == 0 ? runway::ProfileFormat::Csv : runway::ProfileFormat::Columns;
  if (r.has("header_lines")) lay.header_lines = r.integer("header_lines", 0, 1 << 30, "a count of lines to skip");
  if (r.has("distance_column")) lay.distance_column = r.integer("distance_column", 1, 64, "a column number");
  if (r.has("elevation_column")) lay.elevation_column = r.integer("elevation_column", 1, 64, "a column number");
  if (lay.distance_column == 0 && lay.elevation_column == 1)
    r.fail("elevation_column", "1, the default distance column", "another column than the distances' (set distance_column too)");
  if (lay.distance_column > 0 && lay.distance_column == (lay.elevation_column > 0 ? lay.elevation_column : 2))
    r.fail("distance_column", std::to_string(lay.distance_column) + ", the elevation column too",
           "another column than the elevations'");
  t.distance_factor = lengthFactor(r, "distance_unit", units, "the profile's distances");
  t.height_factor = lengthFactor(r, "height_unit", units, "the profile's elevations");
  t.scale = r.real("scale", {Sign::Any, ""}, 1.0);
  t.offset = r.real("offset", kPosition, 0.0);
  if (r.has("highpass")) t.highpass = r.real("highpass", kPositiveLength);
  t.smooth = r.boolean("smooth", false);
  if (r.has("kinks")) {
    if (!t.smooth)
      r.fail("kinks", "kinks without smooth = true",
             "smooth = true with them (without it every point of the table is a kink already)");
    t.kinks = r.reals("kinks", kPosition);
    for (std::size_t i = 1; i < t.kinks.size(); ++i) {
      if (!(t.kinks[i] > t.kinks[i - 1]))
        r.failItem("kinks", i, shortest(t.kinks[i]) + " after " + shortest(t.kinks[i - 1]),
                   "strictly increasing distances of table points");
    }
  }
  try {
    // One pass over the file, in constant memory: the run streams it again.
    runway::scanProfile(t, r.path().substr(r.path().find('.') + 1));
  } catch (const ConfigError& e) {
    // The profile's file and line, and which key of which config asked for it.
    throw ConfigError(e.file(), e.key(), e.detail() + " (" + joinKey(r.path(), "file") + " in " + config + ")");
  }
  return t;
}

// [runway.<name>] of type "iso8608". The standard's quantities are SI (G_d(n0) in m³,
// spatial frequencies in cycles/m) and stay so in the params; positions are the config's.
runway::Iso8608Params readIso8608(TableReader& r, const Units& units) {
  runway::Iso8608Params p;
  p.metre = metresFactor(r, "type", units,
                         "an ISO 8608 profile (G_d(n0) in m^3, spatial frequencies in cycles/m)");
  // The class letter stands for its geometric mean, 16·4^k × 10⁻⁶ m³ (A: k = 0 … H: k = 7).
  static const std::vector<std::string_view> kClasses = {"A", "B", "C", "D", "E", "F", "G", "H"};
  const bool by_class = r.has("class"), by_level = r.has("level");
  if (by_class && by_level)
    r.fail("level", r.seen("level", 0), "either class or level, not both (a class stands for its level)");
  if (by_class) {
    p.level = 16e-6 * std::pow(4.0, static_cast<double>(r.choice("class", kClasses)));
  } else if (by_level) {
    p.level = r.real("level", {Sign::Positive, "m^3"});
  } else {
    r.missing("class", "an ISO 8608 class \"A\"..\"H\", or level = G_d(n0) [m^3]");
  }
  p.waviness = r.real("waviness", {Sign::Positive, ""}, p.waviness);
  p.seed = static_cast<std::uint64_t>(r.integer("seed", 0, kNoLimit, "a seed"));
  p.start = r.real("start", kPosition, 0.0);
  p.length = r.real("length", kPositiveLength);
  if (r.has("taper")) p.taper = r.real("taper", kLengthAtLeast0);
  p.n_min = r.real("n_min", {Sign::Positive, "cycles/m"}, p.n_min);
  p.n_max = r.real("n_max", {Sign::Positive, "cycles/m"}, p.n_max);
  if (!(p.n_max > p.n_min))
    r.fail("n_max", r.seen("n_max", p.n_max), "more than n_min = " + shortest(p.n_min) + " [cycles/m]");
  p.components = r.integer("components", 1, 1 << 16, "a count of harmonics", p.components);
  return p;
}

runway::FeatureParams readFeature(TableReader& r, const fs::path& dir, const std::string& config,
                                  const Units& units) {
  enum Type { kAm2, kRamp, kStep, kCosine, kTable, kIso8608 };
  switch (r.choice("type", {"am2", "ramp", "step", "cosine", "table", "iso8608"})) {
    case kAm2: {
      runway::Am2MatParams p;
      p.start = r.real("start", kPosition);
      p.length = r.real("length", kPositiveLength);
      p.ramp = r.real("ramp", kPositiveLength);  // at most half the length: the mat's own check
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
    case kIso8608:
      return readIso8608(r, units);
    default:
      return readTable(r, dir, config, units);
  }
}

std::vector<runway::NamedFeature> readRunway(TableReader& root, const fs::path& dir, const std::string& file,
                                             bool symmetric, const Units& units) {
  std::vector<runway::NamedFeature> features;
  TableReader group = root.optionalTable("runway", "a table of runway features, [runway.<name>]");
  forEachNamed(group, "a table [runway.<name>] of a runway feature",
               [&](const std::string& name, TableReader& r) {
                 features.push_back({name, readFeature(r, dir, file, units)});
                 // The tracks that see it: a lateral band [y_min, y_max], all tracks by default.
                 runway::NamedFeature& f = features.back();
                 f.y_min = r.has("y_min") ? r.real("y_min", kPosition) : f.y_min;
                 f.y_max = r.has("y_max") ? r.real("y_max", kPosition) : f.y_max;
                 if (f.y_max < f.y_min)
                   r.fail("y_max", r.seen("y_max", f.y_max), "at least y_min = " + shortest(f.y_min) + " [length]");
                 if (symmetric && f.y_min != -f.y_max)
                   r.fail(r.has("y_min") ? "y_min" : "y_max", "a band [" + shortest(f.y_min) + ", " + shortest(f.y_max) + "]",
                          "a band symmetric about y = 0 in a half-model (structure.symmetric = true sees only "
                          "symmetric input; use the full model for a band under one side)");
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

timehist::MotionParams readMotion(TableReader& root, const Units& units) {
  TableReader r = root.table("motion", "a table [motion]");
  timehist::MotionParams m;
  // Speeds (and accelerations, per second) in knots or another unit, if asked for.
  const double v_unit = speedFactor(r, "speed_unit", units, "speeds");
  const bool scheduled = r.has("schedule_time") || r.has("schedule_speed");
  if (scheduled) {
    // A speed schedule: V at times, linear between them.
    if (r.has("speed")) r.fail("speed", "both speed and a schedule", "one of them (the schedule gives V(0))");
    if (r.has("acceleration")) r.fail("acceleration", "both acceleration and a schedule", "one of them");
    m.schedule_time = r.reals("schedule_time", {Sign::NonNegative, "time"});
    m.schedule_speed = r.reals("schedule_speed", {Sign::NonNegative, "length/time"});
    if (m.schedule_time.size() < 2) r.fail("schedule_time", std::to_string(m.schedule_time.size()) + " times", "at least 2, from 0");
    if (m.schedule_speed.size() != m.schedule_time.size())
      r.fail("schedule_speed", std::to_string(m.schedule_speed.size()) + " speeds",
             std::to_string(m.schedule_time.size()) + ", one per schedule_time");
    if (m.schedule_time[0] != 0.0) r.failItem("schedule_time", 0, shortest(m.schedule_time[0]), "0 (the schedule starts at t = 0)");
    for (size_t i = 1; i < m.schedule_time.size(); ++i) {
      if (!(m.schedule_time[i] > m.schedule_time[i - 1]))
        r.failItem("schedule_time", i, shortest(m.schedule_time[i]),
               "a time after schedule_time[" + std::to_string(i - 1) + "] = " + shortest(m.schedule_time[i - 1]));
    }
    if (!(m.schedule_speed[0] > 0) && !(m.schedule_speed[1] > 0))
      r.fail("schedule_speed", "a start at rest that stays at rest", "a schedule that moves from t = 0");
    for (double& v : m.schedule_speed) v *= v_unit;
    m.speed = m.schedule_speed[0];
  } else {
    m.speed = r.real("speed", {Sign::Positive, "length/time"}) * v_unit;
    // A takeoff roll (> 0) or a rollout (< 0: the speed falls to 0 and holds there).
    m.acceleration = r.real("acceleration", {Sign::Any, "length/time^2"}, m.acceleration) * v_unit;
  }
  m.duration = r.real("duration", kPositiveTime);
  if (scheduled && m.schedule_time.back() < m.duration)
    r.fail("schedule_time", "a last time of " + shortest(m.schedule_time.back()),
           "a schedule that covers the run's duration = " + shortest(m.duration) + " [time]");
  m.start = r.real("start", kPosition, m.start);
  r.finish();
  return m;
}

// [lift] (optional): ½ρV²S·C_L or a table of L against V, shared over nodes by
// [[lift.share]] tables (a node and its fraction of the whole lift).
timehist::LiftParams readLift(TableReader& root, const Structure& st, const Units& units) {
  timehist::LiftParams l;
  if (!root.has("lift")) return l;
  TableReader r = root.table("lift", "a table [lift]");
  const bool formula = r.has("density") || r.has("area") || r.has("cl");
  const bool table = r.has("speeds") || r.has("forces");
  if (formula == table)
    r.fail("", formula ? "both the formula and a table" : "neither the formula nor a table",
           "density, area and cl (L = 0.5*density*V^2*area*cl), or speeds and forces (a table of L against V)");
  if (formula) {
    l.density = r.real("density", {Sign::Positive, "mass/length^3"});
    l.area = r.real("area", {Sign::Positive, "length^2"});
    l.cl = r.real("cl", {Sign::Any, ""});
  } else {
    const double v_unit = speedFactor(r, "speed_unit", units, "the lift table's speeds");
    l.speeds = r.reals("speeds", {Sign::NonNegative, "length/time"});
    l.forces = r.reals("forces", {Sign::Any, "force"});
    if (l.speeds.size() < 2) r.fail("speeds", std::to_string(l.speeds.size()) + " speeds", "at least 2");
    if (l.forces.size() != l.speeds.size())
      r.fail("forces", std::to_string(l.forces.size()) + " forces", std::to_string(l.speeds.size()) + ", one per speed");
    for (size_t i = 1; i < l.speeds.size(); ++i) {
      if (!(l.speeds[i] > l.speeds[i - 1]))
        r.failItem("speeds", i, shortest(l.speeds[i]),
                   "a speed above speeds[" + std::to_string(i - 1) + "] = " + shortest(l.speeds[i - 1]));
    }
    for (double& v : l.speeds) v *= v_unit;
  }
  std::vector<TableReader> shares = r.tables("share", "a table [[lift.share]] with a node and its fraction");
  if (shares.empty()) r.missing("share", "[[lift.share]] tables: the nodes the lift acts at and their fractions");
  double sum = 0;
  for (size_t i = 0; i < shares.size(); ++i) {
    TableReader& sh = shares[i];
    const NodeRef at = readNode(sh, st);
    for (size_t k = 0; k < l.nodes.size(); ++k) {
      if (l.nodes[k] == at.node)
        sh.fail(at.key, sh.seen(at.key, 0), "a node not shared already (lift.share[" + std::to_string(k) + "] has it)");
    }
    l.nodes.push_back(at.node);
    l.fractions.push_back(sh.real("fraction", {Sign::Positive, ""}));
    sum += l.fractions.back();
    sh.finish();
  }
  if (std::abs(sum - 1.0) > 1e-9)
    r.fail("share", "fractions summing to " + shortest(sum), "fractions of the whole lift that sum to 1");
  r.finish();
  return l;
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

AnalysisParams readAnalysis(TableReader& root, int dofs, const timehist::MotionParams& motion) {
  AnalysisParams a;
  TableReader r = root.optionalTable("analysis", "a table [analysis]");
  const Method methods[] = {Method::TimeHistory, Method::Hybrid, Method::Iterative};
  a.method = methods[r.choice("method", {methodName(methods[0]), methodName(methods[1]), methodName(methods[2])}, 1)];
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
  const SynthChoice synths[] = {SynthChoice::Auto, SynthChoice::Fft, SynthChoice::Recurrence, SynthChoice::Split};
  a.synth = synths[r.choice("synth", {synthChoiceName(synths[0]), synthChoiceName(synths[1]),
                                      synthChoiceName(synths[2]), synthChoiceName(synths[3])}, 0)];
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
  // Events that end the run instead of only being reported; in EventKind order, as the enum lists.
  using timehist::EventKind;
  const EventKind stops[] = {EventKind::StrutBottoming, EventKind::TopOut, EventKind::TireLiftoff,
                             EventKind::TireTouchdown, EventKind::OffProfile};
  std::vector<std::string_view> stop_names;
  for (EventKind k : stops) stop_names.push_back(timehist::eventKindName(k));
  std::vector<std::size_t> picked = r.choices("stop_on", stop_names, {});
  std::sort(picked.begin(), picked.end());
  for (std::size_t i : picked) a.stop_on.push_back(stops[i]);
  const bool iterative = a.method == Method::Iterative;
  for (const char* key : {"iteration_tolerance", "max_iterations", "nonconvergence", "iteration_window", "anderson_depth",
                          "cheap_passes", "first_pass_tolerance", "causal_first_pass"}) {
    if (!iterative && r.has(key))
      r.fail(key, r.seen(key, 0.0), "only with method = \"iterative\"");
  }
  if (iterative) {
    a.iteration_tolerance = r.real("iteration_tolerance", {Sign::Positive, "-"}, a.iteration_tolerance);
    if (a.iteration_tolerance >= 1e-1 || a.iteration_tolerance < 1e-13)
      r.fail("iteration_tolerance", r.seen("iteration_tolerance", a.iteration_tolerance),
             "a relative tolerance 1e-13 <= iteration_tolerance < 0.1 (of the static strut force)");
    a.max_iterations = r.integer("max_iterations", 1, 1000, "an iteration count", a.max_iterations);
    a.stop_unconverged = r.choice("nonconvergence", {"stop", "warn"}, 0) == 0;
    a.iteration_window =
        r.integer("iteration_window", 16, kMaxWindow, "a window length in samples", a.iteration_window);
    a.anderson_depth = r.integer("anderson_depth", 0, 50, "a count of past passes (0: none)", a.anderson_depth);
    a.cheap_passes = r.boolean("cheap_passes", a.cheap_passes);
    a.causal_first_pass = r.boolean("causal_first_pass", a.causal_first_pass);
    // Left 0 (100 × the tolerance in use, run::Simulation) unless given; at least the
    // tolerance in use (checked there, where it is known).
    a.first_pass_tolerance = r.real("first_pass_tolerance", {Sign::Positive, "-"}, 0.0);
    if (r.has("first_pass_tolerance") && !(a.first_pass_tolerance < 1e-2))
      r.fail("first_pass_tolerance", r.seen("first_pass_tolerance", a.first_pass_tolerance),
             "a relative tolerance below 1e-2 (and at least analysis.tolerance)");
    if (a.fd_stride != 1)
      r.fail("fd_dt", r.seen("fd_dt", a.fd_dt),
             "fd_dt = dt with method = \"iterative\" (the time history sees the synthesis at every step)");
  }
  if (r.has("decoupling_estimate") && a.method != Method::Hybrid)
    r.fail("decoupling_estimate", r.seen("decoupling_estimate", 0.0), "only with method = \"hybrid\"");
  a.decoupling_estimate = r.boolean("decoupling_estimate", a.decoupling_estimate) && a.method == Method::Hybrid;
  if (r.has("quasi_static_above") && a.method == Method::TimeHistory)
    r.fail("quasi_static_above", r.seen("quasi_static_above", 0.0),
           "only with method = \"iterative\" or \"hybrid\" (the higher modes' coupling)");
  // Left 0 (the Nyquist frequency, run::Simulation) unless given. Below the sample grid's
  // Nyquist frequency a mode's response to the held forces is not its static one: it
  // would be wrong, and (its rate answering at once to the forces' slope) could keep the
  // passes from converging.
  a.quasi_static_above = r.real("quasi_static_above", {Sign::Positive, "1/time"}, 0.0);
  if (a.quasi_static_above != 0 && a.quasi_static_above < 0.5 / a.dt * (1.0 - 1e-12))
    r.fail("quasi_static_above", r.seen("quasi_static_above", a.quasi_static_above),
           "at least the Nyquist frequency 1/(2·dt) = " + shortest(0.5 / a.dt) + " [1/time]");
  r.finish();
  return a;
}

// Sort key of a cut: a beam's by node, fore before aft, then name; others by name.
struct CutEntry {
  structure::CutParams cut;
  int node = 0, side = 0;
};

std::vector<structure::CutParams> readCuts(TableReader& root, const Structure& st) {
  std::vector<CutEntry> cuts;
  const structure::StickParams& s = st.stick;
  TableReader group = root.optionalTable("cut", "a table of cuts, [cut.<name>]");
  forEachNamed(group, "a table [cut.<name>]: element, node, free_body and load (or, on a beam, node or x, side and load)",
               [&](const std::string& name, TableReader& r) {
                 CutEntry c;
                 c.cut.name = name;
                 const structure::CutLoad loads[] = {structure::CutLoad::Shear, structure::CutLoad::Moment,
                                                     structure::CutLoad::Torsion};
                 if (st.type >= StructureType::Modal) {
                   // A model known at grids: the cut at a grid, across an axis, its free body
                   // the grids beyond or behind it (or those listed).
                   c.cut.node = readNode(r, st).node;
                   const bool along_y = r.choice("axis", {"x", "y"}) == 1;
                   c.cut.axis_x = along_y ? 0.0 : 1.0;
                   c.cut.axis_y = along_y ? 1.0 : 0.0;
                   c.cut.beyond = r.choice("free_body", {"beyond", "behind"}) == 0;
                   c.cut.load = loads[r.choice("load", {"shear", "moment", "torsion"})];
                   if (r.has("grids")) {
                     bool numeric = true;
                     for (const auto& n : s.nodes) numeric = numeric && !n.name.empty() &&
                                                             n.name.find_first_not_of("-0123456789") == std::string::npos;
                     if (numeric) {
                       for (int id : r.integers("grids", std::numeric_limits<int>::min(), std::numeric_limits<int>::max(), "a grid id", {})) {
                         const int k = st.index.find(std::to_string(id));
                         if (k < 0) r.fail("grids", std::to_string(id), "grids of the model");
                         c.cut.grids.push_back(k);
                       }
                     } else {
                       std::vector<std::string_view> names;
                       for (const auto& n : s.nodes) names.push_back(n.name);
                       for (std::size_t k : r.choices("grids", names, {})) c.cut.grids.push_back(static_cast<int>(k));
                     }
                   } else {
                     // The half-plane: (p − c)·e beyond (or behind) by more than 1e-9 of the model's size.
                     const auto& at = s.nodes[c.cut.node];
                     double size = 0;
                     for (const auto& n : s.nodes) size = std::max(size, std::hypot(n.x - at.x, n.y - at.y));
                     for (size_t k = 0; k < s.nodes.size(); ++k) {
                       const double d = (s.nodes[k].x - at.x) * c.cut.axis_x + (s.nodes[k].y - at.y) * c.cut.axis_y;
                       if (c.cut.beyond ? d > 1e-9 * size : d < -1e-9 * size) c.cut.grids.push_back(static_cast<int>(k));
                     }
                   }
                   if (c.cut.grids.empty())
                     r.fail("free_body", c.cut.beyond ? "\"beyond\"" : "\"behind\"", "a free body with grids (none lie on that side)");
                   c.node = -1;
                 } else if (r.has("element")) {
                   // A cut on any element: at one of its end nodes, with the free body named.
                   int e = -1;
                   if (r.isText("element")) {
                     const std::string en = r.text("element");
                     for (size_t i = 0; i < s.elements.size(); ++i) {
                       if (s.elements[i].name == en) e = static_cast<int>(i);
                     }
                     if (e < 0) r.fail("element", "\"" + printable(en) + "\"", "the name of an element of the structure");
                   } else {
                     e = r.integer("element", 1, static_cast<int>(s.elements.size()), "an element number") - 1;
                   }
                   const structure::StickElement& el = s.elements[e];
                   const NodeRef at = readStickNode(r, s, st.index, "node");
                   if (at.node != el.a && at.node != el.b)
                     r.fail("node", "\"" + s.nodes[at.node].name + "\"",
                            "an end of element " + el.name + ": " + s.nodes[el.a].name + " or " + s.nodes[el.b].name);
                   c.cut.element = e;
                   c.cut.node = at.node;
                   const structure::FreeBody sides[] = {structure::FreeBody::ElementSide, structure::FreeBody::NodeSide};
                   c.cut.free_body = sides[r.choice("free_body", {"element", "node"})];
                   c.cut.load = loads[r.choice("load", {"shear", "moment", "torsion"})];
                   if (c.cut.load == structure::CutLoad::Torsion && !(el.gj > 0))
                     r.fail("load", "\"torsion\" on element " + el.name + " without gj", "\"shear\" or \"moment\" (or give the element gj)");
                   c.node = -1;
                 } else {
                   // A beam cut just fore or aft of a node (the reference's keys).
                   if (st.type != StructureType::Beam)
                     r.missing("element", "the element the cut is on (with node, free_body and load)");
                   c.node = readNode(r, st).node;
                   const int sd = static_cast<int>(r.choice("side", {"fore", "aft"}));
                   c.cut.load = loads[r.choice("load", {"shear", "moment"})];
                   const int last = st.beam.elements;
                   if (sd == 0 && c.node == 0)
                     r.fail("side", "\"fore\" at node 1", "\"aft\": there is no structure fore of node 1");
                   if (sd == 1 && c.node == last)
                     r.fail("side", "\"aft\" at node " + std::to_string(c.node + 1),
                            "\"fore\": there is no structure aft of the last node");
                   // Fore of node b: element b−1 at its aft end, the free body that element's side;
                   // aft of node a: element a at its fore end, the free body the node's side.
                   c.cut.node = c.node;
                   c.cut.element = sd == 0 ? c.node - 1 : c.node;
                   c.cut.free_body = sd == 0 ? structure::FreeBody::ElementSide : structure::FreeBody::NodeSide;
                   c.side = sd;
                 }
                 c.cut.components = r.boolean("components", false);
                 cuts.push_back(c);
               });
  // A beam's by node, fore before aft, then name: the order of the cut channels.
  std::stable_sort(cuts.begin(), cuts.end(), [](const auto& a, const auto& b) {
    return std::tie(a.node, a.side, a.cut.name) < std::tie(b.node, b.side, b.cut.name);
  });
  std::vector<structure::CutParams> out;
  for (const CutEntry& c : cuts) out.push_back(c.cut);
  return out;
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

loads::OutputParams readOutput(TableReader& root, const Structure& st, std::vector<structure::PointParams>& points) {
  using loads::GearQuantity;
  using structure::Recovery;
  loads::OutputParams o;
  TableReader r = root.optionalTable("output", "a table [output]");
  // Names come from the channel definitions so that they live in one place.
  o.gear_channels = readEnumList(
      r, "gear_channels",
      {GearQuantity::StrutForce, GearQuantity::TireForce, GearQuantity::Stroke, GearQuantity::StrokeRate},
      loads::gearQuantityName, o.gear_channels);
  o.recovery = readEnumList(r, "recovery", {Recovery::ModeDisplacement, Recovery::ForceSummation},
                            structure::recoveryName, o.recovery);
  o.ride_threshold = r.real("ride_threshold", {Sign::Positive, "g"}, o.ride_threshold);
  o.rainflow = r.boolean("rainflow", o.rainflow);
  o.psd = r.boolean("psd", o.psd);
  if (r.has("psd_segment")) {
    o.psd_segment = r.integer("psd_segment", 8, 1 << 24, "a number of samples per PSD segment (even)");
    if (o.psd_segment % 2 != 0)
      r.fail("psd_segment", std::to_string(o.psd_segment), "an even number of samples (the segments overlap by half)");
  }
  {
    TableReader levels = r.optionalTable("crossings", "a table mapping a channel name to an array of levels");
    for (const std::string& name : levels.keys()) {
      std::vector<double> v = levels.reals(name, {Sign::Any, "the channel's unit"});
      if (v.empty()) levels.fail(name, "[]", "at least one level");
      std::vector<double> sorted = v;
      std::sort(sorted.begin(), sorted.end());
      if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
        levels.fail(name, "a level given twice", "distinct levels");
      o.crossings.emplace_back(name, std::move(v));
    }
    levels.finish();
  }
  // Node outputs by number: channels node<k>.w and node<k>.acc.
  const int nodes = static_cast<int>(st.stick.nodes.size());
  for (int k : readNodes(r, "displacement_nodes", nodes))
    points.push_back({"node" + std::to_string(k + 1), k, 0, 0, {structure::PointQuantity::Displacement}});
  for (int k : readNodes(r, "acceleration_nodes", nodes))
    points.push_back({"node" + std::to_string(k + 1), k, 0, 0, {structure::PointQuantity::Acceleration}});
  r.finish();
  return o;
}

// [point.<name>]: a node plus a rigid arm (the pilot's seat, the cg) and its quantities.
void readPoints(TableReader& root, const Structure& st, std::vector<structure::PointParams>& points) {
  using structure::PointQuantity;
  TableReader group = root.optionalTable("point", "a table of output points, [point.<name>]");
  forEachNamed(group, "a table [point.<name>]: node (or x and y), dx, dy, quantities",
               [&](const std::string& name, TableReader& r) {
                 structure::PointParams p;
                 p.name = name;
                 p.node = readNode(r, st).node;
                 p.dx = r.real("dx", kPosition, 0.0);
                 p.dy = r.real("dy", kPosition, 0.0);
                 if (!r.has("quantities")) r.missing("quantities", "an array of \"w\", \"acc\", \"acc_g\"");
                 p.quantities = readEnumList(r, "quantities",
                                             {PointQuantity::Displacement, PointQuantity::Acceleration,
                                              PointQuantity::AccelerationG},
                                             structure::pointQuantityName, {});
                 if (p.quantities.empty()) r.fail("quantities", "[]", "at least one of \"w\", \"acc\", \"acc_g\"");
                 points.push_back(p);
               });
}

RunConfig validate(const toml::table& table, const Source& source) {
  TableReader root(table, "", source);
  RunConfig c;
  c.file = source.file;
  c.units = readUnits(root);
  const fs::path dir = fs::path(source.file).parent_path();
  // Structure first: node references and mode counts depend on it.
  readStructure(root, c, dir);
  const Structure st{c.structure_type, c.beam, c.stick};
  c.gears = readGears(root, st);
  c.runway = readRunway(root, dir, source.file, c.stick.symmetric, c.units);
  c.motion = readMotion(root, c.units);
  c.lift = readLift(root, st, c.units);
  // An imported model's mode count is known when it is read (run::buildModel checks it).
  c.analysis = readAnalysis(root, c.importedStructure() ? 1 << 20 : structure::stickDofs(c.stick), c.motion);
  c.cuts = readCuts(root, st);
  c.output = readOutput(root, st, c.points);
  const size_t n_node_points = c.points.size();
  readPoints(root, st, c.points);
  // Channel prefixes are unique: gears, cuts and points.
  std::map<std::string, std::string> prefix;
  auto claim = [&](const std::string& name, const std::string& key) {
    auto [it, fresh] = prefix.emplace(name, key);
    if (!fresh && it->second != key)
      throw ConfigError(source.file, key, "the channel prefix '" + name + "' is " + it->second +
                                              "'s too; expected names unique among gears, cuts and points");
  };
  for (const auto& g : c.gears) claim(g.name, "gear." + g.name);
  for (const auto& cut : c.cuts) claim(cut.name, "cut." + cut.name);
  const auto& rec = c.output.recovery;
  for (const auto& cut : c.cuts) {
    if (cut.components && std::find(rec.begin(), rec.end(), structure::Recovery::ForceSummation) == rec.end())
      throw ConfigError(source.file, "cut." + cut.name + ".components",
                        "true, but output.recovery has no \"fs\"; expected the components of a force-summation channel "
                        "with \"fs\" in output.recovery (or components = false)");
  }
  for (size_t i = 0; i < c.points.size(); ++i)
    claim(c.points[i].name, i < n_node_points ? "output" : "point." + c.points[i].name);
  root.finish();
  return c;
}

}  // namespace

std::string readConfigFile(const std::string& path) {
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

structure::ModelRequest RunConfig::request() const {
  structure::ModelRequest r;
  for (const auto& g : gears) r.gear_nodes.push_back(g.node);
  // The lift's nodes without a gear are inputs too, after the gears (run::buildModel
  // folds them into the lift's row).
  for (int n : lift.nodes) {
    if (std::find(r.gear_nodes.begin(), r.gear_nodes.end(), n) == r.gear_nodes.end()) {
      r.gear_nodes.push_back(n);
      ++r.lift_inputs;
    }
  }
  r.cuts = cuts;
  r.recovery = output.recovery;
  r.points = points;
  return r;
}

const char* methodName(Method m) {
  switch (m) {
    case Method::Hybrid: return "hybrid";
    case Method::Iterative: return "iterative";
    default: return "time-history";
  }
}

const char* integratorName(Integrator i) { return i == Integrator::Rk4 ? "rk4" : "dopri5"; }

const char* synthChoiceName(SynthChoice s) {
  switch (s) {
    case SynthChoice::Fft: return "fft";
    case SynthChoice::Recurrence: return "recurrence";
    case SynthChoice::Split: return "split";
    case SynthChoice::Auto: break;
  }
  return "auto";
}

toml::table parseToml(const std::string& toml_text, const std::string& name) {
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
  return root;
}

RunConfig parseConfig(const std::string& toml_text, const std::string& name,
                      const std::vector<std::string>& overrides) {
  toml::table root = parseToml(toml_text, name);
  Source source{name, {}};
  applyOverrides(root, overrides, source);
  return validate(root, source);
}

RunConfig loadConfig(const std::string& path, const std::vector<std::string>& overrides) {
  return parseConfig(readConfigFile(path), path, overrides);
}

}  // namespace taxidyn::config
