#include "taxidyn/import/modal_file.hpp"

#include <toml++/toml.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unordered_map>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/common/text.hpp"

namespace taxidyn::import {

namespace fs = std::filesystem;
using structure::Dof;
using structure::ModeKind;

namespace {

constexpr std::string_view kBlanks = " \t\r\f\v";
constexpr const char* kFormat = "taxidyn-modal";

// Lines of a CSV table with their numbers; '#' lines and blank lines skipped.
class CsvLines {
 public:
  explicit CsvLines(std::string path) : path_(std::move(path)) {
    std::error_code ec;
    if (fs::is_directory(path_, ec)) throw ConfigError(path_, "", "cannot read: it is a directory; expected a CSV table");
    in_.open(path_, std::ios::binary);
    if (!in_) throw ConfigError(path_, "", "cannot read it; expected a CSV table of the modal model");
  }
  // The next row's fields; false at the end.
  bool next(std::vector<std::string_view>& fields) {
    while (std::getline(in_, line_)) {
      ++no_;
      const std::string_view body = trim(line_, kBlanks);
      if (body.empty() || body.front() == '#') continue;
      fields = splitFields(body, kBlanks);
      return true;
    }
    if (in_.bad()) fail("", "a read error; expected the whole table");
    return false;
  }
  [[noreturn]] void fail(const std::string& got, const std::string& expected) const {
    throw ConfigError(path_, "line " + std::to_string(no_), (got.empty() ? "" : "got " + got + "; ") + "expected " + expected);
  }
  double number(std::string_view f, const char* what) const {
    double v = 0;
    if (parseNumber(f, v) != Parsed::Finite) fail("\"" + shown(f) + "\"", std::string("a finite number (") + what + ")");
    return v;
  }
  // The header must be exactly these columns, then `extra` numbered ones 1..extra.
  void header(const std::vector<std::string>& cols, int extra) {
    std::vector<std::string_view> f;
    if (!next(f)) fail("an empty table", "a header row");
    std::string want;
    for (const auto& c : cols) want += (want.empty() ? "" : ",") + c;
    if (extra > 0) want += ",1.." + std::to_string(extra);
    if (f.size() != cols.size() + extra) fail(std::to_string(f.size()) + " columns", "the header " + want);
    for (size_t i = 0; i < cols.size(); ++i) {
      if (f[i] != cols[i]) fail("\"" + shown(f[i]) + "\"", "the header " + want);
    }
    for (int j = 0; j < extra; ++j) {
      if (f[cols.size() + j] != std::to_string(j + 1)) fail("\"" + shown(f[cols.size() + j]) + "\"", "the header " + want);
    }
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ifstream in_;
  std::string line_;
  int no_ = 0;
};

const char* kindName(ModeKind k) { return structure::modeKindName(k); }

ModeKind kindNamed(const CsvLines& t, std::string_view s) {
  for (ModeKind k : {ModeKind::Bounce, ModeKind::Pitch, ModeKind::Roll, ModeKind::Flexible}) {
    if (s == kindName(k)) return k;
  }
  t.fail("\"" + shown(s) + "\"", "bounce, pitch, roll or flexible");
}

std::string sibling(const fs::path& header, const std::string& name) {
  const fs::path p(name);
  return (p.is_absolute() ? p : header.parent_path() / p).string();
}

}  // namespace

ModalFile readModalHeader(const std::string& path) {
  ModalFile f;
  f.path = path;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw ConfigError(path, "", "cannot read: it is a directory; expected a modal model (TOML)");
  if (!fs::exists(path, ec))
    throw ConfigError(path, "", "cannot read: no such file; expected a modal model's TOML header (taxidyn modes --save)");
  toml::table t;
  try {
    t = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw ConfigError(path, "line " + std::to_string(e.source().begin.line), std::string(e.description()) +
                                                                               "; expected a modal model's TOML header");
  }
  auto text = [&](const char* key) {
    const auto v = t[key].value<std::string>();
    if (!v) throw ConfigError(path, key, "missing or not a string; expected " + std::string(key) + " = \"...\"");
    return *v;
  };
  auto real = [&](const char* key) {
    const auto v = t[key].value<double>();
    if (!v || !std::isfinite(*v)) throw ConfigError(path, key, "missing or not a finite number; expected a number");
    return *v;
  };
  if (text("format") != kFormat) throw ConfigError(path, "format", "expected \"taxidyn-modal\"");
  if (t["version"].value<int64_t>().value_or(0) != 1) throw ConfigError(path, "version", "expected 1");
  f.source = t["source"].value<std::string>().value_or("");
  f.gravity = real("gravity");
  f.weight = real("weight");
  f.grids.gravity = f.gravity;
  f.grids.symmetric = t["symmetric"].value<bool>().value_or(false);
  if (const toml::array* g = t["gears"].as_array()) {
    for (const auto& e : *g) {
      if (!e.is_string()) throw ConfigError(path, "gears", "expected an array of grid names");
      f.gears.push_back(*e.value<std::string>());
    }
  }
  f.modes_csv = sibling(path, text("modes"));
  f.grids_csv = sibling(path, text("grids"));
  f.shapes_csv = sibling(path, text("shapes"));
  f.channels_csv = sibling(path, text("channels"));

  CsvLines g(f.grids_csv);
  g.header({"grid", "x", "y", "mass", "mass_dx", "mass_dy", "j_aa", "j_bb", "j_ab"}, 0);
  std::vector<std::string_view> row;
  std::unordered_map<std::string, int> seen;
  while (g.next(row)) {
    if (row.size() != 9) g.fail(std::to_string(row.size()) + " fields", "9 (the header's columns)");
    structure::GridPoint p;
    p.name = std::string(row[0]);
    if (p.name.empty() || !seen.emplace(p.name, 0).second) g.fail("grid \"" + shown(row[0]) + "\"", "a unique grid name");
    p.x = g.number(row[1], "x");
    p.y = g.number(row[2], "y");
    p.mass = g.number(row[3], "mass");
    p.mx = g.number(row[4], "mass_dx");
    p.my = g.number(row[5], "mass_dy");
    p.jaa = g.number(row[6], "j_aa");
    p.jbb = g.number(row[7], "j_bb");
    p.jab = g.number(row[8], "j_ab");
    if (p.mass < 0 || p.jaa < 0 || p.jbb < 0) g.fail("a negative mass or inertia", "non-negative masses");
    f.grids.grids.push_back(p);
  }
  if (f.grids.grids.empty()) g.fail("no grids", "at least one grid row");
  CsvLines m(f.modes_csv);
  m.header({"mode", "kind", "omega", "zeta", "generalized_mass", "gravity_force"}, 0);
  while (m.next(row)) ++f.modes;
  if (f.modes == 0) m.fail("no modes", "at least one mode row");
  return f;
}

structure::ModalModel readModalModel(const ModalFile& f, const structure::ModelRequest& req) {
  const int nm = f.modes;
  std::vector<ModeKind> kind;
  Eigen::VectorXd omega(nm), zeta(nm), gen_mass(nm), applied(nm);
  {
    CsvLines m(f.modes_csv);
    m.header({"mode", "kind", "omega", "zeta", "generalized_mass", "gravity_force"}, 0);
    std::vector<std::string_view> row;
    for (int j = 0; m.next(row); ++j) {
      if (j >= nm) m.fail("more modes than when the header was read", "the same file");
      if (row.size() != 6) m.fail(std::to_string(row.size()) + " fields", "6 (the header's columns)");
      if (row[0] != std::to_string(j + 1)) m.fail("mode \"" + shown(row[0]) + "\"", "mode " + std::to_string(j + 1) + " (in order)");
      kind.push_back(kindNamed(m, row[1]));
      omega(j) = m.number(row[2], "omega");
      zeta(j) = m.number(row[3], "zeta");
      gen_mass(j) = m.number(row[4], "generalized_mass");
      applied(j) = m.number(row[5], "gravity_force");
      const bool rigid = kind[j] != ModeKind::Flexible;
      if (rigid ? omega(j) != 0 || zeta(j) != 0 : !(omega(j) > 0))
        m.fail("omega " + shortest(omega(j)) + ", zeta " + shortest(zeta(j)),
               rigid ? "omega = 0 and zeta = 0 for a rigid-body mode" : "omega > 0 for a flexible mode");
      if (!(gen_mass(j) > 0)) m.fail("generalized_mass " + shortest(gen_mass(j)), "a positive generalized mass");
      if (zeta(j) < 0 || zeta(j) >= 1) m.fail("zeta " + shortest(zeta(j)), "0 <= zeta < 1");
    }
    if (static_cast<int>(kind.size()) != nm) m.fail("fewer modes than when the header was read", "the same file");
  }

  // Shapes, grid by grid: every row streams into the reduction.
  std::unordered_map<std::string, int> index;
  for (size_t k = 0; k < f.grids.grids.size(); ++k) index.emplace(f.grids.grids[k].name, static_cast<int>(k));
  structure::GridReduction red(f.grids, req, nm, "cut");
  std::vector<char> has_w(f.grids.grids.size(), 0);
  {
    CsvLines s(f.shapes_csv);
    s.header({"grid", "dof"}, nm);
    std::vector<std::string_view> row;
    while (s.next(row)) {
      if (static_cast<int>(row.size()) != 2 + nm) s.fail(std::to_string(row.size()) + " fields", std::to_string(2 + nm) + " (the header's columns)");
      const auto it = index.find(std::string(row[0]));
      if (it == index.end()) s.fail("grid \"" + shown(row[0]) + "\"", "a grid of the grids table");
      const Dof d = row[1] == "w" ? Dof::W : row[1] == "a" ? Dof::A : row[1] == "b" ? Dof::B
                                            : (s.fail("dof \"" + shown(row[1]) + "\"", "w, a or b"), Dof::W);
      if (d == Dof::W) has_w[it->second] = 1;
      for (int j = 0; j < nm; ++j) red.add(it->second, j, d, s.number(row[2 + j], "a mode shape value"));
    }
  }
  auto needShape = [&](int k, const std::string& what) {
    if (!has_w[k])
      throw ConfigError(f.shapes_csv, "", "no shape at grid " + f.grids.grids[k].name + ", which " + what +
                                              " uses; expected its rows w (and a, b) in the shapes table");
  };
  for (int k : req.gear_nodes) needShape(k, "a gear");
  for (const auto& p : req.points) needShape(p.node, "point " + p.name);
  for (const auto& c : req.cuts) {
    if (f.grids.symmetric)
      throw ConfigError(f.path, "", "cut " + c.name + " on a half-model's saved modes; expected the cuts saved with it "
                                    "(new cuts need the whole aircraft's grids)");
    for (int k : c.grids) {
      if (f.grids.grids[k].mass != 0) needShape(k, "cut " + c.name + "'s free body");
    }
  }
  structure::ModalModel out = red.finish(kind, omega, zeta, gen_mass);
  out.applied = applied;  // the producer's (consistent) weights, not the lumped ones
  out.weight = f.weight;
  if (f.grids.symmetric) {
    for (size_t g = 0; g < req.gear_nodes.size(); ++g) out.gear_count[g] = f.grids.grids[req.gear_nodes[g]].y != 0 ? 2.0 : 1.0;
  }

  // Saved channels first, in the file's order.
  std::vector<std::string> gear_names;
  for (int k : req.gear_nodes) gear_names.push_back(f.grids.grids[k].name);
  std::vector<std::string> names, units;
  std::vector<Eigen::RowVectorXd> q, v, a, fr;
  std::vector<double> c;
  {
    CsvLines t(f.channels_csv);
    t.header({"channel", "unit", "term"}, nm);
    std::vector<std::string_view> row;
    while (t.next(row)) {
      if (static_cast<int>(row.size()) != 3 + nm) t.fail(std::to_string(row.size()) + " fields", std::to_string(3 + nm) + " (the header's columns)");
      const std::string name(row[0]);
      if (name.empty()) t.fail("an empty channel name", "a name");
      if (names.empty() || names.back() != name) {
        for (const auto& n : names) {
          if (n == name) t.fail("channel " + name + " again after others", "each channel's rows together");
        }
        names.push_back(name);
        units.emplace_back(row[1]);
        q.push_back(Eigen::RowVectorXd::Zero(nm));
        v.push_back(Eigen::RowVectorXd::Zero(nm));
        a.push_back(Eigen::RowVectorXd::Zero(nm));
        fr.push_back(Eigen::RowVectorXd::Zero(req.gear_nodes.size()));
        c.push_back(0.0);
      }
      const std::string_view term = row[2];
      if (term == "q" || term == "v" || term == "a") {
        Eigen::RowVectorXd& r = term == "q" ? q.back() : term == "v" ? v.back() : a.back();
        for (int j = 0; j < nm; ++j) r(j) = t.number(row[3 + j], "a map coefficient");
      } else if (term == "f") {
        if (f.gears != gear_names) {
          std::string saved, now;
          for (const auto& s : f.gears) saved += (saved.empty() ? "" : ", ") + s;
          for (const auto& s : gear_names) now += (now.empty() ? "" : ", ") + s;
          throw ConfigError(f.path, "gears", "channel " + name + " was saved for gears at grids [" + saved +
                                                 "], the config has them at [" + now +
                                                 "]; expected the same gears (or save the model again)");
        }
        for (size_t g = 0; g < gear_names.size(); ++g) fr.back()(g) = t.number(row[3 + g], "a gear coefficient");
      } else if (term == "c") {
        c.back() = t.number(row[3], "a constant");
      } else {
        t.fail("term \"" + shown(term) + "\"", "q, v, a, f or c");
      }
    }
  }
  const int ns = static_cast<int>(names.size()), nc = out.channels();
  structure::ModalModel m = out;
  m.channel_names = names;
  m.channel_units = units;
  m.channel_names.insert(m.channel_names.end(), out.channel_names.begin(), out.channel_names.end());
  m.channel_units.insert(m.channel_units.end(), out.channel_units.begin(), out.channel_units.end());
  const int ng = static_cast<int>(req.gear_nodes.size());
  m.map_q.resize(ns + nc, nm);
  m.map_v.resize(ns + nc, nm);
  m.map_a.resize(ns + nc, nm);
  m.map_f.resize(ns + nc, ng);
  m.map_c.resize(ns + nc);
  for (int i = 0; i < ns; ++i) {
    m.map_q.row(i) = q[i];
    m.map_v.row(i) = v[i];
    m.map_a.row(i) = a[i];
    m.map_f.row(i) = fr[i];
    m.map_c(i) = c[i];
  }
  m.map_q.bottomRows(nc) = out.map_q;
  m.map_v.bottomRows(nc) = out.map_v;
  m.map_a.bottomRows(nc) = out.map_a;
  m.map_f.bottomRows(nc) = out.map_f;
  m.map_c.tail(nc) = out.map_c;
  return m;
}

namespace {

// A file written completely or not at all: a temporary beside it, renamed at the end.
class AtomicText {
 public:
  explicit AtomicText(std::string path) : path_(std::move(path)), tmp_(path_ + ".tmp." + std::to_string(::getpid())) {}
  std::string& text() { return text_; }
  void commit() {
    {
      std::ofstream f(tmp_, std::ios::binary);
      f << text_;
      f.close();
      if (!f) {
        std::remove(tmp_.c_str());
        throw IoError(path_ + ": write failed");
      }
    }
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
      std::remove(tmp_.c_str());
      throw IoError(path_ + ": cannot rename the completed file");
    }
  }

 private:
  std::string path_, tmp_, text_;
};

void numbers(std::string& out, const Eigen::Ref<const Eigen::RowVectorXd>& r) {
  for (Eigen::Index j = 0; j < r.size(); ++j) {
    out += ",";
    appendShortest(out, r(j));
  }
}

std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') o += '\\';
    o += ch;
  }
  return o + "\"";
}

}  // namespace

void writeModalFile(const std::string& path, const ModalSave& s) {
  const structure::ModalModel& m = *s.model;
  const structure::GridModel& g = *s.grids;
  const int nm = m.modes();
  const fs::path p(path);
  const std::string stem = (p.extension() == ".toml" ? p.stem() : p.filename()).string();
  const std::string names[4] = {stem + ".modes.csv", stem + ".grids.csv", stem + ".shapes.csv", stem + ".channels.csv"};
  auto beside = [&](const std::string& n) { return (p.parent_path() / n).string(); };
  std::string cols;
  for (int j = 0; j < nm; ++j) cols += "," + std::to_string(j + 1);

  AtomicText modes(beside(names[0]));
  modes.text() = "mode,kind,omega,zeta,generalized_mass,gravity_force\n";
  for (int j = 0; j < nm; ++j) {
    std::string& o = modes.text();
    o += std::to_string(j + 1) + "," + kindName(m.kind[j]);
    numbers(o, Eigen::RowVector4d(m.omega(j), m.zeta(j), m.gen_mass(j), m.applied(j)));
    o += "\n";
  }
  AtomicText grids(beside(names[1]));
  grids.text() = "grid,x,y,mass,mass_dx,mass_dy,j_aa,j_bb,j_ab\n";
  for (const structure::GridPoint& q : g.grids) {
    std::string& o = grids.text();
    o += q.name;
    numbers(o, (Eigen::RowVectorXd(8) << q.x, q.y, q.mass, q.mx, q.my, q.jaa, q.jbb, q.jab).finished());
    o += "\n";
  }
  AtomicText shapes(beside(names[2]));
  shapes.text() = "grid,dof" + cols + "\n";
  const int per = s.slopes ? 3 : 1;
  for (size_t i = 0; i < s.shape_grids.size(); ++i) {
    for (int d = 0; d < per; ++d) {
      std::string& o = shapes.text();
      o += g.grids[s.shape_grids[i]].name + "," + structure::dofName(static_cast<Dof>(d));
      numbers(o, s.shapes.row(per * i + d));
      o += "\n";
    }
  }
  AtomicText channels(beside(names[3]));
  channels.text() = "channel,unit,term" + cols + "\n";
  for (int c = 0; c < m.channels(); ++c) {
    std::string& o = channels.text();
    const std::string lead = m.channel_names[c] + "," + m.channel_units[c] + ",";
    const std::string blank(static_cast<size_t>(nm), ',');
    for (const auto& [term, map] : {std::pair{"q", &m.map_q}, std::pair{"v", &m.map_v}, std::pair{"a", &m.map_a}}) {
      if (map->row(c).isZero(0.0)) continue;
      o += lead + term;
      numbers(o, map->row(c));
      o += "\n";
    }
    if (!m.map_f.row(c).isZero(0.0)) {
      o += lead + "f";
      numbers(o, m.map_f.row(c));
      o += blank.substr(0, nm - m.gears()) + "\n";
    }
    if (m.map_c(c) != 0.0) {
      o += lead + "c,";
      appendShortest(o, m.map_c(c));
      o += blank.substr(0, nm - 1) + "\n";
    }
    if (m.map_q.row(c).isZero(0.0) && m.map_v.row(c).isZero(0.0) && m.map_a.row(c).isZero(0.0) &&
        m.map_f.row(c).isZero(0.0) && m.map_c(c) == 0.0)
      o += lead + "c,0" + blank.substr(0, nm - 1) + "\n";  // a channel that is zero still exists
  }
  AtomicText header(path);
  std::string& h = header.text();
  h = "# taxidyn modal model (docs/modal-format.md)\nformat = \"taxidyn-modal\"\nversion = 1\n";
  h += "source = " + quoted(s.source) + "\n";
  h += "gravity = " + shortest(g.gravity) + "\n";
  h += "weight = " + shortest(m.weight) + "\n";
  h += std::string("symmetric = ") + (g.symmetric ? "true" : "false") + "\n";
  h += "gears = [";
  for (size_t i = 0; i < s.gears.size(); ++i) h += (i ? ", " : "") + quoted(s.gears[i]);
  h += "]\n";
  h += "modes = " + quoted(names[0]) + "\ngrids = " + quoted(names[1]) + "\nshapes = " + quoted(names[2]) +
       "\nchannels = " + quoted(names[3]) + "\n";
  modes.commit();
  grids.commit();
  shapes.commit();
  channels.commit();
  header.commit();  // last: a header names only tables that are complete
}

}  // namespace taxidyn::import
