#include "swarmcap/util/json.h"

#include <algorithm>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {

nlohmann::json ParseJson(const std::string& text, const std::string& file) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is 1-based and points just past the offending character.
    const size_t byte = std::min(e.byte == 0 ? size_t{0} : e.byte - 1, text.size());
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(byte), '\n'));
    throw InputError(file, line, "", "invalid JSON: " + JsonErrorText(e));
  } catch (const nlohmann::json::exception& e) {
    // out_of_range (a number too large for a double, 9E999), ...
    throw InputError(file, 0, "", "invalid JSON: " + JsonErrorText(e));
  }
}

nlohmann::json ReadJsonFile(const std::string& path) { return ParseJson(ReadFileToString(path), path); }

}  // namespace swarmcap
