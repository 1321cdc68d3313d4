// The issue-5 study with the simulator (the paper's section 5, Figures 13 and 14): 7 fixture
// crossings x 19 wheels, each crossing as the scan pipeline delivers it from its scanner-like
// cloud, each wheel's rigid trajectory over it as the excitation of the reference simulator
// (the paper's simulation case 1: nominal UIC60 track of Table 4, 160 km/h, the X2 cabin-car
// bogie, the paper's move per crossing: trailing for HO 21B and VAD 102). 133 runs at the
// simulator's coarse setting (1e-4 s, 0.3 m rail elements: within 0.2 % of the defaults on Q_max,
// docs/simulator.md, Convergence): labelled slow (Release only; CMakeLists.txt builds this .cc
// into railcm_geo_study_tests). Prints the per-crossing figures that docs/geometry.md quotes.
// Variants for the documentation (not run in CI): RAILCM_GEO_STUDY_MOVE=facing|trailing holds the
// move fixed for all seven crossings; RAILCM_GEO_STUDY_BATTER=1 (or asbuilt) adds the batter over
// the as-built landing zone, RAILCM_GEO_STUDY_BATTER=worn the one over the worn panel's landing
// zone, both studied in fixtures/geometry/degraded_crossings.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "core/geo/crossing_geometry.hpp"
#include "core/geo/crossing_profiles.hpp"
#include "core/geo/scan_pipeline.hpp"
#include "core/geo/wheel_kinematics.hpp"
#include "core/geo/wheel_set.hpp"
#include "core/sim/sim_summary.hpp"
#include "core/sim/simulator.hpp"
#include "fixtures/geometry/design_kinematics.hpp"
#include "fixtures/geometry/fixture_crossings.hpp"
#include "fixtures/geometry/scan_generator.hpp"

namespace railcm::geo {
namespace {

struct Case {
  std::string crossing, wheel;
  double transition = 0, dip = 0, q_max = 0;
};

std::string env(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v && *v ? v : fallback;
}

// The simulator's coarse setting (docs/simulator.md, Convergence).
void coarse(sim::SimParams& p) {
  p.time_step = 1e-4;
  p.element_length = 0.3;
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = double(a.size());
  double ma = 0, mb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ma += a[i] / n;
    mb += b[i] / n;
  }
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// The 133 cases, computed once per process.
const std::vector<Case>& study() {
  static std::vector<Case> cases;
  static bool done = false;
  if (done) return cases;
  done = true;
  // "d1,d2,d3,centre,half_width" in mm: other hollow grooves than the stored set's, for studies
  // of hollow wear (docs/geometry.md, "Hollow grooves and the late side of Figure 14a"); the
  // Must-show assertions are about the stored set.
  HollowGrooves hollow;
  const std::string hollow_env = env("RAILCM_GEO_STUDY_HOLLOW", "");
  if (!hollow_env.empty()) {
    const Status parsed = geofix::parse_hollow_grooves(hollow_env, hollow);
    EXPECT_TRUE(parsed.ok()) << "RAILCM_GEO_STUDY_HOLLOW: " << parsed.message();
  }
  std::vector<NamedWheelProfile> wheels;
  EXPECT_TRUE(make_wheel_set(1e-4, wheels, hollow).ok());
  std::vector<std::pair<WheelTrajectory, sim::SimParams>> runs;
  const std::string move = env("RAILCM_GEO_STUDY_MOVE", "paper");
  // "1" (or "asbuilt"): the batter over the as-built landing zone; "worn": over the worn panel's.
  const std::string batter_env = env("RAILCM_GEO_STUDY_BATTER", "0");
  const geofix::LandingZoneBatter batter = batter_env == "1" || batter_env == "asbuilt" ? geofix::LandingZoneBatter::kAsBuilt
                                           : batter_env == "worn"                        ? geofix::LandingZoneBatter::kWornPanel
                                                                                         : geofix::LandingZoneBatter::kNone;
  std::printf("study: move %s, landing-zone batter %s, hollow grooves %s\n", move.c_str(), batter_env.c_str(),
              hollow_env.empty() ? "stored" : hollow_env.c_str());
  for (const auto& c : geofix::fixture_crossings()) {
    geofix::GeneratedScan scan;
    const CrossingGeometry g = batter != geofix::LandingZoneBatter::kNone ? geofix::degraded_geometry(c.severity, batter) : c.geometry;
    EXPECT_TRUE(geofix::generate_scan(g, c.scan, scan).ok());
    ScanResult processed;
    const Status s = process_scan(scan.cloud, ScanOptions(), processed);
    EXPECT_TRUE(s.ok()) << c.id << ": " << s.message();
    if (!s.ok()) continue;
    const CrossingProfiles& p = processed.profiles;
    // As ext/geo_store does: 2 mm x 1 mm surface, scan holes bridged up to 0.15 m along x.
    RunningSurface surface;
    EXPECT_TRUE(profiles_to_surface(p, 0.002, 10, surface, 0.15).ok());
    KinematicsOptions o;
    o.x_begin = std::max(-1.0, p.x.front() + o.search_half_length);
    o.x_end = std::min(1.5, p.x.back() - o.search_half_length);
    for (const auto& w : wheels) {
      Case k{c.id, w.id};
      WheelTrajectory t;
      EXPECT_TRUE(wheel_trajectory(surface, w.profile, o, t).ok());
      EXPECT_TRUE(transition_location(t, k.transition).ok()) << c.id << " " << w.id;
      EXPECT_TRUE(dip_angle(t, k.transition, 0.15, k.dip).ok());
      sim::SimParams params;
      params.move = move == "paper" ? c.direction : move;
      params.dip_position = k.transition;
      coarse(params);
      cases.push_back(k);
      runs.emplace_back(t, params);
    }
  }
  // The simulations, on two threads.
  std::atomic<size_t> next{0};
  std::mutex failure_lock;
  std::string failure;
  auto worker = [&]() {
    for (size_t i = next++; i < runs.size(); i = next++) {
      sim::SimExcitation ex;
      ex.wheel[0][0].x = runs[i].first.x;
      ex.wheel[0][0].z = runs[i].first.z;
      // As ext/geo_store does: heights relative to the wheel's on the approach.
      const auto& zs = ex.wheel[0][0].z;
      const double approach = runs[i].second.move == "trailing" ? zs.back() : zs.front();
      for (double& v : ex.wheel[0][0].z) v -= approach;
      ex.wheel[1][0] = ex.wheel[0][0];
      sim::SimResult r;
      sim::SimSummary sum;
      Status s = sim::simulate(runs[i].second, ex, r);
      if (s.ok()) s = sim::summarize(runs[i].second, r, sum);
      if (!s.ok() || r.unconverged_steps) {
        std::lock_guard<std::mutex> lock(failure_lock);
        failure = cases[i].crossing + " " + cases[i].wheel + ": " + (s.ok() ? "unconverged steps" : s.message());
        continue;
      }
      cases[i].q_max = sum.q_max;
    }
  };
  std::thread a(worker), b(worker);
  a.join();
  b.join();
  EXPECT_TRUE(failure.empty()) << failure;
  return cases;
}

struct Figures {
  double r_all = 0;
  std::map<std::string, double> r_crossing, dip_min, dip_max;
  double early = 0, mid = 0, late = 0;
};

Figures figures(bool print) {
  const std::vector<Case>& cases = study();
  Figures f;
  std::vector<double> all_q, all_dip;
  std::map<std::string, std::vector<const Case*>> by_crossing;
  for (const Case& k : cases) {
    all_q.push_back(k.q_max);
    all_dip.push_back(k.dip);
    by_crossing[k.crossing].push_back(&k);
  }
  const double r_all = pearson(all_dip, all_q);
  f.r_all = r_all;
  if (print) std::printf("| crossing | dip angle (mrad) | transition (m) | Q_max (kN) | Pearson(Q_max, dip) |\n|---|---|---|---|---|\n");
  std::map<std::string, double> r_crossing;
  for (const auto& c : geofix::fixture_crossings()) {
    const auto& list = by_crossing[c.id];
    std::vector<double> q, d;
    double dmin = 1, dmax = 0, tmin = 9, tmax = -9, qmin = 1e9, qmax = 0;
    for (const Case* k : list) {
      q.push_back(k->q_max);
      d.push_back(k->dip);
      dmin = std::min(dmin, k->dip), dmax = std::max(dmax, k->dip);
      tmin = std::min(tmin, k->transition), tmax = std::max(tmax, k->transition);
      qmin = std::min(qmin, k->q_max), qmax = std::max(qmax, k->q_max);
    }
    r_crossing[c.id] = pearson(d, q);
    f.dip_min[c.id] = dmin;
    f.dip_max[c.id] = dmax;
    if (print) std::printf("| %s | %.1f–%.1f | %.3f–%.3f | %.0f–%.0f | %.3f |\n", c.id.c_str(), 1e3 * dmin, 1e3 * dmax, tmin, tmax,
                1e-3 * qmin, 1e-3 * qmax, r_crossing[c.id]);
  }
  f.r_crossing = r_crossing;
  if (print) std::printf("all 133: Pearson(Q_max, dip angle) = %.3f\n", r_all);
  // By the paper's move of the crossing (the five facing ones, the two trailing ones).
  for (const char* dir : {"facing", "trailing"}) {
    std::vector<double> q, d;
    for (const auto& c : geofix::fixture_crossings())
      if (c.direction == dir)
        for (const Case* k : by_crossing[c.id]) {
          q.push_back(k->q_max);
          d.push_back(k->dip);
        }
    if (print) std::printf("crossings whose paper move is %s (%zu runs): Pearson %.3f\n", dir, q.size(), pearson(d, q));
  }
  for (const Case& k : cases)
    if (print) std::printf("  %-8s %-8s transition %.3f m dip %.2f mrad Q_max %.1f kN\n", k.crossing.c_str(), k.wheel.c_str(),
                k.transition, 1e3 * k.dip, 1e-3 * k.q_max);

  // Early and late transitions give higher Q_max than mid ones (Figure 14a): over all 133,
  // the mean Q_max of the earliest and of the latest 10 % of transitions each exceed that of the
  // middle half.
  std::vector<const Case*> sorted;
  for (const Case& k : cases) sorted.push_back(&k);
  std::sort(sorted.begin(), sorted.end(), [](const Case* x, const Case* y) { return x->transition < y->transition; });
  const size_t n = sorted.size(), tenth = n / 10;
  auto mean_q = [&](size_t from, size_t to) {
    double s = 0;
    for (size_t i = from; i < to; ++i) s += sorted[i]->q_max;
    return s / double(to - from);
  };
  const double early = mean_q(0, tenth), late = mean_q(n - tenth, n), mid = mean_q(n / 4, n - n / 4);
  f.early = early;
  f.mid = mid;
  f.late = late;
  if (print) std::printf("mean Q_max: earliest 10 %% %.1f kN (transitions to %.3f m), middle half %.1f kN, latest 10 %% %.1f kN (from %.3f m)\n",
              1e-3 * early, sorted[tenth - 1]->transition, 1e-3 * mid, 1e-3 * late, sorted[n - tenth]->transition);
  // The same within each crossing (printed only): its 3 earliest, its middle 7 and its 3 latest.
  for (const auto& c : geofix::fixture_crossings()) {
    std::vector<const Case*> own;
    for (const Case* k : sorted)
      if (k->crossing == c.id) own.push_back(k);
    if (own.size() != 19 || !print) continue;
    auto own_mean = [&](size_t from, size_t to) {
      double s = 0;
      for (size_t i = from; i < to; ++i) s += own[i]->q_max;
      return 1e-3 * s / double(to - from);
    };
    std::printf("  %-8s mean Q_max: earliest 3 %.1f kN, middle 7 %.1f kN, latest 3 %.1f kN\n", c.id.c_str(),
                own_mean(0, 3), own_mean(6, 13), own_mean(16, 19));
  }
  return f;
}

// What the study shows (the parts of the Must show that hold with these fixtures).
TEST(GeometryStudy, QmaxRisesWithDipAngleOverAllAndOnTheNominalCrossing) {
  const Figures f = figures(true);
  // Q_max rises with the dip angle (the paper's Figure 14b): over all 133 (met since the nose
  // ramp was derived from the paper's 3.5 mm datum, nominal_crossing.md) and on the nominal crossing.
  EXPECT_GE(f.r_all, 0.9) << "Pearson over all 133";
  EXPECT_GE(f.r_crossing.at("NOMINAL"), 0.7) << "Pearson on the nominal crossing";
  // Dip angles 5..17 mrad on the nominal crossing as scanned and on the mildly worn ones.
  for (const char* id : {"NOMINAL", "HO 21B", "HO 22A", "SG 21A", "SG 21B", "VAD 102"}) {
    EXPECT_GE(f.dip_min.at(id), 5e-3) << id;
    EXPECT_LE(f.dip_max.at(id), 17e-3) << id;
  }
  // 17.5..28 mrad on the VAD 131-like panel as scanned. Its late stage was sized to this band on
  // the design surface (degraded_crossings.md, "The late stage"), so what this checks is that the
  // scanner-like cloud and the scan pipeline (rotation, noise, outliers, holes, smoothing) keep
  // the design's kinematics; the simulator's Q_max there was not part of the sizing.
  EXPECT_GE(f.dip_min.at("VAD 131"), 17.5e-3);
  EXPECT_LE(f.dip_max.at("VAD 131"), 28e-3);
}

// The nose ramp's end (the "crest", where the linear nose top meets the flat top of rail) and the
// trailing move (docs/geometry.md). A crest 0.17-0.39 m before a trailing wheel's transition
// (where a 40 mm nose width at top of rail would put it, 0.518 m) drives the trailing Q_max; with
// the ramp derived from the paper's datum (nominal_crossing.md) it is at 1.160 m, 0.5-0.9 m from
// every transition. Test: the
// same trajectories with the nose leg continued straight beyond x_t + 0.1 m (no crest); Q_max
// changes by less than 3 % in both moves for the latest- and the earliest-landing worn wheels
// (WORN01, WORN15), so the trailing Q_max no longer follows the crest.
TEST(GeometryStudy, NoseRampCrestBeyondTheTransitionsHardlyMovesQmax) {
  std::vector<NamedWheelProfile> wheels;
  ASSERT_TRUE(make_wheel_set(1e-4, wheels).ok());
  CrossingProfiles p;
  ASSERT_TRUE(sample_crossing_profiles(CrossingGeometry(), -1.0, 1.5, 0.01, -0.08, 0.08, 1e-4, p).ok());
  RunningSurface surface;
  ASSERT_TRUE(profiles_to_surface(p, 0.002, 10, surface, 0.15).ok());
  KinematicsOptions o;
  o.x_begin = -0.85;
  o.x_end = 1.35;
  std::map<std::string, double> q;  // key: move / crest / wheel
  for (const auto& w : wheels) {
    if (w.id != "WORN01" && w.id != "WORN15") continue;
    WheelTrajectory t;
    double xt = 0;
    ASSERT_TRUE(wheel_trajectory(surface, w.profile, o, t).ok());
    ASSERT_TRUE(transition_location(t, xt).ok());
    for (const char* move : {"facing", "trailing"})
      for (const bool crest : {true, false}) {
        sim::SimExcitation ex;
        ex.wheel[0][0].x = t.x;
        ex.wheel[0][0].z = t.z;
        auto& z = ex.wheel[0][0].z;
        if (!crest) {
          size_t a = 0, b = 0;
          while (t.x[a] < xt + 0.05) ++a;
          while (t.x[b] < xt + 0.1) ++b;
          const double slope = (t.z[b] - t.z[a]) / (t.x[b] - t.x[a]);
          for (size_t m = b; m < t.x.size(); ++m) z[m] = t.z[b] + slope * (t.x[m] - t.x[b]);
        }
        const double approach = std::string(move) == "trailing" ? z.back() : z.front();
        for (double& v : z) v -= approach;
        ex.wheel[1][0] = ex.wheel[0][0];
        sim::SimParams params;
        params.move = move;
        params.dip_position = xt;
        coarse(params);
        sim::SimResult r;
        sim::SimSummary sum;
        ASSERT_TRUE(sim::simulate(params, ex, r).ok());
        ASSERT_TRUE(sim::summarize(params, r, sum).ok());
        q[std::string(move) + (crest ? "/crest/" : "/none/") + w.id] = sum.q_max;
      }
  }
  for (const auto& [key, value] : q) std::printf("  nominal design %-24s Q_max %.1f kN\n", key.c_str(), 1e-3 * value);
  for (const char* move : {"facing", "trailing"})
    for (const char* wheel : {"WORN01", "WORN15"}) {
      const std::string m(move);
      EXPECT_NEAR(q[m + "/none/" + wheel], q[m + "/crest/" + wheel], 0.03 * q[m + "/crest/" + wheel])
          << move << " " << wheel << ": the crest 0.5-0.9 m from the transition hardly matters";
    }
}

}  // namespace
}  // namespace railcm::geo
