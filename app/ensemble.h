// `millviz ensemble` (README "Ensembles"): seeds of each run, their per-seed results, and summaries over
// the seeds (median and the 2.5-97.5 % percentile interval).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "scene.h"

namespace millviz {

struct EnsembleRequest {
  std::vector<std::string> scenes;  // names, paths, or "table1" (runs 1-16)
  int seeds = 8;                    // seeds 1..seeds
  std::vector<std::string> readings = {"design"};
  int jobs = 1;                     // worker processes
  int threads = 1;                  // engine threads per worker
  std::filesystem::path out;        // default out/ensemble
  bool keep_logs = false;           // keep each trajectory in the cache after all its runs are written
  bool progress = true;
};
int ensemble_command(const EnsembleRequest& req);

// One finished member of an ensemble: its run folder.
struct EnsembleMember {
  std::string run, reading;
  int seed = 1;
  std::filesystem::path dir;
};

// What one member's run folder gives.
struct EnsembleRow {
  std::string run, reading, end_reason;
  int seed = 1;
  double nu_hz = 0, k_per_s = 0, d_ig_m = 0, alpha_min = 0, period_s = 0;
  double t01_s, t05_s, t09_s;        // [s] NaN: not reached
  double alpha_cum_final = 0;
  int ignited = 0, first_candidates = 0;
  double t_first_s;                  // [s] NaN: never ignited
  double simulated_s = 0;            // [s]
  std::vector<double> t_ig_s;        // [s] ignition times (ignition.csv)
  struct MainImpact {
    double t_s, speed_m_s, restitution;
  };
  std::vector<MainImpact> main_impacts;  // ball-base impacts above 0.5 m/s after two swings (impacts.csv)
  std::filesystem::path dir;             // the run folder (snapshots, compactness.csv)
  double dt_s = 0, lattice_spacing_m = 0, vial_length_m = 0;  // [s], [m], [m] of the scene
  std::vector<double> snapshot_times_s, histogram_times_s;    // [s] of the scene
};
struct EnsembleResult {
  int status = 0;  // worst exit status of the workers
  std::vector<EnsembleMember> members;
  std::vector<EnsembleRow> rows;  // what each member's run folder gives, in the members' order
};
// Runs (or resumes) the ensemble and writes its CSVs; what ensemble_command and `figures --seeds` use.
EnsembleResult run_ensemble(const EnsembleRequest& req);

EnsembleRow read_member(const Scene& scene, const std::string& run, const std::string& reading, int seed, const std::filesystem::path& dir);
// The paper's claims over the seeds (Markdown table, one column per reading, each verdict by the rule in
// its row): the second part of ensemble.md and the body of `figures --seeds`'s validate.md.
std::string ensemble_claims_md(const std::vector<EnsembleRow>& rows);
// ensemble_runs.csv (one row per seed and run), ensemble_summary.csv (per reading and run),
// ensemble_pooled.csv (per reading and frequency, pooled over seeds), ensemble.md.
void write_ensemble_outputs(const std::vector<EnsembleRow>& rows, const std::filesystem::path& out);

}  // namespace millviz
