// mbs_calibrate(crossing_id [, options_json]): see ext/mbs_jobs.hpp (work in progress).
#include "ext/functions.hpp"
#include "ext/mbs_jobs.hpp"

namespace railcm::ext {

std::string run_calibration(const Call& call, sqlite3*, const std::string&, std::string_view, long long) {
  call.fail("calibration is not available yet");
}

const std::vector<ScalarFunction>& calibrate_functions() {
  static const std::vector<ScalarFunction> table = {};
  return table;
}

}  // namespace railcm::ext
