#include "swarmcap/body/json_file.h"

#include <algorithm>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap::internal {
namespace {
int LineOfByte(const std::string& text, size_t byte) {
  byte = std::min(byte, text.size());
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(byte), '\n'));
}
}  // namespace

nlohmann::json ReadJsonFile(const std::string& path, std::string* text) {
  std::string contents = ReadFileToString(path);
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(contents);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is 1-based and points just past the offending character.
    throw InputError(path, LineOfByte(contents, e.byte == 0 ? 0 : e.byte - 1), "",
                     "invalid JSON: " + JsonErrorText(e));
  }
  if (text) *text = std::move(contents);
  return doc;
}

int LineOfKey(const std::string& text, const std::string& key) {
  const size_t pos = text.find("\"" + key + "\"");
  return pos == std::string::npos ? 0 : LineOfByte(text, pos);
}

}  // namespace swarmcap::internal
