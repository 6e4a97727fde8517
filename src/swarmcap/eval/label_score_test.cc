#include "swarmcap/eval/label_score.h"

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

namespace fs = std::filesystem;

std::string Write(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / "swarmcap_label_score_test";
  fs::create_directories(dir);
  const std::string path = (dir / name).string();
  WriteFileAtomically(path, text);
  return path;
}

TEST(LabelScoreTest, CountsWrongLabelsBothWays) {
  const LabelScore s = ScoreLabels({{0, 1, -1, 2}}, {{0, 2, 3, -1}});
  EXPECT_EQ(s.true_positives, 1);
  EXPECT_EQ(s.false_positives, 2);  // point 1 (wrong marker), point 3 (a ghost labelled)
  EXPECT_EQ(s.false_negatives, 2);  // point 1, point 2 (missed)
  EXPECT_NEAR(s.precision(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(s.recall(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(s.f1(), 1.0 / 3.0, 1e-12);
  const LabelScore none;
  EXPECT_EQ(none.precision(), 1.0);
  EXPECT_EQ(none.recall(), 1.0);
}

TEST(LabelScoreTest, RowsGivePerMarkerCounts) {
  // rows: A right, B given C, a ghost given A, C missed, a ghost left.
  const LabelEvalResult r = ScoreRowLabels({"A", "C", "A", "", ""}, {"A", "B", "", "C", ""});
  EXPECT_EQ(r.observations, 5);
  EXPECT_EQ(r.labels_given, 3);
  EXPECT_EQ(r.truly_labelled, 3);
  EXPECT_EQ(r.total.true_positives, 1);
  EXPECT_EQ(r.total.false_positives, 2);
  EXPECT_EQ(r.total.false_negatives, 2);
  ASSERT_EQ(r.markers, (std::vector<std::string>{"A", "B", "C"}));
  EXPECT_EQ(r.per_marker[0].true_positives, 1);   // A
  EXPECT_EQ(r.per_marker[0].false_positives, 1);  // the ghost
  EXPECT_EQ(r.per_marker[1].false_negatives, 1);  // B, given C
  EXPECT_EQ(r.per_marker[1].false_positives, 0);
  EXPECT_EQ(r.per_marker[2].false_positives, 1);  // C on B's row
  EXPECT_EQ(r.per_marker[2].false_negatives, 1);  // C missed
  const nlohmann::json j = LabelEvalToJson(r);
  EXPECT_NEAR(j["f1"].get<double>(), 1.0 / 3.0, 1e-12);
  EXPECT_EQ(j["per_marker"]["C"]["false_negatives"].get<long>(), 1);
  EXPECT_EQ(j["per_marker"]["A"]["precision"].get<double>(), 0.5);
}

TEST(LabelScoreTest, ReadsEveryRowOnceInAnyOrder) {
  const std::string p = Write("ok.csv", "row,marker\n2,LKNE\n0,\n\n1,RKNE\n");
  EXPECT_EQ(ReadRowLabelsCsv(p, -1, "points.csv"), (std::vector<std::string>{"", "RKNE", "LKNE"}));
  EXPECT_EQ(ReadRowLabelsCsv(p, 3, "points.csv").size(), 3u);
  EXPECT_EQ(CountCsvRows(Write("d.csv", "frame,view,u,v\n0,0,1,2\n\n0,1,3,4\n"), "frame,view,u,v"), 2);
}

// Each broken file: the message names the file, line and field.
TEST(LabelScoreTest, BadFilesNameFileLineAndField) {
  struct Case {
    std::string text;
    long num_rows;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"row,label\n0,A\n", -1, ":1: field 'header'"},
      {"row,marker,extra\n0,A,1\n", -1, ":1: field 'header'"},
      {"row,marker\n0,A,1\n", -1, ":2: field '(field 3)'"},
      {"row,marker\n0\n", -1, ":2: field 'marker'"},
      {"row,marker\nx,A\n", -1, ":2: field 'row'"},
      {"row,marker\n-1,A\n", -1, ":2: field 'row'"},
      {"row,marker\n0,A\n1,B\n0,C\n", -1, ":4: field 'row': row 0 is labelled twice (first on line 2)"},
      {"row,marker\n0,A\n5,B\n", 3, ":3: field 'row': row 5 is outside points.csv's 3 data rows"},
      {"row,marker\n0,A\n2,B\n", -1, "field 'row': points.csv has 3 data rows but row 1 has no label"},
      {"row,marker\n0,A\n", 2, "field 'row': points.csv has 2 data rows but row 1 has no label"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string p = Write("bad" + std::to_string(i) + ".csv", cases[i].text);
    try {
      ReadRowLabelsCsv(p, cases[i].num_rows, "points.csv");
      ADD_FAILURE() << "case " << i << " was read";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(cases[i].expect), std::string::npos) << "case " << i << ": " << e.what();
    }
  }
}

}  // namespace
}  // namespace swarmcap
