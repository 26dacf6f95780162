// The run pipeline (ARCHITECTURE.md): plan -> trajectory from the store -> advance until the replay
// decides the end -> one writer per output -> manifest. run_scene() in run.cpp is this sequence; every
// command that runs a scene (run, render, table1, figures) goes through it.
#pragma once

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "alpha_cum.h"
#include "frames.h"
#include "reaction.h"
#include "replay.h"
#include "run.h"
#include "run_folder.h"
#include "run_writers.h"
#include "scene.h"
#include "trajectory.h"
#include "trajectory_store.h"

namespace millviz {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0);

// Proximity thresholds recorded by default: every d_ig of the embedded scenes sharing the trajectory.
std::vector<double> shared_proximity_thresholds(const Scene& scene);

// What a run must compute, decided before anything is simulated.
struct RunPlan {
  Scene scene;
  std::filesystem::path out;
  bool with_reaction = false;
  double t_end_s = 0;       // [s] horizon
  long total_steps = 0;     // horizon in steps
  ReactionParams params;
  std::vector<long> snapshot_steps, histogram_steps, still_steps;
  std::vector<long> spread_candidates;  // steps recorded for [output] snapshot_count (129 over the horizon)
  long frame_every = 1;     // steps between video frames
  TrajectoryNeeds needs;
  long last_output_step = 0;  // snapshots, histograms and stills within the horizon must be reached
};
// The snapshot steps a run that ended at step `end` writes: the scene's times, and [output] snapshot_count
// of the candidates, each the nearest to j/(count - 1) of the end.
std::vector<long> snapshot_steps_written(const RunPlan& p, long end);
// Validates the request (horizon, stability, output folders, --at times); throws SceneError/OutputError.
RunPlan plan_run(const RunRequest& req);

// A reaction replayed on a recorded trajectory as `millviz run` would replay it for `scene` (no stills, no
// video): the replay, the step the run would end at (-1: the trajectory is too short to decide), and the
// alpha_cum curve the run would write to alpha_cum.csv (when undecided, up to what is recorded). The
// scene's d_ig must be one of the trajectory's proximity thresholds.
struct ReplayedRun {
  ReplayOutcome replay;
  long end_step = -1;
  AlphaCumCurve curve;
};
ReplayedRun replay_run(const Trajectory& traj, const Scene& scene);

// How the mechanics advanced and where the run ends.
struct Advance {
  long end = -1;           // the run's last step (outputs are cut there)
  long reaction_end = -1;  // where the online run's mechanics would stop for the reaction
  ReplayOutcome replay;
  int status = kOk;
  std::string failure;
  double replay_ms = 0, dem_wall_s = 0;
  bool extended = false;
  int threads_before_log = 1;  // engine threads until the proximity log started, in this advance
};
// Extends `traj` in chunks, replaying the reaction after each, until the end is decided; saves a
// checkpoint to `store_file` every req.checkpoint_every_s wall seconds.
// Frames whose colour is final (every ignition up to their time is known) go to `video` as they are
// recorded, so that the video is drawn beside the simulation.
Advance advance_until_decided(const RunRequest& req, const RunPlan& plan, Trajectory& traj,
                              const std::filesystem::path& store_file, VideoPipe* video);

// The reaction's outputs and their summary (alpha_cum.csv, ignition.csv, the manifest's "reaction").
struct ReactionOutputs {
  AlphaCumCurve curve;
  std::string end_reason;
  int status = kOk;  // kNoIgnition when the reaction never ignited
  nlohmann::ordered_json json;
};
// Writers, one per output; each appends to the folder's list of written files.
void write_mechanics_outputs(const RunPlan& plan, const Trajectory& traj, const Advance& adv,
                             const ReactionResult* rr, RunFolder& folder);
ReactionOutputs write_reaction_outputs(const RunPlan& plan, const Advance& adv, const ReactionResult& rr,
                                       RunFolder& folder);
nlohmann::ordered_json write_images(const RunRequest& req, const RunPlan& plan, const Trajectory& traj,
                                    const Advance& adv, const ReactionResult* rr, long cached_steps, VideoPipe* video,
                                    RunFolder& folder);

// The manifest (docs/outputs.md): version, parameters, hashes, wall time, trajectory provenance,
// error indicators, reaction, images, outputs.
struct ManifestInputs {
  const RunRequest& req;
  const RunPlan& plan;
  const Trajectory& traj;
  const Advance& adv;
  const TrajectoryStore::Found& found;  // trajectory provenance
  long cached_steps = 0;
  Clock::time_point t_start;
  std::string end_reason;
  const nlohmann::ordered_json* reaction = nullptr;  // null: no reaction outputs
  const nlohmann::ordered_json* images = nullptr;
};
nlohmann::ordered_json manifest_json(const ManifestInputs& in, const std::vector<std::string>& outputs);
// What a run's outputs should be read with care for (manifest "warnings", also printed on stderr): a wall
// overlap beyond 2 diameters.
std::vector<std::string> run_warnings(const Simulation& sim);

}  // namespace millviz
