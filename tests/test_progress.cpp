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
  l.after_s = 2, l.beside_after_est_s = 4;  // under 5 s since: the main lane's pace
  EXPECT_DOUBLE_EQ(two_lane_eta_s(l), 40 * 1.5);
  l.after_s = 10, l.beside_after_est_s = 8;  // then its own: 10 s of wall per 8 s of estimate
  EXPECT_DOUBLE_EQ(two_lane_eta_s(l), 40 * 10.0 / 8.0);
}

TEST(Progress, TwoLaneEtaBeforeAnyWorkIsTheEstimate) {
  TwoLanes l;
  l.main_left_est_s = 50, l.beside_left_est_s = 30;  // nothing done, no time elapsed: pace 1, nothing beside yet
  EXPECT_DOUBLE_EQ(two_lane_eta_s(l), 50 + 30);
  l.main_left_est_s = -1, l.beside_left_est_s = -2;  // estimates overrun: nothing left, not a negative ETA
  EXPECT_DOUBLE_EQ(two_lane_eta_s(l), 0);
}
