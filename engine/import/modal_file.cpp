#include "taxidyn/import/modal_file.hpp"

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <unordered_map>

#include "taxidyn/common/atomic_file.hpp"
#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/common/text.hpp"

namespace taxidyn::import {

namespace fs = std::filesystem;
using structure::Dof;
using structure::ModeKind;

namespace {

constexpr std::string_view kBlanks = kLineBlanks;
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

namespace {

// A mode's row, checked: the rules of the modes table in either form.
std::string modeProblem(ModeKind kind, double omega, double zeta, double gen_mass) {
  const bool rigid = kind != ModeKind::Flexible;
  if (rigid ? omega != 0 || zeta != 0 : !(omega > 0))
    return "omega " + shortest(omega) + ", zeta " + shortest(zeta) + "; expected " +
           (rigid ? "omega = 0 and zeta = 0 for a rigid-body mode" : "omega > 0 for a flexible mode");
  if (!(gen_mass > 0)) return "generalized_mass " + shortest(gen_mass) + "; expected a positive generalized mass";
  if (zeta < 0 || zeta >= 1) return "zeta " + shortest(zeta) + "; expected 0 <= zeta < 1";
  return "";
}

std::string gridProblem(const structure::GridPoint& p) {
  if (p.mass < 0 || p.jaa < 0 || p.jbb < 0) return "a negative mass or inertia at grid " + p.name + "; expected non-negative masses";
  return "";
}

struct ModeTable {
  std::vector<ModeKind> kind;
  Eigen::VectorXd omega, zeta, gen_mass, applied;
};

struct ChannelTable {
  std::vector<std::string> names, units;
  std::vector<Eigen::RowVectorXd> q, v, a, f;
  std::vector<double> c;
  void add(const std::string& name, const std::string& unit, int nm, int ng) {
    names.push_back(name);
    units.push_back(unit);
    q.push_back(Eigen::RowVectorXd::Zero(nm));
    v.push_back(Eigen::RowVectorXd::Zero(nm));
    a.push_back(Eigen::RowVectorXd::Zero(nm));
    f.push_back(Eigen::RowVectorXd::Zero(ng));
    c.push_back(0.0);
  }
};

// ---- the binary twin: float64 blocks, a JSON sidecar naming them ----

bool isBinary(const std::string& path) {
  return path.size() > 4 && (path.ends_with(".f64") || path.ends_with(".f64.json"));
}

// Reads blocks of the .f64 file: rows × cols doubles at an offset (in doubles). Rows are
// served from a buffer read kBuffer doubles at a time (the readers go through the file
// in order): a fine model's 1800 shape rows were a seek and a read each.
class F64File {
 public:
  explicit F64File(const ModalFile& f) : path_(f.data) {
    file_ = std::fopen(path_.c_str(), "rb");
    if (!file_) throw ConfigError(path_, "", "cannot read it; expected the binary modal model's data");
  }
  ~F64File() { std::fclose(file_); }
  F64File(const F64File&) = delete;
  F64File& operator=(const F64File&) = delete;
  // Row r of `b` into out (b.cols doubles), every value finite.
  void row(const ModalFile::Block& b, long r, double* out) {
    const long at = b.offset + r * b.cols;
    if (!(at >= buf_at_ && at + b.cols <= buf_at_ + buf_n_)) {
      const long want = std::max<long>(b.cols, kBuffer);
      buf_.resize(static_cast<size_t>(want));
      buf_at_ = at;
      buf_n_ = 0;
      if (std::fseek(file_, at * 8, SEEK_SET) != 0) ioFailure("cannot seek to", b, r);
      buf_n_ = static_cast<long>(std::fread(buf_.data(), 8, static_cast<size_t>(want), file_));
      if (std::ferror(file_)) ioFailure("cannot read", b, r);
    }
    if (at + b.cols > buf_at_ + buf_n_)
      throw ConfigError(path_, "", "ends before block " + b.name + " row " + std::to_string(r) +
                                       "; expected the blocks the sidecar names (a truncated file?)");
    std::copy_n(buf_.data() + (at - buf_at_), b.cols, out);
    for (long c = 0; c < b.cols; ++c) {
      if (!std::isfinite(out[c]))
        throw ConfigError(path_, "", "block " + b.name + " row " + std::to_string(r) + " column " + std::to_string(c) +
                                         " is not finite; expected finite numbers");
    }
  }

 private:
  // A failed seek or read is not a short file: it says so, with the system's reason.
  [[noreturn]] void ioFailure(const char* what, const ModalFile::Block& b, long r) const {
    const int e = errno;
    throw ConfigError(path_, "", std::string(what) + " block " + b.name + " row " + std::to_string(r) + ": " +
                                     std::strerror(e) + "; expected a readable regular file");
  }
  static constexpr long kBuffer = 1 << 15;  // doubles (256 KiB)
  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<double> buf_;
  long buf_at_ = 0, buf_n_ = 0;  // the buffer's first double in the file, and how many it holds
};

ModalFile readBinaryHeader(const std::string& path) {
  ModalFile f;
  const std::string side = path.ends_with(".json") ? path : path + ".json";
  f.path = side;
  f.data = side.substr(0, side.size() - 5);
  f.binary = true;
  std::error_code ec;
  if (fs::is_directory(side, ec)) throw ConfigError(side, "", "cannot read: it is a directory; expected a modal model's JSON sidecar");
  std::ifstream in(side, std::ios::binary);
  if (!in) throw ConfigError(side, "", "cannot read: no such file; expected a modal model's JSON sidecar (taxidyn modes --save FILE.f64)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(side, "", std::string(e.what()) + "; expected JSON");
  }
  auto get = [&](const char* key, auto fallback) {
    using T = decltype(fallback);
    try {
      if (!j.contains(key)) throw ConfigError(side, key, "missing");
      return j.at(key).get<T>();
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError(side, key, std::string(e.what()) + "; expected a value of the modal format");
    }
  };
  if (get("format", std::string()) != kFormat) throw ConfigError(side, "format", "expected \"taxidyn-modal\"");
  if (get("version", 0) != 1) throw ConfigError(side, "version", "expected 1");
  f.source = j.value("source", "");
  f.gravity = get("gravity", 0.0);
  f.weight = get("weight", 0.0);
  f.grids.gravity = f.gravity;
  f.grids.symmetric = get("symmetric", false);
  f.gears = get("gears", std::vector<std::string>());
  const auto kinds = get("kinds", std::vector<std::string>());
  f.modes = static_cast<int>(kinds.size());
  if (f.modes == 0) throw ConfigError(side, "kinds", "empty; expected a kind per mode");
  f.kind_names = kinds;
  const auto grids = get("grids", std::vector<std::string>());
  if (grids.empty()) throw ConfigError(side, "grids", "empty; expected at least one grid");
  f.shape_grids = get("shape_grids", std::vector<std::string>());
  f.slopes = get("slopes", true);
  f.channel_names = get("channels", std::vector<std::string>());
  f.channel_units = get("units", std::vector<std::string>());
  if (f.channel_units.size() != f.channel_names.size())
    throw ConfigError(side, "units", "a different count than channels; expected a unit per channel");
  const long nm = f.modes, ng = static_cast<long>(f.gears.size()), nc = static_cast<long>(f.channel_names.size());
  const long rows_per = f.slopes ? 3 : 1;
  const std::pair<const char*, std::pair<long, long>> blocks[] = {
      {"modes", {nm, 4}}, {"grids", {static_cast<long>(grids.size()), 8}},
      {"shapes", {rows_per * static_cast<long>(f.shape_grids.size()), nm}},
      {"map_q", {nc, nm}}, {"map_v", {nc, nm}}, {"map_a", {nc, nm}}, {"map_f", {nc, ng}}, {"map_c", {nc, 1}}};
  long offset = 0;
  for (const auto& [name, dims] : blocks) {
    ModalFile::Block b{name, offset, dims.first, dims.second};
    f.blocks.push_back(b);
    offset += dims.first * dims.second;
  }
  if (!fs::exists(f.data, ec)) throw ConfigError(f.data, "", "cannot read: no such file; expected the data beside " + side);
  const auto size = fs::file_size(f.data, ec);
  if (ec || size != static_cast<std::uintmax_t>(offset) * 8)
    throw ConfigError(f.data, "", "has " + std::to_string(ec ? 0 : size) + " bytes; expected " +
                                      std::to_string(offset * 8) + " (the blocks " + side + " names)");
  F64File data(f);
  std::unordered_map<std::string, int> seen;
  double row[8];
  for (size_t k = 0; k < grids.size(); ++k) {
    data.row(f.blocks[1], static_cast<long>(k), row);
    structure::GridPoint p;
    p.name = grids[k];
    if (p.name.empty() || !seen.emplace(p.name, 0).second)
      throw ConfigError(side, "grids", "grid \"" + shown(p.name) + "\" empty or twice; expected unique grid names");
    p.x = row[0], p.y = row[1], p.mass = row[2], p.mx = row[3], p.my = row[4], p.jaa = row[5], p.jbb = row[6], p.jab = row[7];
    if (const std::string e = gridProblem(p); !e.empty()) throw ConfigError(f.data, "grids", e);
    f.grids.grids.push_back(p);
  }
  return f;
}

ModeTable readModesBinary(const ModalFile& f, F64File& data) {
  ModeTable t;
  const int nm = f.modes;
  t.omega.resize(nm), t.zeta.resize(nm), t.gen_mass.resize(nm), t.applied.resize(nm);
  double row[4];
  for (int j = 0; j < nm; ++j) {
    ModeKind k = ModeKind::Flexible;
    bool known = false;
    for (ModeKind c : {ModeKind::Bounce, ModeKind::Pitch, ModeKind::Roll, ModeKind::Flexible}) {
      if (f.kind_names[j] == kindName(c)) k = c, known = true;
    }
    if (!known) throw ConfigError(f.path, "kinds", "\"" + shown(f.kind_names[j]) + "\"; expected bounce, pitch, roll or flexible");
    data.row(f.blocks[0], j, row);
    t.kind.push_back(k);
    t.omega(j) = row[0], t.zeta(j) = row[1], t.gen_mass(j) = row[2], t.applied(j) = row[3];
    if (const std::string e = modeProblem(k, row[0], row[1], row[2]); !e.empty())
      throw ConfigError(f.data, "modes", "mode " + std::to_string(j + 1) + ": " + e);
  }
  return t;
}

}  // namespace

ModalFile readModalHeader(const std::string& path) {
  if (isBinary(path)) return readBinaryHeader(path);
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
    if (const std::string e = gridProblem(p); !e.empty()) g.fail("", e.substr(e.find("expected ") + 9));
    f.grids.grids.push_back(p);
  }
  if (f.grids.grids.empty()) g.fail("no grids", "at least one grid row");
  CsvLines m(f.modes_csv);
  m.header({"mode", "kind", "omega", "zeta", "generalized_mass", "gravity_force"}, 0);
  while (m.next(row)) ++f.modes;
  if (f.modes == 0) m.fail("no modes", "at least one mode row");
  return f;
}

namespace {

ModeTable readModesText(const ModalFile& f) {
  const int nm = f.modes;
  ModeTable t;
  t.omega.resize(nm), t.zeta.resize(nm), t.gen_mass.resize(nm), t.applied.resize(nm);
  CsvLines m(f.modes_csv);
  m.header({"mode", "kind", "omega", "zeta", "generalized_mass", "gravity_force"}, 0);
  std::vector<std::string_view> row;
  for (int j = 0; m.next(row); ++j) {
    if (j >= nm) m.fail("more modes than when the header was read", "the same file");
    if (row.size() != 6) m.fail(std::to_string(row.size()) + " fields", "6 (the header's columns)");
    if (row[0] != std::to_string(j + 1)) m.fail("mode \"" + shown(row[0]) + "\"", "mode " + std::to_string(j + 1) + " (in order)");
    t.kind.push_back(kindNamed(m, row[1]));
    t.omega(j) = m.number(row[2], "omega");
    t.zeta(j) = m.number(row[3], "zeta");
    t.gen_mass(j) = m.number(row[4], "generalized_mass");
    t.applied(j) = m.number(row[5], "gravity_force");
    if (const std::string e = modeProblem(t.kind[j], t.omega(j), t.zeta(j), t.gen_mass(j)); !e.empty())
      m.fail(e.substr(0, e.find("; expected")), e.substr(e.find("; expected") + 11));
  }
  if (static_cast<int>(t.kind.size()) != nm) m.fail("fewer modes than when the header was read", "the same file");
  return t;
}

// Every shape row: (grid index, dof, values of all modes).
using ShapeRow = std::function<void(int, Dof, const double*)>;

void shapesText(const ModalFile& f, const std::unordered_map<std::string, int>& index, const ShapeRow& use) {
  const int nm = f.modes;
  CsvLines s(f.shapes_csv);
  s.header({"grid", "dof"}, nm);
  std::vector<std::string_view> row;
  std::vector<double> values(nm);
  while (s.next(row)) {
    if (static_cast<int>(row.size()) != 2 + nm) s.fail(std::to_string(row.size()) + " fields", std::to_string(2 + nm) + " (the header's columns)");
    const auto it = index.find(std::string(row[0]));
    if (it == index.end()) s.fail("grid \"" + shown(row[0]) + "\"", "a grid of the grids table");
    const Dof d = row[1] == "w" ? Dof::W : row[1] == "a" ? Dof::A : row[1] == "b" ? Dof::B
                                          : (s.fail("dof \"" + shown(row[1]) + "\"", "w, a or b"), Dof::W);
    for (int j = 0; j < nm; ++j) values[j] = s.number(row[2 + j], "a mode shape value");
    use(it->second, d, values.data());
  }
}

void shapesBinary(const ModalFile& f, F64File& data, const std::unordered_map<std::string, int>& index, const ShapeRow& use) {
  std::vector<double> values(f.modes);
  const int per = f.slopes ? 3 : 1;
  for (size_t i = 0; i < f.shape_grids.size(); ++i) {
    const auto it = index.find(f.shape_grids[i]);
    if (it == index.end())
      throw ConfigError(f.path, "shape_grids", "grid \"" + shown(f.shape_grids[i]) + "\"; expected a grid of grids");
    for (int d = 0; d < per; ++d) {
      data.row(f.blocks[2], per * static_cast<long>(i) + d, values.data());
      use(it->second, static_cast<Dof>(d), values.data());
    }
  }
}

ChannelTable channelsText(const ModalFile& f, int ng, const std::function<void(const std::string&)>& gear_terms) {
  const int nm = f.modes;
  ChannelTable ch;
  CsvLines t(f.channels_csv);
  t.header({"channel", "unit", "term"}, nm);
  std::vector<std::string_view> row;
  while (t.next(row)) {
    if (static_cast<int>(row.size()) != 3 + nm) t.fail(std::to_string(row.size()) + " fields", std::to_string(3 + nm) + " (the header's columns)");
    const std::string name(row[0]);
    if (name.empty()) t.fail("an empty channel name", "a name");
    if (ch.names.empty() || ch.names.back() != name) {
      for (const auto& n : ch.names) {
        if (n == name) t.fail("channel " + name + " again after others", "each channel's rows together");
      }
      ch.add(name, std::string(row[1]), nm, ng);
    }
    const std::string_view term = row[2];
    if (term == "q" || term == "v" || term == "a") {
      Eigen::RowVectorXd& r = term == "q" ? ch.q.back() : term == "v" ? ch.v.back() : ch.a.back();
      for (int j = 0; j < nm; ++j) r(j) = t.number(row[3 + j], "a map coefficient");
    } else if (term == "f") {
      gear_terms(name);
      for (int g = 0; g < ng; ++g) ch.f.back()(g) = t.number(row[3 + g], "a gear coefficient");
    } else if (term == "c") {
      ch.c.back() = t.number(row[3], "a constant");
    } else {
      t.fail("term \"" + shown(term) + "\"", "q, v, a, f or c");
    }
  }
  return ch;
}

ChannelTable channelsBinary(const ModalFile& f, F64File& data, int ng, const std::function<void(const std::string&)>& gear_terms) {
  const int nm = f.modes, nc = static_cast<int>(f.channel_names.size());
  ChannelTable ch;
  std::vector<double> row(std::max<size_t>(nm, f.gears.size()) + 1);
  for (int c = 0; c < nc; ++c) {
    ch.add(f.channel_names[c], f.channel_units[c], nm, ng);
    for (int b = 0; b < 3; ++b) {
      data.row(f.blocks[3 + b], c, row.data());
      (b == 0 ? ch.q : b == 1 ? ch.v : ch.a).back() = Eigen::Map<const Eigen::RowVectorXd>(row.data(), nm);
    }
    data.row(f.blocks[6], c, row.data());
    const Eigen::Map<const Eigen::RowVectorXd> fr(row.data(), f.blocks[6].cols);
    if (!fr.isZero(0.0)) {
      gear_terms(f.channel_names[c]);
      ch.f.back() = fr;
    }
    data.row(f.blocks[7], c, row.data());
    ch.c.back() = row[0];
  }
  return ch;
}

}  // namespace

structure::ModalModel readModalModel(const ModalFile& f, const structure::ModelRequest& req) {
  const int nm = f.modes;
  std::unique_ptr<F64File> data;
  if (f.binary) data = std::make_unique<F64File>(f);
  const ModeTable modes = f.binary ? readModesBinary(f, *data) : readModesText(f);

  // Shapes, grid by grid: every row streams into the reduction.
  std::unordered_map<std::string, int> index;
  for (size_t k = 0; k < f.grids.grids.size(); ++k) index.emplace(f.grids.grids[k].name, static_cast<int>(k));
  structure::GridReduction red(f.grids, req, nm, "cut");
  std::vector<char> has_w(f.grids.grids.size(), 0);
  const ShapeRow use = [&](int k, Dof d, const double* v) {
    if (d == Dof::W) has_w[k] = 1;
    for (int j = 0; j < nm; ++j) red.add(k, j, d, v[j]);
  };
  if (f.binary) {
    shapesBinary(f, *data, index, use);
  } else {
    shapesText(f, index, use);
  }
  const std::string& shapes_file = f.binary ? f.data : f.shapes_csv;
  auto needShape = [&](int k, const std::string& what) {
    if (!has_w[k])
      throw ConfigError(shapes_file, "", "no shape at grid " + f.grids.grids[k].name + ", which " + what +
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
  structure::ModalModel out = red.finish(modes.kind, modes.omega, modes.zeta, modes.gen_mass);
  out.applied = modes.applied;  // the producer's (consistent) weights, not the lumped ones
  out.weight = f.weight;
  if (f.grids.symmetric) {
    for (size_t g = 0; g < req.gear_nodes.size(); ++g) out.gear_count[g] = f.grids.grids[req.gear_nodes[g]].y != 0 ? 2.0 : 1.0;
  }

  // Saved channels first, in the file's order. Gear terms need the saved gears.
  std::vector<std::string> gear_names;
  for (int k : req.gear_nodes) gear_names.push_back(f.grids.grids[k].name);
  const int ng = static_cast<int>(req.gear_nodes.size());
  const auto gear_terms = [&](const std::string& name) {
    if (f.gears == gear_names) return;
    const std::vector<std::string> gears_only(gear_names.begin(), gear_names.end() - req.lift_inputs);
    if (req.lift_inputs > 0 && f.gears == gears_only)
      throw ConfigError(f.path, "lift", "channel " + name + " was saved without the lift's input at grid " +
                                            gear_names[gears_only.size()] +
                                            "; expected the lift at the saved gears' grids only (a saved channel has terms for "
                                            "those inputs alone: make the cuts in this config on the saved grids instead)");
    std::string saved, now;
    for (const auto& s : f.gears) saved += (saved.empty() ? "" : ", ") + s;
    for (const auto& s : gear_names) now += (now.empty() ? "" : ", ") + s;
    throw ConfigError(f.path, "gears", "channel " + name + " was saved for gears at grids [" + saved +
                                           "], the config has them at [" + now +
                                           "]; expected the same gears (or save the model again)");
  };
  const ChannelTable ch = f.binary ? channelsBinary(f, *data, ng, gear_terms) : channelsText(f, ng, gear_terms);
  const int ns = static_cast<int>(ch.names.size()), nc = out.channels();
  structure::ModalModel m = out;
  m.channel_names = ch.names;
  m.channel_units = ch.units;
  m.channel_names.insert(m.channel_names.end(), out.channel_names.begin(), out.channel_names.end());
  m.channel_units.insert(m.channel_units.end(), out.channel_units.begin(), out.channel_units.end());
  m.map_q.resize(ns + nc, nm);
  m.map_v.resize(ns + nc, nm);
  m.map_a.resize(ns + nc, nm);
  m.map_f.resize(ns + nc, ng);
  m.map_c.resize(ns + nc);
  for (int i = 0; i < ns; ++i) {
    m.map_q.row(i) = ch.q[i];
    m.map_v.row(i) = ch.v[i];
    m.map_a.row(i) = ch.a[i];
    m.map_f.row(i) = ch.f[i];
    m.map_c(i) = ch.c[i];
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
  explicit AtomicText(std::string path) : path_(std::move(path)) {}
  std::string& text() { return text_; }
  void commit() { writeFileAtomically(path_, {text_}, "the modal model's table"); }

 private:
  std::string path_, text_;
};

void numbers(std::string& out, const Eigen::Ref<const Eigen::RowVectorXd>& r) {
  for (Eigen::Index j = 0; j < r.size(); ++j) {
    out += ",";
    appendShortest(out, r(j));
  }
}


}  // namespace

namespace {


// The binary twin: the blocks the sidecar names, float64 little-endian, back to back.
void writeBinary(const std::string& path, const ModalSave& s) {
  const structure::ModalModel& m = *s.model;
  const structure::GridModel& g = *s.grids;
  AtomicText data(path);
  std::string& o = data.text();
  auto put = [&](double v) { o.append(reinterpret_cast<const char*>(&v), 8); };
  for (int j = 0; j < m.modes(); ++j) {
    for (double v : {m.omega(j), m.zeta(j), m.gen_mass(j), m.applied(j)}) put(v);
  }
  for (const structure::GridPoint& q : g.grids) {
    for (double v : {q.x, q.y, q.mass, q.mx, q.my, q.jaa, q.jbb, q.jab}) put(v);
  }
  for (Eigen::Index r = 0; r < s.shapes.rows(); ++r) {
    for (Eigen::Index j = 0; j < s.shapes.cols(); ++j) put(s.shapes(r, j));
  }
  for (const Eigen::MatrixXd* map : {&m.map_q, &m.map_v, &m.map_a, &m.map_f}) {
    for (Eigen::Index r = 0; r < map->rows(); ++r) {
      for (Eigen::Index j = 0; j < map->cols(); ++j) put((*map)(r, j));
    }
  }
  for (int c = 0; c < m.channels(); ++c) put(m.map_c(c));
  std::vector<std::string> kinds, grids, shape_grids;
  for (ModeKind k : m.kind) kinds.push_back(kindName(k));
  for (const auto& q : g.grids) grids.push_back(q.name);
  for (int k : s.shape_grids) shape_grids.push_back(g.grids[k].name);
  AtomicText side(path + ".json");
  std::string& h = side.text();
  h = "{\n  \"format\": \"taxidyn-modal\",\n  \"version\": 1,\n  \"source\": " + quote(s.source) + ",\n";
  h += "  \"gravity\": " + shortest(g.gravity) + ",\n  \"weight\": " + shortest(m.weight) + ",\n";
  h += std::string("  \"symmetric\": ") + (g.symmetric ? "true" : "false") + ",\n";
  h += "  \"gears\": " + quotedList(s.gears) + ",\n  \"kinds\": " + quotedList(kinds) + ",\n";
  h += "  \"grids\": " + quotedList(grids) + ",\n  \"shape_grids\": " + quotedList(shape_grids) + ",\n";
  h += std::string("  \"slopes\": ") + (s.slopes ? "true" : "false") + ",\n";
  h += "  \"channels\": " + quotedList(m.channel_names) + ",\n  \"units\": " + quotedList(m.channel_units) + ",\n";
  h += "  \"layout\": \"float64 little-endian blocks, row-major: modes (omega, zeta, generalized_mass, "
       "gravity_force per mode), grids (x, y, mass, mass_dx, mass_dy, j_aa, j_bb, j_ab), shapes (w[, a, b] rows "
       "of shape_grids, a value per mode), map_q, map_v, map_a (channel x mode), map_f (channel x gear), map_c\"\n}\n";
  data.commit();
  side.commit();  // last: a sidecar names only data that is complete
}

}  // namespace

void writeModalFile(const std::string& path, const ModalSave& s) {
  if (path.ends_with(".f64")) return writeBinary(path, s);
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
  h += "source = " + quote(s.source) + "\n";
  h += "gravity = " + shortest(g.gravity) + "\n";
  h += "weight = " + shortest(m.weight) + "\n";
  h += std::string("symmetric = ") + (g.symmetric ? "true" : "false") + "\n";
  h += "gears = [";
  for (size_t i = 0; i < s.gears.size(); ++i) h += (i ? ", " : "") + quote(s.gears[i]);
  h += "]\n";
  h += "modes = " + quote(names[0]) + "\ngrids = " + quote(names[1]) + "\nshapes = " + quote(names[2]) +
       "\nchannels = " + quote(names[3]) + "\n";
  modes.commit();
  grids.commit();
  shapes.commit();
  channels.commit();
  header.commit();  // last: a header names only tables that are complete
}

}  // namespace taxidyn::import
