// A libFuzzer harness for one reader; SWARMCAP_FUZZ_TARGET names it (see
// fuzz_targets.h). Built once per target by fuzz/CMakeLists.txt.
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const swarmcap::fuzz::Target& target = swarmcap::fuzz::FindTarget(SWARMCAP_FUZZ_TARGET);
  swarmcap::fuzz::RunOne(target, data, size);
  return 0;
}
