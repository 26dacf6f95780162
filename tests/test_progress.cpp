// The ETA of a command that runs two lanes at the same time (runs/progress.h two_lane_eta_s, `table1`):
// hand-worked cases of docs/commands.md "Progress".
#include <gtest/gtest.h>

#include "progress.h"

using namespace millviz;

TEST(Progress, TwoLaneEtaIsTheLaterLanesEnd) {
  // Main lane: 40 s of estimate done in 80 s of wall time (pace 2), 60 s of estimate left: 120 s more.
  // Beside it: 10 s of estimate done in those 80 s (1/8 of a second of estimate per second), 100 s left.
  TwoLanes l;
  l.main_done_est_s = 40, l.main_left_est_s = 60, l.main_elapsed_s = 80, l.elapsed_s = 80;
  l.beside_done_est_s = 10, l.beside_left_est_s = 100;
  // in the main lane's 120 s the lane beside does 15 s of its 100; the 85 s left then take 85 * 2 s
  EXPECT_DOUBLE_EQ(two_lane_eta_s(l), 120 + 85 * 2);
  // the lane beside nearly done: the main lane's end
  l.beside_left_est_s = 5;
  EXPECT_DOUBLE_EQ(two_lane_eta_s(l), 120);
}

TEST(Progress, TwoLaneEtaAfterTheMainLaneUsesTheLaneBesidesOwnPace) {
  TwoLanes l;
  l.main_done = true, l.main_done_est_s = 100, l.main_elapsed_s = 150, l.elapsed_s = 152;  // pace 1.5
  l.beside_done_est_s = 30, l.beside_left_est_s = 40;
  l.after_s = 19, l.beside_after_est_s = 4;  // under 20 s since: the main lane's pace
  EXPECT_DOUBLE_EQ(two_lane_eta_s(l), 40 * 1.5);
  l.after_s = 20, l.beside_after_est_s = 16;  // then its own: 20 s of wall per 16 s of estimate
  EXPECT_DOUBLE_EQ(two_lane_eta_s(l), 40 * 20.0 / 16.0);
  l.beside_after_est_s = 0;  // no progress reported since: the main lane's pace
  EXPECT_DOUBLE_EQ(two_lane_eta_s(l), 40 * 1.5);
  l.beside_after_est_s = 0.5;  // a pace of 40 s per s of estimate is clamped to 20
  EXPECT_DOUBLE_EQ(two_lane_eta_s(l), 40 * 20.0);
}

TEST(Progress, TwoLaneEtaBeforeAnyWorkIsTheEstimate) {
  TwoLanes l;
  l.main_left_est_s = 50, l.beside_left_est_s = 30;  // nothing done, no time elapsed: pace 1, nothing beside yet
  EXPECT_DOUBLE_EQ(two_lane_eta_s(l), 50 + 30);
  l.main_left_est_s = -1, l.beside_left_est_s = -2;  // estimates overrun: nothing left, not a negative ETA
  EXPECT_DOUBLE_EQ(two_lane_eta_s(l), 0);
}

TEST(Progress, CommandWithALaneBesideCountsItsLastItemAsTheWait) {
  // Two main items of 1000 s of estimate, then the wait for 3000 s beside them. The test takes far less
  // than a second, so every measured pace is clamped to its floor, 0.05 s of wall per s of estimate.
  CommandProgress cp("test", 3, false);
  cp.set_costs({1000, 1000, 3000});
  double beside = 0;  // [s] of estimate done beside
  cp.set_beside(3000, [&] { return beside; });
  EXPECT_DOUBLE_EQ(cp.eta_s(-1), 2000 + 3000);  // nothing done: pace 1, the lane beside not started
  cp.start("a");
  cp.item_progress(0.5, 1000);  // main: 500 done, 1500 left at pace 0.05; beside: all 3000 after it
  EXPECT_DOUBLE_EQ(cp.eta_s(-1), 1500 * 0.05 + 3000 * 0.05);
  beside = 1000;  // the lane beside, fast so far, ends before the main lane: the main lane's end
  EXPECT_DOUBLE_EQ(cp.eta_s(-1), 1500 * 0.05);
  cp.finish();
  cp.start("b");
  cp.finish();
  cp.start("wait");  // the main lane is done: the 2000 s left beside at the main lane's pace
  EXPECT_DOUBLE_EQ(cp.eta_s(-1), 2000 * 0.05);
}
