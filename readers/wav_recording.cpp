#include "readers/wav_recording.hpp"

#include <sndfile.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

namespace railcm::readers {
namespace {

// libsndfile reads the file's bytes from memory: it never opens a path itself.
struct Memory {
  const std::string* data;
  sf_count_t pos;
};

sf_count_t mem_length(void* user) {
  return static_cast<sf_count_t>(static_cast<Memory*>(user)->data->size());
}

sf_count_t mem_seek(sf_count_t offset, int whence, void* user) {
  auto* m = static_cast<Memory*>(user);
  const sf_count_t size = static_cast<sf_count_t>(m->data->size());
  sf_count_t base = whence == SEEK_CUR ? m->pos : whence == SEEK_END ? size : 0;
  // Clamped: a damaged header may ask for any offset.
  if (offset > size - base) offset = size - base;
  if (offset < -base) offset = -base;
  m->pos = base + offset;
  return m->pos;
}

sf_count_t mem_read(void* ptr, sf_count_t count, void* user) {
  auto* m = static_cast<Memory*>(user);
  const sf_count_t left = static_cast<sf_count_t>(m->data->size()) - m->pos;
  const sf_count_t n = std::max<sf_count_t>(0, std::min(count, left));
  if (n > 0) std::memcpy(ptr, m->data->data() + m->pos, static_cast<size_t>(n));
  m->pos += n;
  return n;
}

sf_count_t mem_write(const void*, sf_count_t, void*) { return 0; }
sf_count_t mem_tell(void* user) { return static_cast<Memory*>(user)->pos; }

uint32_t le32(const std::string& d, size_t at) {
  uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(d[at + static_cast<size_t>(k)]);
  return v;
}

// The data chunk's declared size, from the RIFF chunk list (libsndfile quietly shortens a
// chunk that runs past the end of the file; a truncated recording must be refused instead).
// RF64 states its size elsewhere (ds64): kUnknown.
constexpr uint64_t kUnknown = UINT64_MAX;

Status data_chunk_size(const std::string& d, uint64_t& size) {
  if (d.size() < 12 || (d.compare(0, 4, "RIFF") != 0 && d.compare(0, 4, "RF64") != 0) ||
      d.compare(8, 4, "WAVE") != 0) {
    return Status::Error("is not a WAV file (it does not start with RIFF....WAVE)");
  }
  const bool rf64 = d.compare(0, 4, "RF64") == 0;
  size_t at = 12;
  while (at + 8 <= d.size()) {
    const uint32_t chunk = le32(d, at + 4);
    if (d.compare(at, 4, "data") == 0) {
      if (rf64 && chunk == 0xFFFFFFFFu) {
        size = kUnknown;
        return Status::Ok();
      }
      if (chunk > d.size() - at - 8) {
        return Status::Error("is truncated: its data chunk declares " + std::to_string(chunk) + " bytes, " +
                             std::to_string(d.size() - at - 8) + " follow it");
      }
      size = chunk;
      return Status::Ok();
    }
    at += 8 + static_cast<size_t>(chunk) + (chunk & 1u);  // chunks are padded to even sizes
  }
  return Status::Error("has no data chunk (truncated?)");
}

struct Subtype {
  int code;
  const char* name;
  int bytes;
  int shift;  // sf_readf_int gives integers left-justified in 32 bits
};
constexpr Subtype kSubtypes[] = {{SF_FORMAT_PCM_16, "int16", 2, 16},
                                 {SF_FORMAT_PCM_24, "int24", 3, 8},
                                 {SF_FORMAT_PCM_32, "int32", 4, 0},
                                 {SF_FORMAT_FLOAT, "float32", 4, -1},
                                 {SF_FORMAT_DOUBLE, "float64", 8, -1}};

class SoundFile {
 public:
  explicit SoundFile(SNDFILE* f) : f_(f) {}
  ~SoundFile() {
    if (f_) sf_close(f_);
  }
  SoundFile(const SoundFile&) = delete;
  SoundFile& operator=(const SoundFile&) = delete;
  SNDFILE* get() const { return f_; }

 private:
  SNDFILE* f_;
};

}  // namespace

Status read_wav(const std::string& data, const ReadRequest& request, ChannelSamples& out) {
  uint64_t declared = 0;
  RAILCM_RETURN_IF_ERROR(data_chunk_size(data, declared));
  Memory memory{&data, 0};
  SF_VIRTUAL_IO io{mem_length, mem_seek, mem_read, mem_write, mem_tell};
  SF_INFO info{};
  SoundFile file(sf_open_virtual(&io, SFM_READ, &info, &memory));
  if (!file.get()) return Status::Error("is not a readable WAV file: " + std::string(sf_strerror(nullptr)));
  const int major = info.format & SF_FORMAT_TYPEMASK;
  if (major != SF_FORMAT_WAV && major != SF_FORMAT_WAVEX && major != SF_FORMAT_RF64) {
    return Status::Error("is not a WAV file (libsndfile reads it as another format)");
  }
  const Subtype* subtype = nullptr;
  for (const Subtype& s : kSubtypes) {
    if ((info.format & SF_FORMAT_SUBMASK) == s.code) subtype = &s;
  }
  if (!subtype) {
    return Status::Error(
        "holds samples of a kind other than PCM 16, 24 or 32-bit integers or 32/64-bit floats");
  }
  if (info.channels < 1 || info.channels > kMaxChannels) {
    return Status::Error("has " + std::to_string(info.channels) + " channels, not from 1 to " +
                         std::to_string(kMaxChannels));
  }
  const long long channels = info.channels;
  if (request.channel > channels) {
    return Status::Error("has " + std::to_string(channels) + " channel" + (channels > 1 ? "s" : "") +
                         ": channel " + std::to_string(request.channel) + " is not among them");
  }
  const long long frame_bytes = channels * subtype->bytes;
  if (declared != kUnknown && declared % static_cast<uint64_t>(frame_bytes) != 0) {
    return Status::Error("has a data chunk of " + std::to_string(declared) +
                         " bytes, not a whole number of " + std::to_string(frame_bytes) +
                         "-byte frames (truncated?)");
  }
  if (info.frames < 1) return Status::Error("holds no samples");
  if (info.frames > kMaxRecordingSamples) return Status::TooLarge(over_recording_limit(info.frames));
  const long long frames = info.frames;
  if (declared != kUnknown &&
      static_cast<uint64_t>(frames) != declared / static_cast<uint64_t>(frame_bytes)) {
    return Status::Error("holds " + std::to_string(frames) + " frames where its data chunk declares " +
                         std::to_string(declared / static_cast<uint64_t>(frame_bytes)));
  }
  // Stored values, not normalised to [-1, 1].
  sf_command(file.get(), SFC_SET_NORM_DOUBLE, nullptr, SF_FALSE);
  out.values.clear();
  out.values.reserve(static_cast<size_t>(frames));
  constexpr long long kBlock = 4096;
  const size_t c = static_cast<size_t>(request.channel - 1);
  std::vector<int> ints;
  std::vector<double> doubles;
  long long done = 0;
  while (done < frames) {
    const long long want = std::min(kBlock, frames - done);
    sf_count_t got;
    if (subtype->shift >= 0) {
      ints.resize(static_cast<size_t>(want * channels));
      got = sf_readf_int(file.get(), ints.data(), want);
      for (sf_count_t i = 0; i < got; ++i) {
        // Arithmetic shift of a left-justified value: the stored integer, exactly.
        out.values.push_back(static_cast<double>(
            ints[static_cast<size_t>(i) * static_cast<size_t>(channels) + c] >> subtype->shift));
      }
    } else {
      doubles.resize(static_cast<size_t>(want * channels));
      got = sf_readf_double(file.get(), doubles.data(), want);
      for (sf_count_t i = 0; i < got; ++i) {
        out.values.push_back(doubles[static_cast<size_t>(i) * static_cast<size_t>(channels) + c]);
      }
    }
    if (got <= 0) {
      return Status::Error("ends after " + std::to_string(done) + " of its " + std::to_string(frames) +
                           " frames: " + sf_strerror(file.get()));
    }
    done += got;
  }
  out.type = subtype->name;
  out.channels = channels;
  out.has_fs = true;
  out.fs = info.samplerate;
  out.fs_from = "header";
  return Status::Ok();
}

}  // namespace railcm::readers
