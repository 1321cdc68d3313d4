// The stop token (core/stop_token.hpp): a simulation, an FRF sweep and a batch of calibration
// evaluations end with "interrupted" soon after another thread sets it, and a run whose token
// is never set is not disturbed by it.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "core/sim/simulator.hpp"
#include "core/sim/track_frf.hpp"
#include "core/stop_token.hpp"

namespace railcm::sim {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A run of several seconds on any machine: 10 m at 10 m/s with a 2e-5 s step (50,000 steps;
// the default run has 4,500), coarse rail elements so that each step stays cheap.
SimParams long_run() {
  SimParams p;
  p.speed = 10;
  p.time_step = 2e-5;
  p.element_length = 0.3;
  return p;
}

TEST(StopToken, ASimulationStopsWithinASecondOfTheToken) {
  const SimParams p = long_run();
  StopToken stop;
  Clock::time_point set_at{};
  std::thread setter([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    set_at = Clock::now();
    stop.request_stop();
  });
  SimResult r;
  const auto start = Clock::now();
  const Status s = simulate(p, r, &stop);
  const auto returned = Clock::now();
  setter.join();
  ASSERT_FALSE(s.ok()) << "the run finished before the token stopped it (" << seconds_since(start) << " s)";
  EXPECT_EQ(s.message(), kInterruptedMessage);
  const double after = std::chrono::duration<double>(returned - set_at).count();
  EXPECT_GE(after, 0.0);
  EXPECT_LT(after, 1.0) << "returned " << after << " s after the token was set";
}

TEST(StopToken, AnUnsetTokenChangesNothing) {
  SimParams p;  // the default run (0.3 s)
  p.time_step = 1e-4;
  p.element_length = 0.3;
  StopToken stop;
  SimResult with, without;
  ASSERT_TRUE(simulate(p, with, &stop).ok());
  ASSERT_TRUE(simulate(p, without).ok());
  ASSERT_EQ(with.steps, without.steps);
  for (Eigen::Index k = 0; k < with.contact_force.rows(); ++k) {
    ASSERT_EQ(with.contact_force(k, 0), without.contact_force(k, 0)) << "step " << k;
  }
}

TEST(StopToken, AnFrfSweepStopsAtTheNextFrequency) {
  SimParams p;
  p.track = "plain";
  const Vec f = Vec::LinSpaced(2000, 10, 2000);
  StopToken stop;
  stop.request_stop();
  Eigen::VectorXcd frf;
  const auto start = Clock::now();
  const Status s = track_frf(p, FrfResponse::kSleeperAccelerance, f, frf, &stop);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), kInterruptedMessage);
  EXPECT_LT(seconds_since(start), 1.0);
}

}  // namespace
}  // namespace railcm::sim
