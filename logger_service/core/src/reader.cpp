// SPDX-License-Identifier: MIT
#include "lpz/log/reader.hpp"

#include <limits>
#include <map>
#include <stdexcept>

#include "lpz/scene_json.hpp"
#include "schema.hpp"
#include "sqlite.hpp"

namespace lpz::log {

class Reader::Impl {
 public:
  explicit Impl(sql::Database database) : db(std::move(database)) {}
  sql::Database db;
};

namespace {

uint64_t as_u64(const sql::Statement& s, int column) {
  return static_cast<uint64_t>(s.column_int(column));
}

bool is_primary(int code, int wanted) { return (code & 0xff) == wanted; }

}  // namespace

Reader Reader::open(const std::string& path) {
  try {
    sql::Database db(path, sql::Database::Mode::read_only);
    sqlite3_busy_timeout(db.handle(), 5000);
    if (!schema::table_exists(db, "runs") || !schema::table_exists(db, "sources")) {
      throw std::runtime_error(path + ": not a logger database (no runs/sources tables)");
    }
    return Reader(std::make_unique<Impl>(std::move(db)));
  } catch (const sql::Error& e) {
    if (is_primary(e.code(), SQLITE_NOTADB) || is_primary(e.code(), SQLITE_CORRUPT)) {
      throw std::runtime_error(path + ": not a SQLite database or corrupt; detail: " + e.what());
    }
    if (is_primary(e.code(), SQLITE_CANTOPEN)) {
      throw std::runtime_error(path + ": cannot open (missing file or no permission); detail: " +
                               e.what());
    }
    throw std::runtime_error(e.what());
  }
}

Reader::Reader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Reader::Reader(Reader&&) noexcept = default;
Reader& Reader::operator=(Reader&&) noexcept = default;
Reader::~Reader() = default;

const std::string& Reader::path() const { return impl_->db.path(); }

std::vector<RunInfo> Reader::runs() const {
  auto q = impl_->db.prepare(
      "SELECT id, name, config_yaml, config_path, seed, vendor, version, git_revision, host, "
      "started_at, ended_at, summary_json FROM runs ORDER BY id");
  std::vector<RunInfo> runs;
  while (q.step()) {
    RunInfo r;
    r.id = q.column_int(0);
    r.meta = {q.column_text(1), q.column_text(2), q.column_text(3), q.column_text(4),
              q.column_text(5), q.column_text(6), q.column_text(7), q.column_text(8),
              q.column_text(9)};
    r.ended_at = q.column_text(10);
    r.summary_json = q.column_text(11);
    runs.push_back(std::move(r));
  }
  return runs;
}

RunInfo Reader::run(int64_t id) const {
  std::string known;
  for (auto& r : runs()) {
    if (r.id == id) return r;
    known += (known.empty() ? "" : ", ") + std::to_string(r.id);
  }
  throw std::runtime_error(path() + ": no run " + std::to_string(id) +
                           (known.empty() ? " (the database holds no runs)" : " (runs: " + known + ")"));
}

std::vector<SourceInfo> Reader::sources(int64_t run) const {
  auto q = impl_->db.prepare(
      "SELECT id, run_id, kind, name, table_name, robot, step_interval, received, gaps, "
      "duplicates, restarts, malformed, first_step, last_step FROM sources WHERE run_id = ? "
      "ORDER BY id");
  q.bind(1, run);
  std::vector<SourceInfo> sources;
  while (q.step()) {
    SourceInfo s;
    s.id = q.column_int(0);
    s.run = q.column_int(1);
    s.kind = q.column_text(2);
    s.name = q.column_text(3);
    s.table = q.column_text(4);
    s.robot = q.column_text(5);
    s.step_interval = static_cast<uint32_t>(q.column_int(6));
    s.recorded.received = as_u64(q, 7);
    s.recorded.gaps = as_u64(q, 8);
    s.recorded.duplicates = as_u64(q, 9);
    s.recorded.restarts = as_u64(q, 10);
    s.recorded.malformed = as_u64(q, 11);
    s.recorded.first_step = as_u64(q, 12);
    s.recorded.last_step = as_u64(q, 13);
    sources.push_back(std::move(s));
  }
  auto c = impl_->db.prepare(
      "SELECT name, table_name, column_name FROM channels WHERE source_id = ? ORDER BY position");
  for (auto& s : sources) {
    c.bind(1, s.id);
    while (c.step()) s.channels.push_back({c.column_text(0), c.column_text(1), c.column_text(2)});
    c.reset();
  }
  return sources;
}

std::vector<EventRow> Reader::events(int64_t run) const {
  const bool with_incarnation = schema::column_exists(impl_->db, "events", "incarnation");
  auto q = impl_->db.prepare(std::string("SELECT source, step, sim_time, kind, text, ") +
                             (with_incarnation ? "incarnation" : "NULL") + " FROM events WHERE run_id = ? ORDER BY id");
  q.bind(1, run);
  std::vector<EventRow> rows;
  while (q.step()) {
    rows.push_back({q.column_text(0), as_u64(q, 1), q.column_double(2), q.column_text(3),
                    q.column_text(4), as_u64(q, 5)});
  }
  return rows;
}

std::vector<ParameterChangeRow> Reader::parameter_changes(int64_t run) const {
  auto q = impl_->db.prepare(
      "SELECT owner, step, sim_time, name, old_value, new_value, changed_by "
      "FROM parameter_changes WHERE run_id = ? ORDER BY id");
  q.bind(1, run);
  std::vector<ParameterChangeRow> rows;
  while (q.step()) {
    rows.push_back({q.column_text(0), as_u64(q, 1), q.column_double(2), q.column_text(3),
                    q.column_double(4), q.column_double(5), q.column_text(6)});
  }
  return rows;
}

std::vector<ParameterRow> Reader::parameters(int64_t run) const {
  auto q = impl_->db.prepare(
      "SELECT owner, step, name, value, min_value, max_value, help FROM parameters "
      "WHERE run_id = ? ORDER BY rowid");
  q.bind(1, run);
  std::vector<ParameterRow> rows;
  while (q.step()) {
    rows.push_back({q.column_text(0), as_u64(q, 1),
                    {q.column_text(2), q.column_double(3), q.column_double(4),
                     q.column_double(5), q.column_text(6)}});
  }
  return rows;
}

std::vector<GapRow> Reader::gaps(int64_t source) const {
  auto q = impl_->db.prepare(
      "SELECT after_step, next_step, missing, sim_time FROM gaps WHERE source_id = ? "
      "ORDER BY rowid");
  q.bind(1, source);
  std::vector<GapRow> rows;
  while (q.step()) rows.push_back({as_u64(q, 0), as_u64(q, 1), as_u64(q, 2), q.column_double(3)});
  return rows;
}

int64_t Reader::row_count(const SourceInfo& source) const {
  auto q = impl_->db.prepare("SELECT count(*) FROM " + sql::quote(source.table));
  q.step();
  return q.column_int(0);
}

// Each table of a source is read by its own query in rowid order: one
// query over all of them could exceed SQLite's 2000-column result limit.
// Continuation rows share the main row's rowid, so the queries advance in
// lockstep; a part row that is missing reads as NaN.
class FrameCursor::Impl {
 public:
  struct Part {
    sql::Statement query;             // rowid, step, sim_time, channels...
    std::vector<std::size_t> values;  // where each channel goes in Frame::values
    bool has_row = false;
  };

  Impl(std::vector<Part> parts, std::size_t channels) : parts_(std::move(parts)), channels_(channels) {
    for (std::size_t k = 1; k < parts_.size(); ++k) parts_[k].has_row = parts_[k].query.step();
  }

  bool next(Frame& frame) {
    auto& main = parts_.front();
    if (!main.query.step()) return false;
    const int64_t rowid = main.query.column_int(0);
    frame.step = as_u64(main.query, 1);
    frame.sim_time = main.query.column_double(2);
    frame.values.assign(channels_, std::numeric_limits<double>::quiet_NaN());
    copy_values(main, frame);
    for (std::size_t k = 1; k < parts_.size(); ++k) {
      auto& part = parts_[k];
      while (part.has_row && part.query.column_int(0) < rowid) part.has_row = part.query.step();
      if (part.has_row && part.query.column_int(0) == rowid) {
        copy_values(part, frame);
        part.has_row = part.query.step();
      }
    }
    return true;
  }

 private:
  static void copy_values(const Part& part, Frame& frame) {
    for (std::size_t i = 0; i < part.values.size(); ++i) {
      const int column = static_cast<int>(i) + 3;
      if (!part.query.is_null(column)) frame.values[part.values[i]] = part.query.column_double(column);
    }
  }

  std::vector<Part> parts_;
  std::size_t channels_;
};

FrameCursor::FrameCursor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FrameCursor::FrameCursor(FrameCursor&&) noexcept = default;
FrameCursor& FrameCursor::operator=(FrameCursor&&) noexcept = default;
FrameCursor::~FrameCursor() = default;
bool FrameCursor::next(Frame& frame) { return impl_->next(frame); }

FrameCursor Reader::frames(const SourceInfo& source) const {
  std::vector<std::string> tables = {source.table};  // main table first
  std::map<std::string, std::vector<std::size_t>> positions;
  std::map<std::string, std::string> columns;
  for (std::size_t i = 0; i < source.channels.size(); ++i) {
    const auto& channel = source.channels[i];
    if (positions.count(channel.table) == 0 && channel.table != source.table) {
      tables.push_back(channel.table);
    }
    positions[channel.table].push_back(i);
    columns[channel.table] += ", " + sql::quote(channel.column);
  }
  std::vector<FrameCursor::Impl::Part> parts;
  for (const auto& table : tables) {
    parts.push_back({impl_->db.prepare("SELECT rowid, step, sim_time" + columns[table] + " FROM " +
                                       sql::quote(table) + " ORDER BY rowid"),
                     positions[table], false});
  }
  return FrameCursor(std::make_unique<FrameCursor::Impl>(std::move(parts), source.channels.size()));
}

int64_t Reader::for_each_frame(const SourceInfo& source,
                               const std::function<void(const Frame&)>& visit) const {
  auto cursor = frames(source);
  Frame frame;
  int64_t count = 0;
  for (; cursor.next(frame); ++count) visit(frame);
  return count;
}

void Reader::for_each_step(const SourceInfo& source,
                           const std::function<void(uint64_t)>& visit) const {
  auto q = impl_->db.prepare("SELECT step FROM " + sql::quote(source.table) + " ORDER BY rowid");
  while (q.step()) visit(as_u64(q, 0));
}

void Reader::for_each_distinct_step(const SourceInfo& source, const std::function<void(uint64_t)>& visit) const {
  auto q = impl_->db.prepare("SELECT DISTINCT step FROM " + sql::quote(source.table) + " ORDER BY step");
  while (q.step()) visit(as_u64(q, 0));
}

std::vector<HeldSteps> Reader::steps_by_incarnation(const SourceInfo& source) const {
  std::vector<IncarnationSwitch> switches;
  if (schema::table_exists(impl_->db, "incarnations")) {
    auto s = impl_->db.prepare("SELECT first_rowid, incarnation FROM incarnations WHERE source_id = ? ORDER BY first_rowid");
    s.bind(1, source.id);
    while (s.step()) switches.push_back(IncarnationSwitch{s.column_int(0), as_u64(s, 1)});
  }
  IncarnationSorter sorter(std::move(switches));
  auto q = impl_->db.prepare("SELECT rowid, step FROM " + sql::quote(source.table) + " ORDER BY rowid");
  while (q.step()) sorter.row(q.column_int(0), as_u64(q, 1));
  return sorter.finish();
}

namespace {
// The stored JSON of the run's geometries of `kind`, each with its name for messages.
template <class Geometry>
std::vector<Geometry> read_scene(sql::Database& db, const std::string& path, int64_t run, const char* kind,
                                 Geometry (*parse)(const nlohmann::json&)) {
  std::vector<Geometry> out;
  if (!schema::table_exists(db, "scene")) return out;  // recorded before the scene was
  auto q = db.prepare("SELECT sim, name, json FROM scene WHERE run_id = ? AND kind = ? ORDER BY sim, name");
  q.bind(1, run).bind(2, std::string(kind));
  while (q.step()) {
    try {
      out.push_back(parse(nlohmann::json::parse(q.column_text(2))));
    } catch (const std::exception& e) {
      throw std::runtime_error(path + ": run " + std::to_string(run) + ": the " + kind + " geometry of " +
                               q.column_text(0) + "/" + q.column_text(1) + " does not parse: " + e.what());
    }
  }
  return out;
}
}  // namespace

std::vector<RobotGeometry> Reader::robot_geometries(int64_t run) const {
  return read_scene<RobotGeometry>(impl_->db, path(), run, "robot", scene::robot_geometry_from_json);
}

std::vector<WorldGeometry> Reader::world_geometries(int64_t run) const {
  return read_scene<WorldGeometry>(impl_->db, path(), run, "world", scene::world_geometry_from_json);
}

std::vector<SourceInfo> Reader::body_sources(int64_t run) const {
  std::vector<SourceInfo> out;
  for (auto& s : sources(run))
    if (s.kind == kBodiesKind || s.kind == kWorldBodiesKind) out.push_back(std::move(s));
  return out;
}

bool Reader::frame_at(const SourceInfo& source, uint64_t step, Frame& frame) const {
  auto find = impl_->db.prepare("SELECT rowid, step, sim_time FROM " + sql::quote(source.table) +
                                " WHERE step <= ? ORDER BY step DESC, rowid DESC LIMIT 1");
  find.bind(1, static_cast<int64_t>(step));
  if (!find.step()) return false;
  const int64_t rowid = find.column_int(0);
  frame.step = as_u64(find, 1);
  frame.sim_time = find.column_double(2);
  frame.values.assign(source.channels.size(), std::numeric_limits<double>::quiet_NaN());
  // One query per table (continuation tables share the main row's rowid).
  std::map<std::string, std::vector<std::size_t>> positions;
  for (std::size_t i = 0; i < source.channels.size(); ++i) positions[source.channels[i].table].push_back(i);
  for (const auto& [table, channels] : positions) {
    std::string columns;
    for (std::size_t i : channels) columns += (columns.empty() ? "" : ", ") + sql::quote(source.channels[i].column);
    auto row = impl_->db.prepare("SELECT " + columns + " FROM " + sql::quote(table) + " WHERE rowid = ?");
    row.bind(1, rowid);
    if (!row.step()) continue;
    for (std::size_t k = 0; k < channels.size(); ++k)
      if (!row.is_null(static_cast<int>(k))) frame.values[channels[k]] = row.column_double(static_cast<int>(k));
  }
  return true;
}

std::optional<BodyPoses> Reader::body_poses_at(const SourceInfo& source, uint64_t step) const {
  Frame frame;
  if (!frame_at(source, step, frame)) return std::nullopt;
  BodyPoses poses;
  const auto dot = source.name.find('.');
  poses.owner_id = source.kind == kWorldBodiesKind && dot != std::string::npos ? source.name.substr(dot + 1)
                                                                               : source.name;
  poses.step = frame.step;
  poses.sim_time = frame.sim_time;
  poses.poses = std::move(frame.values);
  return poses;
}

std::string Reader::integrity_check() const {
  auto q = impl_->db.prepare("PRAGMA integrity_check");
  std::string result;
  while (q.step()) result += (result.empty() ? "" : "\n") + q.column_text(0);
  return result;
}

}  // namespace lpz::log
