// bench_reconstruction_noise: the displacement reconstruction's error under sensor noise (issue
// 23), on PASSAGES synthesized X2 passages at 130-200 km/h (stiff and soft, degradation 0.1-0.3,
// seeds SEED + 1 ..), in three conditions side by side:
//   noise       0.05 m/s² white noise; bogies detected from the signal at the true speed;
//   noise+drift the same plus a 0.05 m/s² slow offset drift;
//   floor       the noise alone, with the true bogie passages and speed given (the method's
//               noise floor: what no better detection can remove).
// The error of a passage is RMS(u_rec - u_true) over the recording / max |u_true|. Prints each
// passage's errors, then per condition the mean, the median and the worst. Asserts nothing.
//   bench_reconstruction_noise [--passages N] [--seed S]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/monitor/motion_reconstruction.hpp"
#include "fixtures/synth/passage_synth.hpp"

namespace {

using railcm::Vec;

// The relative error, or NaN when the reconstruction refused the passage.
double error_of(const railcm::synth::Passage& p, const railcm::Status& s, const railcm::MotionReconstruction& m) {
  if (!s.ok()) return std::nan("");
  const double peak = p.displacement.cwiseAbs().maxCoeff();
  return std::sqrt((m.displacement - p.displacement).squaredNorm() / static_cast<double>(p.displacement.size())) / peak;
}

railcm::synth::PassageSpec spec_of(int k, unsigned long long seed, bool drift) {
  railcm::synth::PassageSpec spec;
  spec.speed = (130.0 + 70.0 * static_cast<double>(k % 15) / 14.0) / 3.6;
  spec.support = k % 2 ? "stiff" : "soft";
  spec.degradation = 0.1 + 0.02 * (k % 11);
  spec.power_car_leading = k % 3 != 0;
  spec.speed_drift = 0.02 * (static_cast<double>(k % 5) / 4.0 - 0.5);
  spec.noise_rms = 0.05;
  spec.drift_amplitude = drift ? 0.05 : 0.0;
  spec.seed = seed + static_cast<unsigned long long>(k);
  return spec;
}

struct Summary {
  std::vector<double> errors;
  int refused = 0;
  void add(double e) {
    if (std::isnan(e)) ++refused;
    else errors.push_back(e);
  }
  void print(const char* name) const {
    std::vector<double> sorted = errors;
    std::sort(sorted.begin(), sorted.end());
    double mean = 0;
    for (double e : sorted) mean += e / static_cast<double>(sorted.size());
    const double median = sorted.empty() ? NAN : sorted[sorted.size() / 2];
    std::printf("%-12s %3zu passages (%d refused): mean %.2f %%, median %.2f %%, worst %.2f %%\n", name, sorted.size(),
                refused, 100 * mean, 100 * median, sorted.empty() ? NAN : 100 * sorted.back());
  }
};

}  // namespace

int main(int argc, char** argv) {
  int passages = 60;
  unsigned long long seed = 5000;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--passages") && i + 1 < argc) passages = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) seed = std::strtoull(argv[++i], nullptr, 10);
    else {
      std::fprintf(stderr, "usage: bench_reconstruction_noise [--passages N] [--seed S]\n");
      return 2;
    }
  }
  Summary noise, drift, floor;
  std::printf("passage  km/h support   noise  +drift   floor\n");
  for (int k = 1; k <= passages; ++k) {
    double e[3];
    for (int c = 0; c < 2; ++c) {
      const railcm::synth::PassageSpec spec = spec_of(k, seed, c == 1);
      railcm::synth::Passage p;
      if (!railcm::synth::synthesize(spec, p).ok()) return 1;
      const Vec x = railcm::synth::recorded(p);
      railcm::MotionReconstruction m;
      e[c] = error_of(p, railcm::reconstruct_motion(x, spec.fs, p.mean_speed, 2.9, m), m);
      if (c == 0) {
        // The true bogie passages, in the form bogie detection gives them.
        std::vector<railcm::BogiePassage> bogies;
        for (const auto& b : p.bogies) {
          railcm::BogiePassage t;
          t.t_center = b.t_center, t.t0 = b.t0, t.t1 = b.t1, t.dist_prev = b.dist_prev, t.dist_next = b.dist_next;
          t.strength = 1;
          bogies.push_back(t);
        }
        railcm::MotionReconstruction truth;
        e[2] = error_of(p, railcm::reconstruct_motion(x, spec.fs, p.mean_speed, bogies, truth), truth);
      }
    }
    noise.add(e[0]), drift.add(e[1]), floor.add(e[2]);
    const railcm::synth::PassageSpec spec = spec_of(k, seed, false);
    std::printf("%7d %5.0f %-7s %6.2f%% %6.2f%% %6.2f%%\n", k, spec.speed * 3.6, spec.support.c_str(), 100 * e[0],
                100 * e[1], 100 * e[2]);
  }
  noise.print("noise");
  drift.print("noise+drift");
  floor.print("floor");
  return 0;
}
