#pragma once
// Tables of a config given as CSV files (a stick model's nodes, elements, masses):
// a header row names the columns (the keys of the inline tables), one row per
// entry; each row is read by a TableReader, so a CSV row and an inline table obey
// the same rules. Errors name the CSV file and line.
#include <string>
#include <string_view>
#include <vector>

#include "table_reader.hpp"

namespace taxidyn::config {

// Rows of `path` as tables: cells of `text_columns` are strings, the others numbers
// (a cell that is not a number stays text, and the reader refuses it by type); an
// empty cell is an absent key. '#' starts a comment line; blank lines are skipped.
std::vector<TableReader> readCsvRows(const std::string& path, const std::vector<std::string_view>& text_columns);

}  // namespace taxidyn::config
