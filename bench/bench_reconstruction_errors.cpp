// Reconstruction errors against the synthesizer's truth on a fixed set of noisy passages, to
// compare two builds of the method (figures in docs/method.md):
//
//   build/bench/bench_reconstruction_errors [DUMP|-] [SEED_BASE]
//
// prints, per passage, the chosen f_hp and the RMS error of the displacement over the whole
// recording relative to the true peak, then their mean and worst. With DUMP, it also writes the
// errors and the cabin bogie's window of displacement (binary: per passage int32 seed, float64
// error, f_hp, true peak, int32 count, count float64 samples) for a side-by-side comparison of
// two builds (docs/method.md gives the numpy lines that compare two dumps). SEED_BASE (default
// 1000) picks another set of 48 passages: seeds SEED_BASE + 1 .. SEED_BASE + 48.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/monitor/motion_reconstruction.hpp"
#include "fixtures/synth/passage_synth.hpp"

int main(int argc, char** argv) {
  const bool dumping = argc > 1 && std::string(argv[1]) != "-";
  std::FILE* dump = dumping ? std::fopen(argv[1], "wb") : nullptr;
  const uint64_t seed_base = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1000;
  if (dumping && !dump) {
    std::fprintf(stderr, "cannot write %s\n", argv[1]);
    return 1;
  }
  double sum = 0, worst = 0;
  int count = 0;
  for (int32_t seed = 1; seed <= 48; ++seed) {
    railcm::synth::PassageSpec spec;
    spec.speed = (130.0 + (seed % 4) * 25.0) / 3.6;
    spec.support = seed % 2 ? "stiff" : "soft";
    spec.degradation = 0.1 + 0.02 * (seed % 10);
    spec.seed = seed_base + static_cast<uint64_t>(seed);
    spec.noise_rms = 0.05, spec.drift_amplitude = 0.05;
    spec.power_car_leading = seed % 3 != 0;
    railcm::synth::Passage p;
    if (!railcm::synth::synthesize(spec, p).ok()) continue;
    railcm::Vec x(static_cast<Eigen::Index>(p.accel.size()));
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = p.accel[static_cast<size_t>(i)];
    railcm::MotionReconstruction m;
    const railcm::Status s = railcm::reconstruct_motion(x, spec.fs, p.mean_speed, 2.9, m);
    if (!s.ok()) {
      std::printf("seed %d: %s\n", seed, s.message().c_str());
      continue;
    }
    const double peak = p.displacement.cwiseAbs().maxCoeff();
    const double error = std::sqrt((m.displacement - p.displacement).squaredNorm() / static_cast<double>(x.size())) / peak;
    sum += error, worst = std::max(worst, error), ++count;
    std::printf("seed %2d %3.0f km/h %-5s f_hp %.3f Hz error %.2f %%\n", seed, spec.speed * 3.6, spec.support.c_str(),
                m.f_highpass, 100 * error);
    if (dump) {
      int32_t i0 = 0, n = 0;
      if (p.cabin_bogie >= 0) {
        const auto& b = p.bogies[static_cast<size_t>(p.cabin_bogie)];
        i0 = static_cast<int32_t>(b.t0 * spec.fs), n = static_cast<int32_t>(b.t1 * spec.fs) - i0;
      }
      std::fwrite(&seed, 4, 1, dump), std::fwrite(&error, 8, 1, dump), std::fwrite(&m.f_highpass, 8, 1, dump);
      std::fwrite(&peak, 8, 1, dump), std::fwrite(&n, 4, 1, dump);
      std::fwrite(m.displacement.data() + i0, 8, static_cast<size_t>(n), dump);
    }
  }
  if (dump) std::fclose(dump);
  std::printf("%d passages: mean error %.3f %%, worst %.2f %%\n", count, 100 * sum / std::max(count, 1), 100 * worst);
  return 0;
}
