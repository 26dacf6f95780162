// Observers hang off the step loop and run only when an output needs them (docs/model.md "Numerical
// scheme"). Each reads the simulation after a step; none changes it.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "serial.h"
#include "simulation.h"

namespace millviz {

// Ball-wall impact log: an impact opens when the ball's surface comes within `gap_m` of a wall and
// closes when it leaves; particles overlapping both the ball and that wall meanwhile are "compressed".
class ImpactLog {
 public:
  explicit ImpactLog(double gap_m) : gap_m_(gap_m) {}
  void after_step(const Simulation& sim);
  const std::vector<Impact>& impacts() const { return done_; }
  const Impact* open_impact(int wall) const { return open_[wall] ? &cur_[wall] : nullptr; }
  // Particle ids (ascending) compressed between the ball and `wall` at the last observed step.
  const std::vector<int>& compressed_now(int wall) const { return now_[wall]; }
  void save(ByteWriter& w) const;  // open impacts, marks and the closed list (checkpoints)
  void load(ByteReader& r);

 private:
  double gap_m_;
  bool open_[3] = {false, false, false};
  Impact cur_[3];
  std::vector<char> mark_;  // particles already listed for the open impact of each wall
  std::vector<int> now_[3];  // compressed at the last step, per wall
  std::vector<Impact> done_;
};

// Full powder state at one step, by id (VTK snapshots, x histograms).
struct SnapshotRecord {
  long step = 0;
  double t_s = 0;
  std::vector<double> x, y, z, vx, vy, vz;  // [m], [m/s]
  Vec3 ball_x, ball_v;
};
SnapshotRecord capture_snapshot(const Simulation& sim);

// x-coordinate histogram of the powder (paper Figure 3): bins of `bin_m` over the vial length.
struct Histogram {
  double t_s = 0;
  double x_lo_m = 0, bin_m = 0;
  std::vector<long> counts;
};
Histogram x_histogram(const Scene& scene, const SnapshotRecord& snap, double bin_m);

// How compact the charge is (compactness.csv; the paper: "the granular body remains quite compact ... the
// vast majority of powder particles simply remain in contact with the reactor walls or quite close to
// them"): the fraction of particles whose surface lies within one particle diameter of a wall, and the
// x-extent holding the central 90 % of them.
struct Compactness {
  double near_wall_fraction = 0;   // [-] gap to the nearest wall <= d (lateral: R - sqrt(y^2 + z^2) - r; base: H - |x| - r)
  double near_wall2_fraction = 0;  // [-] gap to the nearest wall <= 2 d
  double wall_contact_fraction = 0;  // [-] gap to the nearest wall <= 0 (overlapping a wall: in contact)
  double x_extent90_m = 0;        // [m] 95 % minus 5 % quantile of the particles' x (type 7)
};
Compactness compactness(const Scene& scene, const Simulation& sim);

// Powder and ball positions at one step, in particle-id order, single precision (video frames, stills;
// the conversion degree is a function of the ignition times and is computed when the frame is drawn).
struct FrameRecord {
  long step = 0;
  std::vector<float> xyz;          // 3 per particle [m], vial frame
  std::array<float, 3> ball{};     // [m]
};
FrameRecord capture_frame(const Simulation& sim);

// Steps at which an output requested at times `t_s` is taken: the nearest step to each time.
std::vector<long> steps_for_times(const std::vector<double>& t_s, double dt_s);

}  // namespace millviz
