#include "selfcharge/core/progress.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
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

// A run driven by a scripted clock: `steps` phases of (seconds, steps per
// second), updated every 0.1 s, lines every 5 s (not a terminal here). The
// ETA of the last running line.
struct Phase {
  double seconds, rate;
};
double last_eta(std::uint64_t total, std::initializer_list<Phase> phases) {
  using Clock = std::chrono::steady_clock;
  Clock::time_point now{};
  testing::internal::CaptureStderr();
  {
    Progress p("dem", total, "steps", false, 5.0, [&] { return now; });
    double done = 0;
    for (const Phase& ph : phases)
      for (int i = 0; i < static_cast<int>(ph.seconds * 10 + 0.5); ++i) {
        now += std::chrono::milliseconds(100);
        done += ph.rate * 0.1;
        p.update(static_cast<std::uint64_t>(done + 0.5));
      }
  }
  const std::string err = testing::internal::GetCapturedStderr();
  const std::size_t at = err.rfind("ETA ");
  EXPECT_NE(at, std::string::npos) << err;
  return at == std::string::npos ? -1.0 : std::stod(err.substr(at + 4));
}

TEST(Progress, EtaFollowsTheRecentPaceAfterAPhaseChange) {
  // 10 s of settling at 1000 steps/s, then charging at 10 steps/s: 60 s into
  // it, 3600 of its 4200 steps are left, 360 s at its pace. The average since
  // the start (151 steps/s) would say 24 s.
  const double eta = last_eta(10000 + 4200, {{10, 1000}, {60, 10}});
  EXPECT_NEAR(eta, 360.0, 0.2 * 360.0);
}

TEST(Progress, EtaOfASteadyRunIsItsAverageSinceTheStart) {
  // 100 steps/s for 20 s (less than the window) and for 120 s (more): 1000
  // steps left are 10 s at either length.
  EXPECT_NEAR(last_eta(2000 + 1000, {{20, 100}}), 10.0, 0.5);
  EXPECT_NEAR(last_eta(12000 + 1000, {{120, 100}}), 10.0, 0.5);
}

TEST(Progress, EtaOfAShortRunAfterAPhaseChangeStillCountsFromTheStart) {
  // Within the first window the rate is the average since the start, as the
  // final line's: 5 s at 1000/s then 5 s at 10/s is 505 steps/s.
  const double eta = last_eta(5050 + 5050, {{5, 1000}, {5, 10}});
  EXPECT_NEAR(eta, 10.0, 0.5);
}

}  // namespace
}  // namespace selfcharge
