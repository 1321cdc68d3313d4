// The fatigue area (the paper's section 5, after its reference [5]): the stretch of the crossing
// nose where most wheel transitions happen, over a set of wheel profiles. Here: the shortest
// interval of x holding at least `share` of the transitions (ties: the earliest). A short area
// means condensed impacts, the sign of a worn crossing.
#pragma once

#include <vector>

#include "core/status.hpp"

namespace railcm::geo {

struct FatigueArea {
  double x_from = 0, x_to = 0;  // m from the nose tip
  int inside = 0;               // transitions in [x_from, x_to]
  int total = 0;
  double length() const { return x_to - x_from; }
};

Status fatigue_area(const std::vector<double>& transitions, double share, FatigueArea& out);

}  // namespace railcm::geo
