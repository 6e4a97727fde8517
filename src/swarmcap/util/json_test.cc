#include "swarmcap/util/json.h"

#include <gtest/gtest.h>

#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

TEST(ParseJson, SyntaxErrorNamesFileAndLine) {
  try {
    ParseJson("{\n  \"a\": 1,\n  oops\n}", "x.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().file, "x.json");
    EXPECT_EQ(e.where().line, 3);
    EXPECT_EQ(std::string(e.what()).find("[json.exception"), std::string::npos) << e.what();
  }
}

TEST(ParseJson, NumberOverflowIsABadFileNotACrash) {
  // Found by the take_json fuzzer: nlohmann throws out_of_range here, not
  // parse_error.
  for (const char* text : {"9E0908;89", "{\"frames\": 1e999}", "[-1e400]"}) {
    try {
      ParseJson(text, "take.json");
      FAIL() << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.where().file, "take.json");
      EXPECT_EQ(std::string(e.what()).find("[json.exception"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(ParseJson("{\"a\": 2}", "ok.json")["a"].get<int>(), 2);
}

}  // namespace
}  // namespace swarmcap
