// WAV files (RIFF WAVE, WAVE_FORMAT_EXTENSIBLE, RF64) through libsndfile, read from memory.
#pragma once

#include <string>

#include "core/status.hpp"
#include "readers/channel_samples.hpp"

namespace railcm::readers {

// The request's channel of the WAV file whose bytes are `data`: PCM 16, 24 or 32-bit integers
// as their integer values (counts), or 32/64-bit floats as stored; the rate from the header.
// A data chunk that runs past the file's end or holds a partial frame is refused.
Status read_wav(const std::string& data, const ReadRequest& request, ChannelSamples& out);

}  // namespace railcm::readers
