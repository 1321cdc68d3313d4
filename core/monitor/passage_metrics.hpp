// The per-passage chain: speed, saturation, train recognition, cabin-car bogie window,
// reconstructed displacement and velocity, peaks, and the three indicators C_{λ1-λ2,γ}.
// One function so that the SQL refresh, the benchmarks and the simulator's "measured" view
// all compute a passage the same way.
#pragma once

#include <optional>
#include <string>

#include "core/eigen_types.hpp"
#include "core/monitor/indicator.hpp"
#include "core/monitor/train_recognition.hpp"
#include "core/status.hpp"

namespace railcm {

// Quality flags, a bit each (stored as an integer in passage_metrics.flags).
enum PassageFlag : int {
  kFlagTooShort = 1,        // shorter than kMinPassageSeconds or than the filters need
  kFlagNoAxles = 2,         // no axle pulses / no speed
  kFlagNoCabinCar = 4,      // the recording holds no reference bogie of its type (X2: cabin car)
  kFlagSpeedOutOfRange = 8, // outside [kMinTrainSpeed, kMaxTrainSpeed]
  kFlagNoisy = 16,          // at-rest acceleration RMS above kNoisyRestRms
  kFlagSaturated = 32,      // clipped at the sensor's range
  kFlagNoReconstruction = 64, // displacement reconstruction failed (no at-rest interval)
  kFlagFailed = 128,         // the passage could not be computed at all (the row's error says why)
  kFlagUnknownTrain = 256,   // the axles match no train type of the catalogue, or two alike: no speed
  kFlagTypeDisagrees = 512,  // the recognised type differs from the one the source reported
  kFlagTypeFromReport = 1024 // the axles fit the reported type and another equally: the report settled it
};

inline constexpr double kMinPassageSeconds = 1.0;
inline constexpr double kMinTrainSpeed = 5.0;     // m/s
inline constexpr double kMaxTrainSpeed = 110.0;   // m/s
inline constexpr double kNoisyRestRms = 0.5;      // m/s², acceleration RMS on unloaded track
inline constexpr double kPeakLowpass = 250.0;     // Hz (the paper, section 4)

struct PassageInput {
  double fs = 2000;               // Hz
  double range_g = 0;             // sensor range in g; 0 = unknown (no saturation check)
  double axle_spacing = 2.9;      // m
  double lambda_long = kIndicatorLambdaLong;
  double lambda_short = kIndicatorLambdaShort;
  std::optional<double> known_speed;                  // m/s, e.g. from a simulated passage
  std::optional<std::pair<double, double>> known_window;  // s, the bogie window [t0, t1)
  // The recogniser of the catalogue's train types (train_recognition.hpp). Without one, only the
  // X2 is known (train_layout.hpp) and any other train's speed is its wheelbase's.
  const TrainRecogniser* recogniser = nullptr;
  std::string reported_train_type;  // as the source reported it; empty: not reported
};

struct PassageMetrics {
  int flags = 0;
  std::string train_type = "unknown";  // a catalogue id or "unknown" ("X2" or "other" without one)
  int vehicles = 0;                    // recognised vehicles with an axle in the recording
  double recognition_confidence = 0;   // 0..1 (train_recognition.hpp)
  std::string note;                    // the first reason a value is missing
  std::optional<double> speed;         // m/s
  bool saturated = false;
  std::optional<double> window_t0, window_t1, window_center;  // s, cabin-car bogie
  std::optional<double> peak_u, peak_v, peak_a;   // m, m/s, m/s² (250 Hz low-passed, max |.|)
  std::optional<double> c_u, c_v, c_a;            // m, m/s, m/s²
  std::optional<double> f_highpass;               // Hz, chosen by the reconstruction
  bool used_known_speed = false, used_known_window = false;
};

// The failure of a passage whose chain could not have its memory.
inline std::string out_of_memory_computing(Eigen::Index samples) {
  return "out of memory computing " + std::to_string(samples) + " samples";
}

// Never fails on a bad recording: what cannot be had stays empty and a flag says why.
// Fails only on bad parameters (fs, range_g, λ) — a caller's error, not the data's.
Status compute_passage_metrics(ConstVecRef accel, const PassageInput& input, PassageMetrics& metrics);

}  // namespace railcm
