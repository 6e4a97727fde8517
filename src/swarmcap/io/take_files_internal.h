// Helpers shared by the take readers of take_files.cc and take_stream.cc.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace swarmcap::take_files_internal {

// "a,b,c".
std::string JoinNames(const std::vector<std::string>& names);
// Parses an id in [0, limit) (limit < 0: no upper bound); InputError naming path, line and column.
int ParseId(std::string_view token, const std::string& path, int line, const char* column, int limit,
            const char* what);
// The marker names, ", "-separated.
std::string MarkerNameList();

}  // namespace swarmcap::take_files_internal
