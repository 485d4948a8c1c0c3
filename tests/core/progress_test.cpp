#include "selfcharge/core/progress.hpp"

#include <gtest/gtest.h>

#include <string>

namespace selfcharge {
namespace {

TEST(Progress, PaceOfAResumedRunCountsOnlyThisProcesssWork) {
  // 50 steps in 0.5 s after resuming at 900 of 1000: 100 steps/s, 50 left → 0.5 s.
  const Progress::Pace p = Progress::pace(900, 950, 1000, 0.5);
  EXPECT_DOUBLE_EQ(p.rate, 100.0);
  EXPECT_DOUBLE_EQ(p.eta_s, 0.5);
  // A fresh run: all 950 steps are its own.
  const Progress::Pace q = Progress::pace(0, 950, 1000, 0.5);
  EXPECT_DOUBLE_EQ(q.rate, 1900.0);
  EXPECT_NEAR(q.eta_s, 50.0 / 1900.0, 1e-15);
}

TEST(Progress, PaceWithNothingDoneOrNothingLeftHasNoEta) {
  EXPECT_EQ(Progress::pace(900, 900, 1000, 2.0).rate, 0.0);
  EXPECT_EQ(Progress::pace(900, 900, 1000, 2.0).eta_s, 0.0);
  EXPECT_EQ(Progress::pace(0, 1000, 1000, 2.0).eta_s, 0.0);
  EXPECT_EQ(Progress::pace(0, 10, 1000, 0.0).rate, 0.0);  // no time has passed
}

TEST(Progress, ResumedRunsLinesShowTheTotalsPositionAndItsOwnCount) {
  testing::internal::CaptureStderr();
  {
    Progress p("dem", 1000, "steps", false, 0.0);  // not a terminal here: one line per update
    p.resume_from(900);
    p.update(950);
    p.finish();
  }
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("dem: 950/1000 steps (95%)"), std::string::npos) << err;
  EXPECT_NE(err.find("dem: 50 steps from 900 in "), std::string::npos) << err;
}

TEST(Progress, LinesFollowATotalLearnedOnTheWay) {
  // A settling budget of 1000 steps that ends at 100, then 400 steps of
  // agitation: the lines after it show 500 as the total.
  testing::internal::CaptureStderr();
  {
    Progress p("dem", 1400, "steps", false, 0.0);
    p.update(50);
    p.set_total(500);
    p.update(200);
    p.finish();
  }
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("dem: 50/1400 steps (4%)"), std::string::npos) << err;
  EXPECT_NE(err.find("dem: 200/500 steps (40%)"), std::string::npos) << err;
}

}  // namespace
}  // namespace selfcharge
