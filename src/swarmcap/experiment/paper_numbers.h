// The numbers the paper publishes in section IV (Tables II, IV, V, VI and
// VII), printed beside ours in the experiment report. Copied from the
// paper's tables as printed, inconsistencies included (Table II's mean mu
// 12.77 mm vs Table VII's 11.69 mm for the same setting; NOTES.md).
// MMTA in %, distances in mm; NaN where the paper prints NaN.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace swarmcap {

struct PaperMetrics {
  std::string row;  // an action, "mean", or a configuration name
  double mmta_pct, mmtp_mm, mean_mm, std_mm;
};

// Table II: base configuration, 25 fps (rows stretch, wave, walk, jump,
// skip, mean; the paper has no jog).
const std::vector<PaperMetrics>& PaperTable2();
// Table IV: the mean row of each configuration (base, config1, config2, config3).
const std::vector<PaperMetrics>& PaperTable4();
// Table V: base configuration, 12 fps.
const std::vector<PaperMetrics>& PaperTable5();

struct PaperStageTime {
  std::string stage;  // "torso", "arms", "legs", "head"
  double seconds;     // per frame (MATLAB, 2.67 GHz Core2)
};
// Table VI.
const std::vector<PaperStageTime>& PaperTable6();

struct PaperComparison {
  std::string row;  // an action or "mean"
  double apso_mm, pa_mm, apf_mm;
};
// Table VII: mean tracking error of the proposed algorithm, PA and APF
// (the paper has no PF column despite its caption).
const std::vector<PaperComparison>& PaperTable7();

// The row called `row` of a table, nullptr when the paper has none.
const PaperMetrics* FindPaperRow(const std::vector<PaperMetrics>& table, std::string_view row);
const PaperComparison* FindPaperRow(const std::vector<PaperComparison>& table, std::string_view row);

}  // namespace swarmcap
