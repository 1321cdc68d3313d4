#include "core/monitor/impact_times.hpp"

#include <algorithm>
#include <cmath>

#include "core/signal/zero_phase.hpp"

namespace railcm {

std::vector<double> impact_times(ConstVecRef accel, double fs) {
  std::vector<double> times;
  if (!(fs >= 2.5 * kImpactHighPass) || accel.size() < 3) return times;
  Vec high;
  if (!highpass(accel, fs, kImpactHighPass, kImpactHighPassOrder, high).ok()) return times;
  const Vec e = high.cwiseAbs();
  std::vector<double> sorted(e.data(), e.data() + e.size());
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double floor = kImpactNoiseFactor * sorted[sorted.size() / 2];
  std::vector<Eigen::Index> peaks;
  for (Eigen::Index i = 1; i + 1 < e.size(); ++i) {
    if (e[i] > floor && e[i] > e[i - 1] && e[i] >= e[i + 1]) peaks.push_back(i);
  }
  // The largest first; a peak within kImpactSeparation of a larger one is its ringing.
  std::sort(peaks.begin(), peaks.end(), [&](Eigen::Index a, Eigen::Index b) { return e[a] > e[b]; });
  const auto separation = static_cast<Eigen::Index>(std::ceil(kImpactSeparation * fs));
  std::vector<Eigen::Index> strikes;
  std::vector<char> taken(static_cast<size_t>(e.size()), 0);
  for (Eigen::Index i : peaks) {
    if (taken[static_cast<size_t>(i)]) continue;
    strikes.push_back(i);
    const Eigen::Index from = std::max<Eigen::Index>(0, i - separation), to = std::min(e.size() - 1, i + separation);
    std::fill(taken.begin() + from, taken.begin() + to + 1, 1);
  }
  if (strikes.empty()) return times;
  std::vector<double> heights;
  for (Eigen::Index i : strikes) heights.push_back(e[i]);
  std::nth_element(heights.begin(), heights.begin() + heights.size() * 3 / 4, heights.end());
  const double threshold = kImpactShare * heights[heights.size() * 3 / 4];
  for (Eigen::Index i : strikes) {
    if (e[i] >= threshold) times.push_back(static_cast<double>(i) / fs);
  }
  std::sort(times.begin(), times.end());
  return times;
}

}  // namespace railcm
