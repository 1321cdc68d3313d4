// bench_train_recognition: the train recogniser on mixed traffic (fixtures/synth/
// recognition_trial.hpp): every catalogue type --per-type times, and a third as many near misses
// and novel trains each, synthesized with seed --seed. Prints the confusion matrix, the share
// recognised right, the share of foreign trains read 'unknown', the worst speed error and the
// recogniser's CPU time per passage. --reported gives every passage the type a train describer
// would report (fixtures/synth/recognition_trial.hpp). Asserts nothing.
//   bench_train_recognition [--per-type N] [--seed S] [--reported]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "ext/train_catalogue_store.hpp"
#include "fixtures/synth/recognition_trial.hpp"

int main(int argc, char** argv) {
  int per_type = 300;
  unsigned long long seed = 1;
  bool reported = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--per-type") && i + 1 < argc) per_type = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) seed = std::strtoull(argv[++i], nullptr, 10);
    else if (!std::strcmp(argv[i], "--reported")) reported = true;
    else {
      std::fprintf(stderr, "usage: bench_train_recognition [--per-type N] [--seed S] [--reported]\n");
      return 2;
    }
  }
  const auto catalogue = railcm::ext::shipped_train_catalogue();
  railcm::synth::RecognitionTrial trial;
  const railcm::Status s = railcm::synth::run_recognition_trial(*catalogue, per_type, seed, trial, reported);
  if (!s.ok()) {
    std::fprintf(stderr, "bench_train_recognition: %s\n", s.message().c_str());
    return 1;
  }
  if (reported) std::printf("with the types a train describer reports\n");
  std::printf("%s", railcm::synth::confusion_table(*catalogue, trial).c_str());
  for (const std::string& miss : trial.misses) std::printf("  %s\n", miss.c_str());
  const int passages = trial.catalogue_passages + trial.foreign_passages;
  const auto share = [](const char* what, int right, int of) {
    std::printf("%s%d / %d = %.2f %%\n", what, right, of, of > 0 ? 100.0 * right / of : 0.0);
  };
  share("catalogue trains recognised right: ", trial.catalogue_right, trial.catalogue_passages);
  share("  unclipped recordings (target >= 99 %): ", trial.catalogue_right - trial.clipped_catalogue_right,
        trial.catalogue_passages - trial.clipped_catalogue_passages);
  share("    of those, degradation <= 0.5:         ", trial.healthy_catalogue_right, trial.healthy_catalogue_passages);
  share("  clipped recordings:                    ", trial.clipped_catalogue_right, trial.clipped_catalogue_passages);
  share("foreign trains read 'unknown':     ", trial.foreign_unknown, trial.foreign_passages);
  share("  unclipped recordings (target >= 99 %): ", trial.foreign_unknown - trial.clipped_foreign_unknown,
        trial.foreign_passages - trial.clipped_foreign_passages);
  share("  clipped recordings (target >= 99 %):   ", trial.clipped_foreign_unknown, trial.clipped_foreign_passages);
  std::printf("worst speed error of a recognised passage: %.3f %% (target <= 1 %%); %d passages beyond 1 %%\n",
              100 * trial.worst_speed_error, trial.speeds_off);
  std::printf("recogniser CPU time: %.3f ms per passage over %d passages\n", 1e3 * trial.seconds_recognising / passages,
              passages);
  return 0;
}
