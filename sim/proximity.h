// Proximity log for the reaction replay (README "Reaction replay"): for every step from `start_step` on
// and each surface-gap threshold d_k, the intervals of consecutive steps during which a pair's surface gap
// is <= d_k (overlap counts as within). The gap is computed with exactly the expression of the online
// reaction, so the replay decides "in range" bit for bit as the online check does.
//
// How it stays cheap (README "Speed"):
// - Candidate pairs: every pair that can be within 2 r + d_max is in a list, kept up to date per body.
//   Each body has an anchor; a body past half a skin from its anchor is re-anchored where it is: its
//   pairs now beyond 2 r + d_max + 1.5 skin are dropped and the bodies within that distance added,
//   found in a grid of the anchors. A pair left out then cannot come within 2 r + d_max before one of
//   its two bodies is re-anchored again, so the list never needs a full rebuild (only at the start and
//   after a checkpoint is loaded).
// - Every step, every candidate pair's squared centre distance is compared with the band of its
//   current threshold level (bounds a relative 1e-9 inside the thresholds); only a pair outside its
//   band is checked exactly, with the online expression. So the log is the one an every-step check of
//   every pair gives.
// - Anchors are relative to the powder's mean position: the granular body crosses the vial as a whole,
//   and a common translation changes no pair distance.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "cell_grid.h"
#include "serial.h"
#include "simulation.h"

namespace millviz {

struct ProximityInterval {
  std::int32_t i = 0, j = 0;    // particle ids, i < j
  std::int64_t first = 0, last = 0;  // steps, inclusive
};

class ProximityRecorder {
 public:
  // thresholds_m ascending; `skin_m`: candidate-list margin [m] (a body is re-anchored past half of it).
  // The vial (half length along x, radius) [m] bounds the anchor grid: positions relative to the mean lie
  // within twice its extent; any beyond fall in its edge cells.
  ProximityRecorder(std::vector<double> thresholds_m, double particle_radius_m, int particle_count,
                    double vial_half_length_m, double vial_radius_m, double skin_m = 4.0e-4);
  // The recorder for a scene's powder and vial.
  static std::unique_ptr<ProximityRecorder> for_scene(const std::vector<double>& thresholds_m, const Scene& s) {
    return std::make_unique<ProximityRecorder>(thresholds_m, s.particle_radius_m(), s.particle_count, s.half_length_m(),
                                               s.vial_radius_m);
  }
  ~ProximityRecorder();
  ProximityRecorder(const ProximityRecorder&) = delete;
  ProximityRecorder& operator=(const ProximityRecorder&) = delete;
  // Records the step the simulation has just completed. With its own thread, only the positions are
  // copied here and the recording runs on that thread, the same computation in the same order, so the
  // log is the same bit for bit; every accessor below first waits until the queued steps are recorded.
  void after_step(const Simulation& sim);
  // On: record on a worker thread beside the engine (a bounded queue of `queue_steps` position sets).
  void set_own_thread(bool on, std::size_t queue_steps = 32);
  bool own_thread() const { return async_ != nullptr; }
  const std::vector<double>& thresholds() const { return d_; }
  // Closed intervals of threshold k, plus the open ones as if they closed at `last_step` (the last step
  // recorded): the log of the trajectory so far.
  std::vector<ProximityInterval> intervals(std::size_t k, long last_step) const;
  std::size_t interval_count() const;  // closed and open, all thresholds
  // Calls f(interval) for every interval of threshold k (open ones end at last_step), without copying.
  template <class F>
  void for_each_interval(std::size_t k, long last_step, F&& f) const {
    drain();
    for (const auto& v : closed_[k]) f(v);
    for (std::size_t p = 0; p < ci_.size(); ++p)
      if (k0_[p] <= k) f(ProximityInterval{ci_[p], cj_[p], start_[p * d_.size() + k], last_step});
  }
  std::size_t candidate_pairs() const { return drain(), ci_.size(); }
  // Where the recording time goes (`millviz bench --mode proximity`; off unless set_timing(true)):
  // wall time [s] summed over the steps recorded with timing on, per part of record().
  struct PhaseTimes {
    long steps = 0;
    double mean_and_scan_s = 0;  // the mean position and the scan for bodies past half a skin
    double reanchor_s = 0;       // re-anchoring those bodies (their pairs dropped and added)
    double band_s = 0;           // every candidate pair against its band
    double exact_s = 0;          // the exact checks of the pairs outside their band
  };
  void set_timing(bool on) { timing_ = on; }
  PhaseTimes phase_times() const { return drain(), times_; }
  long builds() const { return drain(), builds_; }            // full candidate builds (the first step, after a load)
  long anchors() const { return drain(), anchors_; }          // bodies re-anchored
  long drops() const { return drain(), drops_; }              // candidate pairs dropped at re-anchorings
  long pair_checks() const { return drain(), pair_checks_; }  // exact pair checks
  void save(ByteWriter& w) const;  // closed intervals and the open state (the candidate list is rebuilt)
  void load(ByteReader& r);

 private:
  struct Async;
  void record(long step);  // one step from the positions in px_, py_, pz_
  void drain() const;      // waits until every queued step is recorded; rethrows the thread's failure
  std::unique_ptr<Async> async_;
  void full_build(long step);
  void reanchor(int i);
  void add_pair(int a, int b);
  void remove_pair(std::size_t p);
  void check_pair(std::size_t p, long step);  // exact check at `step`: intervals opened or closed
  void grid_insert(int id, int cell);
  void grid_remove(int id);
  template <class F>
  void for_each_anchor_within(double x, double y, double z, double radius, F&& f) const;
  std::vector<double> d_;
  double r_;
  int n_;
  double skin_;
  std::vector<double> in2_, out2_;    // per threshold: (2 r + d_k)^2 (1 -/+ 1e-9) [m^2]
  std::vector<double> band_lo_, band_hi_;  // per level k (0..K): a pair at level k stays there while lo < s^2 < hi [m^2]
  std::vector<double> px_, py_, pz_;  // by id, this step [m]
  std::array<double, 3> shift_{};     // the powder's mean position this step [m]
  struct AnchorNode {  // by id: the anchor relative to the mean position [m], and its cell's list links
    double x = 0, y = 0, z = 0;
    int next = -1, prev = -1;
  };
  std::vector<AnchorNode> node_;
  std::vector<std::uint64_t> mark_;   // scratch: partner stamps while re-anchoring
  std::vector<int> fast_scratch_;     // scratch: bodies to re-anchor this step
  std::vector<std::size_t> drop_scratch_;  // scratch: pairs to drop
  std::vector<std::uint32_t> due_scratch_;  // scratch: pairs to check exactly this step
  std::uint64_t stamp_ = 0;
  bool built_ = false;
  bool timing_ = false;
  PhaseTimes times_;
  long builds_ = 0, anchors_ = 0, drops_ = 0, pair_checks_ = 0;
  std::vector<std::int32_t> ci_, cj_;  // candidate pairs, i < j
  std::vector<std::uint8_t> k0_;       // per pair: first threshold index in range (K = size of d_: none)
  std::vector<std::int64_t> start_;    // per pair and threshold: first step of the open interval
  std::vector<std::vector<std::int32_t>> pairs_of_;  // per body: its candidate pair indices
  std::vector<std::vector<ProximityInterval>> closed_;
  double hx_, hr_;
  // anchor grid: cubic cells over the mean-relative positions, a doubly linked list of bodies per cell
  CellGrid grid_;  // the anchor grid's cells (cell_at clamps points outside into its edge cells)
  std::vector<int> head_, gcell_of_;  // first body per cell; cell per body
};

}  // namespace millviz
