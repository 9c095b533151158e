// readCalculix: CalculiX .frd (modes), .dat (eigenvalues) and .inp (masses) readers.
#include "taxidyn/import/calculix.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/text.hpp"

namespace taxidyn::import {

namespace {

using structure::fe::Grid;
using structure::fe::ImportSink;
using structure::fe::Mesh;
using structure::fe::PointMass;

constexpr std::string_view kBlanks = kLineBlanks;

std::string lineKey(long n) { return "line " + std::to_string(n); }

// Reads a file line by line through a large buffer (the .frd may be gigabytes): each
// line is a view into the buffer, valid until the next call.
class LineReader {
 public:
  // `what` describes the file for messages ("a CalculiX .frd results file").
  LineReader(const std::string& path, const std::string& what) : path_(path), what_(what) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) fail("", "got a directory; expected " + what);
    file_.reset(std::fopen(path.c_str(), "rb"));
    if (!file_) fail("", std::string("cannot be opened (") + std::strerror(errno) + "); expected " + what);
    // A small file gets a small buffer (the .dat, the .inp).
    const auto size = std::filesystem::file_size(path, ec);
    buf_.resize(ec ? kBuffer : std::clamp<std::size_t>(static_cast<std::size_t>(size) + 1, 4096, kBuffer));
  }

  // The next line without its newline (and CR); false at the end of the file.
  bool next(std::string_view& line) {
    for (;;) {
      const char* nl = static_cast<const char*>(std::memchr(buf_.data() + pos_, '\n', end_ - pos_));
      if (nl) {
        const std::size_t len = static_cast<std::size_t>(nl - (buf_.data() + pos_));
        line = take(len, len + 1);
        return true;
      }
      if (eof_) {
        if (pos_ == end_) return false;
        line = take(end_ - pos_, end_ - pos_);
        return true;
      }
      if (pos_ == 0 && end_ == buf_.size() && buf_.size() < kBuffer) buf_.resize(kBuffer);  // the file grew
      if (end_ - pos_ > kMaxLine)
        fail(lineKey(line_no_ + 1), "got a line longer than " + std::to_string(kMaxLine) + " bytes; expected " + what_);
      std::memmove(buf_.data(), buf_.data() + pos_, end_ - pos_);
      end_ -= pos_;
      pos_ = 0;
      const std::size_t got = std::fread(buf_.data() + end_, 1, buf_.size() - end_, file_.get());
      if (got == 0) {
        if (std::ferror(file_.get())) fail(lineKey(line_no_ + 1), "read failed; expected a readable file");
        eof_ = true;
      }
      end_ += got;
    }
  }

  long lineNo() const { return line_no_; }
  const std::string& path() const { return path_; }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const { throw ConfigError(path_, key, what); }
  // An error on the line just read.
  [[noreturn]] void failHere(const std::string& what) const { fail(lineKey(line_no_), what); }

 private:
  static constexpr std::size_t kBuffer = std::size_t{1} << 20;
  static constexpr std::size_t kMaxLine = 65536;

  std::string_view take(std::size_t len, std::size_t advance) {
    std::string_view l(buf_.data() + pos_, len);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    pos_ += advance;
    ++line_no_;
    return l;
  }

  struct Closer {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::string path_, what_;
  std::unique_ptr<std::FILE, Closer> file_;
  std::vector<char> buf_;
  std::size_t pos_ = 0, end_ = 0;
  bool eof_ = false;
  long line_no_ = 0;
};

// Columns `from`..`from + width − 1` (1-based) of `line`, clipped to its length.
std::string_view column(std::string_view line, std::size_t from, std::size_t width) {
  if (line.size() < from) return {};
  return line.substr(from - 1, width);
}

bool parseLong(std::string_view s, long& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::string upper(std::string_view s) {
  std::string u(s);
  for (char& c : u) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return u;
}

// A finite number from a field, or an error on the reader's current line naming `what`.
double number(const LineReader& r, std::string_view field, const std::string& what) {
  const std::string_view f = trim(field, kBlanks);
  double v = 0;
  switch (parseNumber(f, v)) {
    case Parsed::Finite:
      return v;
    case Parsed::NotFinite:
      r.failHere("got '" + shown(f) + "' for " + what + "; expected a finite number");
    case Parsed::NotNumber:
      break;
  }
  r.failHere("got '" + shown(f) + "' for " + what + "; expected a number");
}

// Grid id → index in the .frd's node block: a flat table when the ids are dense
// enough, else a hash map.
class NodeIndex {
 public:
  void build(const std::vector<Grid>& grids) {
    long max_id = 0;
    for (const Grid& g : grids) max_id = std::max(max_id, g.id);
    dense_ = max_id <= 4 * static_cast<long>(grids.size()) + 1024;
    if (dense_) {
      table_.assign(static_cast<std::size_t>(max_id) + 1, -1);
      for (std::size_t i = 0; i < grids.size(); ++i) table_[static_cast<std::size_t>(grids[i].id)] = static_cast<int>(i);
    } else {
      for (std::size_t i = 0; i < grids.size(); ++i) map_[grids[i].id] = static_cast<int>(i);
    }
  }
  // The index, or −1 when the id is not a grid.
  int find(long id) const {
    if (dense_) return id >= 0 && id < static_cast<long>(table_.size()) ? table_[static_cast<std::size_t>(id)] : -1;
    const auto it = map_.find(id);
    return it == map_.end() ? -1 : it->second;
  }

 private:
  bool dense_ = true;
  std::vector<int> table_;
  std::unordered_map<long, int> map_;
};

// ---------------------------------------------------------------------------------
// .dat: the eigenvalue table.

struct Eigenvalue {
  long mode;
  double lambda;
  long line;
};

std::vector<Eigenvalue> readDat(const std::string& path) {
  const std::string what = "a CalculiX .dat file with the eigenvalue table of a *FREQUENCY step";
  LineReader r(path, what);
  std::vector<Eigenvalue> rows;
  std::string_view line;
  int tables = 0;
  bool in_table = false, empty = true;
  while (r.next(line)) {
    empty = false;
    const std::string_view t = trim(line, kBlanks);
    if (t == "E I G E N V A L U E   O U T P U T") {
      if (++tables > 1)
        r.failHere("got a second eigenvalue table; expected one (the .dat of one *FREQUENCY step)");
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    // Rows: mode number, eigenvalue, then ω, f and the imaginary part.
    std::vector<std::string_view> tok;
    for (std::size_t i = 0; i < t.size();) {
      const std::size_t b = t.find_first_not_of(kBlanks, i);
      if (b == std::string_view::npos) break;
      const std::size_t e = std::min(t.find_first_of(kBlanks, b), t.size());
      tok.push_back(t.substr(b, e - b));
      i = e;
    }
    long mode = 0;
    if (tok.empty() || !parseLong(tok[0], mode)) {
      if (!rows.empty()) in_table = false;  // the table ends at its first line that is not a row
      continue;
    }
    if (tok.size() < 2) r.failHere("got '" + shown(t) + "'; expected a mode number and its eigenvalue");
    const double lambda = number(r, tok[1], "the eigenvalue of mode " + std::to_string(mode));
    const long expected = rows.empty() ? 1 : rows.back().mode + 1;
    if (mode != expected)
      r.failHere("got mode " + std::to_string(mode) + "; expected mode " + std::to_string(expected) +
                 " (rows numbered 1, 2, ...)");
    rows.push_back({mode, lambda, r.lineNo()});
  }
  if (empty) r.fail("", "got an empty file; expected " + what);
  if (rows.empty()) r.fail(lineKey(r.lineNo()), "got no eigenvalue table; expected " + what);
  return rows;
}

// ---------------------------------------------------------------------------------
// .inp: nodes, elements, sets, materials, sections, masses.

struct InpNode {
  double x, y, z;
  long line;
};

struct InpElement {
  std::string type;  // upper case
  std::vector<long> nodes;
  long line;
};

struct Section {
  std::string elset, material, kind;  // kind: RECT, PIPE, or the keyword of a section not lumped
  std::vector<double> dims;
  double n1[3] = {0, 1, 0};
  bool lumped;
  long line;
};

struct MassCard {
  std::string elset;
  double mass;
  long line;
};

struct Deck {
  std::map<long, InpNode> nodes;
  std::map<long, InpElement> elements;
  std::map<std::string, std::vector<long>> elsets;  // element ids, by upper-case name
  std::map<std::string, std::optional<double>> densities;  // by material
  std::vector<Section> sections;
  std::vector<MassCard> masses;
  std::vector<std::string> unseen;
  bool section_forces = false;  // *EL FILE, SECTION FORCES
};

struct Keyword {
  std::string name;                                  // upper case, e.g. "BEAM SECTION"
  std::vector<std::pair<std::string, std::string>> params;  // upper-case key, value as written
  std::string param(const std::string& key) const {
    for (const auto& [k, v] : params)
      if (k == key) return v;
    return {};
  }
  bool has(const std::string& key) const {
    for (const auto& p : params)
      if (p.first == key) return true;
    return false;
  }
};

std::vector<std::string_view> splitCommas(std::string_view line) {
  std::vector<std::string_view> out;
  for (;;) {
    const std::size_t c = line.find(',');
    out.push_back(trim(line.substr(0, c), kBlanks));
    if (c == std::string_view::npos) break;
    line.remove_prefix(c + 1);
  }
  if (out.size() > 1 && out.back().empty()) out.pop_back();  // a trailing comma
  return out;
}

Keyword parseKeyword(std::string_view text) {
  Keyword k;
  const auto parts = splitCommas(text.substr(1));
  k.name = upper(parts[0]);
  for (std::size_t i = 1; i < parts.size(); ++i) {
    if (parts[i].empty()) continue;
    const std::size_t eq = parts[i].find('=');
    if (eq == std::string_view::npos)
      k.params.emplace_back(upper(parts[i]), "");
    else
      k.params.emplace_back(upper(trim(parts[i].substr(0, eq), kBlanks)), std::string(trim(parts[i].substr(eq + 1), kBlanks)));
  }
  return k;
}

// Nodes per element of the types whose mass is lumped (data lines continue until
// these are read); other types continue only after a trailing comma.
int nodesOf(const std::string& type) {
  if (type == "MASS") return 1;
  if (type == "B31" || type == "B31R") return 2;
  if (type == "B32" || type == "B32R") return 3;
  return 0;
}

Deck readInp(const std::string& path) {
  const std::string what = "a CalculiX input deck (.inp)";
  LineReader r(path, what);
  Deck d;
  std::string_view raw;
  std::string keyword_text;  // a keyword line with its continuations
  Keyword kw;
  int data_line = 0;  // data lines read under the current keyword
  long kw_line = 0;
  std::string material;  // of the last *MATERIAL
  InpElement* open_element = nullptr;  // an element whose node list continues
  long open_element_id = 0;
  bool empty = true;
  bool continuing_keyword = false;
  const auto where = [&](long line) { return path + ":" + std::to_string(line); };

  const auto startKeyword = [&]() {
    kw = parseKeyword(keyword_text);
    kw_line = r.lineNo();
    data_line = 0;
    open_element = nullptr;
    if (kw.name == "MATERIAL") {
      material = upper(kw.param("NAME"));
      if (material.empty()) r.failHere("got *MATERIAL without NAME; expected *MATERIAL, NAME=...");
      d.densities.emplace(material, std::nullopt);
    } else if (kw.name == "INCLUDE") {
      d.unseen.push_back("*INCLUDE, INPUT=" + shown(kw.param("INPUT")) + " (" + where(kw_line) +
                         "): not followed; its masses are not read");
    } else if (kw.name == "EL FILE" && kw.has("SECTION FORCES")) {
      d.section_forces = true;
    } else if (kw.name == "SOLID SECTION" || kw.name == "SHELL SECTION" || kw.name == "MEMBRANE SECTION" ||
               kw.name == "BEAM GENERAL SECTION" ||
               (kw.name == "BEAM SECTION" && upper(kw.param("SECTION")) != "RECT" &&
                upper(kw.param("SECTION")) != "PIPE")) {
      Section s;
      s.elset = upper(kw.param("ELSET"));
      s.material = upper(kw.param("MATERIAL"));
      s.kind = "*" + kw.name + (kw.has("SECTION") ? ", SECTION=" + upper(kw.param("SECTION")) : "");
      s.lumped = false;
      s.line = kw_line;
      d.sections.push_back(s);
    } else if (kw.name == "BEAM SECTION") {
      Section s;
      s.elset = upper(kw.param("ELSET"));
      s.material = upper(kw.param("MATERIAL"));
      s.kind = upper(kw.param("SECTION"));
      s.lumped = true;
      s.line = kw_line;
      if (s.elset.empty() || s.material.empty())
        r.failHere("got *BEAM SECTION without ELSET or MATERIAL; expected *BEAM SECTION, ELSET=..., MATERIAL=..., SECTION=...");
      d.sections.push_back(s);
    } else if (kw.name == "ELEMENT") {
      if (kw.param("TYPE").empty()) r.failHere("got *ELEMENT without TYPE; expected *ELEMENT, TYPE=...");
    } else if (kw.name == "MASS") {
      if (kw.param("ELSET").empty()) r.failHere("got *MASS without ELSET; expected *MASS, ELSET=...");
    } else if (kw.name == "ELSET") {
      if (kw.param("ELSET").empty()) r.failHere("got *ELSET without ELSET=; expected *ELSET, ELSET=...");
      d.elsets[upper(kw.param("ELSET"))];
    }
  };

  while (r.next(raw)) {
    empty = false;
    const std::string_view line = trim(raw, kBlanks);
    if (line.starts_with("**")) continue;
    if (continuing_keyword) {  // a keyword line that ended with a comma goes on here
      keyword_text += std::string(line);
      continuing_keyword = !line.empty() && line.back() == ',';
      if (!continuing_keyword) startKeyword();
      continue;
    }
    if (line.empty()) continue;
    if (line.front() == '*') {
      keyword_text = std::string(line);
      continuing_keyword = line.back() == ',';
      if (!continuing_keyword) startKeyword();
      continue;
    }
    ++data_line;
    const auto fields = splitCommas(line);
    const auto num = [&](std::size_t i, const std::string& what_field) {
      return i < fields.size() && !fields[i].empty() ? number(r, fields[i], what_field) : 0.0;
    };
    const auto id = [&](std::string_view f, const std::string& what_field) {
      long v = 0;
      if (!parseLong(f, v) || v <= 0)
        r.failHere("got '" + shown(f) + "' for " + what_field + "; expected a positive integer");
      return v;
    };
    if (kw.name == "NODE") {
      const long n = id(fields[0], "a node number");
      const InpNode node{num(1, "x"), num(2, "y"), num(3, "z"), r.lineNo()};
      if (!d.nodes.emplace(n, node).second)
        r.failHere("got node " + std::to_string(n) + " again (first at line " + std::to_string(d.nodes[n].line) +
                   "); expected each node once");
    } else if (kw.name == "ELEMENT") {
      std::size_t first = 0;
      if (!open_element) {
        open_element_id = id(fields[0], "an element number");
        auto [it, fresh] = d.elements.emplace(open_element_id, InpElement{upper(kw.param("TYPE")), {}, r.lineNo()});
        if (!fresh)
          r.failHere("got element " + std::to_string(open_element_id) + " again (first at line " +
                     std::to_string(it->second.line) + "); expected each element once");
        open_element = &it->second;
        const std::string elset = upper(kw.param("ELSET"));
        if (!elset.empty()) d.elsets[elset].push_back(open_element_id);
        first = 1;
      }
      for (std::size_t i = first; i < fields.size(); ++i)
        if (!fields[i].empty()) open_element->nodes.push_back(id(fields[i], "a node of element " + std::to_string(open_element_id)));
      const int need = nodesOf(open_element->type);
      const bool more = line.back() == ',' || (need > 0 && static_cast<int>(open_element->nodes.size()) < need);
      if (need > 0 && static_cast<int>(open_element->nodes.size()) > need)
        r.failHere("got " + std::to_string(open_element->nodes.size()) + " nodes for element " +
                   std::to_string(open_element_id) + " of type " + open_element->type + "; expected " + std::to_string(need));
      if (!more) open_element = nullptr;
    } else if (kw.name == "ELSET") {
      auto& set = d.elsets[upper(kw.param("ELSET"))];
      if (kw.has("GENERATE")) {
        const long a = id(fields[0], "the first element"), b = fields.size() > 1 ? id(fields[1], "the last element") : a;
        const long step = fields.size() > 2 ? id(fields[2], "the increment") : 1;
        if (b < a || (b - a) / step > 10'000'000)
          r.failHere("got the range " + std::to_string(a) + " to " + std::to_string(b) +
                     "; expected first ≤ last and at most 10^7 elements");
        for (long e = a; e <= b; e += step) set.push_back(e);
      } else {
        for (std::string_view f : fields) {
          if (f.empty()) continue;
          long e = 0;
          if (parseLong(f, e)) {
            set.push_back(e);
          } else {
            const auto other = d.elsets.find(upper(f));
            if (other == d.elsets.end())
              r.failHere("got '" + shown(f) + "'; expected an element number or a set defined earlier");
            const std::vector<long> copy = other->second;
            set.insert(set.end(), copy.begin(), copy.end());
          }
        }
      }
    } else if (kw.name == "DENSITY") {
      if (material.empty()) r.failHere("got *DENSITY outside a material; expected it after *MATERIAL, NAME=...");
      if (data_line == 1) {
        const double rho = num(0, "the density");
        if (rho < 0) r.failHere("got density " + shown(fields[0]) + "; expected a density ≥ 0");
        d.densities[material] = rho;
      } else {
        d.unseen.push_back("*DENSITY of material " + shown(material) + " (" + where(r.lineNo()) +
                           "): temperature-dependent; the first value is used");
      }
    } else if (kw.name == "BEAM SECTION" && d.sections.back().lumped) {
      Section& s = d.sections.back();
      if (data_line == 1) {
        for (std::size_t i = 0; i < fields.size(); ++i) s.dims.push_back(num(i, "a section dimension"));
        const std::size_t need = 2;
        if (s.dims.size() < need || s.dims[0] <= 0 || s.dims[1] <= 0 || (s.kind == "PIPE" && s.dims[1] > s.dims[0]))
          r.failHere("got '" + shown(line) + "'; expected " +
                     (s.kind == "RECT" ? std::string("the sides a, b > 0") : std::string("outer radius r > 0 and thickness 0 < t ≤ r")));
      } else if (data_line == 2) {
        for (int i = 0; i < 3; ++i) s.n1[i] = num(static_cast<std::size_t>(i), "the direction line");
      }
    } else if (kw.name == "MASS") {
      if (data_line == 1) {
        const double m = num(0, "the mass");
        if (m < 0) r.failHere("got mass " + shown(fields[0]) + "; expected a mass ≥ 0");
        d.masses.push_back({upper(kw.param("ELSET")), m, kw_line});
      }
    }
  }
  if (empty) r.fail("", "got an empty file; expected " + what);
  return d;
}

// The mesh's masses from the deck; also the sign s of each grid's section forces
// (+1, −1; 0 when unknown). Errors name the .inp.
struct InpMasses {
  std::vector<PointMass> masses;
  std::vector<std::string> unseen;
  std::vector<signed char> sign;  // by grid index
  bool section_forces;
};

[[noreturn]] void inpFail(const std::string& path, long line, const std::string& what) {
  throw ConfigError(path, lineKey(line), what);
}

InpMasses lumpMasses(const std::string& path, const Deck& d, const std::vector<Grid>& grids,
                     const std::vector<long>& grid_lines, const std::string& frd, const NodeIndex& index) {
  const auto fail = [&](long line, const std::string& what) { inpFail(path, line, what); };
  // The files describe the same model: every grid of the .frd is a node of the deck, at
  // the same place (to the .frd's 6 digits).
  double extent = 0;
  for (const Grid& g : grids) extent = std::max({extent, std::abs(g.x), std::abs(g.y), std::abs(g.z)});
  for (std::size_t i = 0; i < grids.size(); ++i) {
    const Grid& g = grids[i];
    const auto it = d.nodes.find(g.id);
    if (it == d.nodes.end())
      throw ConfigError(frd, lineKey(grid_lines[i]),
                        "got node " + std::to_string(g.id) + ", which " + path +
                            " does not define; expected the .frd and .inp of the same model");
    const InpNode& n = it->second;
    const double a[3] = {g.x, g.y, g.z}, b[3] = {n.x, n.y, n.z};
    for (int c = 0; c < 3; ++c)
      if (!(std::abs(a[c] - b[c]) <= 1e-5 * std::abs(b[c]) + 1e-9 * extent))
        fail(n.line, "got node " + std::to_string(g.id) + " at a place other than in " + frd + " (line " +
                         std::to_string(grid_lines[i]) + "); expected the .frd and .inp of the same model");
  }

  std::vector<double> m(grids.size(), 0), ixx(grids.size(), 0), iyy(grids.size(), 0);
  std::vector<signed char> sign(grids.size(), 0);
  std::vector<bool> signed_by_beam(grids.size(), false);
  const auto gridOf = [&](long node, long id, long line) {
    const int g = index.find(node);
    if (g < 0)
      fail(line, "got node " + std::to_string(node) + " of element " + std::to_string(id) + ", which is not in " + frd +
                     "'s node block; expected the nodes of masses to be grids (*NODE FILE, OUTPUT=2D)");
    return g;
  };
  const auto elset = [&](const std::string& name, long line) -> const std::vector<long>& {
    const auto it = d.elsets.find(name);
    if (it == d.elsets.end()) fail(line, "got ELSET=" + shown(name) + "; expected an element set the deck defines");
    return it->second;
  };
  const auto element = [&](long id, long line) -> const InpElement& {
    const auto it = d.elements.find(id);
    if (it == d.elements.end()) fail(line, "got element " + std::to_string(id) + " in a set; expected an element the deck defines");
    return it->second;
  };
  const auto density = [&](const std::string& material, long line) {
    const auto it = d.densities.find(material);
    if (it == d.densities.end()) fail(line, "got MATERIAL=" + shown(material) + "; expected a material the deck defines");
    return it->second.value_or(0.0);
  };

  for (const MassCard& c : d.masses)
    for (long id : elset(c.elset, c.line)) {
      const InpElement& e = element(id, c.line);
      if (e.type != "MASS")
        fail(c.line, "got element " + std::to_string(id) + " of type " + shown(e.type) + " in *MASS, ELSET=" + shown(c.elset) +
                         "; expected TYPE=MASS elements");
      if (e.nodes.size() != 1)
        fail(e.line, "got " + std::to_string(e.nodes.size()) + " nodes for element " + std::to_string(id) +
                         " of type MASS; expected 1");
      m[static_cast<std::size_t>(gridOf(e.nodes[0], id, e.line))] += c.mass;
    }

  std::vector<std::string> unseen = d.unseen;
  for (const Section& s : d.sections) {
    const double rho = s.material.empty() ? 0.0 : density(s.material, s.line);
    const std::vector<long>& set = elset(s.elset, s.line);
    if (!s.lumped) {
      if (rho > 0)
        unseen.push_back(shown(s.kind) + ", ELSET=" + shown(s.elset) + " (" + path + ":" + std::to_string(s.line) + "): " +
                         std::to_string(set.size()) + " elements of density " + std::to_string(rho) + " not lumped");
      continue;
    }
    if (s.dims.size() < 2) fail(s.line, "got *BEAM SECTION without its line of dimensions; expected one after it");
    double area = 0, polar = 0;
    if (s.kind == "RECT") {
      const double a = s.dims[0], b = s.dims[1];
      area = a * b;
      polar = a * b * (a * a + b * b) / 12;
    } else {  // PIPE: outer radius r, thickness t
      const double r = s.dims[0], ri = s.dims[0] - s.dims[1];
      area = std::numbers::pi * (r * r - ri * ri);
      polar = std::numbers::pi / 2 * (r * r * r * r - ri * ri * ri * ri);
    }
    for (long id : set) {
      const InpElement& e = element(id, s.line);
      const int n = nodesOf(e.type);
      if (n < 2)
        fail(s.line, "got element " + std::to_string(id) + " of type " + shown(e.type) +
                         " in *BEAM SECTION; expected beam elements B31, B32 or B32R");
      if (static_cast<int>(e.nodes.size()) != n)
        fail(e.line, "got " + std::to_string(e.nodes.size()) + " nodes for element " + std::to_string(id) +
                         " of type " + e.type + "; expected " + std::to_string(n));
      int g[3];
      for (int k = 0; k < n; ++k) g[k] = gridOf(e.nodes[static_cast<std::size_t>(k)], id, e.line);
      const Grid& a = grids[static_cast<std::size_t>(g[0])];
      const Grid& b = grids[static_cast<std::size_t>(g[n - 1])];
      const double ex = b.x - a.x, ey = b.y - a.y, ez = b.z - a.z;
      const double len = std::sqrt(ex * ex + ey * ey + ez * ez);
      if (!(len > 0)) fail(e.line, "got element " + std::to_string(id) + " of zero length; expected distinct end nodes");
      const double u[3] = {ex / len, ey / len, ez / len};
      const double share2[2] = {0.5, 0.5}, share3[3] = {1.0 / 6, 2.0 / 3, 1.0 / 6};
      const double* share = n == 2 ? share2 : share3;
      const double mass = rho * area * len, rotary = rho * polar * len;
      if (!std::isfinite(mass) || !std::isfinite(rotary))
        fail(s.line, "got element " + std::to_string(id) + " of mass " + std::to_string(mass) + " and rotary inertia " +
                         std::to_string(rotary) + "; expected finite values (density, dimensions, length)");
      // Local 2 = e × n1 (n1 made normal to e): its vertical component's sign.
      const double* n1 = s.n1;
      const double n2z = u[0] * n1[1] - u[1] * n1[0];
      const double n1e = n1[0] * u[0] + n1[1] * u[1] + n1[2] * u[2];
      const double n1n = std::sqrt(std::max(0.0, n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2] - n1e * n1e));
      const signed char s_el = n1n > 0 && std::abs(n2z) > 0.9 * n1n ? (n2z > 0 ? 1 : -1) : 2;
      for (int k = 0; k < n; ++k) {
        const auto i = static_cast<std::size_t>(g[k]);
        m[i] += share[k] * mass;
        ixx[i] += share[k] * rotary * u[0] * u[0];
        iyy[i] += share[k] * rotary * u[1] * u[1];
        if (!signed_by_beam[i]) {
          sign[i] = s_el;
          signed_by_beam[i] = true;
        } else if (sign[i] != s_el) {
          sign[i] = 2;
        }
      }
    }
  }
  InpMasses out;
  for (std::size_t i = 0; i < grids.size(); ++i) {
    if (!std::isfinite(m[i]) || !std::isfinite(ixx[i]) || !std::isfinite(iyy[i]))
      throw ConfigError(path, "", "got a total mass or rotary inertia at node " + std::to_string(grids[i].id) +
                                      " that is not finite; expected finite masses");
    if (sign[i] == 2) sign[i] = 0;  // disagreeing or vertical direction lines: no section force
    if (m[i] != 0 || ixx[i] != 0 || iyy[i] != 0) {
      PointMass p;
      p.grid = grids[i].id;
      p.mass = m[i];
      p.ixx = ixx[i];
      p.iyy = iyy[i];
      out.masses.push_back(p);
    }
  }
  // Nodes with no beam keep +1 (a STRESS value there is not expected anyway).
  for (std::size_t i = 0; i < grids.size(); ++i)
    if (!signed_by_beam[i]) sign[i] = 1;
  out.unseen = std::move(unseen);
  out.sign = std::move(sign);
  out.section_forces = d.section_forces;
  return out;
}

// ---------------------------------------------------------------------------------
// .frd

// One result block's layout: the data columns wanted, by name.
struct BlockColumns {
  int count = 0;               // data columns (components the file writes)
  std::vector<std::string> names;
};

class FrdReader {
 public:
  FrdReader(const CalculixFiles& files, ImportSink& sink)
      : files_(files), sink_(sink), r_(files.frd, "a CalculiX .frd results file of a *FREQUENCY step") {}

  void run() {
    if (!files_.dat.empty()) eigen_ = readDat(files_.dat);
    std::string_view line;
    bool any = false;
    while (r_.next(line)) {
      any = true;
      const std::string_view key = leadKey(line);
      if (key == "9999") return finish();
      if (key == "2C") {
        readNodes(line);
      } else if (key == "3C") {
        skipBlock("the element block");
      } else if (key == "100CL") {
        result(line);
      } else if (key.starts_with("1") && key.size() > 1 && (key[1] == 'C' || key[1] == 'U' || key[1] == 'P')) {
        // Header (1C, 1U...) and parameter (1P...) lines.
      } else if (trim(line, kBlanks).empty()) {
      } else {
        r_.failHere("got '" + shown(line) + "'; expected a record of a .frd file (1C, 1U, 2C, 3C, 1P, 100CL or 9999)");
      }
    }
    if (!any) r_.fail("", "got an empty file; expected a CalculiX .frd results file of a *FREQUENCY step");
    r_.fail(lineKey(r_.lineNo()), "got the end of the file; expected 9999 (the .frd's last line): is the file truncated?");
  }

 private:
  // The record type: the first word of the line ("2C", "100CL", "-1", "1PSTEP").
  static std::string_view leadKey(std::string_view line) {
    const std::size_t b = line.find_first_not_of(' ');
    if (b == std::string_view::npos) return {};
    std::size_t e = line.find_first_of(' ', b);
    std::string_view k = line.substr(b, e == std::string_view::npos ? std::string_view::npos : e - b);
    // Data records are followed directly by a number in the short format: " -1    1...".
    if (k.size() > 2 && k[0] == '-' && (k[1] >= '1' && k[1] <= '5')) k = k.substr(0, 2);
    return k;
  }

  // The node-id width of a format flag (0: 5 columns, 1: 10).
  int idWidth(std::string_view flag_field, const char* what) {
    long f = -1;
    parseLong(trim(flag_field, kBlanks), f);
    if (f != 0 && f != 1)
      r_.failHere("got format flag '" + shown(trim(flag_field, kBlanks)) + "' in " + what +
                  "; expected 0 or 1 (ASCII .frd, short or long node numbers)");
    return f == 0 ? 5 : 10;
  }

  long count(std::string_view field, const char* what) {
    long n = -1;
    if (!parseLong(trim(field, kBlanks), n) || n < 0)
      r_.failHere("got '" + shown(trim(field, kBlanks)) + "' for " + what + "; expected a count ≥ 0");
    return n;
  }

  long nodeId(std::string_view line, int width) {
    long id = 0;
    const std::string_view f = trim(column(line, 4, static_cast<std::size_t>(width)), kBlanks);
    if (!parseLong(f, id) || id <= 0)
      r_.failHere("got node number '" + shown(f) + "' in columns 4–" + std::to_string(3 + width) +
                  "; expected a positive integer");
    return id;
  }

  // Columns of value k (0-based) on a data line with ids of `width`.
  static std::size_t valueColumn(int width, int k) { return static_cast<std::size_t>(4 + width + 12 * k); }

  // `n` values from a data line.
  void values(std::string_view line, int width, int n, double* out) {
    const std::size_t need = valueColumn(width, n) - 1;
    if (line.size() < need)
      r_.failHere("got " + std::to_string(line.size()) + " characters; expected " + std::to_string(need) +
                  " (a node number and " + std::to_string(n) + " 12-column fields)");
    if (!trim(line.substr(need), kBlanks).empty())
      r_.failHere("got '" + shown(trim(line.substr(need), kBlanks)) + "' after column " + std::to_string(need) +
                  "; expected " + std::to_string(n) + " 12-column fields");
    for (int k = 0; k < n; ++k) {
      const std::size_t c = valueColumn(width, k);
      const std::string_view field = line.substr(c - 1, 12);
      // The message only when needed: this is the reader's inner loop.
      if (parseNumber(trim(field, kBlanks), out[k]) != Parsed::Finite)
        number(r_, field, "the field in columns " + std::to_string(c) + "–" + std::to_string(c + 11));
    }
  }

  void readNodes(std::string_view head) {
    if (!grids_.empty() || nodes_read_) r_.failHere("got a second node block; expected one");
    const long declared = count(column(head, 25, 12), "the node count (columns 25–36)");
    const int width = idWidth(column(head, 74, 2), "the node block");
    std::string_view line;
    while (r_.next(line)) {
      const std::string_view key = leadKey(line);
      if (key == "-3") {
        if (static_cast<long>(grids_.size()) != declared)
          r_.failHere("got " + std::to_string(grids_.size()) + " nodes; expected " + std::to_string(declared) +
                      " (the node block's count)");
        nodes_read_ = true;
        index_.build(grids_);
        // Duplicates: the index keeps the last one of an id.
        for (std::size_t i = 0; i < grids_.size(); ++i) {
          const auto last = static_cast<std::size_t>(index_.find(grids_[i].id));
          if (last != i)
            r_.fail(lineKey(grid_lines_[last]), "got node " + std::to_string(grids_[i].id) + " again (first at line " +
                                                    std::to_string(grid_lines_[i]) + "); expected each node once");
        }
        return;
      }
      if (key != "-1") r_.failHere("got '" + shown(line) + "'; expected a node line (-1) or the block's end (-3)");
      Grid g;
      g.id = nodeId(line, width);
      double xyz[3];
      values(line, width, 3, xyz);
      g.x = xyz[0], g.y = xyz[1], g.z = xyz[2];
      grids_.push_back(g);
      grid_lines_.push_back(r_.lineNo());
    }
    truncated("the node block");
  }

  [[noreturn]] void truncated(const char* what) {
    r_.fail(lineKey(r_.lineNo()), std::string("got the end of the file in ") + what +
                                      "; expected its end (-3): is the file truncated?");
  }

  void skipBlock(const char* what) {
    std::string_view line;
    while (r_.next(line)) {
      const std::string_view key = leadKey(line);
      if (key == "-3") return;
      if (key != "-1" && key != "-2")
        r_.failHere("got '" + shown(line) + "' in " + what + "; expected data lines (-1, -2) or its end (-3)");
    }
    truncated(what);
  }

  void emitMesh() {
    if (mesh_sent_) return;
    if (!nodes_read_) r_.failHere("got a result block before the node block (2C); expected the node block first");
    Mesh mesh;
    mesh.grids = grids_;
    sign_.assign(grids_.size(), 1);
    if (!files_.inp.empty()) {
      const Deck deck = readInp(files_.inp);
      InpMasses m = lumpMasses(files_.inp, deck, grids_, grid_lines_, files_.frd, index_);
      mesh.masses = std::move(m.masses);
      mesh.unseen_mass = std::move(m.unseen);
      sign_ = std::move(m.sign);
      use_stress_ = m.section_forces;
    }
    sink_.mesh(mesh);
    mesh_sent_ = true;
    seen_.assign(grids_.size(), 0);
    in_first_.assign(grids_.size(), 0);
  }

  // A result block: its 100CL line has just been read.
  void result(std::string_view head) {
    emitMesh();
    long type = -1;
    parseLong(trim(column(head, 57, 2), kBlanks), type);
    if (type != 2)
      r_.failHere("got a result block of analysis type '" + shown(trim(column(head, 57, 2), kBlanks)) +
                  "' (columns 57–58; 0 is a static step); expected 2, the modes of a *FREQUENCY step");
    long mode = 0;
    if (!parseLong(trim(column(head, 59, 5), kBlanks), mode) || mode <= 0)
      r_.failHere("got mode number '" + shown(trim(column(head, 59, 5), kBlanks)) +
                  "' (columns 59–63); expected a positive integer");
    const double f_frd = number(r_, column(head, 13, 12), "the frequency (columns 13–24)");
    const long declared = count(column(head, 25, 12), "the node count (columns 25–36)");
    const int width = idWidth(column(head, 74, 2), "the 100CL line");

    if (!in_mode_ || mode != mode_number_) {
      if (in_mode_) closeMode();
      if (modes_ > 0 && mode <= mode_number_)
        r_.failHere("got mode " + std::to_string(mode) + " after mode " + std::to_string(mode_number_) +
                    "; expected increasing mode numbers (the modes of one *FREQUENCY step)");
      beginMode(mode, f_frd);
    }

    // -4: the block's name and component count; -5: the components.
    std::string_view line;
    if (!r_.next(line) || leadKey(line) != "-4")
      r_.failHere("got '" + shown(line) + "'; expected the block's -4 line");
    const std::string name(trim(column(line, 6, 8), kBlanks));
    const std::string name_line = lineKey(r_.lineNo());
    const long comps = count(column(line, 14, 5), "the component count (columns 14–18)");
    if (comps > 1000) r_.failHere("got " + std::to_string(comps) + " components; expected at most 1000");
    std::vector<std::string> columns;
    for (long c = 0; c < comps; ++c) {
      if (!r_.next(line)) truncated("a result block's header");
      if (leadKey(line) != "-5")
        r_.failHere("got '" + shown(line) + "'; expected component line " + std::to_string(c + 1) + " of " +
                    std::to_string(comps) + " (-5)");
      long exist = 0;
      parseLong(trim(column(line, 34, 5), kBlanks), exist);
      if (exist != 1) columns.emplace_back(trim(column(line, 6, 8), kBlanks));  // 1: computed, not written
    }
    if (name == "DISP") {
      if (disp_done_) r_.fail(name_line, "got a second DISP block for mode " + std::to_string(mode) + "; expected one");
      readDisp(columns, declared, width);
      disp_done_ = true;
    } else if (name == "STRESS" && use_stress_) {
      if (!disp_done_)
        r_.fail(name_line, "got the STRESS block of mode " + std::to_string(mode) + " before its DISP block; expected DISP first");
      if (stress_done_) r_.fail(name_line, "got a second STRESS block for mode " + std::to_string(mode) + "; expected one");
      readStress(columns, declared, width);
      stress_done_ = true;
    } else {
      skipData(static_cast<int>(columns.size()), width, declared);
    }
  }

  void beginMode(long number, double f_frd) {
    double f = f_frd;
    if (!eigen_.empty()) {
      if (static_cast<std::size_t>(modes_) >= eigen_.size())
        r_.failHere("got mode " + std::to_string(number) + ", but " + files_.dat + " has " +
                    std::to_string(eigen_.size()) + " eigenvalues; expected the .frd and .dat of the same run");
      const Eigenvalue& e = eigen_[static_cast<std::size_t>(modes_)];
      if (e.mode != number)
        r_.failHere("got mode " + std::to_string(number) + " as the " + std::to_string(modes_ + 1) + "th mode, but " +
                    files_.dat + " line " + std::to_string(e.line) + " has mode " + std::to_string(e.mode) +
                    "; expected the .frd and .dat of the same run");
      const double fd = std::copysign(std::sqrt(std::abs(e.lambda)), e.lambda) / (2 * std::numbers::pi);
      // The .frd writes a negative eigenvalue's frequency as 0, 6 digits at least.
      if (!(std::abs(f_frd - std::max(fd, 0.0)) <= 1e-5 * std::max(std::abs(f_frd), std::abs(fd))))
        r_.failHere("got frequency " + std::to_string(f_frd) + " Hz for mode " + std::to_string(number) + ", but " +
                    files_.dat + " line " + std::to_string(e.line) + " gives " + std::to_string(fd) +
                    " Hz; expected them to agree to 1e-5 (mismatched files?)");
      f = fd;
    }
    sink_.beginMode(static_cast<int>(std::min<long>(number, 1L << 30)), f);
    in_mode_ = true;
    disp_done_ = stress_done_ = false;
    mode_number_ = number;
    ++modes_;
  }

  void closeMode() {
    if (!disp_done_)
      r_.failHere("got mode " + std::to_string(mode_number_) + " without a DISP block; expected *NODE FILE with U");
    sink_.endMode();
    in_mode_ = false;
  }

  void finish() {
    if (!mesh_sent_ || modes_ == 0)
      r_.failHere("got the end of the results (9999) with no mode; expected the modes of a *FREQUENCY step (100CL blocks)");
    closeMode();
    if (!eigen_.empty() && static_cast<std::size_t>(modes_) != eigen_.size())
      r_.failHere("got " + std::to_string(modes_) + " modes, but " + files_.dat + " has " +
                  std::to_string(eigen_.size()) + " eigenvalues; expected the .frd and .dat of the same run");
    sink_.end();
  }

  int columnOf(const std::vector<std::string>& cols, const char* name) {
    for (std::size_t i = 0; i < cols.size(); ++i)
      if (cols[i] == name) return static_cast<int>(i);
    r_.failHere(std::string("got a block without component ") + name + "; expected it");
  }

  // Reads the data lines of a block: each node once, each a grid; calls `use` with the
  // grid index and the values.
  // The block's node count against its 100CL line's (at its -3 line).
  void checkDeclared(long n, long declared) {
    if (n != declared)
      r_.failHere("got " + std::to_string(n) + " node lines; expected " + std::to_string(declared) +
                  " (the 100CL line's count)");
  }

  template <class Use>
  long readData(int ncols, int width, Use use) {
    if (ncols > 1000) r_.failHere("got " + std::to_string(ncols) + " components; expected at most 1000");
    ++stamp_;
    std::vector<double>& v = row_;
    v.resize(static_cast<std::size_t>(std::max(ncols, 1)));
    long n = 0;
    std::string_view line;
    while (r_.next(line)) {
      const std::string_view key = leadKey(line);
      if (key == "-3") return n;
      if (key != "-1") r_.failHere("got '" + shown(line) + "'; expected a data line (-1) or the block's end (-3)");
      const long id = nodeId(line, width);
      const int g = index_.find(id);
      if (g < 0)
        r_.failHere("got node " + std::to_string(id) + ", which is not in the node block; expected its nodes");
      if (seen_[static_cast<std::size_t>(g)] == stamp_)
        r_.failHere("got node " + std::to_string(id) + " twice in this block; expected each node once");
      seen_[static_cast<std::size_t>(g)] = stamp_;
      int got = std::min(ncols, 6);
      values(line, width, got, v.data());
      while (got < ncols) {  // continuation lines: the id field blank
        if (!r_.next(line)) truncated("a result block");
        if (leadKey(line) != "-2") r_.failHere("got '" + shown(line) + "'; expected a continuation line (-2)");
        const int k = std::min(ncols - got, 6);
        values(line, width, k, v.data() + got);
        got += k;
      }
      use(g, v.data());
      ++n;
    }
    truncated("a result block");
  }

  void readDisp(const std::vector<std::string>& cols, long declared, int width) {
    const int c1 = columnOf(cols, "D1"), c2 = columnOf(cols, "D2"), c3 = columnOf(cols, "D3");
    const bool first = modes_ == 1;
    long count = 0;
    const long n = readData(static_cast<int>(cols.size()), width, [&](int g, const double* v) {
      const auto i = static_cast<std::size_t>(g);
      if (first) {
        in_first_[i] = 1;
      } else if (!in_first_[i]) {
        r_.failHere("got node " + std::to_string(grids_[i].id) + " in mode " + std::to_string(mode_number_) +
                    ", which the first mode does not have; expected the same nodes in every mode");
      }
      sink_.gridValue(grids_[i].id, v[c1], v[c2], v[c3], 0, 0, false);
      ++count;
    });
    if (first) {
      first_count_ = count;
    } else if (count != first_count_) {
      for (std::size_t i = 0; i < grids_.size(); ++i)
        if (in_first_[i] && seen_[i] != stamp_)
          r_.failHere("got mode " + std::to_string(mode_number_) + " without node " + std::to_string(grids_[i].id) +
                      ", which earlier modes have; expected the same nodes in every mode");
    }
    checkDeclared(n, declared);
  }

  void readStress(const std::vector<std::string>& cols, long declared, int width) {
    const int cv = columnOf(cols, "SYY"), cm = columnOf(cols, "SYZ"), ct = columnOf(cols, "SXY");
    const long n = readData(static_cast<int>(cols.size()), width, [&](int g, const double* v) {
      const auto i = static_cast<std::size_t>(g);
      const double s = sign_[i];
      if (s != 0) sink_.sectionForce(grids_[i].id, -s * v[cv], -s * v[cm], v[ct]);
    });
    checkDeclared(n, declared);
  }

  // Blocks not read (ERROR, ...): their structure is still checked.
  void skipData(int ncols, int width, long declared) {
    checkDeclared(readData(ncols, width, [](int, const double*) {}), declared);
  }

  const CalculixFiles& files_;
  ImportSink& sink_;
  LineReader r_;
  std::vector<Eigenvalue> eigen_;
  std::vector<Grid> grids_;
  std::vector<long> grid_lines_;
  NodeIndex index_;
  bool nodes_read_ = false, mesh_sent_ = false, use_stress_ = true;
  std::vector<signed char> sign_;
  std::vector<long> seen_;  // stamp of the block that last had the grid
  std::vector<char> in_first_;
  long stamp_ = 0, first_count_ = 0;
  std::vector<double> row_;
  bool in_mode_ = false, disp_done_ = false, stress_done_ = false;
  long mode_number_ = 0;
  long modes_ = 0;
};

}  // namespace

void readCalculix(const CalculixFiles& files, ImportSink& sink) {
  FrdReader(files, sink).run();
}

}  // namespace taxidyn::import
