#include "core/geo/fatigue_area.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/format.hpp"

namespace railcm::geo {

Status fatigue_area(const std::vector<double>& transitions, double share, FatigueArea& out) {
  if (!(share > 0.0 && share <= 1.0)) return Status::Error("share = " + fmt_num(share) + " must be in (0, 1]");
  if (transitions.empty()) return Status::Error("no transitions");
  for (double t : transitions)
    if (!std::isfinite(t)) return Status::Error("a transition is not finite");
  std::vector<double> x = transitions;
  std::sort(x.begin(), x.end());
  const int n = int(x.size());
  const int k = std::max(1, int(std::ceil(share * n - 1e-9)));
  int best = 0;
  for (int i = 1; i + k - 1 < n; ++i)
    if (x[size_t(i + k - 1)] - x[size_t(i)] < x[size_t(best + k - 1)] - x[size_t(best)]) best = i;
  out.x_from = x[size_t(best)];
  out.x_to = x[size_t(best + k - 1)];
  out.total = n;
  out.inside = int(std::count_if(x.begin(), x.end(), [&](double v) { return v >= out.x_from && v <= out.x_to; }));
  return Status::Ok();
}

}  // namespace railcm::geo
