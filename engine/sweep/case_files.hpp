#pragma once
// Where a sweep's case keeps its files, and when it is done; internal to the sweep stage.
#include <cstdint>
#include <string>

#include "taxidyn/config/sweep.hpp"
#include "taxidyn/sweep/sweep.hpp"

namespace taxidyn::sweep {

std::string caseDir(const config::SweepSpec& s, const config::SweepCase& c);
// Its load history's file, empty with history = "none".
std::string historyPath(const config::SweepSpec& s, const config::SweepCase& c);
// The config hash its summary records (run::configHash of the base and its overrides).
std::uint64_t caseHash(const config::SweepSpec& s, const config::SweepCase& c);
// A file's text, empty if it cannot be read.
std::string readText(const std::string& path);
// Its summary is complete and records its config hash, and its history exists.
bool caseDone(const config::SweepSpec& s, const config::SweepCase& c);

}  // namespace taxidyn::sweep
