#include "swarmcap/body/markers.h"

#include "swarmcap/util/error.h"

namespace swarmcap {

std::string_view MarkerName(int index) {
  SWARMCAP_CHECK(index >= 0 && index < kNumMarkers);
  return kMarkerNames[index];
}

int MarkerIndex(std::string_view name) {
  for (int i = 0; i < kNumMarkers; ++i) {
    if (kMarkerNames[i] == name) return i;
  }
  return -1;
}

}  // namespace swarmcap
