#pragma once
// Command-line overrides of config keys ("dotted.key.path=VALUE"), internal to the
// config stage.
#include <toml++/toml.h>

#include <string>
#include <vector>

#include "table_reader.hpp"

namespace taxidyn::config {

// Applies each override to `root` in order, creating missing tables, and notes every
// key it set (and every table it created) in `source` so that validation errors say
// where the value came from. VALUE is read as a TOML value, else as a bare string.
// Throws ConfigError("--set", override, ...) for a malformed override.
void applyOverrides(toml::table& root, const std::vector<std::string>& overrides, Source& source);

// How --set addresses an entry of an array of tables: by its `name`. The first such
// entry of `a` and its index; null if there is none.
toml::table* namedEntry(toml::array& a, std::string_view name, std::size_t* index = nullptr);
// The value at a dotted key path as --set addresses it; null if there is none.
const toml::node* findKey(const toml::table& root, std::string_view key);

}  // namespace taxidyn::config
