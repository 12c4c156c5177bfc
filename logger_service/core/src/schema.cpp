// SPDX-License-Identifier: MIT
#include "schema.hpp"

#include <algorithm>
#include <cctype>
#include <set>

#include "lpz/log/store.hpp"

namespace lpz::log::schema {
namespace {

// Every fixed table; the per-source wide tables are created by add_source.
constexpr const char* kFixedTables = R"sql(
CREATE TABLE IF NOT EXISTS runs(
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL,
  config_yaml TEXT, config_path TEXT, seed TEXT, vendor TEXT, version TEXT,
  git_revision TEXT, host TEXT,
  started_at TEXT, ended_at TEXT, summary_json TEXT);
CREATE TABLE IF NOT EXISTS sources(
  id INTEGER PRIMARY KEY,
  run_id INTEGER NOT NULL REFERENCES runs(id),
  kind TEXT NOT NULL, name TEXT NOT NULL,
  table_name TEXT NOT NULL UNIQUE,
  channel_count INTEGER NOT NULL,
  step_interval INTEGER NOT NULL,
  robot TEXT NOT NULL DEFAULT '',
  received INTEGER NOT NULL DEFAULT 0, gaps INTEGER NOT NULL DEFAULT 0,
  duplicates INTEGER NOT NULL DEFAULT 0, restarts INTEGER NOT NULL DEFAULT 0,
  malformed INTEGER NOT NULL DEFAULT 0,
  first_step INTEGER, last_step INTEGER);
CREATE TABLE IF NOT EXISTS channels(
  source_id INTEGER NOT NULL REFERENCES sources(id),
  position INTEGER NOT NULL,
  name TEXT NOT NULL,
  table_name TEXT NOT NULL,
  column_name TEXT NOT NULL,
  PRIMARY KEY(source_id, position));
CREATE TABLE IF NOT EXISTS gaps(
  source_id INTEGER NOT NULL REFERENCES sources(id),
  after_step INTEGER NOT NULL, next_step INTEGER NOT NULL,
  missing INTEGER NOT NULL, sim_time REAL);
CREATE TABLE IF NOT EXISTS events(
  id INTEGER PRIMARY KEY,
  run_id INTEGER NOT NULL REFERENCES runs(id),
  source TEXT NOT NULL, step INTEGER NOT NULL, sim_time REAL NOT NULL,
  kind TEXT NOT NULL, text TEXT NOT NULL,
  incarnation INTEGER);
CREATE TABLE IF NOT EXISTS incarnations(
  source_id INTEGER NOT NULL REFERENCES sources(id),
  first_rowid INTEGER NOT NULL, incarnation INTEGER NOT NULL,
  PRIMARY KEY(source_id, first_rowid));
CREATE TABLE IF NOT EXISTS parameter_changes(
  id INTEGER PRIMARY KEY,
  run_id INTEGER NOT NULL REFERENCES runs(id),
  owner TEXT NOT NULL, step INTEGER NOT NULL, sim_time REAL NOT NULL,
  name TEXT NOT NULL, old_value REAL, new_value REAL, changed_by TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS parameters(
  run_id INTEGER NOT NULL REFERENCES runs(id),
  owner TEXT NOT NULL, step INTEGER NOT NULL,
  name TEXT NOT NULL, value REAL, min_value REAL, max_value REAL, help TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS scene(
  run_id INTEGER NOT NULL REFERENCES runs(id),
  kind TEXT NOT NULL, sim TEXT NOT NULL, name TEXT NOT NULL, json TEXT NOT NULL,
  PRIMARY KEY(run_id, kind, sim, name));
)sql";

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

}  // namespace

void create(sql::Database& db) {
  auto version_query = db.prepare("PRAGMA user_version");
  version_query.step();
  const auto version = version_query.column_int(0);
  if (version > kSchemaVersion) {
    throw std::runtime_error(db.path() + ": written by a newer lpzdds (schema version " +
                             std::to_string(version) + ", this build knows " +
                             std::to_string(kSchemaVersion) + ")");
  }
  db.exec(kFixedTables);
  // Databases written before events had an incarnation get the column (NULL: none).
  if (!column_exists(db, "events", "incarnation")) db.exec("ALTER TABLE events ADD COLUMN incarnation INTEGER");
  db.exec("PRAGMA user_version = " + std::to_string(kSchemaVersion));
}

bool column_exists(sql::Database& db, const std::string& table, const std::string& column) {
  auto query = db.prepare("SELECT 1 FROM pragma_table_info(?) WHERE name = ?");
  query.bind(1, table).bind(2, column);
  return query.step();
}

bool table_exists(sql::Database& db, const std::string& name) {
  auto query = db.prepare("SELECT 1 FROM sqlite_master WHERE lower(name) = lower(?)");
  query.bind(1, name);
  return query.step();
}

std::string unique_table_name(sql::Database& db, const std::string& kind, const std::string& name,
                              long long run, std::size_t parts) {
  const auto is_free = [&](const std::string& base) {
    for (std::size_t part = 1; part <= parts; ++part) {
      if (table_exists(db, part_table_name(base, part))) return false;
    }
    return true;
  };
  const std::string base = kind + "_" + name;
  if (is_free(base)) return base;
  const std::string with_run = base + "_r" + std::to_string(run);
  if (is_free(with_run)) return with_run;
  for (int k = 2;; ++k) {
    const std::string candidate = with_run + "_" + std::to_string(k);
    if (is_free(candidate)) return candidate;
  }
}

std::vector<std::string> column_names(const std::vector<std::string>& channels) {
  std::set<std::string> taken = {"step", "sim_time", "rowid", "oid", "_rowid_"};
  std::vector<std::string> columns;
  columns.reserve(channels.size());
  for (std::size_t i = 0; i < channels.size(); ++i) {
    const std::string wanted = channels[i].empty() ? "c" + std::to_string(i) : channels[i];
    std::string column = wanted;
    for (int k = 2; taken.count(lower(column)) != 0; ++k) column = wanted + "~" + std::to_string(k);
    taken.insert(lower(column));
    columns.push_back(column);
  }
  return columns;
}

std::string part_table_name(const std::string& base, std::size_t part) {
  return part <= 1 ? base : base + "_part" + std::to_string(part);
}

}  // namespace lpz::log::schema
