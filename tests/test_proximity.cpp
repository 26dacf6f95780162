// The proximity log (sim/proximity.h) against a brute-force log that checks every pair at every step:
// the same intervals, for the default skin, a small one and a tiny one (the candidate list built again at
// almost every step, its open intervals carried over each time), on a relaxed 300-particle charge; and the
// log recorded on its own thread is the same, interval for interval and in the same order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <tuple>

#include "proximity.h"
#include "scene.h"
#include "simulation.h"
#include "step_loop.h"

using namespace millviz;

namespace {

using Key = std::tuple<int, int, long, long>;  // i, j, first, last

// Every pair, every step, with the online check's expression for the gap (docs/outputs.md "Trajectory cache, reaction replay and resumption").
class BruteForceLog {
 public:
  BruteForceLog(std::vector<double> d, double r, int n) : d_(std::move(d)), r_(r), n_(n), k0_(n * n, d_.size()), start_(n * n * d_.size()) {}
  void after_step(const Simulation& sim) {
    const long st = sim.step_index();
    const auto X = sim.x(), Y = sim.y(), Z = sim.z();
    const std::size_t K = d_.size();
    for (int i = 0; i < n_; ++i)
      for (int j = i + 1; j < n_; ++j) {
        const double ex = X[i] - X[j], ey = Y[i] - Y[j], ez = Z[i] - Z[j];
        const double gap = std::sqrt(ex * ex + ey * ey + ez * ez) - 2 * r_;
        std::size_t k = 0;
        while (k < K && !(gap <= d_[k])) ++k;
        const std::size_t p = static_cast<std::size_t>(i) * n_ + j, old = k0_[p];
        for (std::size_t q = k; q < old; ++q) start_[p * K + q] = st;
        for (std::size_t q = old; q < k; ++q) closed_.push_back({q, Key{i, j, start_[p * K + q], st - 1}});
        k0_[p] = k;
      }
    last_ = st;
  }
  std::vector<Key> intervals(std::size_t q) const {
    std::vector<Key> v;
    for (const auto& [t, key] : closed_)
      if (t == q) v.push_back(key);
    for (int i = 0; i < n_; ++i)
      for (int j = i + 1; j < n_; ++j) {
        const std::size_t p = static_cast<std::size_t>(i) * n_ + j;
        if (k0_[p] <= q) v.push_back({i, j, start_[p * d_.size() + q], last_});
      }
    std::sort(v.begin(), v.end());
    return v;
  }

 private:
  std::vector<double> d_;
  double r_;
  int n_;
  std::vector<std::size_t> k0_;
  std::vector<long> start_;
  std::vector<std::pair<std::size_t, Key>> closed_;
  long last_ = 0;
};

std::vector<Key> sorted_intervals(const ProximityRecorder& rec, std::size_t q, long last) {
  std::vector<Key> v;
  rec.for_each_interval(q, last, [&](const ProximityInterval& x) { v.push_back({x.i, x.j, x.first, x.last}); });
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

TEST(Proximity, SameIntervalsAsCheckingEveryPairEveryStep) {
  const Scene s = parse_scene({"prox-300.toml", "base = \"run01\"\n[charge]\nparticle_count = 300\n[output]\nsnapshot_times_s = []\n"});
  const std::vector<double> d = {0.0, 7e-5, 7e-4};  // overlap only, and both Table 1 values of d_ig [m]
  for (double skin : {6.0e-4, 1.0e-4, 2.0e-5}) {
    SCOPED_TRACE("skin " + std::to_string(skin));
    Simulation sim(s, SimOptions{});
    StepLoop loop;
    loop.advance(sim, std::lround(2.0 * s.period_s() / s.dt_s));  // relaxed (two swings)
    ProximityRecorder rec(d, s.particle_radius_m(), s.particle_count, s.half_length_m(), s.vial_radius_m, skin);
    ProximityRecorder threaded(d, s.particle_radius_m(), s.particle_count, s.half_length_m(), s.vial_radius_m, skin);
    threaded.set_own_thread(true, 4);  // a short queue: the engine waits for the log's thread often
    BruteForceLog ref(d, s.particle_radius_m(), s.particle_count);
    loop.add(Trigger::always(), [&](const Simulation& sm) {
      rec.after_step(sm);
      threaded.after_step(sm);
      ref.after_step(sm);
    });
    loop.advance(sim, sim.step_index() + 3000);
    const long last = sim.step_index();
    std::size_t total = 0;
    for (std::size_t q = 0; q < d.size(); ++q) {
      const auto a = sorted_intervals(rec, q, last), b = ref.intervals(q);
      std::vector<Key> only_a, only_b;
      std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(only_a));
      std::set_difference(b.begin(), b.end(), a.begin(), a.end(), std::back_inserter(only_b));
      EXPECT_TRUE(only_a.empty() && only_b.empty()) << "threshold " << d[q] << ": " << only_a.size() << " intervals only in the log, "
                                                    << only_b.size() << " only in the brute-force log";
      for (std::size_t k = 0; k < std::min<std::size_t>(4, only_a.size()); ++k)
        std::printf("  only log: %d %d %ld %ld\n", std::get<0>(only_a[k]), std::get<1>(only_a[k]), std::get<2>(only_a[k]), std::get<3>(only_a[k]));
      for (std::size_t k = 0; k < std::min<std::size_t>(4, only_b.size()); ++k)
        std::printf("  only brute force: %d %d %ld %ld\n", std::get<0>(only_b[k]), std::get<1>(only_b[k]), std::get<2>(only_b[k]), std::get<3>(only_b[k]));
      total += b.size();
      // on its own thread: the same computation, so the same intervals in the same order
      std::vector<Key> in_order, in_order_threaded;
      rec.for_each_interval(q, last, [&](const ProximityInterval& x) { in_order.push_back({x.i, x.j, x.first, x.last}); });
      threaded.for_each_interval(q, last, [&](const ProximityInterval& x) { in_order_threaded.push_back({x.i, x.j, x.first, x.last}); });
      EXPECT_EQ(in_order, in_order_threaded) << "threshold " << d[q] << ": the log recorded on its own thread differs";
    }
    EXPECT_EQ(threaded.builds(), rec.builds());
    EXPECT_EQ(threaded.pair_checks(), rec.pair_checks());
    EXPECT_GT(total, 300u) << "too few intervals to test anything";
    EXPECT_GT(rec.builds(), 50) << "building the list again (and carrying its open intervals) was not exercised";
    if (skin < 5e-5) {
      EXPECT_GT(rec.builds(), 3000 / 2) << "the tiny skin should build the list again at most steps";
    }
    std::printf("skin %g m: %ld candidate-list builds, %zu candidate pairs, %.3g exact pair checks per step\n", skin,
                rec.builds(), rec.candidate_pairs(), rec.pair_checks() / 3000.0);
  }
}
