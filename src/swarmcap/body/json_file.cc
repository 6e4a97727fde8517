#include "swarmcap/body/json_file.h"

#include <algorithm>

#include "swarmcap/util/error.h"
#include "swarmcap/util/json.h"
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
  nlohmann::json doc = ParseJson(contents, path);
  if (text) *text = std::move(contents);
  return doc;
}

int LineOfKey(const std::string& text, const std::string& key) {
  const size_t pos = text.find("\"" + key + "\"");
  return pos == std::string::npos ? 0 : LineOfByte(text, pos);
}

}  // namespace swarmcap::internal
