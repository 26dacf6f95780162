// Replay over the proximity log against the online reaction (docs/outputs.md "Trajectory cache, reaction replay and resumption"): identical
// ignition times and igniters for every particle of a 1000-particle scene, for parameter sets that cover
// alpha_min = 0.05, both Table 1 d_ig values and a check interval > 1; and a trajectory saved, reloaded
// and extended gives the same log as one recorded in one go.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "hash.h"
#include "serial.h"
#include "replay.h"
#include "scene.h"
#include "trajectory.h"

using namespace millviz;

namespace {

// Design reading: this small scene ignites early and spreads within its 0.25 s only there (the literal
// reading's powder rests against the walls, and 1000 particles give few ball-base compressions); the replay
// itself does not depend on the reading.
Scene small_scene() {
  return parse_scene({"replay-1000.toml",
                      "base = \"run01\"\n[charge]\nparticle_count = 1000\n[reaction]\nrelaxation_periods = 0.5\n"
                      "[contacts]\nreading = \"design\"\n"
                      "[output]\nsnapshot_times_s = []\n"});
}

struct Set {
  double k, d, amin;
  int ci;
};

// A trajectory file in the temporary folder, named per process so that parallel test runs do not collide.
std::filesystem::path temp_traj(const std::string& stem) {
  return std::filesystem::temp_directory_path() / (stem + "_" + std::to_string(::getpid()) + ".traj");
}
}  // namespace

TEST(Replay, IdenticalToOnlineForEveryParticle) {
  const Scene scene = small_scene();
  const std::vector<Set> sets = {{684.5, 7e-4, 0.3, 1}, {684.5, 7e-5, 0.05, 1}, {2000.0, 7e-4, 0.05, 3},
                                 {684.5, 7e-4, 0.3, 4}};
  std::vector<ReactionParams> ps;
  std::vector<std::unique_ptr<OnlineReaction>> online;
  TrajectoryNeeds needs;
  for (const auto& s : sets) {
    ReactionParams p = ReactionParams::from(scene);
    p.k_per_s = s.k, p.d_ig_m = s.d, p.alpha_min = s.amin, p.check_interval_steps = s.ci;
    ps.push_back(p);
    online.push_back(std::make_unique<OnlineReaction>(p, scene.particle_count, scene.particle_radius_m(), scene.seed));
    needs.thresholds_m.push_back(s.d);
  }
  needs.t_relax_s = ps[0].t_relax_s;
  Trajectory tr(scene, needs, 1);
  const long steps = std::lround(0.25 / scene.dt_s);
  tr.extend(steps, [&](long) {
    for (auto& o : online) o->after_step(tr.simulation(), &tr.impact_log());
  });
  for (std::size_t k = 0; k < sets.size(); ++k) {
    SCOPED_TRACE("parameter set " + std::to_string(k));
    const auto rep = replay_reaction(tr, ps[k], scene.dt_s, scene.seed);
    ASSERT_TRUE(rep.log_sufficient);
    const auto on = online[k]->result();
    ASSERT_TRUE(on.ignited());
    EXPECT_EQ(rep.result.first.particle, on.first.particle);
    EXPECT_EQ(rep.result.first.candidates, on.first.candidates) << "the replay's ignition candidates are the online ones";
    EXPECT_DOUBLE_EQ(rep.result.first.t_s, on.first.t_s);
    EXPECT_GT(on.ignited_count(), 20) << "too few ignitions to test propagation";
    EXPECT_EQ(rep.result.ignited_count(), on.ignited_count());
    int diff = 0;
    for (int id = 0; id < scene.particle_count; ++id) {
      // bitwise: both are step * dt of the same step
      if (rep.result.t_ig[id] != on.t_ig[id] || rep.result.igniter[id] != on.igniter[id]) ++diff;
    }
    EXPECT_EQ(diff, 0);
    EXPECT_EQ(rep.result.order, on.order);
    std::cout << "set " << k << ": " << on.ignited_count() << " of " << scene.particle_count
              << " ignited, identical in replay\n";
  }
}

TEST(Replay, SaveLoadExtendGivesTheSameLog) {
  const Scene scene = small_scene();
  TrajectoryNeeds needs;
  needs.thresholds_m = {7e-5, 7e-4};
  needs.t_relax_s = 0.5 * scene.period_s();
  needs.energy = true;
  const long mid = std::lround(0.08 / scene.dt_s), end = std::lround(0.12 / scene.dt_s);
  Trajectory whole(scene, needs, 1);
  whole.extend(end);
  Trajectory first(scene, needs, 2);
  first.extend(mid);
  const auto path = temp_traj("millviz_replay_test");
  first.save(path);
  auto resumed = Trajectory::load(path, scene, 1);
  auto key = [](const ProximityInterval& v) { return std::tuple(v.i, v.j, v.first, v.last); };
  auto less = [&](const ProximityInterval& x, const ProximityInterval& y) { return key(x) < key(y); };
  for (double d : needs.thresholds_m) {  // loaded, before any step: the saved log, open intervals included
    auto a = first.proximity(d), b = resumed->proximity(d);
    std::sort(a.begin(), a.end(), less);
    std::sort(b.begin(), b.end(), less);
    ASSERT_EQ(a.size(), b.size()) << "d = " << d;
    for (std::size_t k = 0; k < a.size(); ++k) ASSERT_EQ(key(a[k]), key(b[k]));
    EXPECT_TRUE(std::any_of(a.begin(), a.end(), [&](const ProximityInterval& v) { return v.last == mid; }))
        << "no interval open at the save: the check above tests nothing of the open state";
  }
  resumed->extend(end);
  std::filesystem::remove(path);
  ASSERT_GE(whole.proximity_start_step(), 0);
  EXPECT_EQ(resumed->proximity_start_step(), whole.proximity_start_step());
  for (double d : needs.thresholds_m) {
    auto a = whole.proximity(d), b = resumed->proximity(d);
    std::sort(a.begin(), a.end(), less);
    std::sort(b.begin(), b.end(), less);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) ASSERT_EQ(key(a[k]), key(b[k]));
  }
  EXPECT_EQ(resumed->simulation().save_state(), whole.simulation().save_state());
  EXPECT_EQ(resumed->candidates().size(), whole.candidates().size());
  ASSERT_EQ(resumed->indicators().size(), whole.indicators().size());
  EXPECT_EQ(resumed->indicators().back().max_abs_residual_j, whole.indicators().back().max_abs_residual_j);
}

TEST(Replay, CorruptTrajectoryFileIsNamed) {
  const Scene scene = small_scene();
  TrajectoryNeeds needs;
  Trajectory t(scene, needs, 1);
  t.extend(10);
  const auto path = temp_traj("millviz_corrupt_test");
  t.save(path);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x7f');
  }
  try {
    Trajectory::load(path, scene, 1);
    FAIL() << "a corrupt file must be refused";
  } catch (const CorruptFileError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos);
  }
  std::filesystem::resize_file(path, 50);
  EXPECT_THROW(Trajectory::load(path, scene, 1), CorruptFileError);
  std::filesystem::remove(path);
}

// Files from elsewhere: a cached trajectory whose bytes were changed but whose checksum was recomputed
// (as a crafted or foreign file would be) is loaded or refused with CorruptFileError naming the file,
// never a crash, another exception or an allocation beyond what its size implies (ByteReader bounds them).
TEST(Replay, MutatedTrajectoryFilesAreRefusedNotCrashed) {
  namespace fs = std::filesystem;
  const Scene scene = parse_scene({"mutate-300.toml", "base = \"run01\"\n[charge]\nparticle_count = 300\n[reaction]\n"
                                                      "relaxation_periods = 0.5\n[output]\nsnapshot_times_s = [0.02]\n"});
  TrajectoryNeeds needs;
  needs.thresholds_m = {7e-4};
  needs.t_relax_s = 0.5 * scene.period_s();
  needs.snapshot_steps = {std::lround(0.02 / scene.dt_s)};
  needs.frame_steps = {std::lround(0.03 / scene.dt_s)};
  Trajectory tr(scene, needs, 1);
  tr.extend(std::lround(0.06 / scene.dt_s));
  const fs::path f = temp_traj("millviz_mutate");
  tr.save(f);
  std::ifstream in(f, std::ios::binary);
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(file.size(), 8u + 64u);
  const std::string magic = file.substr(0, 8), payload = file.substr(8, file.size() - 72);
  std::uint64_t z = 12345;
  int refused = 0, loaded = 0;
  for (int k = 0; k < 300; ++k) {
    std::string p = payload;
    const int flips = 1 + k % 4;
    for (int q = 0; q < flips; ++q) {
      z = z * 6364136223846793005ULL + 1442695040888963407ULL;
      const std::size_t at = (z >> 17) % p.size();
      p[at] = static_cast<char>(p[at] ^ static_cast<char>(1 << ((z >> 9) % 8)));
    }
    std::ofstream(f, std::ios::binary) << magic << p << sha256_hex(p);
    try {
      auto t = Trajectory::load(f, scene, 1);
      ++loaded;  // a change that keeps it consistent (a position, a time): usable
    } catch (const CorruptFileError& e) {
      ++refused;
      EXPECT_NE(std::string(e.what()).find(f.string()), std::string::npos) << e.what();
    }
  }
  std::printf("300 mutated files: %d refused, %d loaded\n", refused, loaded);
  EXPECT_GT(refused, 30);
  fs::remove(f);
}

// Regression of the trajectory fuzzer's first finding: an empty list was copied through a null pointer
// (undefined behaviour, reported by UBSan); it round-trips, and so do its neighbours.
TEST(Serial, EmptyListsRoundTrip) {
  ByteWriter w;
  w.vec(std::vector<double>{});
  w.vec(std::vector<int>{7, 8});
  w.vec(std::vector<long>{});
  const std::string bytes = w.bytes();
  ByteReader r(bytes, "test");
  EXPECT_TRUE(r.vec<double>().empty());
  EXPECT_EQ(r.vec<int>(), (std::vector<int>{7, 8}));
  EXPECT_TRUE(r.vec<long>().empty());
  EXPECT_TRUE(r.at_end());
}
