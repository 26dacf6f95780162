// Proximity log for the reaction replay (README "Reaction replay"): for every step from `start_step` on
// and each surface-gap threshold d_k, the intervals of consecutive steps during which a pair's surface gap
// is <= d_k (overlap counts as within). The gap is computed with exactly the expression of the online
// reaction, so the replay decides "in range" bit for bit as the online check does.
#pragma once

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
  // thresholds_m ascending; `skin_m`: candidate-list margin (rebuild when two displacements exceed it).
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
  long builds() const { return builds_; }
  void save(ByteWriter& w) const;  // closed intervals and the open state (the candidate list is rebuilt)
  void load(ByteReader& r);

 private:
  void rebuild();
  std::vector<double> d_;
  double r_;
  int n_;
  double skin_;
  std::vector<double> px_, py_, pz_, bx_, by_, bz_;  // by id: now and at the last candidate build
  bool built_ = false;
  long builds_ = 0;
  std::vector<std::int32_t> ci_, cj_;  // candidate pairs, sorted by (i, j)
  std::vector<std::uint8_t> k0_;       // first threshold index in range (size of d_: none)
  std::vector<std::int64_t> start_;    // per pair and threshold: first step of the open interval
  std::vector<std::vector<ProximityInterval>> closed_;
  double hx_, hr_;
  CellGrid grid_;             // cells of the candidate reach over the vial
  std::vector<int> cell_of_;  // per id at the candidate build
};

}  // namespace millviz
