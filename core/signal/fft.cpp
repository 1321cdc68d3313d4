#include "core/signal/fft.hpp"

#include <fftw3.h>

#include <climits>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <algorithm>
#include <mutex>
#include <new>
#include <string>
#include <unordered_map>

#include "core/signal/fftw_wisdom.hpp"
#include "core/signal/memory_events.hpp"
#include "core/signal/scratch.hpp"

namespace railcm {
namespace {

// 64-byte aligned buffers for planning; execution uses 64-byte aligned scratch (scratch.hpp),
// so FFTW's requirement for new-array execution (same alignment as at planning) always holds.
struct AlignedFree {
  void operator()(void* p) const { std::free(p); }
};
using Buffer = std::unique_ptr<void, AlignedFree>;

Buffer aligned_buffer(size_t bytes) {
  const size_t alignment = 64;
  const size_t rounded = (bytes + alignment - 1) / alignment * alignment;
  return Buffer(std::aligned_alloc(alignment, rounded == 0 ? alignment : rounded));
}

// FFTW allocates with an allocator that aborts the process when memory runs out (kernel/alloc.c),
// while planning and, for some plans, while executing (buffers of about n reals). Before either
// for a length that could fail, a block of the size FFTW will ask for, with margin, is taken and
// given back: when it cannot be had, the transform fails with "out of memory" instead.
constexpr int kProbeFromLength = 1 << 16;  // shorter transforms need less than 1.1 MiB
bool room_for_fftw(int n) {
  const size_t bytes = 16 * static_cast<size_t>(n) + (size_t{1} << 20);
  void* block = std::malloc(bytes);
  if (!block) return false;
  static_cast<volatile unsigned char*>(block)[0] = 0;  // used, so that the compiler keeps the pair
  std::free(block);
  return true;
}
bool room_to_execute(int n) { return n < kProbeFromLength || room_for_fftw(n); }

struct Plans {
  fftw_plan forward = nullptr;   // r2c, out of place
  fftw_plan backward = nullptr;  // c2r, out of place (destroys its input, a scratch copy)
  ~Plans() {
    if (forward) fftw_destroy_plan(forward);
    if (backward) fftw_destroy_plan(backward);
  }
};

class PlanCache {
 public:
  // The plans timed once for the lengths railcm uses (scripts/make-fftw-wisdom). FFTW_ESTIMATE
  // takes a plan from wisdom where it has one; a wisdom FFTW cannot use (another FFTW version)
  // is refused whole, and every plan is then estimated.
  // FFTW's planner and the wisdom take a few MiB on first use, through the aborting allocator:
  // without room for a generous 16 MiB the cache is not made (std::bad_alloc; made on a later
  // call that has the room).
  PlanCache() {
    if (!room_for_fftw(1 << 20)) throw std::bad_alloc();  // 16 MiB + 1 MiB
    wisdom_loaded_ = fftw_import_wisdom_from_string(kFftwWisdom) != 0;
  }
  bool wisdom_loaded() const { return wisdom_loaded_; }
  // Returns the plans for length n, creating them on first use. The pointer stays valid for
  // the life of the cache (plans are never evicted).
  const Plans* get(int n) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = plans_.find(n);
    if (it != plans_.end()) return it->second.get();
    if (!room_for_fftw(n)) return nullptr;
    auto plans = std::make_unique<Plans>();
    Buffer real = aligned_buffer(sizeof(double) * n);
    Buffer complex = aligned_buffer(sizeof(fftw_complex) * (n / 2 + 1));
    if (!real || !complex) return nullptr;
    // FFTW_ESTIMATE does not touch the arrays while planning.
    plans->forward = fftw_plan_dft_r2c_1d(n, static_cast<double*>(real.get()),
                                          static_cast<fftw_complex*>(complex.get()), FFTW_ESTIMATE);
    plans->backward = fftw_plan_dft_c2r_1d(n, static_cast<fftw_complex*>(complex.get()),
                                           static_cast<double*>(real.get()), FFTW_ESTIMATE);
    if (!plans->forward || !plans->backward) return nullptr;
    const Plans* result = plans.get();
    plans_.emplace(n, std::move(plans));
    return result;
  }

 private:
  bool wisdom_loaded_ = false;
  std::mutex mutex_;
  std::unordered_map<int, std::unique_ptr<Plans>> plans_;
};

// The process's plan cache, or null when memory for FFTW's planner cannot be had.
PlanCache* plan_cache() {
  try {
    static PlanCache cache;
    return &cache;
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}

// The plans for length n, or null when memory cannot be had.
const Plans* plans_for(int n) {
  PlanCache* cache = plan_cache();
  return cache ? cache->get(n) : nullptr;
}

}  // namespace

bool fft_wisdom_loaded() {
  const PlanCache* cache = plan_cache();
  return cache && cache->wisdom_loaded();
}

int fft_plan_length(int n) {
  if (n <= 8) return std::max(n, 1);
  int64_t octave = 8;
  while (octave * 2 <= n) octave *= 2;
  for (const int64_t numerator : {8, 9, 10, 12, 14, 16}) {
    const int64_t length = octave / 8 * numerator;
    if (length >= n) return length > INT_MAX ? -1 : static_cast<int>(length);
  }
  return -1;  // unreachable: 16/8 of the octave exceeds n
}

int fft_fast_length(int n) {
  if (n <= 1) return 1;
  const int64_t target = n;
  int64_t best = INT64_MAX;
  for (int64_t p7 = 1; p7 < best; p7 *= 7) {
    for (int64_t p75 = p7; p75 < best; p75 *= 5) {
      for (int64_t p753 = p75; p753 < best; p753 *= 3) {
        int64_t m = p753;
        while (m < target) m *= 2;
        if (m < best) best = m;
      }
    }
  }
  return best > INT_MAX ? -1 : static_cast<int>(best);
}

Status rfft(const double* x, int n, std::complex<double>* spectrum) {
  if (n < 1) return Status::Error("rfft: the signal is empty");
  const Plans* plans = plans_for(n);
  const int bins = n / 2 + 1;
  ScratchLease in(ScratchSlot::FftReal, sizeof(double) * n);
  ScratchLease out(ScratchSlot::FftComplex, sizeof(fftw_complex) * bins);
  if (!plans || !in.data() || !out.data() || !room_to_execute(n)) {
    return out_of_memory_status("rfft: out of memory for n = " + std::to_string(n));
  }
  std::memcpy(in.data(), x, sizeof(double) * n);
  fftw_execute_dft_r2c(plans->forward, in.as<double>(), out.as<fftw_complex>());
  // fftw_complex is double[2], laid out like std::complex<double>.
  std::memcpy(static_cast<void*>(spectrum), out.data(), sizeof(fftw_complex) * bins);
  return Status::Ok();
}

Status irfft(const std::complex<double>* spectrum, int n, double* x) {
  if (n < 1) return Status::Error("irfft: n = " + std::to_string(n) + " must be at least 1");
  const Plans* plans = plans_for(n);
  const int bins = n / 2 + 1;
  ScratchLease in(ScratchSlot::FftComplex, sizeof(fftw_complex) * bins);
  ScratchLease out(ScratchSlot::FftReal, sizeof(double) * n);
  if (!plans || !in.data() || !out.data() || !room_to_execute(n)) {
    return out_of_memory_status("irfft: out of memory for n = " + std::to_string(n));
  }
  std::memcpy(in.data(), static_cast<const void*>(spectrum), sizeof(fftw_complex) * bins);
  fftw_execute_dft_c2r(plans->backward, in.as<fftw_complex>(), out.as<double>());
  const double scale = 1.0 / n;
  const double* result = out.as<double>();
  for (int i = 0; i < n; ++i) x[i] = result[i] * scale;
  return Status::Ok();
}

namespace {

// FFTW's new-array execute needs the alignment the plan was made with (64-byte buffers).
bool planned_alignment(const void* p) {
  return fftw_alignment_of(static_cast<double*>(const_cast<void*>(p))) == 0;
}

}  // namespace

Status rfft_direct(const double* x, int n, std::complex<double>* spectrum) {
  if (n < 1) return Status::Error("rfft: the signal is empty");
  if (!planned_alignment(x) || !planned_alignment(spectrum)) return rfft(x, n, spectrum);
  const Plans* plans = plans_for(n);
  if (!plans || !room_to_execute(n)) return out_of_memory_status("rfft: out of memory for n = " + std::to_string(n));
  // An out-of-place r2c transform preserves its input (FFTW's default for r2c).
  fftw_execute_dft_r2c(plans->forward, const_cast<double*>(x), reinterpret_cast<fftw_complex*>(spectrum));
  return Status::Ok();
}

Status irfft_unscaled_direct(std::complex<double>* spectrum, int n, double* x) {
  if (n < 1) return Status::Error("irfft: n = " + std::to_string(n) + " must be at least 1");
  if (!planned_alignment(x) || !planned_alignment(spectrum)) {
    RAILCM_RETURN_IF_ERROR(irfft(spectrum, n, x));
    for (int i = 0; i < n; ++i) x[i] *= n;
    return Status::Ok();
  }
  const Plans* plans = plans_for(n);
  if (!plans || !room_to_execute(n)) return out_of_memory_status("irfft: out of memory for n = " + std::to_string(n));
  fftw_execute_dft_c2r(plans->backward, reinterpret_cast<fftw_complex*>(spectrum), x);
  return Status::Ok();
}

Status rfft(ConstVecRef x, ComplexVec& spectrum) {
  if (x.size() < 1) return Status::Error("rfft: the signal is empty");
  if (x.size() > INT_MAX) {
    return Status::Error("rfft: signal of " + std::to_string(x.size()) + " samples is too long");
  }
  const int n = static_cast<int>(x.size());
  spectrum.resize(n / 2 + 1);
  return rfft(x.data(), n, spectrum.data());  // a Ref<const Vec> is contiguous
}

Status irfft(const ComplexVec& spectrum, int n, Vec& x) {
  if (n < 1) return Status::Error("irfft: n = " + std::to_string(n) + " must be at least 1");
  const int bins = n / 2 + 1;
  if (spectrum.size() != bins) {
    return Status::Error("irfft: a spectrum of " + std::to_string(spectrum.size()) +
                         " bins does not fit n = " + std::to_string(n) + " (needs " +
                         std::to_string(bins) + ")");
  }
  x.resize(n);
  return irfft(spectrum.data(), n, x.data());
}

}  // namespace railcm
