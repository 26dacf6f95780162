// `millviz compare A B` (docs/speed.md "Comparing releases"): whether two ensembles (two releases, two
// builds, a change of one's own) differ beyond what the seeds' spread allows. Per reading and run, the
// per-seed quantities of ensemble_runs.csv (t at alpha_cum = 0.1, 0.5, 0.9, final alpha_cum, ignited, the
// first ignition) and, per claim and definition, the claims module's per-seed samples (claims.json): the
// two medians, their difference, a two-sided Mann-Whitney U test, and Holm's rule over all of them at a
// family-wise error rate alpha.
#pragma once

#include <filesystem>

namespace millviz {

struct CompareRequest {
  std::filesystem::path a, b;   // ensemble folders (ensemble_runs.csv; claims.json when present)
  std::filesystem::path out;    // when set: compare.md and compare.csv written there
  double alpha = 0.05;          // family-wise error rate of Holm's procedure
};
// 0: no quantity differs; 1: at least one does (Holm-rejected); throws SceneError on bad input.
int compare_command(const CompareRequest& req);

}  // namespace millviz
