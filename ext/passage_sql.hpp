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

// The speed train type `type` is compared near at crossing `crossing` (SQL expressions): a
// crossing_reference_speeds row, else for 'X2' the line speed and for another type
// min(line speed, train_types.reference_speed); NULL where neither is known (no comparable
// passages). sql/views.sql's v_reference_speeds says the same.
inline std::string reference_speed_sql(const std::string& crossing, const std::string& type) {
  return "coalesce((SELECT o.speed FROM crossing_reference_speeds AS o WHERE o.crossing_id = " + crossing +
         " AND o.train_type = " + type + "), (SELECT CASE WHEN " + type + " = 'X2' THEN rc.line_speed "
         "ELSE min(rc.line_speed, (SELECT t.reference_speed FROM train_types AS t WHERE t.train_type_id = " + type +
         ")) END FROM crossings AS rc WHERE rc.crossing_id = " + crossing + "))";
}

}  // namespace railcm::ext
