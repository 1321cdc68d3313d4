#include "core/signal/scratch.hpp"

#include <array>
#include <cstdlib>

namespace railcm {
namespace {

constexpr size_t kAlignment = 64;

void* aligned_allocate(size_t bytes) {
  const size_t rounded = (bytes + kAlignment - 1) / kAlignment * kAlignment;
  return std::aligned_alloc(kAlignment, rounded == 0 ? kAlignment : rounded);
}

struct Slot {
  void* data = nullptr;
  size_t capacity = 0;
  bool leased = false;
  ~Slot() { std::free(data); }
};

thread_local std::array<Slot, static_cast<size_t>(ScratchSlot::Count)> slots;

}  // namespace

ScratchLease::ScratchLease(ScratchSlot slot, size_t bytes) {
  Slot& s = slots[static_cast<size_t>(slot)];
  if (bytes > kScratchRetainBytes || s.leased) {  // too large to keep, or the slot is busy
    data_ = aligned_allocate(bytes);
    owned_ = true;
    return;
  }
  slot_ = &s;
  s.leased = true;
  if (s.capacity < bytes) {
    std::free(s.data);
    s.data = aligned_allocate(bytes);
    s.capacity = s.data ? bytes : 0;
  }
  data_ = s.data;
}

ScratchLease::~ScratchLease() {
  if (owned_) std::free(data_);
  if (slot_) static_cast<Slot*>(slot_)->leased = false;
}

}  // namespace railcm
