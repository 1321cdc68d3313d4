#include "core/monitor/train_recognition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "core/format.hpp"
#include "core/monitor/peak_position.hpp"
#include "core/monitor/saturation.hpp"

namespace railcm {
namespace {


constexpr double kInf = std::numeric_limits<double>::infinity();
static_assert(kIndistinguishableAxles == kGapToleranceFixed);
// The dynamic programme's gate and scale for a neighbour distance d, m: loose, since the speed
// it reads the axles at may be a few per cent off before the fit.
double search_gate(double d) { return 0.3 + 0.04 * d; }
double search_scale(double d) { return 0.05 + 0.01 * d; }
double accept_tolerance(double d) { return kGapToleranceFixed + kGapToleranceShare * d; }

// What a reading's distances are held to, m for a distance d: the band's pulses' (times
// kClippedToleranceScale for a clipped recording), or the strikes' (impact_times.hpp), whose
// every time lies up to a wheel's landing spread from its axle's; the dynamic programme's gate
// and scale widen as much.
struct Tolerances {
  double gap_fixed, gap_share, single_fixed, wheelbase_fixed, wheelbase_share, gate;
  double centre(double d) const { return gap_fixed + gap_share * d; }
  double single(double d) const { return single_fixed + gap_share * d; }
  double wheelbase(double d) const { return wheelbase_fixed + wheelbase_share * d; }
};
Tolerances band_tolerances(double scale) {
  return {scale * kGapToleranceFixed, scale * kGapToleranceShare, scale * kSingleAxleToleranceFixed,
          scale * kWheelbaseToleranceFixed, scale * kWheelbaseToleranceShare, 1.0};
}
Tolerances impact_tolerances() {
  return {kImpactLandingSpread, kGapToleranceShare, kImpactLandingSpread, kImpactLandingSpread, 0.0,
          kImpactLandingSpread / kGapToleranceFixed};
}
// Speeds tried are merged within this share of each other.
constexpr double kSpeedMerge = 0.005;
constexpr double kMinSpeed = 5.0;  // m/s
// A hypothesis may exceed the type's top speed by this share (a train running late).
constexpr double kOverSpeed = 1.15;
constexpr double kMaxSpeedChange = 0.03;
constexpr double kMergeCheckFactor = 2.25;
constexpr double kMinPairSeparation = 0.035;  // s
constexpr double kMinAxleTravel = 1.2;         // m
constexpr double kSettledShare = 0.5;          // of the tolerances

// One axle of a unit as it passes, in the unit's orientation.
struct Slot {
  int group = 0;         // in the type's listing
  int vehicle_type = 0;
  bool reversed = false;
  int axle = 0;          // as the vehicle type lists it
  double position = 0;   // m from the vehicle's leading end as it runs
  double length = 0;     // of the vehicle
  int count = 0;         // vehicles of its group so far, counting this one (0: not counted)
  bool vehicle_first = false, unit_first = false, unit_last = false;
  std::vector<std::pair<int, double>> next;  // slot, distance to it (m)
  struct Over {
    int via, to;
    double d;
  };
  std::vector<Over> next_over;  // the slots two on, through `via`, at distance d (m)
};

// Groups of at most kMaxCountedGroup vehicles (train_catalogue.hpp) are counted by the dynamic
// programme itself (a slot per count), so that vehicles of equal geometry (an X2 coach and its
// driving trailer) are read in the numbers the type allows; longer groups are counted after it
// (group_counts_hold).

// Both orientations of a unit, every alternative vehicle of every group, and for counted groups
// every count of vehicles so far.
std::vector<Slot> unit_slots(const TrainType& type, const TrainCatalogue& catalogue) {
  std::vector<Slot> slots;
  struct Span {
    int o, k, count, first, last;
  };
  std::vector<Span> spans;
  const int groups = static_cast<int>(type.groups.size());
  auto counts_of = [&](int g) { return type.groups[g].max_count <= kMaxCountedGroup ? type.groups[g].max_count : 0; };
  for (int o = 0; o < 2; ++o) {
    for (int k = 0; k < groups; ++k) {
      const int g = o == 0 ? k : groups - 1 - k;
      const int counts = counts_of(g);
      for (int c = counts == 0 ? 0 : 1; c <= counts; ++c) {
        for (int vt : type.groups[g].vehicles) {
          const VehicleType& v = catalogue.vehicles()[vt];
          const int n = static_cast<int>(v.axles.size());
          const int first = static_cast<int>(slots.size());
          spans.push_back({o, k, c, first, first + n - 1});
          for (int j = 0; j < n; ++j) {
            Slot s;
            s.group = g, s.vehicle_type = vt, s.reversed = o == 1, s.length = v.length, s.count = c;
            s.axle = o == 0 ? j : n - 1 - j;
            s.position = o == 0 ? v.axles[j] : v.length - v.axles[n - 1 - j];
            s.vehicle_first = j == 0;
            s.unit_first = k == 0 && j == 0 && c <= 1;
            s.unit_last = k == groups - 1 && j == n - 1 && c >= type.groups[g].min_count * (counts > 0);
            slots.push_back(s);
          }
        }
      }
    }
  }
  // first[o][k][c]: the first slots of the vehicles of the k-th group in orientation o, count c.
  auto firsts = [&](int o, int k, int c) {
    std::vector<int> out;
    for (const Span& sp : spans) {
      if (sp.o == o && sp.k == k && sp.count == c) out.push_back(sp.first);
    }
    return out;
  };
  // Successors: the next axle of the vehicle, or the first of a following vehicle.
  for (const Span& span : spans) {
    for (int s = span.first; s < span.last; ++s) slots[s].next.push_back({s + 1, slots[s + 1].position - slots[s].position});
    Slot& last = slots[span.last];
    const double tail = last.length - last.position;
    auto link = [&](const std::vector<int>& targets) {
      for (int t : targets) slots[span.last].next.push_back({t, tail + slots[t].position});
    };
    const VehicleGroup& g = type.groups[last.group];
    const bool counted = span.count > 0;
    if (!counted && g.max_count > 1) link(firsts(span.o, span.k, 0));
    if (counted && span.count < g.max_count) link(firsts(span.o, span.k, span.count + 1));
    if (counted && span.count < g.min_count) continue;
    auto first_count = [&](int o, int k) { return counts_of(o == 0 ? k : groups - 1 - k) > 0 ? 1 : 0; };
    if (span.k + 1 < groups) link(firsts(span.o, span.k + 1, first_count(span.o, span.k + 1)));
    else if (type.max_units > 1) link(firsts(0, 0, first_count(0, 0))), link(firsts(1, 0, first_count(1, 0)));
  }
  for (Slot& s : slots) {
    for (const auto& [via, d1] : s.next) {
      for (const auto& [to, d2] : slots[via].next) s.next_over.push_back({via, to, d1 + d2});
    }
  }
  return slots;
}

// Speed along the passage: v(t) = c1 + 2 c2 (t - tm), positions c0 + c1 (t - tm) + c2 (t - tm)².
struct Profile {
  double tm = 0, c0 = 0, c1 = 0, c2 = 0;
  double position(double t) const { return c0 + (t - tm) * (c1 + c2 * (t - tm)); }
};

struct Reading {
  std::vector<double> times;  // of the peaks read as axles (spurious ones left out)
  std::vector<int> slots;     // per axle
  std::vector<char> unsure;   // per axle: its pulse is displaced, its time not used
  std::vector<double> gaps;   // per neighbour pair of axles: the type's distance, m
  int spurious = 0, unsure_axles = 0;
};

// The pulses of one band: times (s), and which ones are weak (below kWeakPulseShare of the median
// height).
struct Pulses {
  std::vector<double> t;
  std::vector<char> weak;
};

// How the dynamic programme reached a peak from an earlier one, packed with the slots involved.
enum Step : uint32_t { kStart = 0, kNext, kOverWeak, kOverUnsure, kOverWeakThenUnsure, kOverUnsureThenWeak, kStartOverWeak };
constexpr int kSlotBits = 13;  // kMaxTrainSlots = 2^13
static_assert((1 << kSlotBits) >= kMaxTrainSlots);
constexpr uint32_t kSlotMask = (1u << kSlotBits) - 1;
uint32_t pack(Step step, int from_slot, int unsure_slot) {
  return static_cast<uint32_t>(step) << (2 * kSlotBits) | static_cast<uint32_t>(from_slot) << kSlotBits |
         static_cast<uint32_t>(unsure_slot);
}
constexpr int kStepPeaks[] = {0, 1, 2, 2, 3, 3, 0};  // how many peaks back the step comes from

// The best reading of the pulses as consecutive slots, distances read along `profile`. Beside
// neighbour distances, a step may pass over a weak pulse that is no axle (the ringing of a violent
// impact), or over an axle whose pulse that impact displaced (kept, its time not used): the
// distance then checked is the one across it. Each costs kIrregularCost.
bool best_reading(const std::vector<Slot>& slots, const Pulses& pulses, const Profile& profile, bool start_open,
                  bool end_open, double gate, Reading& out) {
  const std::vector<double>& t = pulses.t;
  const size_t n = t.size(), S = slots.size();
  std::vector<double> cost(4 * S, kInf);  // a ring of the rows of peaks i .. i + 3
  std::vector<uint32_t> back(n * S, 0);
  std::vector<char> alive(n, 0);
  auto row = [&](size_t i) { return cost.data() + (i % 4) * S; };
  for (size_t s = 0; s < S; ++s) {
    if (!start_open && !slots[s].unit_first) continue;
    row(0)[s] = 0.0, alive[0] = 1;
    if (n > 1 && pulses.weak[0]) row(1)[s] = kIrregularCost, back[S + s] = pack(kStartOverWeak, 0, 0), alive[1] = 1;
  }
  std::vector<double> position(n);
  for (size_t i = 0; i < n; ++i) position[i] = profile.position(t[i]);
  auto reach = [&](size_t i, size_t j, double base, Step step, size_t from, int mid, int to, double d) {
    const double err = position[j] - position[i] - d;
    if (std::fabs(err) > gate * search_gate(d)) return;
    const double z = err / (gate * search_scale(d));
    const double c = base + z * z;
    double& here = row(j)[to];
    if (c < here) here = c, back[j * S + to] = pack(step, static_cast<int>(from), mid), alive[j] = 1;
  };
  for (size_t i = 0; i + 1 < n; ++i) {
    // Steps reach at most three peaks on: nothing goes on past three dead peaks.
    if (i >= 2 && !alive[i] && !alive[i - 1] && !alive[i - 2]) return false;
    std::fill(row(i + 3), row(i + 3) + S, kInf);  // the row of peak i - 1, done with
    if (!alive[i]) continue;
    const double* now = row(i);
    const bool weak1 = i + 2 < n && pulses.weak[i + 1], weak2 = i + 3 < n && pulses.weak[i + 2];
    for (size_t s = 0; s < S; ++s) {
      const double c = now[s];
      if (c == kInf) continue;
      for (const auto& [to, d] : slots[s].next) {
        reach(i, i + 1, c, kNext, s, 0, to, d);
        if (weak1) reach(i, i + 2, c + kIrregularCost, kOverWeak, s, 0, to, d);
      }
      if (i + 2 >= n) continue;
      for (const Slot::Over& o : slots[s].next_over) {
        reach(i, i + 2, c + kIrregularCost, kOverUnsure, s, o.via, o.to, o.d);
        if (weak1 && i + 3 < n) reach(i, i + 3, c + 2 * kIrregularCost, kOverWeakThenUnsure, s, o.via, o.to, o.d);
        if (weak2) reach(i, i + 3, c + 2 * kIrregularCost, kOverUnsureThenWeak, s, o.via, o.to, o.d);
      }
    }
  }
  // The last peak, or the one before it with the last weak and no axle.
  size_t best_i = 0;
  int best_s = -1;
  double best_cost = kInf;
  for (size_t back_by = 0; back_by < 2 && back_by < n; ++back_by) {
    const size_t i = n - 1 - back_by;
    if (back_by == 1 && !pulses.weak[n - 1]) break;
    for (size_t s = 0; s < S; ++s) {
      const double c = row(i)[s] + (back_by == 1 ? kIrregularCost : 0.0);
      if ((end_open || slots[s].unit_last) && c < best_cost) best_cost = c, best_i = i, best_s = static_cast<int>(s);
    }
  }
  if (best_s < 0) return false;
  struct Axle {
    size_t peak;
    int slot;
    bool unsure;
  };
  std::vector<Axle> axles;
  size_t i = best_i;
  int s = best_s;
  while (true) {
    axles.push_back({i, s, false});
    const uint32_t b = back[i * S + static_cast<size_t>(s)];
    const auto step = static_cast<Step>(b >> (2 * kSlotBits));
    if (step == kStart || step == kStartOverWeak) break;
    const int from = static_cast<int>((b >> kSlotBits) & kSlotMask), mid = static_cast<int>(b & kSlotMask);
    if (step == kOverUnsure || step == kOverUnsureThenWeak) axles.push_back({i - kStepPeaks[step] + 1, mid, true});
    if (step == kOverWeakThenUnsure) axles.push_back({i - 1, mid, true});
    i -= static_cast<size_t>(kStepPeaks[step]);
    s = from;
  }
  std::reverse(axles.begin(), axles.end());
  out = Reading();
  for (const Axle& a : axles) {
    out.times.push_back(t[a.peak]), out.slots.push_back(a.slot), out.unsure.push_back(a.unsure);
    out.unsure_axles += a.unsure;
  }
  out.spurious = static_cast<int>(n - axles.size());
  for (size_t k = 0; k + 1 < out.slots.size(); ++k) {
    for (const auto& [to, d] : slots[out.slots[k]].next) {
      if (to == out.slots[k + 1]) {
        out.gaps.push_back(d);
        break;
      }
    }
  }
  return out.gaps.size() + 1 == out.slots.size();
}

// Least-squares quadratic of the reading's train positions against time (displaced axles left
// out).
bool fit_profile(const Reading& r, Profile& p) {
  const std::vector<double>& t = r.times;
  const size_t n = t.size();
  if (n < 4) return false;
  double tm = 0;
  size_t used = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!r.unsure[i]) tm += t[i], ++used;
  }
  if (used < 4) return false;
  tm /= static_cast<double>(used);
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double s = 0;
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) s += r.gaps[i - 1];
    if (r.unsure[i]) continue;
    const double x = t[i] - tm;
    const Eigen::Vector3d row(1.0, x, x * x);
    a += row * row.transpose();
    b += row * s;
  }
  const Eigen::Vector3d c = a.ldlt().solve(b);
  if (!c.allFinite()) return false;
  p = Profile{tm, c[0], c[1], c[2]};
  return true;
}
struct Verdict {
  bool accepted = false, within = false;
  // Would be accepted with every tolerance kDoubtScale times as wide: a reading that casts doubt
  // on another type's at another speed.
  bool plausible = false;
  double worst = kInf;  // the largest distance error over its tolerance
  Reading reading;
  Profile profile;
  double rms = kInf, rms_tolerance = 0;
  int centre_gaps = 0;
  double mean_speed = 0, speed_change = 0;
  bool start_open = true, end_open = true;
};

bool group_counts_hold(const TrainType& type, const std::vector<Slot>& slots, const Reading& r, bool start_open,
                       bool end_open);

// Whether the fitted reading's distances are the type's: within each bogie (axles of a vehicle
// closer than kMaxBogieWheelbase) loosely, since the overlap of the two axles' pulses pulls
// their peaks together or apart by up to a few per cent of the wheelbase; and between the
// bogies' centres, where that pull cancels, within kGapToleranceFixed + kGapToleranceShare × d.
// A bogie's centre is found from its axles whose pulses are not displaced; a bogie with none is
// passed over (the distance across it is checked). rms: of the centre distances' errors, m;
// rms_tolerance: of their tolerances.
bool distances_within(const std::vector<Slot>& slots, const Reading& r, const Profile& fitted, const Tolerances& tol,
                      double& rms, double& rms_tolerance, int& centre_gaps, double& worst) {
  const std::vector<double>& t = r.times;
  worst = 0;
  std::vector<double> train_centres, fitted_centres;
  std::vector<bool> single;  // a centre that is an axle alone
  double s = 0, train_sum = 0, offset_sum = 0;
  int in_bogie = 0, seen = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    if (i > 0) s += r.gaps[i - 1];
    train_sum += s, ++in_bogie;
    if (!r.unsure[i]) offset_sum += fitted.position(t[i]) - s, ++seen;
    const bool bogie_goes_on = i + 1 < t.size() && r.gaps[i] < kMaxBogieWheelbase && !slots[r.slots[i + 1]].vehicle_first;
    if (bogie_goes_on) {
      if (r.unsure[i] || r.unsure[i + 1]) continue;
      const double err = fitted.position(t[i + 1]) - fitted.position(t[i]) - r.gaps[i];
      worst = std::max(worst, std::fabs(err) / tol.wheelbase(r.gaps[i]));
      continue;
    }
    if (seen > 0) {
      const double centre = train_sum / in_bogie;
      train_centres.push_back(centre), fitted_centres.push_back(centre + offset_sum / seen);
      single.push_back(in_bogie == 1);
    }
    train_sum = offset_sum = 0, in_bogie = seen = 0;
  }
  double sum = 0, tolerance = 0;
  for (size_t k = 1; k < train_centres.size(); ++k) {
    const double d = train_centres[k] - train_centres[k - 1];
    const double err = fitted_centres[k] - fitted_centres[k - 1] - d;
    const double limit = single[k] && single[k - 1] ? tol.single(d) : tol.centre(d);
    sum += err * err;
    tolerance += limit * limit;
    worst = std::max(worst, std::fabs(err) / limit);
  }
  const double m = static_cast<double>(std::max<size_t>(1, train_centres.size() - 1));
  rms = std::sqrt(sum / m), rms_tolerance = std::sqrt(tolerance / m);
  centre_gaps = static_cast<int>(train_centres.size()) - 1;
  if (train_centres.size() < 2) worst = kInf;
  return worst <= 1;
}

// Reads the axles as `type` from the hypothesis speed v0, refits, and judges the reading.
Verdict try_speed(const TrainType& type, const std::vector<Slot>& slots, const Pulses& pulses, double duration,
                  double v0, const Tolerances& tol) {
  const std::vector<double>& t = pulses.t;
  Verdict best;
  Profile profile{t.front(), 0.0, v0, 0.0};
  for (int pass = 0; pass < 3; ++pass) {
    const double v_start = profile.c1 - 2 * profile.c2 * (profile.tm - t.front());
    const double v_end = profile.c1 + 2 * profile.c2 * (t.back() - profile.tm);
    if (!(v_start > kMinSpeed && v_end > kMinSpeed)) break;
    const bool start_open = t.front() * v_start < kMinEndClearance;
    const bool end_open = (duration - t.back()) * v_end < kMinEndClearance;
    Reading r;
    if (!best_reading(slots, pulses, profile, start_open, end_open, tol.gate, r)) break;
    Profile fitted;
    if (!fit_profile(r, fitted)) break;
    Verdict v;
    v.reading = r, v.profile = fitted, v.start_open = start_open, v.end_open = end_open;
    v.within = distances_within(slots, r, fitted, tol, v.rms, v.rms_tolerance, v.centre_gaps, v.worst);
    // Over the axles whose times are used.
    const auto first = std::find(r.unsure.begin(), r.unsure.end(), 0) - r.unsure.begin();
    const auto last = r.unsure.rend() - std::find(r.unsure.rbegin(), r.unsure.rend(), 0) - 1;
    const double span = r.times[last] - r.times[first];
    v.mean_speed = (fitted.position(r.times[last]) - fitted.position(r.times[first])) / span;
    const int irregular = r.spurious + r.unsure_axles;
    const int allowed = std::max(1, static_cast<int>(r.times.size()) / kAxlesPerIrregular);
    const double dv = 2 * fitted.c2 * span;
    v.speed_change = dv / v.mean_speed;
    v.plausible = v.worst <= kDoubtScale && irregular <= allowed && v.mean_speed >= kMinSpeed &&
                  v.mean_speed <= kOverSpeed * type.max_speed && std::fabs(v.speed_change) <= kMaxSpeedChange &&
                  group_counts_hold(type, slots, r, start_open, end_open);
    v.accepted = v.plausible && v.within;
    if (v.accepted || (!best.accepted && (v.plausible || !best.plausible))) best = v;
    if (std::fabs(fitted.c1 / profile.c1 - 1) < 1e-6 && std::fabs(fitted.c2 - profile.c2) < 1e-9) break;
    profile = fitted;
  }
  return best;
}

// Vehicles per run of one group along a reading, within the type's counts (a run cut by an open end
// of the recording may be shorter). Units are not told apart where they meet: a run of a type's
// only group may span all its units, and a run of an end group two units coupled at that end.
bool group_counts_hold(const TrainType& type, const std::vector<Slot>& slots, const Reading& r, bool start_open,
                       bool end_open) {
  struct Run {
    int group, count;
  };
  std::vector<Run> runs;
  for (size_t i = 0; i < r.slots.size(); ++i) {
    const Slot& s = slots[r.slots[i]];
    if (i > 0 && !s.vehicle_first) continue;
    if (runs.empty() || runs.back().group != s.group) runs.push_back({s.group, 0});
    ++runs.back().count;
  }
  const int groups = static_cast<int>(type.groups.size());
  for (size_t k = 0; k < runs.size(); ++k) {
    const VehicleGroup& g = type.groups[runs[k].group];
    const bool end_group = runs[k].group == 0 || runs[k].group == groups - 1;
    const int units = groups == 1 ? type.max_units : (end_group ? std::min(2, type.max_units) : 1);
    const bool cut = (k == 0 && start_open) || (k + 1 == runs.size() && end_open);
    if (runs[k].count > units * g.max_count || (!cut && runs[k].count < g.min_count)) return false;
  }
  return true;
}

// Local maxima of band that reach kAxleShare of the typical pulse, as times refined between
// samples. A violent impact's ringing can split one pulse into two peaks: peaks closer than
// kMinAxleTravel of travel at the band's speed v are one axle, at their mean time (catalogue
// axles are 1.8 m apart or more, and a band serves speeds up to 1.5 v).
Pulses axle_peaks(const Vec& band, double rate, double v) {
  std::vector<Eigen::Index> at;
  double top = 0;
  for (Eigen::Index i = 1; i + 1 < band.size(); ++i) {
    if (band[i] > 0 && band[i] > band[i - 1] && band[i] >= band[i + 1]) at.push_back(i), top = std::max(top, band[i]);
  }
  std::vector<double> strong;
  for (Eigen::Index i : at) {
    if (band[i] >= 0.1 * top) strong.push_back(band[i]);
  }
  Pulses out;
  if (strong.empty()) return out;
  std::nth_element(strong.begin(), strong.begin() + strong.size() * 3 / 4, strong.end());
  const double threshold = kAxleShare * strong[strong.size() * 3 / 4];
  const double merge = kMinAxleTravel / v;
  std::vector<double> heights;
  bool merged_last = false;
  for (Eigen::Index i : at) {
    if (band[i] < threshold) continue;
    const double t = (static_cast<double>(i) + peak_offset(band, i)) / rate;
    if (!out.t.empty() && !merged_last && t - out.t.back() < merge) {
      out.t.back() = 0.5 * (out.t.back() + t);
      heights.back() = std::max(heights.back(), band[i]);
      merged_last = true;
    } else {
      out.t.push_back(t), heights.push_back(band[i]);
      merged_last = false;
    }
  }
  std::vector<double> sorted = heights;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  for (double h : heights) out.weak.push_back(h < kWeakPulseShare * median);
  return out;
}

// The detection signal and its copies at 1/2, 1/4 and 1/8 of its rate, made when first asked
// for: a slower band is found on the coarsest copy whose rate is still kBandRateMargin times the
// band's upper edge (the copies' low-pass is flat to well above that), at a fraction of the cost.
class CoarseCopies {
 public:
  explicit CoarseCopies(const DetectionSignal& signal) : signal_(signal) {}
  const DetectionSignal& for_band(double v) {
    const double f_high = v / kQuasiStaticShortWavelength;
    int level = 0;
    while (level < kCoarseLevels && signal_.rate / (2 << level) >= kBandRateMargin * f_high) ++level;
    for (int k = 1; k <= level; ++k) {
      DetectionSignal& copy = copies_[k - 1];
      if (copy.rate > 0) continue;
      const DetectionSignal& finer = k == 1 ? signal_ : copies_[k - 2];
      if (!decimate_signal(finer.samples, finer.rate, 2, copy).ok()) copy = finer;
    }
    return level == 0 ? signal_ : copies_[level - 1];
  }

 private:
  static constexpr int kCoarseLevels = 3;
  static constexpr double kBandRateMargin = 4.0;
  const DetectionSignal& signal_;
  DetectionSignal copies_[kCoarseLevels];
};

// Whether axles read at speed v are bogies whose two axles a band made for too low a speed has
// merged into one pulse (a train faster than v read through the wrong band, its bogies taken for
// single axles). In the band made for kMergeCheckFactor × v, such an axle shows as no peak of its
// own but as two around it, further apart than an impact's ringing splits one pulse
// (kMinPairSeparation) and within a bogie's wheelbase at v. Merged when most axles show so.
bool axles_merged(CoarseCopies& coarse, const std::vector<double>& t, double v) {
  Vec band;
  const DetectionSignal& level = coarse.for_band(kMergeCheckFactor * v);
  if (!quasi_static_band(level.samples, level.rate, kMergeCheckFactor * v, band).ok()) return false;
  const std::vector<double> fine = axle_peaks(band, level.rate, kMergeCheckFactor * v).t;
  size_t pairs = 0;
  for (double x : t) {
    const auto after = std::lower_bound(fine.begin(), fine.end(), x);
    if (after == fine.begin() || after == fine.end()) continue;
    const double a = *(after - 1), b = *after, gap = b - a;
    if (gap > kMinPairSeparation && gap * v < kMaxBogieWheelbase && std::fabs(x - 0.5 * (a + b)) < 0.25 * gap) ++pairs;
  }
  return 2 * pairs > t.size();
}

// Another vehicle type whose axles are this one's scaled by `scale` (either way round), within the
// acceptance's tolerances: read at speed v, this vehicle's axles are that one's at scale × v.
struct Alias {
  int vehicle;
  double scale;
};

std::vector<std::vector<Alias>> vehicle_aliases(const TrainCatalogue& catalogue) {
  const std::vector<VehicleType>& vehicles = catalogue.vehicles();
  std::vector<std::vector<Alias>> out(vehicles.size());
  for (size_t a = 0; a < vehicles.size(); ++a) {
    for (size_t b = 0; b < vehicles.size(); ++b) {
      const VehicleType &va = vehicles[a], &vb = vehicles[b];
      const size_t n = va.axles.size();
      const double k = vb.length / va.length;
      if (vb.axles.size() != n || std::fabs(k - 1) <= kSpeedAgreement) continue;
      for (bool reversed : {false, true}) {
        bool alike = true;
        for (size_t j = 0; j < n && alike; ++j) {
          const double xb = reversed ? vb.length - vb.axles[n - 1 - j] : vb.axles[j];
          alike = std::fabs(xb - k * va.axles[j]) <= accept_tolerance(vb.length);
        }
        if (alike) {
          out[a].push_back({static_cast<int>(b), k});
          break;
        }
      }
    }
  }
  return out;
}

// A type that would fit with wider tolerances, and at what speed.
struct Doubt {
  int type;
  double speed;
};

// Whether the reading's span, widened by kClipBurstGap, holds more clipping bursts than its
// axles can have made.
bool too_many_bursts(const std::vector<double>& bursts, const Reading& r) {
  if (bursts.empty() || r.times.empty()) return false;
  const auto from = std::lower_bound(bursts.begin(), bursts.end(), r.times.front() - kClipBurstGap);
  const auto to = std::upper_bound(bursts.begin(), bursts.end(), r.times.back() + kClipBurstGap);
  return static_cast<double>(to - from) > kBurstsPerAxle * static_cast<double>(r.times.size()) + kSpareBursts;
}

struct TypeResult {
  int type = -1;
  Verdict verdict;
  std::vector<double> axle_times;
};

// The best accepted reading of t as each type.
std::vector<TypeResult> read_as_each_type(const TrainCatalogue& catalogue, const std::vector<std::vector<Slot>>& slots,
                                          const Pulses& pulses, double duration, double v_lo, double v_hi,
                                          const Tolerances& tol, std::vector<Doubt>& doubts) {
  std::vector<TypeResult> results;
  const std::vector<double>& t = pulses.t;
  const size_t n = t.size();
  const double anchors[] = {t[1] - t[0], t[n / 2] - t[n / 2 - 1]};
  for (size_t k = 0; k < catalogue.trains().size(); ++k) {
    const TrainType& type = catalogue.trains()[k];
    std::vector<double> speeds;
    for (const Slot& s : slots[k]) {
      for (const auto& [to, d] : s.next) {
        for (double tau : anchors) {
          const double v = d / tau;
          if (!(v >= std::max(kMinSpeed, v_lo) && v <= std::min(kOverSpeed * type.max_speed, v_hi))) continue;
          if (std::none_of(speeds.begin(), speeds.end(), [&](double u) { return std::fabs(u / v - 1) < kSpeedMerge; })) {
            speeds.push_back(v);
          }
        }
      }
    }
    TypeResult best{static_cast<int>(k), {}, {}};
    for (double v : speeds) {
      Verdict verdict = try_speed(type, slots[k], pulses, duration, v, tol);
      const bool served = verdict.mean_speed >= v_lo && verdict.mean_speed <= v_hi;
      verdict.accepted = verdict.accepted && served;
      if (verdict.plausible && served) doubts.push_back({static_cast<int>(k), verdict.mean_speed});
      if (verdict.accepted && (!best.verdict.accepted || verdict.rms < best.verdict.rms)) best.verdict = verdict;
      // A reading well within every tolerance is the one the other hypotheses would converge to.
      if (best.verdict.accepted && best.verdict.worst < kSettledShare) break;
    }
    if (best.verdict.accepted) results.push_back(best);
  }
  std::sort(results.begin(), results.end(),
            [](const TypeResult& a, const TypeResult& b) { return a.verdict.rms < b.verdict.rms; });
  return results;
}

// Another type whose vehicles, at another speed, are the reading's: every vehicle type of the
// reading has an alias at one common scale, all of them vehicles of that other type, which may
// run at the scaled speed. Its id, or empty.
std::string alias_type(const TrainCatalogue& catalogue, const std::vector<std::vector<Alias>>& aliases,
                       const std::vector<Slot>& slots, const TypeResult& best) {
  // The vehicle types read whole (a vehicle cut by the recording's end shows too few axles to
  // tell it from anything).
  std::vector<int> read;
  const std::vector<int>& r = best.verdict.reading.slots;
  for (size_t i = 0; i < r.size();) {
    size_t end = i + 1;
    while (end < r.size() && !slots[r[end]].vehicle_first) ++end;
    const int vehicle = slots[r[i]].vehicle_type;
    const bool whole = end - i == catalogue.vehicles()[vehicle].axles.size();
    if (whole && std::find(read.begin(), read.end(), vehicle) == read.end()) read.push_back(vehicle);
    i = end;
  }
  if (read.empty()) return {};
  for (const Alias& first : aliases[read.front()]) {
    const double k = first.scale;
    for (size_t t = 0; t < catalogue.trains().size(); ++t) {
      const TrainType& other = catalogue.trains()[t];
      if (static_cast<int>(t) == best.type) continue;
      const double v = k * best.verdict.mean_speed;
      if (!(v >= kMinSpeed && v <= kOverSpeed * other.max_speed)) continue;
      const auto in_other = [&](int vehicle) {
        return std::any_of(other.groups.begin(), other.groups.end(), [&](const VehicleGroup& g) {
          return std::find(g.vehicles.begin(), g.vehicles.end(), vehicle) != g.vehicles.end();
        });
      };
      const bool all = std::all_of(read.begin(), read.end(), [&](int vehicle) {
        return std::any_of(aliases[vehicle].begin(), aliases[vehicle].end(), [&](const Alias& a) {
          return std::fabs(a.scale / k - 1) <= kSpeedAgreement && in_other(a.vehicle);
        });
      });
      if (all) return other.id;
    }
  }
  return {};
}

void describe(const TrainCatalogue& catalogue, const std::vector<Slot>& slots, const TypeResult& best,
              TrainRecognition& out) {
  const Verdict& v = best.verdict;
  const Reading& r = v.reading;
  out.train_index = best.type;
  out.train_type = catalogue.trains()[best.type].id;
  out.speed = v.mean_speed;
  out.speed_change = v.speed_change;
  out.starts_in_view = !v.start_open, out.ends_in_view = !v.end_open;
  out.rms_error = v.rms;
  out.confidence = std::clamp(1 - v.rms / v.rms_tolerance, 0.0, 1.0);
  out.displaced_axles = r.unsure_axles, out.spurious_pulses = r.spurious;
  out.axles.clear();
  int vehicle = 0;
  double position = 0;
  for (size_t i = 0; i < r.times.size(); ++i) {
    const Slot& s = slots[r.slots[i]];
    if (i > 0) position += r.gaps[i - 1];
    if (i > 0 && s.vehicle_first) ++vehicle;
    out.axles.push_back({r.times[i], vehicle, s.vehicle_type, s.reversed, s.axle, position, r.unsure[i] != 0});
  }
  out.vehicles = vehicle + 1;
}

// RMS of the bogie centres' positions along the fit about the type's (their mean offset
// removed), m. A strike lies up to the landing spread from its axle, and a bogie's centre
// averages two; a vehicle of another length than the type's (a near miss) shifts every centre
// after it, which the distances between neighbours, each within the spread, do not show.
double centre_residual_rms(const std::vector<Slot>& slots, const Verdict& v) {
  const Reading& r = v.reading;
  std::vector<double> residuals;
  double s = 0, sum = 0;
  int in_bogie = 0;
  for (size_t i = 0; i < r.times.size(); ++i) {
    if (i > 0) s += r.gaps[i - 1];
    sum += v.profile.position(r.times[i]) - s, ++in_bogie;
    const bool bogie_goes_on =
        i + 1 < r.times.size() && r.gaps[i] < kMaxBogieWheelbase && !slots[r.slots[i + 1]].vehicle_first;
    if (bogie_goes_on) continue;
    residuals.push_back(sum / in_bogie);
    sum = 0, in_bogie = 0;
  }
  double mean = 0, squares = 0;
  for (double x : residuals) mean += x;
  mean /= static_cast<double>(residuals.size());
  for (double x : residuals) squares += (x - mean) * (x - mean);
  return std::sqrt(squares / static_cast<double>(residuals.size()));
}

// The readings of a clipped recording from its crossing strikes: each type's best, its bogie
// centres within kImpactCentreRmsShare of the strikes' own scatter (a uniform landing spread
// averaged over a bogie's two axles: spread / √24) about the type's.
std::vector<TypeResult> read_strikes(const TrainCatalogue& catalogue, const std::vector<std::vector<Slot>>& slots,
                                     const std::vector<double>& strikes, double duration, std::vector<Doubt>& doubts) {
  Pulses pulses;
  pulses.t = strikes;
  pulses.weak.assign(strikes.size(), 0);
  std::vector<TypeResult> found = read_as_each_type(catalogue, slots, pulses, duration, kMinSpeed, kInf,
                                                    impact_tolerances(), doubts);
  const double limit = kImpactCentreRmsShare * kImpactLandingSpread / std::sqrt(24.0);
  std::erase_if(found, [&](const TypeResult& r) { return centre_residual_rms(slots[r.type], r.verdict) > limit; });
  for (TypeResult& r : found) r.axle_times = strikes;
  return found;
}

}  // namespace

struct TrainRecogniser::Slots {
  std::vector<std::vector<Slot>> of_type;  // per train type
  std::vector<std::vector<Alias>> aliases;  // per vehicle type
};

TrainRecogniser::TrainRecogniser(const TrainCatalogue& catalogue) : catalogue_(catalogue) {
  auto slots = std::make_unique<Slots>();
  for (const TrainType& type : catalogue.trains()) slots->of_type.push_back(unit_slots(type, catalogue));
  slots->aliases = vehicle_aliases(catalogue);
  slots_ = std::move(slots);
}

TrainRecogniser::~TrainRecogniser() = default;

Status TrainRecogniser::recognise(const DetectionSignal& signal, TrainRecognition& out,
                                  const ClippingMarks& clipping, const std::string& reported_type) const {
  out = TrainRecognition();
  const std::vector<double>& clip_bursts = clipping.bursts;
  const std::vector<double>& strikes = clipping.strikes;
  const bool clipped = !clip_bursts.empty();
  const Tolerances band_tol = band_tolerances(clipped ? kClippedToleranceScale : 1.0);
  const TrainCatalogue& catalogue = catalogue_;
  const std::vector<std::vector<Slot>>& slots = slots_->of_type;
  const double rate = signal.rate;
  const double duration = static_cast<double>(signal.samples.size()) / rate;
  // The speed ladder: each band serves the speeds within kLadderStep^±½ of its own.
  CoarseCopies coarse(signal);
  std::vector<TypeResult> results;
  std::vector<Doubt> doubts;
  size_t most_axles = 0;
  // The fastest band needed is the slowest that still serves the catalogue's top speed.
  const double half = std::sqrt(kLadderStep) * kLadderOverlap;
  double fastest = kMinSpeed;
  for (const TrainType& type : catalogue.trains()) fastest = std::max(fastest, kOverSpeed * type.max_speed);
  double top = kLadderTop;
  while (top / kLadderStep * half >= fastest && top / kLadderStep * std::sqrt(kLadderStep) >= kMinSpeed) top /= kLadderStep;
  for (double v = top; v * std::sqrt(kLadderStep) >= kMinSpeed; v /= kLadderStep) {
    Vec band;
    const DetectionSignal& level = coarse.for_band(v);
    RAILCM_RETURN_IF_ERROR(quasi_static_band(level.samples, level.rate, v, band));
    const Pulses pulses = axle_peaks(band, level.rate, v);
    const std::vector<double>& t = pulses.t;
    most_axles = std::max(most_axles, t.size());
    if (t.size() < static_cast<size_t>(kMinRecognisedAxles) || t.size() > static_cast<size_t>(kMaxReadAxles)) continue;
    std::vector<TypeResult> found = read_as_each_type(catalogue, slots, pulses, duration, v / half, v * half, band_tol, doubts);
    for (TypeResult& r : found) {
      r.axle_times = t;
      auto same = std::find_if(results.begin(), results.end(), [&](const TypeResult& x) { return x.type == r.type; });
      if (same == results.end()) results.push_back(std::move(r));
      else if (r.verdict.rms < same->verdict.rms) *same = std::move(r);
    }
  }
  std::erase_if(results, [&](const TypeResult& r) {
    return axles_merged(coarse, r.axle_times, r.verdict.mean_speed) || too_many_bursts(clip_bursts, r.verdict.reading);
  });
  // A clipped recording's band may show no train at all: its strikes still do. Only the strikes'
  // readings and doubts count then (the band's are the clipping's).
  if (results.empty() && clipped && strikes.size() >= static_cast<size_t>(kMinRecognisedAxles) &&
      strikes.size() <= static_cast<size_t>(kMaxReadAxles)) {
    doubts.clear();
    results = read_strikes(catalogue, slots, strikes, duration, doubts);
    out.from_strikes = !results.empty();
  }
  std::sort(results.begin(), results.end(),
            [](const TypeResult& a, const TypeResult& b) { return a.verdict.rms < b.verdict.rms; });
  if (results.empty()) {
    out.note = most_axles < static_cast<size_t>(kMinRecognisedAxles)
                   ? "not recognised: " + std::to_string(most_axles) + " axles found, at least " +
                         std::to_string(kMinRecognisedAxles) + " needed"
                   : "not recognised: the pattern of the axles matches no train type of the catalogue (or more than " +
                         std::to_string(kMaxReadAxles) + " pulses, more than a train has axles)";
    return Status::Ok();
  }
  out.axle_times = results.front().axle_times;
  // Two readings that both hold: the better one decides only when the other's squared errors
  // exceed its own by kAmbiguityChi2 times the centre distances' variance (a likelihood ratio).
  const auto clearly_better = [](const Verdict& a, const Verdict& b) {
    const double excess = a.centre_gaps * (b.rms * b.rms - a.rms * a.rms);
    return excess > kAmbiguityChi2 * kCentreDistanceSigma * kCentreDistanceSigma;
  };
  // The vehicles in view may be, at another speed, another type's (a cut train of coaches and
  // one of freight wagons of the same proportions): ambiguous whatever the fit says.
  // An ambiguity that only the train's type can settle is settled by the type the source reported
  // (train-describer data), when the axles also read as that type: the signal still gives the
  // speed, that reading's.
  const auto settle = [&] {
    if (reported_type.empty()) return false;
    const auto it = std::find_if(results.begin(), results.end(),
                                 [&](const TypeResult& r) { return catalogue.trains()[r.type].id == reported_type; });
    if (it == results.end()) return false;
    describe(catalogue, slots[it->type], *it, out);
    out.axle_times = it->axle_times;
    out.settled_by_report = true;
    return true;
  };
  if (const std::string other = alias_type(catalogue, slots_->aliases, slots[results[0].type], results[0]); !other.empty()) {
    if (settle()) return Status::Ok();
    out.ambiguous = true;
    out.note = "not recognised: the vehicles in view read as " + quoted_excerpt(catalogue.trains()[results[0].type].id) +
               " at " + fmt_num(results[0].verdict.mean_speed) + " m/s are, scaled, vehicles of " + quoted_excerpt(other) +
               " at another speed";
    return Status::Ok();
  }
  // Another type that fits, even only with kDoubtScale times the tolerances, at another speed is
  // the one ambiguity that would store a wrong speed (a pattern close to another's uniform
  // rescaling, such as a cut train of coaches and one of freight wagons): no likelihood decides.
  const double speed = results[0].verdict.mean_speed;
  const auto doubt = std::find_if(doubts.begin(), doubts.end(), [&](const Doubt& d) {
    return d.type != results[0].type && std::fabs(d.speed / speed - 1) > kSpeedAgreement;
  });
  if (doubt != doubts.end()) {
    if (settle()) return Status::Ok();
    out.ambiguous = true;
    out.note = "not recognised: the axles fit " + quoted_excerpt(catalogue.trains()[results[0].type].id) + " at " +
               fmt_num(speed) + " m/s and nearly " + quoted_excerpt(catalogue.trains()[doubt->type].id) + " at " +
               fmt_num(doubt->speed) + " m/s";
    return Status::Ok();
  }
  if (results.size() > 1 && !clearly_better(results[0].verdict, results[1].verdict)) {
    if (settle()) return Status::Ok();
    out.ambiguous = true;
    out.note = "not recognised: the axles fit both " + quoted_excerpt(catalogue.trains()[results[0].type].id) + " (RMS " +
               fmt_num(results[0].verdict.rms) + " m) and " + quoted_excerpt(catalogue.trains()[results[1].type].id) +
               " (RMS " + fmt_num(results[1].verdict.rms) + " m)";
    return Status::Ok();
  }
  describe(catalogue, slots[results[0].type], results[0], out);
  return Status::Ok();
}

std::optional<BogiePassage> reference_bogie(const TrainRecognition& r, const TrainCatalogue& catalogue,
                                            double duration) {
  if (r.train_index < 0 || !r.speed) return std::nullopt;
  const TrainType& type = catalogue.trains()[r.train_index];
  if (type.reference_vehicle < 0) return std::nullopt;
  const VehicleType& v = catalogue.vehicles()[type.reference_vehicle];
  const int n = static_cast<int>(v.axles.size());
  // The bogie's axles as listed: the first two (or the first alone) for the front one.
  std::vector<int> wanted;
  if (type.reference_bogie == ReferenceBogie::kFront) {
    wanted.push_back(0);
    if (v.axles[1] - v.axles[0] < kMaxBogieWheelbase) wanted.push_back(1);
  } else {
    wanted.push_back(n - 1);
    if (v.axles[n - 1] - v.axles[n - 2] < kMaxBogieWheelbase) wanted.push_back(n - 2);
  }
  // Another vehicle of the formation with the reference vehicle's geometry, either way round?
  bool lookalike = false;
  for (const VehicleGroup& g : type.groups) {
    for (int k : g.vehicles) {
      const VehicleType& w = catalogue.vehicles()[k];
      lookalike = lookalike || (k != type.reference_vehicle && (same_axles(v, w, false, kIndistinguishableAxles) ||
                                                                 same_axles(v, w, true, kIndistinguishableAxles)));
    }
  }
  const bool as_it_runs = unit_is_palindrome(type, catalogue);
  for (size_t i = 0; i < r.axles.size(); ++i) {
    if (r.axles[i].vehicle_type != type.reference_vehicle) continue;
    size_t end = i;  // the vehicle's recorded axles are [i, end]
    while (end + 1 < r.axles.size() && r.axles[end + 1].vehicle == r.axles[i].vehicle) ++end;
    // Whether the wanted bogie leads the vehicle as it runs.
    const bool wanted_leads = (type.reference_bogie == ReferenceBogie::kFront) != (r.axles[i].reversed && !as_it_runs);
    if (lookalike) {
      const bool first_vehicle = r.axles[i].vehicle == 0 && r.starts_in_view;
      const bool last_vehicle = r.axles[i].vehicle == r.axles.back().vehicle && r.ends_in_view;
      if (!((first_vehicle && wanted_leads) || (last_vehicle && !wanted_leads))) {
        i = end;
        continue;
      }
    }
    // The bogie's axles as listed, or, for a unit that reads the same either way, as it runs.
    std::vector<int> axles = wanted;
    if (as_it_runs && r.axles[i].reversed) {
      for (int& a : axles) a = n - 1 - a;
    }
    // The centre's time from the bogie's axles whose pulses are not displaced, each moved by its
    // distance to the centre.
    std::vector<size_t> found;
    for (size_t k = i; k <= end; ++k) {
      if (std::find(axles.begin(), axles.end(), r.axles[k].axle) != axles.end()) found.push_back(k);
    }
    double centre = 0, sum = 0;
    size_t used = 0;
    for (size_t k : found) centre += r.axles[k].position / static_cast<double>(found.size());
    for (size_t k : found) {
      if (!r.axles[k].displaced) sum += r.axles[k].time + (centre - r.axles[k].position) / *r.speed, ++used;
    }
    if (found.size() == axles.size() && used > 0) {
      BogiePassage b;
      b.t_center = sum / static_cast<double>(used);
      const double half = 0.5 * kBogieWindowLength / *r.speed;
      b.t0 = b.t_center - half, b.t1 = b.t_center + half;
      b.strength = 1;
      if (b.t0 >= 0 && b.t1 <= duration) return b;
    }
    i = end;
  }
  return std::nullopt;
}

}  // namespace railcm
