// A recorded trajectory (docs/outputs.md "Trajectory cache, reaction replay and resumption"): what the reaction replay, the outputs and the images
// need of one mechanical run, plus the live state from which it can be extended bit for bit. The reaction
// does not act on the mechanics, so every scene with the same mechanical inputs shares it.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "observers.h"
#include "proximity.h"
#include "simulation.h"
#include "step_loop.h"

namespace millviz {

// Ignition candidates: at a step where the ball has an open impact with base `wall` and particles are
// compressed between them (ids ascending), as the online reaction sees them.
struct CandidateRecord {
  long step = 0;
  int wall = 0;
  double speed_m_s = 0;  // ball speed towards the base when the impact opened [m/s]
  std::vector<int> ids;
};

// The first 8 bytes of a saved trajectory: its format (02: compactness in the indicator rows; 03: the
// fractions within two diameters of a wall and in contact with it, the ball's normal speed after an impact).
inline constexpr char kTrajectoryMagic[8] = {'M', 'V', 'T', 'R', 'A', 'J', '0', '3'};

// Error indicators every 0.1 ms of simulated time.
struct IndicatorRow {
  long step = 0;
  double kinetic_j = 0, spring_j = 0, work_fictitious_j = 0, dissipated_j = 0, residual_j = 0;
  double max_abs_residual_j = 0;
  double max_overlap[kPairClassCount] = {0, 0, 0, 0};
  long neighbour_builds = 0;
  double near_wall_fraction = -1, x_extent90_m = -1;  // [-], [m] (observers.h Compactness); -1: not recorded
  double near_wall2_fraction = -1, wall_contact_fraction = -1;  // [-] (observers.h Compactness); -1: not recorded
};

// What a command needs of the mechanics.
struct TrajectoryNeeds {
  bool energy = false;
  bool compactness = false;          // compactness.csv ([output] compactness_log)
  std::vector<double> thresholds_m;  // proximity log thresholds (empty: no reaction)
  double t_relax_s = 0;              // the log starts after the first ignition candidate at t >= t_relax_s
  long frame_every = 0;              // video frames at multiples of this step count (0: none)
  std::vector<long> frame_steps;     // stills
  std::vector<long> snapshot_steps;  // VTK snapshots and histograms
};

class Trajectory {
 public:
  // A new trajectory at step 0 of `scene`.
  Trajectory(const Scene& scene, const TrajectoryNeeds& needs, int threads);
  // Loads a saved one (cache entry or checkpoint); throws CorruptFileError naming the file.
  static std::unique_ptr<Trajectory> load(const std::filesystem::path& p, const Scene& scene, int threads);
  void save(const std::filesystem::path& p) const;  // atomic

  // Whether extending this trajectory can serve `needs`; otherwise `why` says what is missing.
  bool serves(const TrajectoryNeeds& needs, std::string* why) const;
  // Frames and snapshots requested after the current step are recorded from now on.
  void add_future_needs(const TrajectoryNeeds& needs);
  // Steps the mechanics up to `to_step`, recording; `progress(step)` after each step.
  void extend(long to_step, const std::function<void(long)>& progress = {});

  // Fault injection for tests: after step `step`, particle `id` gets a non-finite velocity.
  void inject_nonfinite(long step, int id) { fault_step_ = step, fault_id_ = id; }

  long steps() const { return sim_->step_index(); }
  const TrajectoryNeeds& needs() const { return needs_; }
  const std::vector<CandidateRecord>& candidates() const { return candidates_; }
  long proximity_start_step() const { return prox_start_; }  // -1: not started
  // Proximity intervals for threshold d (must be one of needs().thresholds_m), up to steps().
  std::vector<ProximityInterval> proximity(double d_m) const;
  // The same without copying: f(interval) for each.
  template <class F>
  void for_each_proximity(double d_m, F&& f) const {
    if (prox_) prox_->for_each_interval(threshold_index(d_m), steps(), f);
  }
  std::size_t proximity_intervals() const;
  const std::map<long, FrameRecord>& frames() const { return frames_; }
  const std::map<long, SnapshotRecord>& snapshots() const { return snapshots_; }
  const std::vector<IndicatorRow>& indicators() const { return rows_; }
  const std::vector<Impact>& impacts() const { return impacts_.impacts(); }
  const ImpactLog& impact_log() const { return impacts_; }
  const Simulation& simulation() const { return *sim_; }
  // Tests: the engine before its first step, to place bodies by hand (Simulation::set_body, refresh) so
  // that a hand-built case is recorded, and replayed, like any trajectory. Throws once it has stepped.
  Simulation& simulation_before_first_step();
  long indicator_every() const { return row_every_; }
  // Records the proximity log on a thread of its own beside the engine (the same log bit for bit).
  void set_log_thread(bool on);
  // Until the proximity log starts, the engine steps on `threads` threads (the core kept for the log's
  // thread is idle until then), and on the trajectory's own count from the log's first step on; the
  // trajectory is the same bit for bit. No effect once the log has started: then returns false.
  bool set_threads_before_log(int threads);

 private:
  // The observers of the recording, in this order: impacts, ignition candidates, proximity log (from
  // its start step on), the log's start decision, frames, snapshots, indicator rows.
  void add_observers();
  void retrigger_outputs();  // frames and snapshots after needs_ changed
  void observe_candidates(const Simulation& sim);
  void start_proximity_if_due(const Simulation& sim);
  void record_indicators(const Simulation& sim);
  std::size_t threshold_index(double d_m) const;
  void check_loaded(const ByteReader& r, long step) const;
  Scene scene_;
  TrajectoryNeeds needs_;
  std::unique_ptr<Simulation> sim_;
  ImpactLog impacts_;
  std::unique_ptr<ProximityRecorder> prox_;
  long prox_start_ = -1;
  bool log_thread_ = false;
  int threads_ = 1;  // engine threads while the log records
  long row_every_ = 1;
  long fault_step_ = -1;
  int fault_id_ = 0;
  std::vector<CandidateRecord> candidates_;
  std::map<long, FrameRecord> frames_;
  std::map<long, SnapshotRecord> snapshots_;
  std::vector<IndicatorRow> rows_;
  StepLoop loop_;
  std::size_t prox_observer_ = 0, frame_observer_ = 0, snapshot_observer_ = 0;
};

}  // namespace millviz
