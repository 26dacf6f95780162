#include "trajectory.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace millviz {

namespace fs = std::filesystem;

namespace {


SimOptions sim_options(const TrajectoryNeeds& n, int threads) {
  SimOptions o;
  o.threads = threads;
  o.energy_balance = n.energy;
  o.track_ball_contacts = true;  // the impact log (and the ignition candidates) always run
  return o;
}

bool contains_all(const std::vector<long>& have, const std::vector<long>& want, long upto) {
  for (long s : want)
    if (s <= upto && !std::binary_search(have.begin(), have.end(), s)) return false;
  return true;
}

}  // namespace

Simulation& Trajectory::simulation_before_first_step() {
  if (sim_->step_index() != 0) throw std::logic_error("Trajectory::simulation_before_first_step: the engine has stepped");
  return *sim_;
}

Trajectory::Trajectory(const Scene& scene, const TrajectoryNeeds& needs, int threads)
    : scene_(scene), needs_(needs), impacts_(scene.impact_gap_m), threads_(threads) {
  std::sort(needs_.thresholds_m.begin(), needs_.thresholds_m.end());
  needs_.thresholds_m.erase(std::unique(needs_.thresholds_m.begin(), needs_.thresholds_m.end()), needs_.thresholds_m.end());
  for (auto* v : {&needs_.frame_steps, &needs_.snapshot_steps}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  sim_ = std::make_unique<Simulation>(scene_, sim_options(needs_, threads));
  row_every_ = std::max(1L, std::lround(1e-4 / scene_.dt_s));  // one indicator row per 0.1 ms
  add_observers();
  loop_.observe(*sim_);
}

bool Trajectory::serves(const TrajectoryNeeds& n, std::string* why) const {
  auto no = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (n.energy && !needs_.energy) return no("it has no energy balance");
  if (n.compactness && !needs_.compactness) return no("it has no compactness log");
  for (double d : n.thresholds_m)
    if (!std::binary_search(needs_.thresholds_m.begin(), needs_.thresholds_m.end(), d))
      return no("its proximity log lacks the threshold d_ig = " + std::to_string(d) + " m");
  if (!n.thresholds_m.empty() && n.t_relax_s < needs_.t_relax_s)
    return no("its proximity log starts after an earlier relaxation time");
  if (n.frame_every > 0 && !(needs_.frame_every > 0 && n.frame_every % needs_.frame_every == 0))
    return no("it has no video frames at this frame interval");
  for (long s : n.frame_steps)
    if (s <= steps() && !frames_.count(s)) {
      const bool video_frame = needs_.frame_every > 0 && s % needs_.frame_every == 0;
      if (!video_frame) return no("it lacks a requested still");
    }
  if (!contains_all(needs_.snapshot_steps, n.snapshot_steps, steps()))
    return no("it lacks a requested snapshot or histogram time");
  return true;
}

void Trajectory::add_future_needs(const TrajectoryNeeds& n) {
  for (auto [have, want] : {std::pair{&needs_.frame_steps, &n.frame_steps}, std::pair{&needs_.snapshot_steps, &n.snapshot_steps}}) {
    for (long s : *want)
      if (s > steps()) have->push_back(s);
    std::sort(have->begin(), have->end());
    have->erase(std::unique(have->begin(), have->end()), have->end());
  }
  retrigger_outputs();
}

void Trajectory::add_observers() {
  loop_.add(Trigger::always(), [this](const Simulation& sim) { impacts_.after_step(sim); });
  loop_.add(Trigger::always(), [this](const Simulation& sim) { observe_candidates(sim); });
  prox_observer_ = loop_.add(Trigger::from_step(prox_start_ >= 0 ? prox_start_ : std::numeric_limits<long>::max()),
                             [this](const Simulation& sim) { prox_->after_step(sim); });
  if (!needs_.thresholds_m.empty())
    loop_.add(Trigger::always(), [this](const Simulation& sim) { start_proximity_if_due(sim); });
  frame_observer_ = loop_.add(Trigger::never(), [this](const Simulation& sim) { frames_[sim.step_index()] = capture_frame(sim); });
  snapshot_observer_ =
      loop_.add(Trigger::never(), [this](const Simulation& sim) { snapshots_[sim.step_index()] = capture_snapshot(sim); });
  loop_.add(Trigger::every(row_every_), [this](const Simulation& sim) { record_indicators(sim); });
  retrigger_outputs();
}

void Trajectory::retrigger_outputs() {
  Trigger frames = Trigger::at(needs_.frame_steps);
  if (needs_.frame_every > 0) frames.also_every(needs_.frame_every);
  loop_.retrigger(frame_observer_, frames);
  loop_.retrigger(snapshot_observer_, Trigger::at(needs_.snapshot_steps));
}

void Trajectory::observe_candidates(const Simulation& sim) {
  for (int w = 0; w < 2; ++w) {  // ignition candidates at the two bases
    const Impact* open = impacts_.open_impact(w);
    const auto& c = impacts_.compressed_now(w);
    if (open && !c.empty()) candidates_.push_back({sim.step_index(), w, open->normal_speed_m_s, c});
  }
}

void Trajectory::start_proximity_if_due(const Simulation& sim) {
  const long st = sim.step_index();
  if (!prox_ && sim.time_s() >= needs_.t_relax_s && !candidates_.empty() && candidates_.back().step == st) {
    // the earliest possible ignition: the log is needed from the next step on
    prox_ = ProximityRecorder::for_scene(needs_.thresholds_m, scene_);
    prox_->set_own_thread(log_thread_);
    if (sim_->threads() != threads_) sim_->set_threads(threads_);  // the log takes its core back
    prox_start_ = st + 1;
    loop_.retrigger(prox_observer_, Trigger::from_step(prox_start_));
  }
}

void Trajectory::set_log_thread(bool on) {
  log_thread_ = on;
  if (prox_) prox_->set_own_thread(on);
}

bool Trajectory::set_threads_before_log(int threads) {
  if (prox_) return false;
  sim_->set_threads(threads);
  return true;
}

void Trajectory::record_indicators(const Simulation& sim) {
  IndicatorRow r;
  r.step = sim.step_index();
  if (needs_.energy) {
    const auto& e = sim.energy();
    r.kinetic_j = e.kinetic_j, r.spring_j = e.spring_j, r.work_fictitious_j = e.work_fictitious_j;
    r.dissipated_j = e.dissipated_j, r.residual_j = e.residual_j(), r.max_abs_residual_j = e.max_abs_residual_j;
  }
  for (int c = 0; c < kPairClassCount; ++c) r.max_overlap[c] = sim.max_overlap_ratio()[c];
  r.neighbour_builds = sim.neighbour_builds();
  if (needs_.compactness) {
    const Compactness c = compactness(scene_, sim);
    r.near_wall_fraction = c.near_wall_fraction, r.x_extent90_m = c.x_extent90_m;
    r.near_wall2_fraction = c.near_wall2_fraction, r.wall_contact_fraction = c.wall_contact_fraction;
  }
  rows_.push_back(r);
}

void Trajectory::extend(long to_step, const std::function<void(long)>& progress) {
  auto inject = [this](Simulation& sim) {  // fault injection (tests) before the step it names
    if (sim.step_index() != fault_step_) return;
    const auto X = sim.x(), Y = sim.y(), Z = sim.z();
    sim.set_body(fault_id_, {X[fault_id_], Y[fault_id_], Z[fault_id_]}, {std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0});
  };
  loop_.advance(*sim_, to_step, inject, progress);
}

std::size_t Trajectory::threshold_index(double d) const {
  const auto& th = prox_->thresholds();
  const auto it = std::find(th.begin(), th.end(), d);
  if (it == th.end()) throw std::logic_error("proximity threshold not recorded");
  return static_cast<std::size_t>(it - th.begin());
}

std::vector<ProximityInterval> Trajectory::proximity(double d) const {
  if (!prox_) return {};
  return prox_->intervals(threshold_index(d), steps());
}

std::size_t Trajectory::proximity_intervals() const {
  return prox_ ? prox_->interval_count() : 0;
}

void Trajectory::save(const fs::path& p) const {
  ByteWriter w;
  w.str(mechanical_input_hash(scene_));
  w.pod<std::uint8_t>(needs_.energy);
  w.pod<std::uint8_t>(needs_.compactness);
  w.vec(needs_.thresholds_m);
  w.pod(needs_.t_relax_s);
  w.pod(needs_.frame_every);
  w.vec(needs_.frame_steps);
  w.vec(needs_.snapshot_steps);
  w.pod(sim_->step_index());
  w.vec(sim_->save_state());
  impacts_.save(w);
  w.pod<std::uint64_t>(candidates_.size());
  for (const auto& c : candidates_) w.pod(c.step), w.pod(c.wall), w.pod(c.speed_m_s), w.vec(c.ids);
  w.pod(prox_start_);
  if (prox_) prox_->save(w);
  w.pod<std::uint64_t>(frames_.size());
  for (const auto& [s, f] : frames_) w.pod(s), w.vec(f.xyz), w.pod(f.ball);
  w.pod<std::uint64_t>(snapshots_.size());
  for (const auto& [s, r] : snapshots_) {
    w.pod(s), w.pod(r.t_s);
    for (auto* v : {&r.x, &r.y, &r.z, &r.vx, &r.vy, &r.vz}) w.vec(*v);
    w.pod(r.ball_x), w.pod(r.ball_v);
  }
  w.vec(rows_);
  write_checked_file(p, kTrajectoryMagic, w.bytes());
}

namespace {
// The trajectory file's parts (Trajectory::save writes them in this order), each read and bounded.
TrajectoryNeeds read_needs(ByteReader& r) {
  TrajectoryNeeds n;
  n.energy = r.pod<std::uint8_t>() != 0;
  n.compactness = r.pod<std::uint8_t>() != 0;
  n.thresholds_m = r.vec<double>();
  n.t_relax_s = r.pod<double>();
  n.frame_every = r.pod<long>();
  n.frame_steps = r.vec<long>();
  n.snapshot_steps = r.vec<long>();
  return n;
}

std::vector<CandidateRecord> read_candidates(ByteReader& r) {
  std::vector<CandidateRecord> candidates;
  const auto nc = r.pod<std::uint64_t>();
  for (std::uint64_t k = 0; k < nc; ++k) {
    CandidateRecord c;
    c.step = r.pod<long>(), c.wall = r.pod<int>(), c.speed_m_s = r.pod<double>(), c.ids = r.vec<int>();
    candidates.push_back(std::move(c));
  }
  return candidates;
}

std::map<long, FrameRecord> read_frames(ByteReader& r) {
  std::map<long, FrameRecord> frames;
  const auto nf = r.pod<std::uint64_t>();
  for (std::uint64_t k = 0; k < nf; ++k) {
    FrameRecord f;
    f.step = r.pod<long>(), f.xyz = r.vec<float>(), f.ball = r.pod<std::array<float, 3>>();
    frames[f.step] = std::move(f);
  }
  return frames;
}

std::map<long, SnapshotRecord> read_snapshots(ByteReader& r) {
  std::map<long, SnapshotRecord> snapshots;
  const auto ns = r.pod<std::uint64_t>();
  for (std::uint64_t k = 0; k < ns; ++k) {
    SnapshotRecord s;
    s.step = r.pod<long>(), s.t_s = r.pod<double>();
    for (auto* v : {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz}) *v = r.vec<double>();
    s.ball_x = r.pod<Vec3>(), s.ball_v = r.pod<Vec3>();
    snapshots[s.step] = std::move(s);
  }
  return snapshots;
}
}  // namespace

std::unique_ptr<Trajectory> Trajectory::load(const fs::path& p, const Scene& scene, int threads) {
  const std::string data = read_checked_file(p, kTrajectoryMagic);
  ByteReader r(data, p.string());
  if (r.str() != mechanical_input_hash(scene)) r.fail("it belongs to other mechanical inputs");
  // Every field is read and bounded first; the engine (and its cell grid) is built only for a file that
  // parses to its end, so that a corrupt file costs no more than its size.
  const TrajectoryNeeds n = read_needs(r);
  const long step = r.pod<long>();
  const auto state = r.vec<double>();
  ImpactLog impacts(scene.impact_gap_m);
  impacts.load(r);
  std::vector<CandidateRecord> candidates = read_candidates(r);
  const long prox_start = r.pod<long>();
  std::unique_ptr<ProximityRecorder> prox;
  if (prox_start >= 0) {
    prox = ProximityRecorder::for_scene(n.thresholds_m, scene);
    prox->load(r);
  }
  std::map<long, FrameRecord> frames = read_frames(r);
  std::map<long, SnapshotRecord> snapshots = read_snapshots(r);
  auto rows = r.vec<IndicatorRow>();
  if (!r.at_end()) r.fail("trailing data");

  auto t = std::unique_ptr<Trajectory>(new Trajectory(scene, n, threads));
  try {
    t->sim_->load_state(step, state);
  } catch (const std::exception& e) {
    r.fail(e.what());
  }
  t->impacts_ = std::move(impacts);
  t->candidates_ = std::move(candidates);
  t->prox_ = std::move(prox);
  t->prox_start_ = prox_start;
  t->loop_.retrigger(t->prox_observer_, prox_start >= 0 ? Trigger::from_step(prox_start) : Trigger::never());
  t->frames_ = std::move(frames);
  t->snapshots_ = std::move(snapshots);
  t->rows_ = std::move(rows);
  t->check_loaded(r, step);
  return t;
}


}  // namespace millviz

namespace millviz {

// A file whose checksum matches may still be inconsistent (written by another build, or crafted): every
// count, id and step is checked against the scene before the trajectory is used.
void Trajectory::check_loaded(const ByteReader& r, long step) const {
  const long n = scene_.particle_count;
  if (step < 0) r.fail("field step = " + std::to_string(step));
  for (const auto& c : candidates_) {
    if (c.step < 0 || c.step > step || c.wall < 0 || c.wall > 1) r.fail("field candidates: step or wall out of range");
    for (int id : c.ids)
      if (id < 0 || id >= n) r.fail("field candidates: particle id " + std::to_string(id) + " of " + std::to_string(n));
  }
  if (prox_start_ > step + 1) r.fail("field proximity_start_step = " + std::to_string(prox_start_));
  for (const auto& [st, f] : frames_)
    if (st < 0 || st > step || f.xyz.size() != static_cast<std::size_t>(3 * n)) r.fail("field frames: step or size");
  for (const auto& [st, sn] : snapshots_)
    for (const auto* v : {&sn.x, &sn.y, &sn.z, &sn.vx, &sn.vy, &sn.vz})
      if (st < 0 || st > step || v->size() != static_cast<std::size_t>(n)) r.fail("field snapshots: step or size");
  for (const auto& row : rows_)
    if (row.step < 0 || row.step > step) r.fail("field indicator rows: step " + std::to_string(row.step));
  for (const auto& row : rows_)
    if (!(row.near_wall_fraction >= -1 && row.near_wall_fraction <= 1) || !std::isfinite(row.x_extent90_m) ||
        !(row.near_wall2_fraction >= -1 && row.near_wall2_fraction <= 1) ||
        !(row.wall_contact_fraction >= -1 && row.wall_contact_fraction <= 1))
      r.fail("field indicator rows: compactness at step " + std::to_string(row.step));
}

}  // namespace millviz
