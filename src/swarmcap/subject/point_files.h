// A take's 3-D point files (docs/FORMATS.md "points.csv, point_labels.csv"):
// points.csv `frame,x,y,z` (metres, world frame, every recorded point of the
// frame, any order) and point_labels.csv `row,marker` (the true label of
// every data row of points.csv, empty for a ghost), and the labeller's
// labels.csv (same layout as point_labels.csv).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace swarmcap {

struct PointRows {
  // points[f]: the points of frame f (frames 0 .. the largest frame named;
  // a frame with no row is empty); row[f][k]: the 0-based data row of
  // points[f][k] in the file.
  std::vector<std::vector<Eigen::Vector3d>> points;
  std::vector<std::vector<long>> row;
  long num_rows = 0;
};

// Throws InputError naming the file, line and field.
PointRows ReadPointsCsv(const std::string& path);

// (point_labels.csv and labels.csv are read by eval/label_score.h's
// ReadRowLabelsCsv.)

// `row,marker` text for every row (label "" = ghost).
std::string PointLabelsCsv(const std::vector<std::string>& label_of_row);
// `frame,x,y,z` text of the points, in row order (rows numbered frame by frame).
std::string PointsCsv(const std::vector<std::vector<Eigen::Vector3d>>& points);

}  // namespace swarmcap
