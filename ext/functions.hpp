// The registration tables of every SQL function group; railcm_ext.cpp registers them all.
#pragma once

#include <vector>

#include "ext/sql_function.hpp"
#include "ext/table_function.hpp"

namespace railcm::ext {

const std::vector<ScalarFunction>& ts_scalar_functions();
const std::vector<TableFunction>& ts_table_functions();
const std::vector<ScalarFunction>& cm_scalar_functions();
const std::vector<TableFunction>& cm_table_functions();
const std::vector<AggregateFunction>& stats_aggregate_functions();
const std::vector<ScalarFunction>& migrate_functions();
const std::vector<ScalarFunction>& refresh_functions();
const std::vector<ScalarFunction>& retention_functions();
const std::vector<ScalarFunction>& compress_functions();
const std::vector<ScalarFunction>& archive_functions();
const std::vector<ScalarFunction>& alert_functions();
const std::vector<ScalarFunction>& mbs_scalar_functions();
const std::vector<TableFunction>& mbs_table_functions();
const std::vector<TableFunction>& mbs_db_table_functions();  // they read the database
const std::vector<ScalarFunction>& geo_scalar_functions();
const std::vector<TableFunction>& geo_table_functions();
const std::vector<ScalarFunction>& reference_functions();
const std::vector<ScalarFunction>& figure16_functions();
const std::vector<ScalarFunction>& request_functions();
const std::vector<ScalarFunction>& calibrate_functions();

}  // namespace railcm::ext
