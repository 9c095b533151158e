#pragma once
// CalculiX (ccx) input decks for the import tests, and ccx run in a test's scratch
// directory: the reference beam (reference-model.md §1 as ccx B32R elements, per
// ../shared/notes/calculix.md) and a planar stick model (fuselage and wing beams,
// point masses) that the engine's stick builder can be compared with.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace taxidyn::testing {

// The reference beam's data (reference-model.md §1).
inline constexpr double kBeamLength = 1200.0;                     // 12 elements of 100 in
inline constexpr double kBeamEI = 2.9e9;                          // lbf·in²
inline constexpr double kBeamMassPerLength = 4608.0 / (386.088 * 100.0);  // lbf·s²/in²

// A real number as ccx reads it: always with a '.' or an exponent, 17 digits.
inline std::string ccxReal(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  std::string s = b;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".";
  return s;
}

// The free-free reference beam, `elements` B32R elements (nodes 1..2·elements+1 along
// x from 0 to 1200, midside nodes even), the section trick of the notes (1 × 1 RECT,
// E = EI·12, ρ = m̄, ν = 0, direction line (0, 1, 0): local 2 = +z), vertical bending
// only (UY, ROTX, ROTZ fixed everywhere, UX at the middle node), `modes` modes,
// shapes at the beam nodes and section forces in the .frd.
inline void writeBeamDeck(const std::filesystem::path& file, int elements, int modes) {
  std::ofstream f(file);
  const int nodes = 2 * elements + 1;
  f << "*HEADING\nreference beam, " << elements << " x B32R\n*NODE, NSET=NALL\n";
  for (int i = 0; i < nodes; ++i) f << i + 1 << ", " << ccxReal(kBeamLength * i / (nodes - 1)) << ", 0., 0.\n";
  f << "*ELEMENT, TYPE=B32R, ELSET=EBEAM\n";
  for (int e = 0; e < elements; ++e) f << e + 1 << ", " << 2 * e + 1 << ", " << 2 * e + 2 << ", " << 2 * e + 3 << "\n";
  f << "*MATERIAL, NAME=BEAM\n*ELASTIC\n" << ccxReal(kBeamEI * 12) << ", 0.\n*DENSITY\n"
    << ccxReal(kBeamMassPerLength) << "\n";
  f << "*BEAM SECTION, ELSET=EBEAM, MATERIAL=BEAM, SECTION=RECT\n1., 1.\n0., 1., 0.\n";
  f << "*BOUNDARY\nNALL, 2, 2\nNALL, 4, 4\nNALL, 6, 6\n" << elements + 1 << ", 1, 1\n";
  f << "*STEP\n*FREQUENCY\n" << modes << "\n*NODE FILE, OUTPUT=2D\nU\n*EL FILE, SECTION FORCES\nS\n*END STEP\n";
}

// A planar stick model: beams in the x–y plane (x aft, y right), vertical bending and
// torsion (the in-plane DOFs UX, UY, ROTZ fixed at every node but the translations of
// point-mass nodes, see writeStickDeck).
struct StickDeck {
  struct Node {
    long id;
    double x, y;
  };
  struct Element {
    long a, b;                   // node ids
    std::string section = "RECT";  // RECT: d1 across (horizontal), d2 depth (vertical); PIPE: d1 outer radius, d2 wall
    double d1 = 1, d2 = 1;
    double E = 1e7;
    double nu = 0.3;             // used when G is 0
    double G = 0;                // shear modulus: ν = E/(2G) − 1 when given
    double density = 0;          // mass per volume
    int divisions = 1;           // B32R elements along it (generated nodes between)
  };
  struct Mass {
    long node;
    double mass;
  };
  std::vector<Node> nodes;
  std::vector<Element> elements;
  std::vector<Mass> masses;
  int modes = 10;
  long first_generated_id = 100001;  // ids of the generated (midside, division) nodes
};

// Writes `d` as a ccx deck: each element is `divisions` B32R elements (direction line
// z × e, so local 2 is up), each point mass a TYPE=MASS element with *MASS.
inline void writeStickDeck(const std::filesystem::path& file, const StickDeck& d) {
  std::ofstream f(file);
  f << "*HEADING\nstick model\n*NODE, NSET=NALL\n";
  for (const auto& n : d.nodes) f << n.id << ", " << ccxReal(n.x) << ", " << ccxReal(n.y) << ", 0.\n";
  const auto at = [&](long id) {
    for (const auto& n : d.nodes)
      if (n.id == id) return n;
    ADD_FAILURE() << "stick deck: no node " << id;
    return StickDeck::Node{id, 0, 0};
  };
  long next_id = d.first_generated_id;
  std::vector<std::vector<long>> chains;  // each element's node ids along it
  for (const auto& e : d.elements) {
    const auto a = at(e.a), b = at(e.b);
    const int k = 2 * e.divisions;
    std::vector<long> chain{e.a};
    for (int i = 1; i < k; ++i) {
      const double t = static_cast<double>(i) / k;
      f << next_id << ", " << ccxReal(a.x + t * (b.x - a.x)) << ", " << ccxReal(a.y + t * (b.y - a.y)) << ", 0.\n";
      chain.push_back(next_id++);
    }
    chain.push_back(e.b);
    chains.push_back(chain);
  }
  long element_id = 1;
  for (std::size_t i = 0; i < d.elements.size(); ++i) {
    f << "*ELEMENT, TYPE=B32R, ELSET=E" << i + 1 << "\n";
    for (std::size_t j = 0; j + 2 < chains[i].size(); j += 2)
      f << element_id++ << ", " << chains[i][j] << ", " << chains[i][j + 1] << ", " << chains[i][j + 2] << "\n";
  }
  for (std::size_t i = 0; i < d.masses.size(); ++i)
    f << "*ELEMENT, TYPE=MASS, ELSET=PM" << i + 1 << "\n" << element_id++ << ", " << d.masses[i].node << "\n";
  for (std::size_t i = 0; i < d.elements.size(); ++i) {
    const auto& e = d.elements[i];
    const auto a = at(e.a), b = at(e.b);
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    const double nu = e.G > 0 ? e.E / (2 * e.G) - 1 : e.nu;
    f << "*MATERIAL, NAME=M" << i + 1 << "\n*ELASTIC\n" << ccxReal(e.E) << ", " << ccxReal(nu) << "\n";
    if (e.density > 0) f << "*DENSITY\n" << ccxReal(e.density) << "\n";
    f << "*BEAM SECTION, ELSET=E" << i + 1 << ", MATERIAL=M" << i + 1 << ", SECTION=" << e.section << "\n"
      << ccxReal(e.d1) << ", " << ccxReal(e.d2) << "\n"
      << ccxReal(-(b.y - a.y) / len) << ", " << ccxReal((b.x - a.x) / len) << ", 0.\n";
  }
  for (std::size_t i = 0; i < d.masses.size(); ++i)
    f << "*MASS, ELSET=PM" << i + 1 << "\n" << ccxReal(d.masses[i].mass) << "\n";
  // ccx refuses a constraint on the translations of a beam node that carries a MASS
  // element ("*ERROR in add_bo_st: coefficient should be 0"): those nodes keep UX, UY
  // free, held in plane by their neighbours (in-plane modes far above the vertical ones).
  f << "*NSET, NSET=NPLANE\n";
  const auto massive = [&](long id) {
    for (const auto& m : d.masses)
      if (m.node == id) return true;
    return false;
  };
  for (const auto& n : d.nodes)
    if (!massive(n.id)) f << n.id << ",\n";
  for (long id = d.first_generated_id; id < next_id; ++id) f << id << ",\n";
  f << "*BOUNDARY\nNPLANE, 1, 2\nNALL, 6, 6\n";
  f << "*STEP\n*FREQUENCY\n" << d.modes << "\n*NODE FILE, OUTPUT=2D\nU\n*EL FILE, SECTION FORCES\nS\n*END STEP\n";
}

// Runs `ccx -i job` (job.inp) in `dir`, one thread (deterministic), its output in
// dir/job.log. Fails (not skips) when ccx is missing: tools/setup.sh installs it.
inline ::testing::AssertionResult runCcx(const std::filesystem::path& dir, const std::string& job) {
  if (std::system("command -v ccx >/dev/null 2>&1") != 0)
    return ::testing::AssertionFailure() << "ccx (CalculiX) is not installed: run tools/setup.sh (package calculix-ccx)";
  const std::string cmd = "cd '" + dir.string() + "' && OMP_NUM_THREADS=1 ccx -i '" + job + "' >'" + job + ".log' 2>&1";
  const int rc = std::system(cmd.c_str());
  if (!WIFEXITED(rc) || WEXITSTATUS(rc) != 0 || !std::filesystem::exists(dir / (job + ".frd")))
    return ::testing::AssertionFailure() << "ccx -i " << job << " failed in " << dir << " (status " << rc
                                         << "); see " << (dir / (job + ".log"));
  std::ifstream log(dir / (job + ".log"));
  for (std::string line; std::getline(log, line);)
    if (line.find("*ERROR") != std::string::npos)
      return ::testing::AssertionFailure() << "ccx -i " << job << " in " << dir << ": " << line;
  return ::testing::AssertionSuccess();
}

}  // namespace taxidyn::testing
