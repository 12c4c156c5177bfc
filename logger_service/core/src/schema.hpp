// SPDX-License-Identifier: MIT
// The database layout (documented in docs/logging.md) and the rules that
// turn source and channel names into table and column names.
#pragma once

#include <string>
#include <vector>

#include "sqlite.hpp"

namespace lpz::log::schema {

// Creates the fixed tables if missing and stamps PRAGMA user_version.
// Throws if the file carries a newer schema than this build knows.
void create(sql::Database& db);

// True if a table or view of that name exists (SQLite compares names
// case-insensitively, so do we).
bool table_exists(sql::Database& db, const std::string& name);
// True if `table` has a column named `column`.
bool column_exists(sql::Database& db, const std::string& table, const std::string& column);

// "<kind>_<name>", or with "_r<run>" and then "_2", "_3", ... appended until
// neither it nor any of its `parts` continuation tables exists.
std::string unique_table_name(sql::Database& db, const std::string& kind, const std::string& name,
                              long long run, std::size_t parts);

// Column names for channels: the channel name itself, unless it is empty or
// collides (case-insensitively) with step, sim_time, rowid or an earlier
// column; then "~2", "~3", ... is appended. Empty names become "c<i>".
std::vector<std::string> column_names(const std::vector<std::string>& channels);

// Name of the k-th table (k >= 1) holding a source's channels.
std::string part_table_name(const std::string& base, std::size_t part);

}  // namespace lpz::log::schema
