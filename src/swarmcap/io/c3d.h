// C3D (biomechanics 3-D trajectory file) reader and writer, after the C3D
// User Guide (c3d.org).
//
// A C3D file is a sequence of 512-byte blocks: a header block, the parameter
// section (groups and parameters, e.g. POINT:LABELS) and the data section
// (per frame: every point's X, Y, Z and a residual word, then the analog
// samples of that frame).
//
// Reading handles the three processor (number) formats (Intel: little-endian
// IEEE; DEC: little-endian integers and VAX F floats; MIPS: big-endian IEEE),
// int16 samples (POINT:SCALE > 0; coordinate = value x scale) and float samples
// (POINT:SCALE < 0), POINT:LABELS continued by LABELS2, LABELS3 ... (and the
// same for DESCRIPTIONS), the residual word (high byte: the mask of the
// cameras that saw the sample, low byte: residual / |POINT:SCALE|; negative:
// missing), all-zero coordinates as missing, the frame range (header words,
// TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD past 65535 frames), events
// (EVENT group, else the header's event table). Analog samples are skipped;
// their size is accounted for and their channel count and rate reported.
//
// Every size read from the file is checked against the file's length before
// anything is allocated; a broken file throws InputError naming the file and
// the byte offset ("byte N") or the parameter ("GROUP:NAME").
//
// Writing produces an Intel float C3D (POINT:SCALE negative) with POINT
// (USED, SCALE, RATE, DATA_START, FRAMES, UNITS, LABELS[2..], DESCRIPTIONS[2..]),
// the model-output lists, ANALOG (USED 0), TRIAL (ACTUAL_START_FIELD, ACTUAL_END_FIELD), EVENT (when
// there are events) and MANUFACTURER (COMPANY "swarmcap") groups, so that
// read -> write -> read gives identical trajectories, labels, rate, units,
// frame numbers, residuals, camera masks and events.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace swarmcap {

enum class C3dProcessor { kIntel, kDec, kMips };
enum class C3dSampleType { kInt16, kFloat };

std::string_view C3dProcessorName(C3dProcessor p);   // "intel", "dec", "mips"
std::string_view C3dSampleTypeName(C3dSampleType s);  // "int16", "float"

struct C3dEvent {
  std::string label;
  std::string context;      // e.g. "Left", "Right", "General"; may be empty
  std::string description;  // may be empty
  double time_s = 0.0;      // seconds from the start of the trial
};

// The trajectories of a C3D file (a plain struct). Samples are frame-major:
// sample index s = frame_index * num_points + point. Coordinates are in the
// file's POINT:UNITS (usually "mm").
struct C3dData {
  std::string path;  // informative (errors, reports)
  C3dProcessor processor = C3dProcessor::kIntel;
  C3dSampleType sample_type = C3dSampleType::kFloat;
  double rate_hz = 0.0;       // POINT:RATE (header rate when absent)
  double point_scale = -1.0;  // POINT:SCALE as stored (negative: float samples)
  std::string units = "mm";   // POINT:UNITS
  int first_frame = 1;        // the file's own frame number of the first frame
  int num_frames = 0;
  int num_points = 0;
  std::vector<std::string> labels;        // raw, trimmed (e.g. "Nick01:LFHD"); num_points of them
  std::vector<std::string> descriptions;  // num_points of them (empty strings when absent)
  // Points that a model wrote (Vicon): POINT:ANGLES, FORCES, MOMENTS,
  // POWERS, SCALARS, REACTIONS, MODELED_MARKERS -> their labels.
  std::map<std::string, std::vector<std::string>> model_outputs;
  std::vector<float> xyz;               // 3 per sample; 0,0,0 for a missing sample
  std::vector<float> residual;          // per sample, in units; -1 for a missing sample
  std::vector<std::uint8_t> camera_mask;  // per sample: bit k = camera k+1 saw it; 0 when missing
  std::vector<C3dEvent> events;
  std::vector<std::string> subjects;  // SUBJECTS:NAMES when present
  // Analog data (skipped): channels (ANALOG:USED), their rate, and the number
  // of analog values per point frame (header word 3) that were skipped.
  int analog_channels = 0;
  double analog_rate_hz = 0.0;
  int analog_values_per_frame = 0;

  int last_frame() const { return first_frame + num_frames - 1; }
  size_t Index(int frame_index, int point) const {
    return static_cast<size_t>(frame_index) * static_cast<size_t>(num_points) + static_cast<size_t>(point);
  }
  bool Missing(int frame_index, int point) const { return residual[Index(frame_index, point)] < 0.0f; }
  // Metres per file unit ("mm" -> 0.001, "cm", "m"); 0 for an unknown unit.
  double MetresPerUnit() const;
  // Sets the sample missing (coordinates 0, residual -1, mask 0).
  void SetMissing(int frame_index, int point);
  // Resizes the sample arrays for num_frames x num_points (all missing).
  void AllocateSamples();
};

// The label without its subject prefix ("Nick01:LFHD" -> "LFHD").
std::string StripSubjectPrefix(std::string_view label);
// The subject prefix ("Nick01:LFHD" -> "Nick01"); empty when none.
std::string SubjectPrefix(std::string_view label);
// An unlabelled reconstruction: empty, or '*' followed by digits (Vicon),
// or "M" + digits / "Unlabeled ..." style generic names.
bool IsUnlabelledPoint(std::string_view label);

// What a point of a C3D file is.
enum class C3dPointKind {
  kMarker,       // a labelled trajectory (a skin marker)
  kUnlabelled,   // see IsUnlabelledPoint
  kModelOutput,  // listed in POINT:ANGLES/FORCES/MOMENTS/POWERS/SCALARS/REACTIONS/MODELED_MARKERS
  kSegmentAxis,  // Plug-in Gait segment axes: the four points XXXO, XXXA, XXXL, XXXP of one segment
};
std::string_view C3dPointKindName(C3dPointKind k);  // "marker", "unlabelled", "model-output", "segment-axis"
std::vector<C3dPointKind> ClassifyPoints(const C3dData& data);

// Reads a C3D file. Throws InputError (file, byte offset or GROUP:NAME).
C3dData ReadC3d(const std::string& path);
// Parses C3D bytes; `file_name` only names the source in errors.
C3dData ParseC3d(std::string_view bytes, const std::string& file_name);

// How to write: Intel float by default (what other tools read best); the
// other processor formats and int16 samples exist for tests and for tools
// that need them. int16 uses |point_scale| as the scale.
struct C3dWriteOptions {
  C3dProcessor processor = C3dProcessor::kIntel;
  C3dSampleType sample_type = C3dSampleType::kFloat;
};

// Serialises (see above). Throws InputError naming `data.path` and the field
// when the data cannot be written (sizes that do not agree, a label longer
// than 255 characters, more than 65535 points, an int16 coordinate out of
// range).
std::string C3dToBytes(const C3dData& data, const C3dWriteOptions& options = {});
// Writes C3dToBytes atomically (WriteFileAtomically).
void WriteC3d(const C3dData& data, const std::string& path, const C3dWriteOptions& options = {});

// Whether the file at `path` is a C3D written by swarmcap
// (MANUFACTURER:COMPANY = "swarmcap"); false for anything unreadable.
bool IsSwarmcapC3d(const std::string& path);

}  // namespace swarmcap
