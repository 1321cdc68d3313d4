// SQL conditions on passages (alias p) that the refresh and the alert walk share, so that both
// judge a row the same way.
#pragma once

#include <string>

#include "core/format.hpp"
#include "core/recording_limits.hpp"

namespace railcm::ext {

// `column` is a start time within core/recording_limits.hpp's bounds.
inline std::string start_time_within_limits_sql(const std::string& column) {
  return column + " >= " + fmt_num(kMinStartTime) + " AND " + column + " < " + fmt_num(kMaxStartTime);
}

// True when passage p's recording was dropped (retention). A subquery by rowid, so that a query
// over every passage can still come from a covering index: only the rows it is asked for are read.
inline constexpr const char* kRecordingDropped =
    "(SELECT typeof(q.accel) = 'null' FROM passages AS q WHERE q.passage_id = p.passage_id)";

}  // namespace railcm::ext
