// Stick-model configs: inline tables and CSV tables read alike, sections, node
// references by name, number and position, and the parse time of a large model.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include "taxidyn/common/error.hpp"
#include "taxidyn/config/config.hpp"

using namespace taxidyn;
using namespace taxidyn::config;

namespace {

namespace fs = std::filesystem;

// A scratch directory of this test's own, removed at the end.
struct Scratch {
  fs::path dir;
  explicit Scratch(const std::string& name) : dir(fs::path(::testing::TempDir()) / ("taxidyn_stick_" + name)) {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Scratch() { fs::remove_all(dir); }
  std::string write(const std::string& file, const std::string& text) const {
    std::ofstream((dir / file).string()) << text;
    return (dir / file).string();
  }
};

// One gear's law (the reference main gear) at a node given by `where`.
std::string gearText(const std::string& name, const std::string& where) {
  return "[gear." + name + "]\n" + where +
         "\nunsprung_weight = 1000.0\ntire_stiffness = 15000.0\ntire_damping = 20.0\npiston_area = 24.0\n"
         "air_volume = 288.0\nair_pressure = 630.0\npolytropic_exponent = 1.1\nstroke = 10.0\n"
         "orifice_compression = 2.0\norifice_extension = 8.0\nfriction = 800.0\nfriction_speed = 1.0\n"
         "stop_stiffness = 1.0e6\n\n";
}

const std::string kTail =
    "[motion]\nspeed = 528.0\nduration = 1.0\n\n[analysis]\nth_modes = 4\nfd_modes = 6\n";

}  // namespace

TEST(StickConfig, InlineTablesAndCsvTablesGiveTheSameModel) {
  Scratch s("inline_csv");
  const std::string inline_text =
      "gravity = 386.088\n[structure]\ntype = \"stick\"\n"
      "nodes = [{name = \"A\", x = 0.0}, {name = \"B\", x = 100.0}, {name = \"C\", x = 200.0, y = 0.0}]\n"
      "elements = [{name = \"E1\", from = \"A\", to = \"B\", ei = 1e9, weight_per_length = 10.0},\n"
      "            {name = \"E2\", from = \"B\", to = \"C\", section = \"aft\", ei = 2e9}]\n"
      "masses = [{name = \"m\", node = \"C\", weight = 500.0, dx = 5.0, jy = 20.0}]\n"
      "[structure.sections.aft]\nei = 3e9\nweight_per_length = 7.0\n\n" +
      gearText("nose", "node = \"A\"") + gearText("main", "x = 200.0\ny = 0.0") + kTail;
  const std::string nodes = s.write("nodes.csv", "name,x,y\n# comment\nA,0,0\nB,100,\nC,200,0\n");
  const std::string elems = s.write("elements.csv", "name,from,to,ei,weight_per_length,section\nE1,A,B,1e9,10,\nE2,B,C,2e9,,aft\n");
  const std::string mass = s.write("masses.csv", "name,node,weight,dx,jy\nm,C,500,5,20\n");
  const std::string csv_text = "gravity = 386.088\n[structure]\ntype = \"stick\"\nnodes_file = \"nodes.csv\"\n"
                               "elements_file = \"elements.csv\"\nmasses_file = \"masses.csv\"\n"
                               "[structure.sections.aft]\nei = 3e9\nweight_per_length = 7.0\n\n" +
                               gearText("nose", "node = 1") + gearText("main", "x = 200.0\ny = 0.0") + kTail;
  const RunConfig a = parseConfig(inline_text, (s.dir / "inline.toml").string());
  const RunConfig b = parseConfig(csv_text, (s.dir / "csv.toml").string());
  ASSERT_EQ(a.stick.nodes.size(), 3u);
  ASSERT_EQ(b.stick.nodes.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(a.stick.nodes[i].name, b.stick.nodes[i].name);
    EXPECT_EQ(a.stick.nodes[i].x, b.stick.nodes[i].x);
    EXPECT_EQ(a.stick.nodes[i].y, b.stick.nodes[i].y);
  }
  ASSERT_EQ(a.stick.elements.size(), 2u);
  for (size_t e = 0; e < 2; ++e) {
    EXPECT_EQ(a.stick.elements[e].ei, b.stick.elements[e].ei);
    EXPECT_EQ(a.stick.elements[e].mass_per_length, b.stick.elements[e].mass_per_length);
  }
  // A section gives defaults that the element's own keys override.
  EXPECT_EQ(a.stick.elements[1].ei, 2e9);
  EXPECT_EQ(a.stick.elements[1].mass_per_length, 7.0 / 386.088);
  ASSERT_EQ(b.stick.masses.size(), 1u);
  EXPECT_EQ(b.stick.masses[0].mass, 500.0 / 386.088);
  EXPECT_EQ(b.stick.masses[0].dx, 5.0);
  EXPECT_EQ(b.stick.masses[0].jy, 20.0);
  // Gears by name, by number and by position land on the same nodes, sorted fore to aft.
  EXPECT_EQ(a.gears[0].node, 0);
  EXPECT_EQ(b.gears[0].node, 0);
  EXPECT_EQ(a.gears[1].node, 2);
  EXPECT_EQ(a.gears[1].x, 200.0);
}

TEST(StickConfig, AFiveThousandNodeCsvModelParsesWellUnderASecond) {
  Scratch s("large");
  const int n = 5000;
  std::string nodes = "name,x,y\n", elems = "name,from,to,ei,weight_per_length,gj,polar_inertia\n",
              masses = "name,node,weight,dx\n";
  for (int i = 0; i < n; ++i) {
    nodes += "N" + std::to_string(i) + "," + std::to_string(i * 1.5) + ",0\n";
    if (i > 0)
      elems += "E" + std::to_string(i) + ",N" + std::to_string(i - 1) + ",N" + std::to_string(i) + ",2.9e9,46.08,1e9,3.5\n";
    if (i % 10 == 0) masses += "M" + std::to_string(i) + ",N" + std::to_string(i) + ",100,0.5\n";
  }
  s.write("nodes.csv", nodes);
  s.write("elements.csv", elems);
  s.write("masses.csv", masses);
  const std::string text = "gravity = 386.088\n[structure]\ntype = \"stick\"\nnodes_file = \"nodes.csv\"\n"
                           "elements_file = \"elements.csv\"\nmasses_file = \"masses.csv\"\n\n" +
                           gearText("nose", "node = \"N10\"") + gearText("main", "node = \"N4000\"") + kTail;
  const std::string path = s.write("large.toml", text);
  const auto t0 = std::chrono::steady_clock::now();
  const RunConfig c = loadConfig(path);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("5000-node stick config (nodes, elements, masses from CSV) parsed in %.3f s\n", seconds);
  EXPECT_EQ(c.stick.nodes.size(), 5000u);
  EXPECT_EQ(c.stick.elements.size(), 4999u);
  EXPECT_EQ(c.stick.masses.size(), 500u);
  EXPECT_EQ(c.gears[1].node, 4000);
#if defined(__SANITIZE_ADDRESS__)
  EXPECT_LT(seconds, 10.0);  // instrumented: about ten times slower
#else
  EXPECT_LT(seconds, 0.5);
#endif
}

TEST(StickConfig, ABadCsvRowNamesTheFileAndLine) {
  Scratch s("bad_row");
  s.write("nodes.csv", "name,x,y\nA,0,0\nB,1oo,0\n");
  const std::string text = "gravity = 386.088\n[structure]\ntype = \"stick\"\nnodes_file = \"nodes.csv\"\n"
                           "elements = [{name = \"E1\", from = \"A\", to = \"B\", ei = 1e9, weight_per_length = 1.0}]\n\n" +
                           gearText("nose", "node = \"A\"") + gearText("main", "node = \"B\"") + kTail;
  try {
    loadConfig(s.write("bad.toml", text));
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), (s.dir / "nodes.csv").string());
    EXPECT_EQ(e.key(), "line 3.x") << e.what();
  }
}

// --set into an array of named tables: the entry by its name. The set weight reaches
// the model (mass = weight / g exactly); the error of a wrong value names the entry by
// its index, and an unknown name lists the names there are.
TEST(StickConfig, OverridesReachArrayEntriesByName) {
  const std::string text =
      "gravity = 386.088\n[structure]\ntype = \"stick\"\n"
      "nodes = [{name = \"A\", x = 0.0}, {name = \"B\", x = 100.0}, {name = \"C\", x = 200.0}]\n"
      "elements = [{name = \"E1\", from = \"A\", to = \"B\", ei = 1e9, weight_per_length = 10.0},\n"
      "            {name = \"E2\", from = \"B\", to = \"C\", ei = 2e9, weight_per_length = 10.0}]\n"
      "masses = [{name = \"m1\", node = \"B\", weight = 500.0}, {name = \"fuel\", node = \"C\", weight = 800.0}]\n\n" +
      gearText("nose", "node = \"A\"") + gearText("main", "node = \"C\"") + kTail;
  const RunConfig c = parseConfig(text, "s.toml", {"structure.masses.fuel.weight=1200.0", "structure.elements.E1.ei=3e9"});
  ASSERT_EQ(c.stick.masses.size(), 2u);
  EXPECT_EQ(c.stick.masses[0].mass, 500.0 / 386.088);
  EXPECT_EQ(c.stick.masses[1].mass, 1200.0 / 386.088);
  EXPECT_EQ(c.stick.elements[0].ei, 3e9);
  EXPECT_EQ(c.stick.elements[1].ei, 2e9);
  try {
    parseConfig(text, "s.toml", {"structure.masses.fuel.weight=-1.0"});
    ADD_FAILURE() << "a negative weight was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "structure.masses[1].weight") << e.what();
    EXPECT_NE(std::string(e.what()).find("command line"), std::string::npos) << e.what();
  }
  try {
    parseConfig(text, "s.toml", {"structure.masses.fual.weight=1.0"});
    ADD_FAILURE() << "an unknown entry was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), "--set");
    EXPECT_NE(std::string(e.what()).find("no entry named 'fual'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("names: m1, fuel"), std::string::npos) << e.what();
  }
}
