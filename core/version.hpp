// The library version and the version of the per-passage method.
// kMethodVersion rises whenever a change alters any stored per-passage metric,
// so that a refresh recomputes passages computed by an older method.
#pragma once

namespace railcm {

inline constexpr const char* kVersion = RAILCM_VERSION;
inline constexpr int kMethodVersion = 6;  // 6: clipped recordings read from their crossing strikes, the reported type settles an ambiguity; 5: train recognition against the catalogue; 4: the detection copy at 333 Hz; 3: the two-rate integration and its f_hp search copy

}  // namespace railcm
