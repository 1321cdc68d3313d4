// bench_fft_plans: for each length of fft_plan_length's ladder from 1024 to 65,536 (the lengths
// core/signal/fftw_wisdom.txt holds), the time of one out-of-place real forward and one backward
// transform with the plan FFTW_ESTIMATE guesses and with the plan railcm takes from its
// compiled-in wisdom, side by side, and their ratio.
//   bench_fft_plans [--seconds S]   (S per length and plan, default 0.2)
// The estimated plans are made before railcm's plan cache first runs (it imports the wisdom,
// after which FFTW_ESTIMATE would find the wisdom's plans too). Both plans run on the same
// 64-byte aligned buffers. Asserts nothing.
#include <fftw3.h>

#include "bench/bench_support.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "core/signal/fft.hpp"

namespace {

using railcm::bench::die;
using railcm::bench::load_average;

struct Pair {
  fftw_plan forward = nullptr, backward = nullptr;
};

Pair plan(int n, double* real, fftw_complex* complex) {
  Pair p;
  p.forward = fftw_plan_dft_r2c_1d(n, real, complex, FFTW_ESTIMATE);
  p.backward = fftw_plan_dft_c2r_1d(n, complex, real, FFTW_ESTIMATE);
  if (!p.forward || !p.backward) die("no plan for n = " + std::to_string(n));
  return p;
}

// Microseconds for one forward and one backward transform, over about `seconds`.
double time_pair(const Pair& p, int n, double* real, double seconds) {
  for (int i = 0; i < n; ++i) real[i] = std::sin(0.37 * i);
  fftw_execute(p.forward), fftw_execute(p.backward);  // warm
  long repeats = 0;
  const auto start = std::chrono::steady_clock::now();
  double elapsed = 0;
  while (elapsed < seconds) {
    for (int k = 0; k < 16; ++k) {
      fftw_execute(p.forward);
      fftw_execute(p.backward);
      // The backward transform scales by n: bring the data back so that nothing grows.
      const double scale = 1.0 / n;
      for (int i = 0; i < n; ++i) real[i] *= scale;
    }
    repeats += 16;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return elapsed / static_cast<double>(repeats) * 1e6;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 0.2;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--seconds" && i + 1 < argc) {
      seconds = std::stod(argv[++i]);
    } else {
      die("usage: bench_fft_plans [--seconds S]");
    }
  }
  std::set<int> ladder;
  for (int n = 1024; n <= 65536; ++n) ladder.insert(railcm::fft_plan_length(n));
  ladder.erase(railcm::fft_plan_length(65537));
  const int longest = *ladder.rbegin();
  auto* real = static_cast<double*>(fftw_malloc(sizeof(double) * longest));
  auto* complex = static_cast<fftw_complex*>(fftw_malloc(sizeof(fftw_complex) * (longest / 2 + 1)));
  std::vector<Pair> estimated;
  for (int n : ladder) estimated.push_back(plan(n, real, complex));
  // railcm's first transform makes its plan cache, which imports the wisdom.
  railcm::Vec x = railcm::Vec::Ones(16);
  railcm::ComplexVec spectrum;
  if (!railcm::rfft(x, spectrum).ok()) die("rfft failed");
  if (!railcm::fft_wisdom_loaded()) die("FFTW refused railcm's wisdom: nothing to compare");
  std::printf("bench_fft_plans: real forward + backward transform, out of place, FFTW %s; load average %s\n",
              fftw_version, load_average().c_str());
  std::printf("%8s %14s %14s %8s\n", "n", "estimate (us)", "wisdom (us)", "ratio");
  double sum_estimated = 0, sum_wisdom = 0;
  size_t k = 0;
  for (int n : ladder) {
    const Pair wise = plan(n, real, complex);
    const double t_estimate = time_pair(estimated[k], n, real, seconds);
    const double t_wisdom = time_pair(wise, n, real, seconds);
    std::printf("%8d %14.2f %14.2f %8.2f\n", n, t_estimate, t_wisdom, t_estimate / t_wisdom);
    sum_estimated += t_estimate, sum_wisdom += t_wisdom;
    fftw_destroy_plan(wise.forward), fftw_destroy_plan(wise.backward);
    fftw_destroy_plan(estimated[k].forward), fftw_destroy_plan(estimated[k].backward);
    ++k;
  }
  std::printf("%8s %14.2f %14.2f %8.2f\n", "sum", sum_estimated, sum_wisdom, sum_estimated / sum_wisdom);
  std::printf("load average after %s\n", load_average().c_str());
  fftw_free(real);
  fftw_free(complex);
  return 0;
}
