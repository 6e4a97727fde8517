// Vicon subject templates (VSK, XML): the marker set they define.
//
// A VSK holds <Parameter NAME VALUE> entries (millimetres), a <Skeleton> of
// nested <Segment>s and a <MarkerSet> whose <Marker NAME SEGMENT POSITION>
// gives each marker's segment and its offset in that segment's frame; a
// POSITION component is a number or a parameter name, optionally negated
// ("LFHD_Head_X", "-HipWidth"). The reader turns that into a MarkerSet
// (metres; segment = the model joint of the Vicon segment, source_segment
// = the VSK's name). Throws InputError (file, line, field).
#pragma once

#include <string>
#include <vector>

#include "swarmcap/body/marker_set.h"

namespace swarmcap {

struct VskTemplate {
  MarkerSet markers;
  std::vector<std::string> segments;  // every <Segment NAME>, in file order
  int num_parameters = 0;
};

VskTemplate ReadVsk(const std::string& path);
VskTemplate ParseVsk(const std::string& text, const std::string& file_name);

}  // namespace swarmcap
