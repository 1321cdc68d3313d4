#include "core/monitor/train_recognition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "core/format.hpp"
#include "core/monitor/peak_position.hpp"

namespace railcm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// The dynamic programme's gate and scale for a neighbour distance d, m: loose, since the speed
// it reads the axles at may be a few per cent off before the fit.
double search_gate(double d) { return 0.3 + 0.04 * d; }
double search_scale(double d) { return 0.05 + 0.01 * d; }
double accept_tolerance(double d) { return kGapToleranceFixed + kGapToleranceShare * d; }
double single_axle_tolerance(double d) { return kSingleAxleToleranceFixed + kGapToleranceShare * d; }
// Speeds tried are merged within this share of each other.
constexpr double kSpeedMerge = 0.005;
constexpr double kMinSpeed = 5.0;  // m/s
// A hypothesis may exceed the type's top speed by this share (a train running late).
constexpr double kOverSpeed = 1.15;
constexpr double kMaxSpeedChange = 0.03;
constexpr double kMergeCheckFactor = 2.25;
constexpr double kMinPairSeparation = 0.035;  // s
constexpr double kMinAxleTravel = 1.2;         // m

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
  return slots;
}

// Speed along the passage: v(t) = c1 + 2 c2 (t - tm), positions c0 + c1 (t - tm) + c2 (t - tm)².
struct Profile {
  double tm = 0, c0 = 0, c1 = 0, c2 = 0;
  double position(double t) const { return c0 + (t - tm) * (c1 + c2 * (t - tm)); }
};

struct Reading {
  std::vector<int> slots;     // per axle
  std::vector<double> gaps;   // per neighbour pair: the type's distance, m
  double cost = kInf;
};

// The best reading of the axle times as consecutive slots, distances read along `profile`.
bool best_reading(const std::vector<Slot>& slots, const std::vector<double>& t, const Profile& profile,
                  bool start_open, bool end_open, Reading& out) {
  const size_t n = t.size(), S = slots.size();
  std::vector<double> cost(S), next_cost(S);
  std::vector<int> back(n * S, -1);
  for (size_t s = 0; s < S; ++s) cost[s] = (start_open || slots[s].unit_first) ? 0.0 : kInf;
  for (size_t i = 0; i + 1 < n; ++i) {
    std::fill(next_cost.begin(), next_cost.end(), kInf);
    const double observed = profile.position(t[i + 1]) - profile.position(t[i]);
    bool alive = false;
    for (size_t s = 0; s < S; ++s) {
      if (cost[s] == kInf) continue;
      for (const auto& [to, d] : slots[s].next) {
        const double err = observed - d;
        if (std::fabs(err) > search_gate(d)) continue;
        const double z = err / search_scale(d);
        const double c = cost[s] + z * z;
        if (c < next_cost[to]) next_cost[to] = c, back[(i + 1) * S + to] = static_cast<int>(s), alive = true;
      }
    }
    if (!alive) return false;
    cost.swap(next_cost);
  }
  int best = -1;
  for (size_t s = 0; s < S; ++s) {
    if ((end_open || slots[s].unit_last) && cost[s] < kInf && (best < 0 || cost[s] < cost[best])) best = static_cast<int>(s);
  }
  if (best < 0) return false;
  out.cost = cost[best];
  out.slots.assign(n, -1);
  out.slots[n - 1] = best;
  for (size_t i = n - 1; i > 0; --i) out.slots[i - 1] = back[i * S + out.slots[i]];
  out.gaps.clear();
  for (size_t i = 0; i + 1 < n; ++i) {
    for (const auto& [to, d] : slots[out.slots[i]].next) {
      if (to == out.slots[i + 1]) {
        out.gaps.push_back(d);
        break;
      }
    }
  }
  return out.gaps.size() + 1 == n;
}

// Least-squares quadratic of the reading's train positions against time.
bool fit_profile(const std::vector<double>& t, const std::vector<double>& gaps, Profile& p) {
  const size_t n = t.size();
  if (n < 4) return false;
  double tm = 0;
  for (double x : t) tm += x;
  tm /= static_cast<double>(n);
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double s = 0;
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) s += gaps[i - 1];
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
// rms: of the centre distances' errors, m; rms_tolerance: of their tolerances.
bool distances_within(const std::vector<Slot>& slots, const std::vector<double>& t, const Reading& r,
                      const Profile& fitted, double scale, double& rms, double& rms_tolerance, int& centre_gaps) {
  bool within = true;
  std::vector<double> train_centres, fitted_centres;
  std::vector<bool> single;  // a centre that is an axle alone
  double s = 0, train_sum = 0, fitted_sum = 0;
  int in_bogie = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    if (i > 0) s += r.gaps[i - 1];
    train_sum += s, fitted_sum += fitted.position(t[i]), ++in_bogie;
    const bool bogie_goes_on = i + 1 < t.size() && r.gaps[i] < kMaxBogieWheelbase && !slots[r.slots[i + 1]].vehicle_first;
    if (bogie_goes_on) {
      const double err = fitted.position(t[i + 1]) - fitted.position(t[i]) - r.gaps[i];
      within = within && std::fabs(err) <= scale * (kWheelbaseToleranceFixed + kWheelbaseToleranceShare * r.gaps[i]);
      continue;
    }
    train_centres.push_back(train_sum / in_bogie), fitted_centres.push_back(fitted_sum / in_bogie);
    single.push_back(in_bogie == 1);
    train_sum = fitted_sum = 0, in_bogie = 0;
  }
  double sum = 0, tolerance = 0;
  for (size_t k = 1; k < train_centres.size(); ++k) {
    const double d = train_centres[k] - train_centres[k - 1];
    const double err = fitted_centres[k] - fitted_centres[k - 1] - d;
    const double limit = scale * (single[k] && single[k - 1] ? single_axle_tolerance(d) : accept_tolerance(d));
    sum += err * err;
    tolerance += limit * limit;
    within = within && std::fabs(err) <= limit;
  }
  const double m = static_cast<double>(std::max<size_t>(1, train_centres.size() - 1));
  rms = std::sqrt(sum / m), rms_tolerance = std::sqrt(tolerance / m);
  centre_gaps = static_cast<int>(train_centres.size()) - 1;
  return within && train_centres.size() >= 2;
}

// Reads the axles as `type` from the hypothesis speed v0, refits, and judges the reading.
Verdict try_speed(const TrainType& type, const std::vector<Slot>& slots, const std::vector<double>& t, double duration,
                  double v0, double scale) {
  Verdict best;
  Profile profile{t.front(), 0.0, v0, 0.0};
  for (int pass = 0; pass < 3; ++pass) {
    const double v_start = profile.c1 - 2 * profile.c2 * (profile.tm - t.front());
    const double v_end = profile.c1 + 2 * profile.c2 * (t.back() - profile.tm);
    if (!(v_start > kMinSpeed && v_end > kMinSpeed)) break;
    const bool start_open = t.front() * v_start < kMinEndClearance;
    const bool end_open = (duration - t.back()) * v_end < kMinEndClearance;
    Reading r;
    if (!best_reading(slots, t, profile, start_open, end_open, r)) break;
    Profile fitted;
    if (!fit_profile(t, r.gaps, fitted)) break;
    Verdict v;
    v.reading = r, v.profile = fitted, v.start_open = start_open, v.end_open = end_open;
    v.within = distances_within(slots, t, r, fitted, scale, v.rms, v.rms_tolerance, v.centre_gaps);
    const double span = t.back() - t.front();
    v.mean_speed = (fitted.position(t.back()) - fitted.position(t.front())) / span;
    const double dv = 2 * fitted.c2 * span;
    v.speed_change = dv / v.mean_speed;
    v.accepted = v.within && v.mean_speed >= kMinSpeed && v.mean_speed <= kOverSpeed * type.max_speed &&
                 std::fabs(v.speed_change) <= kMaxSpeedChange &&
                 group_counts_hold(type, slots, r, start_open, end_open);
    if (v.accepted || !best.accepted) best = v;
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
std::vector<double> axle_peaks(const Vec& band, double rate, double v) {
  std::vector<Eigen::Index> at;
  double top = 0;
  for (Eigen::Index i = 1; i + 1 < band.size(); ++i) {
    if (band[i] > 0 && band[i] > band[i - 1] && band[i] >= band[i + 1]) at.push_back(i), top = std::max(top, band[i]);
  }
  std::vector<double> strong;
  for (Eigen::Index i : at) {
    if (band[i] >= 0.1 * top) strong.push_back(band[i]);
  }
  std::vector<double> times;
  if (strong.empty()) return times;
  std::nth_element(strong.begin(), strong.begin() + strong.size() * 3 / 4, strong.end());
  const double threshold = kAxleShare * strong[strong.size() * 3 / 4];
  const double merge = kMinAxleTravel / v;
  bool merged_last = false;
  for (Eigen::Index i : at) {
    if (band[i] < threshold) continue;
    const double t = (static_cast<double>(i) + peak_offset(band, i)) / rate;
    if (!times.empty() && !merged_last && t - times.back() < merge) {
      times.back() = 0.5 * (times.back() + t);
      merged_last = true;
    } else {
      times.push_back(t);
      merged_last = false;
    }
  }
  return times;
}

// Whether axles read at speed v are bogies whose two axles a band made for too low a speed has
// merged into one pulse (a train faster than v read through the wrong band, its bogies taken for
// single axles). In the band made for kMergeCheckFactor × v, such an axle shows as no peak of its
// own but as two around it, further apart than an impact's ringing splits one pulse
// (kMinPairSeparation) and within a bogie's wheelbase at v. Merged when most axles show so.
bool axles_merged(const DetectionSignal& signal, const std::vector<double>& t, double v) {
  Vec band;
  if (!quasi_static_band(signal.samples, signal.rate, kMergeCheckFactor * v, band).ok()) return false;
  const std::vector<double> fine = axle_peaks(band, signal.rate, kMergeCheckFactor * v);
  size_t pairs = 0;
  for (double x : t) {
    const auto after = std::lower_bound(fine.begin(), fine.end(), x);
    if (after == fine.begin() || after == fine.end()) continue;
    const double a = *(after - 1), b = *after, gap = b - a;
    if (gap > kMinPairSeparation && gap * v < kMaxBogieWheelbase && std::fabs(x - 0.5 * (a + b)) < 0.25 * gap) ++pairs;
  }
  return 2 * pairs > t.size();
}

struct TypeResult {
  int type = -1;
  Verdict verdict;
  std::vector<double> axle_times;
};

// The best accepted reading of t as each type.
std::vector<TypeResult> read_as_each_type(const TrainCatalogue& catalogue, const std::vector<std::vector<Slot>>& slots,
                                          const std::vector<double>& t, double duration, double v_lo, double v_hi,
                                          double scale) {
  std::vector<TypeResult> results;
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
      Verdict verdict = try_speed(type, slots[k], t, duration, v, scale);
      verdict.accepted = verdict.accepted && verdict.mean_speed >= v_lo && verdict.mean_speed <= v_hi;
      if (verdict.accepted && (!best.verdict.accepted || verdict.rms < best.verdict.rms)) best.verdict = verdict;
    }
    if (best.verdict.accepted) results.push_back(best);
  }
  std::sort(results.begin(), results.end(),
            [](const TypeResult& a, const TypeResult& b) { return a.verdict.rms < b.verdict.rms; });
  return results;
}

void describe(const TrainCatalogue& catalogue, const std::vector<Slot>& slots, const std::vector<double>& t,
              const TypeResult& best, TrainRecognition& out) {
  const Verdict& v = best.verdict;
  out.train_index = best.type;
  out.train_type = catalogue.trains()[best.type].id;
  out.speed = v.mean_speed;
  out.speed_change = v.speed_change;
  out.starts_in_view = !v.start_open, out.ends_in_view = !v.end_open;
  out.rms_error = v.rms;
  out.confidence = std::clamp(1 - v.rms / v.rms_tolerance, 0.0, 1.0);
  out.axles.clear();
  int vehicle = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    const Slot& s = slots[v.reading.slots[i]];
    if (i > 0 && s.vehicle_first) ++vehicle;
    out.axles.push_back({t[i], vehicle, s.vehicle_type, s.reversed, s.axle, v.profile.position(t[i]) - v.profile.position(t[0])});
  }
  out.vehicles = vehicle + 1;
}

}  // namespace

struct TrainRecogniser::Slots {
  std::vector<std::vector<Slot>> of_type;  // per train type
};

TrainRecogniser::TrainRecogniser(const TrainCatalogue& catalogue) : catalogue_(catalogue) {
  auto slots = std::make_unique<Slots>();
  for (const TrainType& type : catalogue.trains()) slots->of_type.push_back(unit_slots(type, catalogue));
  slots_ = std::move(slots);
}

TrainRecogniser::~TrainRecogniser() = default;

Status recognise_train(const DetectionSignal& signal, const TrainCatalogue& catalogue, TrainRecognition& out) {
  return TrainRecogniser(catalogue).recognise(signal, out);
}

Status TrainRecogniser::recognise(const DetectionSignal& signal, TrainRecognition& out, bool clipped) const {
  out = TrainRecognition();
  const double scale = clipped ? kClippedToleranceScale : 1.0;
  const TrainCatalogue& catalogue = catalogue_;
  const std::vector<std::vector<Slot>>& slots = slots_->of_type;
  const double rate = signal.rate;
  const double duration = static_cast<double>(signal.samples.size()) / rate;
  // The speed ladder: each band serves the speeds within kLadderStep^±½ of its own.
  std::vector<TypeResult> results;
  size_t most_axles = 0;
  for (double v = kLadderTop; v * std::sqrt(kLadderStep) >= kMinSpeed; v /= kLadderStep) {
    Vec band;
    RAILCM_RETURN_IF_ERROR(quasi_static_band(signal.samples, rate, v, band));
    const std::vector<double> t = axle_peaks(band, rate, v);
    most_axles = std::max(most_axles, t.size());
    if (t.size() < static_cast<size_t>(kMinRecognisedAxles) || t.size() > static_cast<size_t>(kMaxReadAxles)) continue;
    const double half = std::sqrt(kLadderStep) * kLadderOverlap;
    std::vector<TypeResult> found = read_as_each_type(catalogue, slots, t, duration, v / half, v * half, scale);
    for (TypeResult& r : found) {
      r.axle_times = t;
      auto same = std::find_if(results.begin(), results.end(), [&](const TypeResult& x) { return x.type == r.type; });
      if (same == results.end()) results.push_back(std::move(r));
      else if (r.verdict.rms < same->verdict.rms) *same = std::move(r);
    }
  }
  std::erase_if(results, [&](const TypeResult& r) { return axles_merged(signal, r.axle_times, r.verdict.mean_speed); });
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
  // Found again in the quasi-static band at the type's own speed.
  {
    Vec refined_band;
    const double v = results.front().verdict.mean_speed;
    if (quasi_static_band(signal.samples, rate, v, refined_band).ok()) {
      const std::vector<double> t = axle_peaks(refined_band, rate, v);
      if (t.size() >= static_cast<size_t>(kMinRecognisedAxles) && t.size() <= static_cast<size_t>(kMaxReadAxles)) {
        std::vector<TypeResult> again = read_as_each_type(catalogue, slots, t, duration, v / 1.1, v * 1.1, scale);
        for (TypeResult& r : again) {
          if (r.type == results.front().type && r.verdict.rms <= results.front().verdict.rms * 1.5) {
            r.axle_times = t;
            results.front() = std::move(r);
          }
        }
      }
    }
  }
  out.axle_times = results.front().axle_times;
  // Two readings that both hold: the better one decides only when the other's squared errors
  // exceed its own by kAmbiguityChi2 times the centre distances' variance (a likelihood ratio).
  const auto clearly_better = [](const Verdict& a, const Verdict& b) {
    const double excess = a.centre_gaps * (b.rms * b.rms - a.rms * a.rms);
    return excess > kAmbiguityChi2 * kCentreDistanceSigma * kCentreDistanceSigma;
  };
  if (results.size() > 1 && !clearly_better(results[0].verdict, results[1].verdict)) {
    out.ambiguous = true;
    out.note = "not recognised: the axles fit both " + quoted_excerpt(catalogue.trains()[results[0].type].id) + " (RMS " +
               fmt_num(results[0].verdict.rms) + " m) and " + quoted_excerpt(catalogue.trains()[results[1].type].id) +
               " (RMS " + fmt_num(results[1].verdict.rms) + " m)";
    return Status::Ok();
  }
  describe(catalogue, slots[results[0].type], out.axle_times, results[0], out);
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
      lookalike = lookalike || (k != type.reference_vehicle && (same_axles(v, w, false) || same_axles(v, w, true)));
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
    double sum = 0;
    size_t found = 0;
    for (size_t k = i; k <= end; ++k) {
      if (std::find(axles.begin(), axles.end(), r.axles[k].axle) != axles.end()) sum += r.axles[k].time, ++found;
    }
    if (found == axles.size()) {
      BogiePassage b;
      b.t_center = sum / static_cast<double>(found);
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
