#include "swarmcap/eval/label_score.h"

#include <algorithm>
#include <map>

#include <fmt/core.h>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {

double LabelScore::precision() const {
  const long d = true_positives + false_positives;
  return d == 0 ? 1.0 : static_cast<double>(true_positives) / d;
}
double LabelScore::recall() const {
  const long d = true_positives + false_negatives;
  return d == 0 ? 1.0 : static_cast<double>(true_positives) / d;
}
double LabelScore::f1() const {
  const double p = precision(), r = recall();
  return p + r == 0 ? 0.0 : 2 * p * r / (p + r);
}

LabelScorer::LabelScorer(std::vector<std::string> names)
    : names_(std::move(names)), per_marker_(names_.size()) {}

void LabelScorer::Add(int estimated, int truth) {
  SWARMCAP_CHECK(estimated >= -1 && estimated < num_markers() && truth >= -1 && truth < num_markers());
  ++observations_;
  given_ += estimated >= 0;
  labelled_ += truth >= 0;
  if (estimated >= 0 && estimated == truth) {
    ++total_.true_positives;
    ++per_marker_[estimated].true_positives;
    return;
  }
  if (estimated >= 0) ++total_.false_positives, ++per_marker_[estimated].false_positives;
  if (truth >= 0) ++total_.false_negatives, ++per_marker_[truth].false_negatives;
}

LabelEvalResult LabelScorer::Result() const {
  LabelEvalResult r;
  r.total = total_;
  r.observations = observations_;
  r.labels_given = given_;
  r.truly_labelled = labelled_;
  for (size_t m = 0; m < names_.size(); ++m) {
    const LabelScore& s = per_marker_[m];
    if (s.true_positives + s.false_positives + s.false_negatives == 0) continue;
    r.markers.push_back(names_[m]);
    r.per_marker.push_back(s);
  }
  return r;
}

LabelScore ScoreLabels(const std::vector<std::vector<int>>& estimated, const std::vector<std::vector<int>>& truth) {
  SWARMCAP_CHECK(estimated.size() == truth.size());
  int most = -1;
  for (size_t f = 0; f < truth.size(); ++f) {
    SWARMCAP_CHECK(estimated[f].size() == truth[f].size());
    for (size_t p = 0; p < truth[f].size(); ++p) most = std::max({most, estimated[f][p], truth[f][p]});
  }
  LabelScorer scorer(std::vector<std::string>(most + 1));
  for (size_t f = 0; f < truth.size(); ++f) {
    for (size_t p = 0; p < truth[f].size(); ++p) scorer.Add(estimated[f][p], truth[f][p]);
  }
  return scorer.total();
}

LabelEvalResult ScoreRowLabels(const std::vector<std::string>& estimated, const std::vector<std::string>& truth) {
  SWARMCAP_CHECK(estimated.size() == truth.size());
  std::map<std::string, int> index;
  for (const std::vector<std::string>* list : {&estimated, &truth}) {
    for (const std::string& l : *list) {
      if (!l.empty()) index.emplace(l, 0);
    }
  }
  std::vector<std::string> names;
  for (auto& [name, i] : index) {
    i = static_cast<int>(names.size());
    names.push_back(name);
  }
  LabelScorer scorer(names);
  for (size_t r = 0; r < truth.size(); ++r) {
    scorer.Add(estimated[r].empty() ? -1 : index.at(estimated[r]), truth[r].empty() ? -1 : index.at(truth[r]));
  }
  return scorer.Result();
}

namespace {

nlohmann::ordered_json ScoreJson(const LabelScore& s) {
  nlohmann::ordered_json j;
  j["precision"] = s.precision();
  j["recall"] = s.recall();
  j["f1"] = s.f1();
  j["true_positives"] = s.true_positives;
  j["false_positives"] = s.false_positives;
  j["false_negatives"] = s.false_negatives;
  return j;
}

}  // namespace

nlohmann::ordered_json LabelEvalToJson(const LabelEvalResult& result) {
  nlohmann::ordered_json j = ScoreJson(result.total);
  j["observations"] = result.observations;
  j["labels_given"] = result.labels_given;
  j["truly_labelled"] = result.truly_labelled;
  nlohmann::ordered_json per = nlohmann::ordered_json::object();
  for (size_t m = 0; m < result.markers.size(); ++m) per[result.markers[m]] = ScoreJson(result.per_marker[m]);
  j["per_marker"] = std::move(per);
  return j;
}

namespace {

// The data lines of a CSV with the exact header, and their line numbers.
std::vector<std::pair<int, std::string>> DataLines(const std::string& path, const std::string& header) {
  const std::vector<std::string> lines = SplitLines(ReadFileToString(path));
  if (lines.empty() || Trim(lines[0]) != header) {
    throw InputError(path, 1, "header",
                     fmt::format("expected '{}', got {}", header, QuoteInput(lines.empty() ? "" : lines[0])));
  }
  std::vector<std::pair<int, std::string>> out;
  for (size_t i = 1; i < lines.size(); ++i) {
    if (!Trim(lines[i]).empty()) out.emplace_back(static_cast<int>(i + 1), lines[i]);
  }
  return out;
}

}  // namespace

long CountCsvRows(const std::string& path, const std::string& header) {
  return static_cast<long>(DataLines(path, header).size());
}

std::vector<std::string> ReadRowLabelsCsv(const std::string& path, long num_rows, const std::string& rows_of) {
  const std::vector<std::pair<int, std::string>> lines = DataLines(path, "row,marker");
  std::vector<std::pair<long, std::string>> rows;
  std::vector<int> line_of;
  long largest = -1;
  for (const auto& [line, text] : lines) {
    const std::vector<std::string_view> f = SplitDelimited(text, ',');
    if (f.size() != 2) {
      throw InputError(path, line, f.size() < 2 ? "marker" : "(field 3)",
                       fmt::format("expected 2 fields (row,marker), got {}", f.size()));
    }
    const std::string what = fmt::format("a data row of {} (integer >= 0)", rows_of);
    const long row = ParseInt(Trim(f[0]), {path, line, "row"}, what.c_str());
    if (row < 0 || (num_rows >= 0 && row >= num_rows)) {
      throw InputError(path, line, "row",
                       num_rows >= 0 ? fmt::format("row {} is outside {}'s {} data rows", row, rows_of, num_rows)
                                     : fmt::format("row {} is negative", row));
    }
    if (row >= (1L << 31)) throw InputError(path, line, "row", fmt::format("row {} is past any take's rows", row));
    largest = std::max(largest, row);
    rows.emplace_back(row, std::string(Trim(f[1])));
    line_of.push_back(line);
  }
  const long n = num_rows >= 0 ? num_rows : largest + 1;
  if (n > static_cast<long>(rows.size())) {
    // Some row is missing: name the first (the file cannot be complete).
    std::vector<char> seen(rows.size() + 1, 0);
    for (const auto& r : rows) {
      if (r.first < static_cast<long>(seen.size())) seen[r.first] = 1;
    }
    long first = 0;
    while (first < static_cast<long>(seen.size()) && seen[first]) ++first;
    throw InputError(path, 0, "row", fmt::format("{} has {} data rows but row {} has no label", rows_of, n, first));
  }
  std::vector<std::string> label(n);
  std::vector<int> seen(n, 0);
  for (size_t i = 0; i < rows.size(); ++i) {
    const long row = rows[i].first;
    if (seen[row]) {
      throw InputError(path, line_of[i], "row", fmt::format("row {} is labelled twice (first on line {})", row, seen[row]));
    }
    seen[row] = line_of[i];
    label[row] = std::move(rows[i].second);
  }
  return label;
}

}  // namespace swarmcap
