// Labelling precision, recall and F1 (issue 11): which marker each
// observation (a 2-D detection or a 3-D point) was given, against its true
// marker. One computation for `swarmcap label`'s own score and `swarmcap
// eval --labels`.
//
// Over every observation: a true positive when the label given is its true
// label; a label given that is not the observation's (a ghost labelled, or
// the wrong marker) is a false positive; a truly labelled observation not
// given its label (left unlabelled, or labelled wrong) is a false negative
// (a wrong label counts both ways).
//   precision = correct labels / labels given
//   recall    = correct labels / observations with a true label
//   F1        = 2 P R / (P + R)
// Per marker m: tp = observations of m labelled m, fp = labelled m but not
// m, fn = observations of m not labelled m.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace swarmcap {

struct LabelScore {
  long true_positives = 0, false_positives = 0, false_negatives = 0;
  double precision() const;  // 1 when no label was given
  double recall() const;     // 1 when nothing has a true label
  double f1() const;         // 0 when precision + recall is 0
};

struct LabelEvalResult {
  LabelScore total;
  long observations = 0;  // rows scored
  long labels_given = 0;  // rows with an estimated label
  long truly_labelled = 0;  // rows with a true label
  std::vector<std::string> markers;    // every marker that has a count
  std::vector<LabelScore> per_marker;  // same order
};

// Counts observation by observation; markers are indices into `names`
// (-1: no label / a ghost).
class LabelScorer {
 public:
  explicit LabelScorer(std::vector<std::string> names);
  int num_markers() const { return static_cast<int>(names_.size()); }
  void Add(int estimated, int truth);
  const LabelScore& total() const { return total_; }
  // The markers with any count, in `names` order.
  LabelEvalResult Result() const;

 private:
  std::vector<std::string> names_;
  std::vector<LabelScore> per_marker_;
  LabelScore total_;
  long observations_ = 0, given_ = 0, labelled_ = 0;
};

// Frame by frame (same layout; -1 = a ghost / not taken), no names.
LabelScore ScoreLabels(const std::vector<std::vector<int>>& estimated, const std::vector<std::vector<int>>& truth);

// Row by row (label "" = none); the markers are every non-empty label of
// either list, sorted. Sizes must agree (programmer error).
LabelEvalResult ScoreRowLabels(const std::vector<std::string>& estimated, const std::vector<std::string>& truth);

// Keys: precision, recall, f1, true_positives, false_positives,
// false_negatives, observations, labels_given, truly_labelled, per_marker
// {name: {true_positives, false_positives, false_negatives, precision,
// recall, f1}}.
nlohmann::ordered_json LabelEvalToJson(const LabelEvalResult& result);

// A `row,marker` file (detection_labels.csv, point_labels.csv, labels.csv):
// row = the 0-based data row of `rows_of` (the file the rows number; its
// name is used in messages), marker = a label or empty. Every row in
// [0, num_rows) exactly once, in any order; with num_rows < 0 the rows are
// 0 .. the largest named, all of them. Returns the label of every row.
// Throws InputError naming the file, line and field (header, row).
std::vector<std::string> ReadRowLabelsCsv(const std::string& path, long num_rows, const std::string& rows_of);

// The data rows of a CSV whose first line must be `header` (blank lines
// are not rows). Throws InputError for another header.
long CountCsvRows(const std::string& path, const std::string& header);

}  // namespace swarmcap
