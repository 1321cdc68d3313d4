// HDF5 files through libhdf5, opened from memory (the core driver with a file image): only
// this process, never the SQLite extension, parses them, because libhdf5 may crash or loop on a
// damaged file.
#pragma once

#include <string>

#include "core/status.hpp"
#include "readers/channel_samples.hpp"

namespace railcm::readers {

// The request's channel of a 1-D dataset (samples) or 2-D dataset (samples x channels) of 8-,
// 16- or 32-bit integers or IEEE floats, with the rate from a numeric attribute of the dataset
// or a group above it. Links to other files, external or virtual storage and filters other
// than deflate, shuffle and fletcher32 are refused, so no other file and no plugin is opened.
Status read_hdf5(const std::string& data, const ReadRequest& request, ChannelSamples& out);

}  // namespace railcm::readers
