// The paper's claims, each owned here once (docs/claims.md): the paper's words and where they stand, the
// measurement under each definition (the primary one fixed from the words before any result was seen,
// the alternatives beside it), the rule and the verdict. The same code evaluates one seed (`figures`) and N
// seeds (`ensemble`, `figures --seeds`); it emits rows, and every table (validate.md, ensemble.md, the
// report, README) is rendered from the rows, never parsed back.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "measures.h"
#include "run_folder.h"
#include "scene.h"

namespace millviz {

// What the claims read of one finished run folder.
struct RunRecord {
  std::string run, reading;
  int seed = 0;
  Scene scene;
  std::filesystem::path dir;
  double simulated_s = 0;                          // [s] manifest simulated_time_s
  double t01_s = 0, t05_s = 0, t09_s = 0;          // [s] alpha_cum = 0.1, 0.5, 0.9 (NaN: not reached)
  double t_first_s = 0;                            // [s] first ignition (NaN: none)
  double alpha_cum_final = 0;                      // [-]
  int ignited = 0;
  std::vector<double> t_ig_s;                      // [s] ignition times of the ignited particles (ignition.csv)
  std::vector<WallImpact> impacts;                 // impacts.csv
  std::vector<double> c_t_s, near1, near2, contact, extent_m;  // compactness.csv columns (empty: not written)
};
RunRecord read_run_record(const Scene& scene, const std::string& run, int seed, const std::filesystem::path& dir);

// A run dies out when fewer than 10 particles ignite.
inline constexpr int kDiesOutBelowIgnited = 10;
inline bool dies_out(int ignited) { return ignited < kDiesOutBelowIgnited; }

// Relaxation (the paper: "information about starting conditions is lost within two cycles"): of the
// particle pairs that are nearest neighbours in `initial` (centre distance <= 1.05 `spacing_m`), the share
// [-] still that close in each of `later`.
std::vector<double> neighbour_pairs_kept(const SnapshotFile& initial, const std::vector<SnapshotFile>& later, double spacing_m);

// One definition's measurement of a claim in one reading.
struct ClaimValue {
  std::string definition;     // e.g. "alternations between the bases"
  bool primary = false;
  double value = 0, lo = 0, hi = 0;  // median over seeds and its 2.5-97.5 % interval (NaN: none; one seed: lo = hi = NaN)
  int n = 0;                  // seeds measured
  std::string text;           // the measurement as the tables print it
  std::string verdict;        // agrees, differs, single realisation, not shown, by construction
  std::vector<double> samples;  // the per-seed values the median is taken over (+inf: not reached; empty: a
                                // value not taken over seeds, e.g. a ratio of medians); `millviz compare` tests them
};
struct ClaimRow {
  std::string id, claim, quote, where, rule, reading;
  std::vector<ClaimValue> values;  // the primary definition first
  std::string note;                // e.g. what its parameters give analytically; whether the verdict flips
};

// Whether `id` names a claim evaluate_claims can report: the fixed ids, or impacts_per_swing_<nu in Hz>.
bool is_claim_id(const std::string& id);
const std::vector<std::string>& fixed_claim_ids();  // every id but the per-frequency impacts ones, in the rows' order

// Whether a scene has these Table 1 parameters (each within a relative 1e-9): nu [Hz], k [1/s], d_ig [m],
// alpha_min [-]. How the claims find a run by what it is rather than by its name (a companion scene such as
// validation/scenes/run01_alpha_min_0.05.toml beside the embedded ones).
bool has_table1_parameters(const Scene& s, double nu_hz, double k_per_s, double d_ig_m, double alpha_min);

// Every claim for every reading present in `runs` (seeds: the distinct seeds of each reading).
std::vector<ClaimRow> evaluate_claims(const std::vector<RunRecord>& runs);

// Renderings of the rows: a Markdown table (one row per claim and reading; the primary definition's
// verdict, the alternatives in the measurement cell) and JSON (claims.json, which the report reads).
std::string claims_markdown(const std::vector<ClaimRow>& rows);
std::string claims_json(const std::vector<ClaimRow>& rows);
std::vector<ClaimRow> read_claims_json(const std::filesystem::path& p);
std::vector<ClaimRow> read_claims_json_text(const std::string& text);

// The typical seed of a reading (docs/results.md "Default seed"): over the Table 1 runs whose t(alpha_cum = 0.5)
// median over all seeds is reached, the seed with the smallest sum of |ln(t05(seed) / median)|; a seed that
// does not reach 0.5 in such a run is not typical. Ties: the smallest seed. -1 when no seed qualifies.
int typical_seed(const std::vector<RunRecord>& runs, const std::string& reading);

}  // namespace millviz
