// Proximity log for the reaction replay (docs/outputs.md "Trajectory cache, reaction replay and resumption"): for every step from `start_step` on
// and each surface-gap threshold d_k, the intervals of consecutive steps during which a pair's surface gap
// is <= d_k (overlap counts as within). The gap is computed with exactly the expression of the online
// reaction, so the replay decides "in range" bit for bit as the online check does.
//
// How it stays cheap (docs/speed.md):
// - Candidate pairs: every pair within 2 r + d_max + skin [m] when the list was last built, found by a
//   sweep of a cell grid. Each body's position relative to the powder's mean position is kept from that
//   build; once one body is more than half a skin from its kept position, the list is built again. Until
//   then a pair left out cannot have come within 2 r + d_max (its centre distance changed by at most the
//   sum of its two bodies' displacements, less than a skin), so the list holds every pair in range. The
//   mean position is used because the granular body crosses the vial as a whole, and a common
//   translation changes no pair distance.
// - Every step, every candidate pair's squared centre distance is compared with the band of its
//   current threshold level (bounds a relative 1e-9 inside the thresholds); only a pair outside its
//   band is checked exactly, with the online expression. So the log is the one an every-step check of
//   every pair gives.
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
  // thresholds_m ascending; `skin_m`: candidate-list margin [m] (the list is built again once a body has
  // moved half of it; 6e-4 m: fewest builds before the longer list costs more, docs/speed.md).
  // The vial (half length along x, radius) [m] bounds the build's grid; bodies outside it fall in its
  // edge cells.
  ProximityRecorder(std::vector<double> thresholds_m, double particle_radius_m, int particle_count,
                    double vial_half_length_m, double vial_radius_m, double skin_m = 6.0e-4);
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
    double mean_and_scan_s = 0;  // the mean position and the scan for a body past half a skin
    double build_s = 0;          // building the candidate list again
    double band_s = 0;           // every candidate pair against its band
    double exact_s = 0;          // the exact checks of the pairs outside their band
  };
  void set_timing(bool on) { timing_ = on; }
  PhaseTimes phase_times() const { return drain(), times_; }
  long builds() const { return drain(), builds_; }            // candidate-list builds (the first step, then each time a body passed half a skin)
  long pair_checks() const { return drain(), pair_checks_; }  // exact pair checks
  void save(ByteWriter& w) const;  // closed intervals and the open state (the candidate list is rebuilt)
  void load(ByteReader& r);

 private:
  struct Async;
  void record(long step);  // one step from the positions in px_, py_, pz_
  void drain() const;      // waits until every queued step is recorded; rethrows the thread's failure
  std::unique_ptr<Async> async_;
  void build();  // the candidate list from this step's positions, the open intervals carried over
  // build()'s parts: the old list's open pairs by body (returns their count); the bodies in cell order;
  // the sweep into found_ (returns the open pairs found again); open pairs beyond the reach kept; found_
  // made the list
  std::size_t index_open_pairs();
  void sort_bodies_by_cell();
  std::size_t sweep(double reach2);
  void keep_jumped_pairs();
  void adopt_found_pairs();
  bool past_half_skin() const;  // a body past half a skin from its kept position (relative to the mean)
  std::size_t collect_due();    // the pairs outside their level's band, into due_scratch_ (returns their count)
  void check_pair(std::size_t p, long step);  // exact check at `step`: intervals opened or closed
  std::vector<double> d_;
  double r_;
  int n_;
  double skin_;
  std::vector<double> in2_, out2_;    // per threshold: (2 r + d_k)^2 (1 -/+ 1e-9) [m^2]
  std::vector<double> band_lo_, band_hi_;  // per level k (0..K): a pair at level k stays there while lo < s^2 < hi [m^2]
  std::vector<double> px_, py_, pz_;  // by id, this step [m]
  std::array<double, 3> shift_{};     // the powder's mean position this step [m]
  std::vector<double> kx_, ky_, kz_;  // by id: the position relative to the mean when the list was built [m]
  bool built_ = false;
  bool timing_ = false;
  PhaseTimes times_;
  long builds_ = 0, pair_checks_ = 0;
  std::vector<std::int32_t> ci_, cj_;  // candidate pairs, i < j
  std::vector<std::uint8_t> k0_;       // per pair: first threshold index in range (K = size of d_: none)
  std::vector<std::int64_t> start_;    // per pair and threshold: first step of the open interval (for k0 <= k only)
  std::vector<std::vector<ProximityInterval>> closed_;
  double hx_, hr_;
  // The build's grid (cells of at least the list's reach over the vial; bodies outside it fall in its
  // edge cells) and the build's scratch, kept so that a build allocates nothing once it is large enough.
  CellGrid grid_;
  std::vector<int> cell_scratch_;                 // per body: its cell
  std::vector<double> sx_, sy_, sz_;              // positions in cell order [m]
  std::vector<std::uint32_t> open_scratch_;       // the old list's open pairs
  std::vector<std::int64_t> open_head_, open_fill_;  // per body: its open pairs of the old list, [head[i], head[i + 1])
  std::vector<std::int32_t> open_other_, open_pair_;  // those pairs' other body and index in the old list
  std::vector<std::uint64_t> mark_;               // per body: stamp of the body whose open pairs are marked
  std::vector<std::int32_t> mark_pair_;           // per body: the marked old pair
  std::uint64_t stamp_ = 0;
  std::vector<int> hits_;                         // places in the cell order within reach of one body
  struct Found {
    std::int32_t i, j, old;  // a pair of the new list (i < j) and its index in the old one (-1: none)
  };
  std::vector<Found> found_;
  std::vector<char> carried_;                     // per old pair: carried into the new list
  std::vector<std::int32_t> next_i_, next_j_;     // the new list while it is laid out (then swapped in)
  std::vector<std::uint8_t> next_k0_;
  std::vector<std::int64_t> next_start_;
  std::vector<std::uint32_t> due_scratch_;        // pairs to check exactly this step
};

}  // namespace millviz
