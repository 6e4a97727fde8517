// Parsing JSON text for every reader of a JSON file (take.json,
// cameras.json, marker sets, joint mappings, estimate summaries): any
// nlohmann error (bad syntax, a number out of range, ...) becomes an
// InputError naming the file and, for a syntax error, the line; never raw
// library text.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace swarmcap {

nlohmann::json ParseJson(const std::string& text, const std::string& file);

// ParseJson of the whole file at `path` (ReadFileToString's limits).
nlohmann::json ReadJsonFile(const std::string& path);

}  // namespace swarmcap
