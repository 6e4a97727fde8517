// Marker trajectories in the shapes other tools read: TRC (OpenSim,
// Pose2Sim), a labelled C3D, and a wide CSV. Used by `swarmcap export`.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/io/c3d.h"
#include "swarmcap/io/take_files.h"

namespace swarmcap {

// Named 3-D trajectories on a regular frame grid: row r is frame
// first_frame + r (0-based take frame ids, as markers.csv), at time
// (first_frame + r) / fps in the take (an estimate of --frames A:B starts at
// A / fps, as its Frame# starts at A + 1). Positions in metres; a NaN column is a missing sample.
struct MarkerTable {
  std::vector<std::string> names;
  int first_frame = 0;
  double fps = 0.0;
  std::vector<Eigen::Matrix3Xd> positions;  // one 3 x names.size() per row

  int rows() const { return static_cast<int>(positions.size()); }
};

// The track (markers.csv: the 19 named markers, or the track's names: a
// subject's markers) on the grid from its
// smallest to its largest frame id; a frame the track lacks is a row of
// missing samples. Throws InputError naming `file` when the frame ids span
// far more frames than the track has rows (more than 2 x rows + 1000).
MarkerTable MarkerTableFromTrack(const MarkerTrack& track, double fps, const std::string& file);

// TRC text (tab separated, as OpenSim's TRCFileAdapter and Pose2Sim read
// it): the PathFileType line (its last field "swarmcap" marks our files),
// DataRate CameraRate NumFrames NumMarkers Units OrigDataRate
// OrigDataStartFrame OrigNumFrames, `Frame#`/`Time` + names, X1 Y1 Z1 ...,
// then one row per frame (Frame# = take frame + 1, Time in seconds from
// the first row; a missing marker has three empty fields).
// units: "mm" or "m".
std::string TrcToString(const MarkerTable& table, const std::string& units, const std::string& file_name);
// Reads TRC text (any tool's: blank lines before the data are skipped);
// positions are converted to metres from the Units field (mm, cm, m).
// Frame ids: Frame# - 1. Throws InputError (file, line, field).
MarkerTable ParseTrc(const std::string& text, const std::string& file_name);

// The wide CSV: `frame,time,<name>_x,<name>_y,<name>_z,...`, metres and
// seconds, frame = take frame id; a missing marker has empty fields.
std::string WideCsvToString(const MarkerTable& table);
// Its header line (without the newline).
std::string WideCsvHeader(const MarkerTable& table);

// A labelled C3D of the table (units "mm" or "m"; residual 0, no camera
// mask; C3D frame numbers = take frame + 1).
C3dData C3dFromMarkerTable(const MarkerTable& table, const std::string& units);

}  // namespace swarmcap
