#include "core/calib/calibration_problem.hpp"

#include <atomic>
#include <cmath>
#include <thread>

namespace railcm::calib {

Status make_calibration_problem(const sim::SimParams& base, const sim::SimExcitation& excitation,
                                const SearchSpace& space, const std::vector<MeasuredPassage>& passages,
                                CalibrationProblem& problem) {
  RAILCM_RETURN_IF_ERROR(space.validate());
  RAILCM_RETURN_IF_ERROR(base.validate());
  if (passages.empty()) return Status::Error("no measured passage to calibrate against");
  problem = CalibrationProblem();
  problem.base = base;
  problem.excitation = excitation;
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

Status evaluate_track_parameters(const CalibrationProblem& problem, const TrackParameters& t, Evaluation& out) {
  out = Evaluation();
  sim::SimParams params = problem.base;
  apply_track_parameters(t, problem.space, params);
  RAILCM_RETURN_IF_ERROR(params.validate());
  sim::SimResult result;
  RAILCM_RETURN_IF_ERROR(sim::simulate(params, problem.excitation, result));
  Vec accel;
  double t_center = 0;
  RAILCM_RETURN_IF_ERROR(padded_recording(params, result, problem.pad_seconds, accel, t_center));
  Vec u;
  RAILCM_RETURN_IF_ERROR(displacement_signature(accel, params.output_rate, params.speed, t_center, problem.signature, u));
  if (u.size() != problem.measured_mean.size()) return Status::Error("signature lengths differ");
  out.residual = (problem.measured_mean - u) / std::sqrt(static_cast<double>(u.size()));
  out.objective = std::sqrt(out.residual.squaredNorm() + problem.measured_spread);
  return Status::Ok();
}

void evaluate_batch(const CalibrationProblem& problem, const std::vector<TrackParameters>& points, unsigned threads,
                    std::vector<Evaluation>& out) {
  out.assign(points.size(), Evaluation());
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next++; i < points.size(); i = next++) {
      const Status s = evaluate_track_parameters(problem, points[i], out[i]);
      if (!s.ok()) {
        out[i] = Evaluation();
        out[i].error = s.message();
      }
    }
  };
  std::vector<std::thread> pool;
  const unsigned n = std::max(1u, std::min<unsigned>(threads, static_cast<unsigned>(points.size())));
  for (unsigned k = 1; k < n; ++k) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

}  // namespace railcm::calib
