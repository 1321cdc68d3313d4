// What railcm-read takes from a logger's file: one channel's stored values, exact (every 8- to
// 32-bit integer and every float32 or float64 is a double), and the rate the file states.
#pragma once

#include <string>
#include <vector>

#include "core/recording_limits.hpp"

namespace railcm::readers {

// Channels in one dataset or WAV file at most: loggers write a handful; with
// kMaxRecordingSamples frames this bounds what a compressed HDF5 dataset may expand to.
inline constexpr long long kMaxChannels = 64;
// Bytes of one file at most: 2^22 frames of 8 channels of 8-byte values, plus 1 MiB of headers.
inline constexpr size_t kMaxFileBytes = (size_t{1} << 28) + (size_t{1} << 20);

struct ChannelSamples {
  std::vector<double> values;  // the channel's stored values, in file order
  std::string type;            // the stored type: int16, int24, float32, ...
  long long channels = 1;      // channels in the dataset or file
  bool has_fs = false;         // whether the file states its sampling rate
  double fs = 0;               // Hz, when has_fs
  std::string fs_from;         // where: "header", or the attribute's object and name
};

struct ReadRequest {
  std::string dataset;         // HDF5: the dataset's path; empty: the only one at the root
  long long channel = 1;       // from 1
  std::string rate_attribute;  // HDF5: the rate's attribute name; empty: the usual names
};

}  // namespace railcm::readers
