// Proximity log for the reaction replay (README "Reaction replay"): for every step from `start_step` on
// and each surface-gap threshold d_k, the intervals of consecutive steps during which a pair's surface gap
// is <= d_k (overlap counts as within). The gap is computed with exactly the expression of the online
// reaction, so the replay decides "in range" bit for bit as the online check does.
//
// What keeps it cheap (README "Speed"):
// - A pair is checked only when it can have crossed a threshold: after its check with margin m (centre
//   distance to the nearest threshold), its distance cannot change by m before the two bodies' path
//   lengths together grow by m. A step checks exactly only the pairs past that mark, so the log is the
//   one an every-step check of every pair gives.
// - Candidate pairs (centre distance <= 2 r + d_max + skin at the build) are kept up to date per body:
//   a body that moved more than half the skin since its anchor is re-anchored and its missing pairs
//   within 2 r + d_max + 1.5 skin added, instead of rebuilding the whole list for the few fast bodies.
// - Motion is measured relative to the powder's mean position: the granular body crosses the vial as a
//   whole, and a common translation changes no pair distance.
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
  // thresholds_m ascending; `skin_m`: candidate-list margin (a body is re-anchored past half of it).
  // The vial (half length along x, radius) bounds the cell grid; particles outside fall in its edge cells.
  ProximityRecorder(std::vector<double> thresholds_m, double particle_radius_m, int particle_count,
                    double vial_half_length_m, double vial_radius_m, double skin_m = 4.0e-4);
  // The recorder for a scene's powder and vial.
  static std::unique_ptr<ProximityRecorder> for_scene(const std::vector<double>& thresholds_m, const Scene& s) {
    return std::make_unique<ProximityRecorder>(thresholds_m, s.particle_radius_m(), s.particle_count, s.half_length_m(),
                                               s.vial_radius_m);
  }
  void after_step(const Simulation& sim);
  const std::vector<double>& thresholds() const { return d_; }
  // Closed intervals of threshold k, plus the open ones as if they closed at `last_step` (the last step
  // recorded): the log of the trajectory so far.
  std::vector<ProximityInterval> intervals(std::size_t k, long last_step) const;
  std::size_t interval_count() const;  // closed and open, all thresholds
  // Calls f(interval) for every interval of threshold k (open ones end at last_step), without copying.
  template <class F>
  void for_each_interval(std::size_t k, long last_step, F&& f) const {
    for (const auto& v : closed_[k]) f(v);
    for (std::size_t p = 0; p < ci_.size(); ++p)
      if (k0_[p] <= k) f(ProximityInterval{ci_[p], cj_[p], start_[p * d_.size() + k], last_step});
  }
  std::size_t candidate_pairs() const { return ci_.size(); }
  long builds() const { return builds_; }            // full candidate builds
  long anchors() const { return anchors_; }          // bodies re-anchored between builds
  long pair_checks() const { return pair_checks_; }  // exact pair checks
  void save(ByteWriter& w) const;  // closed intervals and the open state (the candidate list is rebuilt)
  void load(ByteReader& r);

 private:
  void full_build(long step);
  void reanchor(const std::vector<int>& fast, long step);
  void add_pair(int a, int b);
  // Exact check of pair p at `step` (intervals opened or closed); returns its safe margin [m].
  double check_pair(std::size_t p, long step);
  std::vector<double> d_;
  double r_;
  int n_;
  double skin_;
  std::vector<double> px_, py_, pz_;  // by id, this step [m]
  std::array<double, 3> shift_{}, build_shift_{};  // the powder's mean position now and at the full build [m]
  std::vector<double> qx_, qy_, qz_;  // by id, the previous step, relative to the mean position [m]
  std::vector<double> ax_, ay_, az_;  // by id, anchor (full build or last re-anchoring), relative to the mean [m]
  std::vector<double> path_;          // by id: relative path length since the full build (sum of L1 steps) [m]
  std::vector<double> wake_;          // per pair: check it once the two path lengths sum to this [m]
  std::vector<int> moved_;            // bodies re-anchored since the full build
  std::vector<char> is_moved_;
  std::vector<int> mark_;             // scratch: partner stamps while re-anchoring
  std::vector<int> fast_scratch_;     // scratch: bodies to re-anchor this step
  std::size_t max_moved_ = 64;        // re-anchored bodies beyond which a full build is cheaper
  int stamp_ = 0;
  bool built_ = false;
  long builds_ = 0, anchors_ = 0, pair_checks_ = 0;
  std::vector<std::int32_t> ci_, cj_;  // candidate pairs, i < j (sorted by (i, j) after a full build)
  std::vector<std::uint8_t> k0_;       // first threshold index in range (size of d_: none)
  std::vector<std::int64_t> start_;    // per pair and threshold: first step of the open interval
  std::vector<std::vector<std::int32_t>> pairs_of_;  // per body: its candidate pair indices
  std::vector<std::vector<ProximityInterval>> closed_;
  double hx_, hr_;
  CellGrid grid_;             // cells of the candidate reach over the vial
  std::vector<int> cell_of_;  // per id at the full build
};

}  // namespace millviz
