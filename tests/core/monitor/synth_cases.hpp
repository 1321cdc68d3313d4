// Shared helpers for monitor tests: synthesized passages with known truth.
#pragma once

#include <gtest/gtest.h>

#include <cmath>

#include "fixtures/synth/passage_synth.hpp"

namespace railcm::test {

inline constexpr double kKmh = 1.0 / 3.6;

inline synth::Passage make_passage(const synth::PassageSpec& spec) {
  synth::Passage passage;
  const Status status = synth::synthesize(spec, passage);
  EXPECT_TRUE(status.ok()) << status.message();
  return passage;
}

using synth::recorded;

}  // namespace railcm::test
