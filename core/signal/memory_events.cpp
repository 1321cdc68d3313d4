#include "core/signal/memory_events.hpp"

#include <utility>

namespace railcm {
namespace {
thread_local unsigned long long events = 0;
}  // namespace

void note_out_of_memory() { ++events; }
unsigned long long out_of_memory_events() { return events; }

Status out_of_memory_status(std::string message) {
  note_out_of_memory();
  return Status::OutOfMemory(std::move(message));
}

}  // namespace railcm
