// The bounds a stored passage must keep, so that no recording, time or rate read from a
// database or a file can make the pipeline allocate without bound, walk centuries of days or
// stall: ingest, the schema (migration 9), the refresh and every function that takes a
// recording check against the same numbers (docs/database.md, "Limits").
#pragma once

#include <string>

namespace railcm {

// Samples in one recording: 2^22, 35 min at 2 kHz, 16 MiB as float32. A train passage over a
// crossing lasts seconds; the bound leaves room for long freight trains at low speed.
inline constexpr long long kMaxRecordingSamples = 1LL << 22;
// t_start, Unix seconds: from 1990-01-01T00:00:00Z (before any such logger) to
// 2100-01-01T00:00:00Z. A time in milliseconds or microseconds since 1970 falls outside.
inline constexpr double kMinStartTime = 631152000.0;
inline constexpr double kMaxStartTime = 4102444800.0;
// Sampling rate of a stored recording, Hz: what sleeper accelerometer loggers use, with margin.
inline constexpr double kMinSampleRate = 100.0;
inline constexpr double kMaxSampleRate = 100000.0;

inline bool start_time_within_limits(double t) { return t >= kMinStartTime && t < kMaxStartTime; }

// "holds N samples, above the maximum recording length of 4194304": the one wording of the limit.
inline std::string over_recording_limit(long long samples) {
  return "holds " + std::to_string(samples) + " samples, above the maximum recording length of " +
         std::to_string(kMaxRecordingSamples);
}

}  // namespace railcm
