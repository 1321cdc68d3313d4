// A count, per thread, of the allocations that failed and were answered with a Status instead
// of an exception (an FFT that could not have its memory, core/signal/fft.cpp). A caller that
// turns some failed steps into flags (the per-passage chain: "no axles", "no reconstruction")
// compares the count before and after, so that a lack of memory is never stored as a property
// of the data.
#pragma once

#include <string>

#include "core/status.hpp"

namespace railcm {

void note_out_of_memory();
// note_out_of_memory(), then Status::OutOfMemory(message).
Status out_of_memory_status(std::string message);
unsigned long long out_of_memory_events();  // on the calling thread

}  // namespace railcm
