// Numbers in messages (util/io.h fmt_sig, fmt_duration): sensible digits, no binary noise such as
// "0.30054000000000003", and the exact shortest form (fmt) kept for data files.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "io.h"

using namespace millviz;

TEST(Format, SignificantDigitsForMessages) {
  EXPECT_EQ(fmt(0.30054000000000003), "0.30054000000000003");  // data files stay exact
  EXPECT_EQ(fmt_sig(0.30054000000000003, 6), "0.30054");
  EXPECT_EQ(fmt_sig(60108 * 5e-6, 6), "0.30054");  // a step count times dt, as the run's summary line
  EXPECT_EQ(fmt_sig(2.0 / 14.6, 4), "0.137");      // two swings at 14.6 Hz
  EXPECT_EQ(fmt_sig(553.24, 4), "553.2");
  EXPECT_EQ(fmt_sig(12345.6, 4), "12346");         // no 1.235e+04 for a large ordinary value
  EXPECT_EQ(fmt_sig(2e-5, 4), "2e-5");
  EXPECT_EQ(fmt_sig(7e-4, 4), "0.0007");
  EXPECT_EQ(fmt_sig(-1.5, 4), "-1.5");
  EXPECT_EQ(fmt_sig(0.0, 4), "0");
  EXPECT_EQ(fmt_sig(1e20, 3), "1e20");
  EXPECT_EQ(fmt_sig(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(fmt_sig(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(Format, Durations) {
  EXPECT_EQ(fmt_duration(0.42), "0.4 s");
  EXPECT_EQ(fmt_duration(42.4), "42 s");
  EXPECT_EQ(fmt_duration(200), "3 min 20 s");
  EXPECT_EQ(fmt_duration(3599.4), "59 min 59 s");
  EXPECT_EQ(fmt_duration(7500), "2 h 05 min");
  EXPECT_EQ(fmt_duration(-1), "-");
}
