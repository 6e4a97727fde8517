// Small helpers for the body module's JSON files (joint mapping, limits).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace swarmcap::internal {

// Reads and parses a JSON file; throws InputError naming the file and the
// line of a syntax error. `text` (optional) receives the file's contents.
nlohmann::json ReadJsonFile(const std::string& path, std::string* text = nullptr);

// The 1-based line of the first occurrence of "key" (quoted) in `text`, 0
// when not found: good enough to point at a key of a small file.
int LineOfKey(const std::string& text, const std::string& key);

}  // namespace swarmcap::internal
