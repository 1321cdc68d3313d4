#include "core/calib/calibration_problem.hpp"

#include <algorithm>
#include <cmath>

#include "core/calib/numerics_threads.hpp"
#include "core/calib/parallel_for_each.hpp"

namespace railcm::calib {

Status speed_quantiles(const std::vector<double>& speeds, int count, std::vector<double>& out) {
  out.clear();
  if (speeds.empty()) return Status::Error("no passage speed to take quantiles of");
  if (count < 1) return Status::Error("speed count = " + std::to_string(count) + " must be >= 1");
  std::vector<double> sorted = speeds;
  std::sort(sorted.begin(), sorted.end());
  const double n = static_cast<double>(sorted.size());
  for (int k = 0; k < count; ++k) {
    // Quantile q of the sample with order statistic i at (i + 1/2) / n.
    const double q = (k + 0.5) / count;
    const double position = std::clamp(q * n - 0.5, 0.0, n - 1);
    const auto i = static_cast<size_t>(std::floor(position));
    const double w = position - static_cast<double>(i);
    out.push_back(i + 1 < sorted.size() ? (1 - w) * sorted[i] + w * sorted[i + 1] : sorted[i]);
  }
  return Status::Ok();
}

Status make_calibration_problem(const sim::SimParams& base, const std::vector<SimulationCase>& cases,
                                const SearchSpace& space, const std::vector<MeasuredPassage>& passages,
                                CalibrationProblem& problem) {
  RAILCM_RETURN_IF_ERROR(space.validate());
  RAILCM_RETURN_IF_ERROR(base.validate());
  if (passages.empty()) return Status::Error("no measured passage to calibrate against");
  if (cases.empty()) return Status::Error("no simulation case to calibrate with");
  for (const SimulationCase& c : cases) {
    if (!(c.speed > 0)) return Status::Error("case '" + c.label + "': speed must be > 0");
  }
  const SignatureOptions signature = problem.signature;  // the caller's choice is kept
  const double pad_seconds = problem.pad_seconds;
  problem = CalibrationProblem();
  problem.signature = signature;
  problem.pad_seconds = pad_seconds;
  problem.base = base;
  problem.cases = cases;
  problem.space = space;
  for (size_t k = 0; k < passages.size(); ++k) {
    const MeasuredPassage& p = passages[k];
    Vec u;
    const Status s = displacement_signature(p.accel, p.fs, p.speed, p.t_center, problem.signature, u);
    if (!s.ok()) return Status::Error("measured passage " + std::to_string(k + 1) + ": " + s.message());
    problem.measured.push_back(u);
  }
  problem.measured_mean = Vec::Zero(problem.measured.front().size());
  for (const Vec& u : problem.measured) problem.measured_mean += u;
  problem.measured_mean /= static_cast<double>(problem.measured.size());
  double spread = 0;
  for (const Vec& u : problem.measured) spread += (u - problem.measured_mean).squaredNorm();
  problem.measured_spread =
      spread / static_cast<double>(problem.measured.size() * static_cast<size_t>(problem.measured_mean.size()));
  return Status::Ok();
}

Status simulated_signature(const CalibrationProblem& problem, const TrackParameters& t, size_t case_index, Vec& u,
                           const StopToken* stop) {
  if (case_index >= problem.cases.size()) return Status::Error("no simulation case " + std::to_string(case_index));
  const SimulationCase& c = problem.cases[case_index];
  sim::SimParams params = problem.base;
  params.speed = c.speed;
  params.dip_position = c.dip_position;
  apply_track_parameters(t, problem.space, params);
  RAILCM_RETURN_IF_ERROR(params.validate());
  sim::SimResult result;
  RAILCM_RETURN_IF_ERROR(sim::simulate(params, c.excitation, result, stop));
  Vec accel;
  double t_center = 0;
  RAILCM_RETURN_IF_ERROR(padded_recording(params, result, problem.pad_seconds, accel, t_center));
  return displacement_signature(accel, params.output_rate, params.speed, t_center, problem.signature, u);
}

Status combine_signatures(const CalibrationProblem& problem, const std::vector<Vec>& simulated, Evaluation& out) {
  out = Evaluation();
  if (simulated.empty()) return Status::Error("no simulated signature");
  Vec mean = Vec::Zero(problem.measured_mean.size());
  for (const Vec& u : simulated) {
    if (u.size() != mean.size()) return Status::Error("signature lengths differ");
    mean += u;
  }
  mean /= static_cast<double>(simulated.size());
  out.residual = (problem.measured_mean - mean) / std::sqrt(static_cast<double>(mean.size()));
  out.objective = std::sqrt(out.residual.squaredNorm() + problem.measured_spread);
  return Status::Ok();
}

Status evaluate_track_parameters(const CalibrationProblem& problem, const TrackParameters& t, Evaluation& out) {
  std::vector<Vec> simulated(problem.cases.size());
  for (size_t c = 0; c < problem.cases.size(); ++c) {
    const Status s = simulated_signature(problem, t, c, simulated[c]);
    if (!s.ok()) {
      out = Evaluation();
      return Status::Error("case '" + problem.cases[c].label + "': " + s.message());
    }
  }
  RAILCM_RETURN_IF_ERROR(combine_signatures(problem, simulated, out));
  out.simulations = static_cast<int>(problem.cases.size());
  return Status::Ok();
}

bool evaluate_batch(const CalibrationProblem& problem, const std::vector<TrackParameters>& points, unsigned threads,
                    std::vector<Evaluation>& out, const std::function<bool()>& stop) {
  const size_t n_cases = problem.cases.size();
  const size_t items = points.size() * n_cases;
  std::vector<Vec> signatures(items);
  std::vector<std::string> errors(items);
  // The calling thread polls stop() (every 50 ms at most) while the pool simulates; once it
  // is true the token ends the running simulations within a time step.
  StopToken token;
  auto work = [&](size_t i) {
    const size_t point = i / n_cases, c = i % n_cases;
    const Status s =
        status_catching([&] { return simulated_signature(problem, points[point], c, signatures[i], &token); });
    if (!s.ok()) errors[i] = "case '" + problem.cases[c].label + "': " + s.message();
  };
  const bool complete = parallel_for_each(items, threads, work, [](size_t) {}, [&] {
    if (!stop || !stop()) return false;
    token.request_stop();
    return true;
  });
  if (!complete) {
    out.clear();
    return false;
  }
  out.assign(points.size(), Evaluation());
  for (size_t p = 0; p < points.size(); ++p) {
    out[p].simulations = static_cast<int>(n_cases);
    std::string error;
    for (size_t c = 0; c < n_cases && error.empty(); ++c) error = errors[p * n_cases + c];
    if (!error.empty()) {
      out[p].error = error;
      continue;
    }
    const std::vector<Vec> mine(signatures.begin() + static_cast<long>(p * n_cases),
                                signatures.begin() + static_cast<long>((p + 1) * n_cases));
    const Status s = combine_signatures(problem, mine, out[p]);
    if (!s.ok()) out[p] = Evaluation(), out[p].error = s.message();
    out[p].simulations = static_cast<int>(n_cases);
  }
  return true;
}

}  // namespace railcm::calib
