// SPDX-License-Identifier: MIT
#include "lpz/log/store.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <unordered_map>

#include "lpz/scene_json.hpp"
#include "schema.hpp"
#include "sequence.hpp"
#include "sqlite.hpp"

namespace lpz::log {
namespace {

using Clock = std::chrono::steady_clock;

// One of the tables holding a source's channels [first, first + count).
struct TablePart {
  std::string table;
  std::size_t first = 0;
  std::size_t count = 0;
  sql::Statement insert;
};

struct Source {
  int64_t run = 0;
  std::string kind, name;
  std::vector<std::string> channels;
  std::vector<TablePart> parts;
  SequenceTracker sequence;
  bool counters_dirty = false;
  StepLedger ledger;                         // each (incarnation, step) once
  std::vector<IncarnationSwitch> switches;   // where each run of rows of one incarnation begins
};

std::string insert_sql(const std::string& table, const std::vector<std::string>& columns,
                       std::size_t first, std::size_t count, bool explicit_rowid) {
  std::string names = explicit_rowid ? "rowid, step, sim_time" : "step, sim_time";
  std::string marks = explicit_rowid ? "?, ?, ?" : "?, ?";
  for (std::size_t i = first; i < first + count; ++i) {
    names += ", " + sql::quote(columns[i]);
    marks += ", ?";
  }
  return "INSERT INTO " + sql::quote(table) + "(" + names + ") VALUES(" + marks + ")";
}

std::string create_sql(const std::string& table, const std::vector<std::string>& columns,
                       std::size_t first, std::size_t count) {
  std::string sql = "CREATE TABLE " + sql::quote(table) +
                    "(step INTEGER NOT NULL, sim_time REAL NOT NULL";
  for (std::size_t i = first; i < first + count; ++i) sql += ", " + sql::quote(columns[i]) + " REAL";
  return sql + ")";
}

}  // namespace

// One writer per database: an exclusive flock(2) on the database file, held while the Store
// lives (released by the kernel when the process dies, so a killed logger leaves no stale lock).
// SQLite's own locks are fcntl(2) locks, which flock does not touch on Linux; the descriptor is
// closed only after SQLite's connections (a close would drop this process's fcntl locks).
class WriterLock {
 public:
  explicit WriterLock(const std::string& path) : fd_(::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)) {
    if (fd_ < 0) return;  // SQLite's open reports why the file cannot be had
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      ::close(fd_);
      fd_ = -1;
      if (error == EWOULDBLOCK)
        throw std::runtime_error(path + ": database is locked by another process (another logger is recording "
                                 "into it; give this one another --db)");
      throw std::runtime_error(path + ": cannot lock the database: " + std::strerror(error));
    }
  }
  WriterLock(WriterLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  WriterLock& operator=(WriterLock&&) = delete;
  WriterLock(const WriterLock&) = delete;
  ~WriterLock() {
    if (fd_ >= 0) ::close(fd_);
  }

 private:
  int fd_;
};

class Store::Impl {
 public:
  Impl(WriterLock lock, sql::Database database, sql::Database checkpointer)
      : lock_(std::move(lock)), db_(std::move(database)), checkpointer_(std::move(checkpointer)) {}

  ~Impl() {
    try {
      flush();
    } catch (...) {
      // A destructor must not throw; the data of the open batch is lost
      // exactly as on a crash.
    }
  }

  int64_t begin_run(const RunMetadata& meta) {
    std::lock_guard lock(mutex_);
    auto insert = db_.prepare(
        "INSERT INTO runs(name, config_yaml, config_path, seed, vendor, version, git_revision, "
        "host, started_at) VALUES(?,?,?,?,?,?,?,?,?)");
    insert.bind(1, meta.name).bind(2, meta.config_yaml).bind(3, meta.config_path);
    insert.bind(4, meta.seed).bind(5, meta.vendor).bind(6, meta.version);
    insert.bind(7, meta.git_revision).bind(8, meta.host).bind(9, meta.started_at);
    return write_now(insert);
  }

  int64_t add_source(int64_t run, const std::string& kind, const std::string& name,
                     const std::vector<std::string>& channels, const SourceOptions& options) {
    std::lock_guard lock(mutex_);
    for (const auto& [id, source] : sources_) {
      if (source.run == run && source.kind == kind && source.name == name &&
          source.channels == channels) {
        return id;
      }
    }
    if (kind.empty() || name.empty()) throw std::invalid_argument("add_source: empty kind or name");
    commit();  // the new tables should be visible to readers at once
    begin();
    try {
      const int64_t id = create_source(run, kind, name, channels, options);
      commit();
      return id;
    } catch (...) {
      rollback();
      throw;
    }
  }

  void append(int64_t source_id, uint64_t step, double sim_time, const double* values,
              std::size_t n, uint64_t incarnation) {
    std::lock_guard lock(mutex_);
    auto& source = find(source_id);
    if (!source.ledger.admit(incarnation, step)) {
      source.sequence.count_duplicate();
      source.counters_dirty = true;
      return;
    }
    const bool switched = source.switches.empty() || source.switches.back().incarnation != incarnation;
    const bool new_incarnation =
        !source.switches.empty() &&
        std::none_of(source.switches.begin(), source.switches.end(),
                     [&](const IncarnationSwitch& s) { return s.incarnation == incarnation; });
    const auto seen = new_incarnation ? source.sequence.restart(step) : source.sequence.observe(step);
    begin();
    if (n != source.channels.size()) source.sequence.count_malformed();
    if (seen.verdict == SequenceTracker::Verdict::gap) record_gap(source_id, seen, step, sim_time);
    int64_t rowid = 0;
    for (auto& part : source.parts) {
      auto& insert = part.insert;
      int index = 1;
      if (&part != &source.parts.front()) insert.bind(index++, rowid);
      insert.bind(index, static_cast<int64_t>(step));
      insert.bind(index + 1, sim_time);
      index += 2;
      for (std::size_t i = part.first; i < part.first + part.count; ++i, ++index) {
        if (i < n) {
          insert.bind(index, values[i]);
        } else {
          insert.bind_null(index);
        }
      }
      insert.run();
      if (&part == &source.parts.front()) rowid = db_.last_insert_rowid();
    }
    if (switched) record_switch(source_id, source, IncarnationSwitch{rowid, incarnation});
    source.counters_dirty = true;
    ++pending_rows_;
    if (pending_rows_ >= kAutoCommitRows ||
        Clock::now() - batch_started_ >= std::chrono::duration<double>(kAutoCommitSeconds)) {
      commit();
    }
  }

  void add_event(int64_t run, const std::string& source, uint64_t step, double sim_time,
                 const std::string& kind, const std::string& text, uint64_t incarnation) {
    std::lock_guard lock(mutex_);
    auto insert = db_.prepare(
        "INSERT INTO events(run_id, source, step, sim_time, kind, text, incarnation) VALUES(?,?,?,?,?,?,?)");
    insert.bind(1, run).bind(2, source).bind(3, static_cast<int64_t>(step)).bind(4, sim_time);
    insert.bind(5, kind).bind(6, text);
    if (incarnation == 0)
      insert.bind_null(7);
    else
      insert.bind(7, static_cast<int64_t>(incarnation));
    write_batched(insert);
  }

  void add_parameter_change(int64_t run, const std::string& owner, uint64_t step, double sim_time,
                            const std::string& name, double old_value, double new_value,
                            const std::string& changed_by) {
    std::lock_guard lock(mutex_);
    auto insert = db_.prepare(
        "INSERT INTO parameter_changes(run_id, owner, step, sim_time, name, old_value, new_value, "
        "changed_by) VALUES(?,?,?,?,?,?,?,?)");
    insert.bind(1, run).bind(2, owner).bind(3, static_cast<int64_t>(step)).bind(4, sim_time);
    insert.bind(5, name).bind(6, old_value).bind(7, new_value).bind(8, changed_by);
    write_batched(insert);
  }

  void add_parameters(int64_t run, const std::string& owner, uint64_t step,
                      const std::vector<Store::Parameter>& parameters) {
    std::lock_guard lock(mutex_);
    auto insert = db_.prepare(
        "INSERT INTO parameters(run_id, owner, step, name, value, min_value, max_value, help) "
        "VALUES(?,?,?,?,?,?,?,?)");
    begin();
    for (const auto& p : parameters) {
      insert.bind(1, run).bind(2, owner).bind(3, static_cast<int64_t>(step)).bind(4, p.name);
      insert.bind(5, p.value).bind(6, p.min_value).bind(7, p.max_value).bind(8, p.help);
      insert.run();
    }
    ++pending_rows_;
  }

  void add_scene(int64_t run, const char* kind, const std::string& sim, const std::string& name,
                 const std::string& json) {
    std::lock_guard lock(mutex_);
    auto insert = db_.prepare("INSERT OR REPLACE INTO scene(run_id, kind, sim, name, json) VALUES(?,?,?,?,?)");
    insert.bind(1, run).bind(2, std::string(kind)).bind(3, sim).bind(4, name).bind(5, json);
    write_batched(insert);
  }

  void flush() {
    {
      std::lock_guard lock(mutex_);
      commit();
    }
    // Copy the WAL into the database file from a second connection, outside
    // the append lock: appends go on meanwhile instead of stalling. At most once
    // a second: readers see what is committed either way, and a page that the
    // commits in between rewrote is copied once instead of at every commit
    // (with fifty robots' tables, checkpoints every 0.25 s cost more than the commits).
    std::lock_guard lock(checkpoint_mutex_);
    const auto now = Clock::now();
    if (now - last_checkpoint_ < kCheckpointInterval) return;
    last_checkpoint_ = now;
    checkpointer_.exec("PRAGMA wal_checkpoint(PASSIVE)");
  }

  void end_run(int64_t run, const std::string& ended_at, const std::string& summary_json) {
    std::lock_guard lock(mutex_);
    auto update = db_.prepare("UPDATE runs SET ended_at = ?, summary_json = ? WHERE id = ?");
    update.bind(1, ended_at).bind(2, summary_json).bind(3, run);
    begin();
    update.run();
    commit();
  }

  SourceStats stats(int64_t source) const {
    std::lock_guard lock(mutex_);
    return find(source).sequence.stats();
  }

  std::vector<StepGap> gaps(int64_t source) {
    std::lock_guard lock(mutex_);
    find(source);  // a clear error for an unknown source
    auto q = db_.prepare("SELECT after_step, next_step FROM gaps WHERE source_id = ? ORDER BY rowid");
    q.bind(1, source);
    std::vector<StepGap> gaps;
    while (q.step())
      gaps.push_back(StepGap{static_cast<uint64_t>(q.column_int(0)), static_cast<uint64_t>(q.column_int(1))});
    return gaps;
  }

  void for_each_distinct_step(int64_t source, const std::function<void(uint64_t)>& visit) {
    std::lock_guard lock(mutex_);
    // The open transaction's rows are visible to this connection too.
    auto q = db_.prepare("SELECT DISTINCT step FROM " + sql::quote(find(source).parts.front().table) + " ORDER BY step");
    while (q.step()) visit(static_cast<uint64_t>(q.column_int(0)));
  }

  std::vector<HeldSteps> steps_by_incarnation(int64_t source_id) {
    std::lock_guard lock(mutex_);
    const auto& source = find(source_id);
    IncarnationSorter sorter(source.switches);
    auto q = db_.prepare("SELECT rowid, step FROM " + sql::quote(source.parts.front().table) + " ORDER BY rowid");
    while (q.step()) sorter.row(q.column_int(0), static_cast<uint64_t>(q.column_int(1)));
    return sorter.finish();
  }

  std::vector<SourceReport> report() const {
    std::lock_guard lock(mutex_);
    std::vector<SourceReport> reports;
    for (const auto& [id, source] : sources_) {
      reports.push_back({id, source.run, source.kind, source.name, source.sequence.stats()});
    }
    std::sort(reports.begin(), reports.end(),
              [](const SourceReport& a, const SourceReport& b) { return a.id < b.id; });
    return reports;
  }

  std::size_t pending_rows() const {
    std::lock_guard lock(mutex_);
    return pending_rows_;
  }

 private:
  int64_t create_source(int64_t run, const std::string& kind, const std::string& name,
                        const std::vector<std::string>& channels, const SourceOptions& options) {
    const std::size_t part_count =
        std::max<std::size_t>(1, (channels.size() + kMaxChannelsPerTable - 1) / kMaxChannelsPerTable);
    const std::string base = schema::unique_table_name(db_, kind, name, run, part_count);
    const auto columns = schema::column_names(channels);

    auto insert = db_.prepare(
        "INSERT INTO sources(run_id, kind, name, table_name, channel_count, step_interval, robot) "
        "VALUES(?,?,?,?,?,?,?)");
    insert.bind(1, run).bind(2, kind).bind(3, name).bind(4, base);
    insert.bind(5, static_cast<int64_t>(channels.size()));
    insert.bind(6, static_cast<int64_t>(options.step_interval)).bind(7, options.robot);
    insert.run();
    const int64_t id = db_.last_insert_rowid();

    Source source{run, kind, name, channels, {}, SequenceTracker(options.step_interval), false};
    auto add_channel = db_.prepare(
        "INSERT INTO channels(source_id, position, name, table_name, column_name) "
        "VALUES(?,?,?,?,?)");
    for (std::size_t part = 1; part <= part_count; ++part) {
      const std::size_t first = (part - 1) * kMaxChannelsPerTable;
      const std::size_t count = std::min(kMaxChannelsPerTable, channels.size() - first);
      const std::string table = schema::part_table_name(base, part);
      db_.exec(create_sql(table, columns, first, count));
      if (options.index_steps && part == 1)
        db_.exec("CREATE INDEX " + sql::quote(table + "_step") + " ON " + sql::quote(table) + "(step)");
      for (std::size_t i = first; i < first + count; ++i) {
        add_channel.bind(1, id).bind(2, static_cast<int64_t>(i)).bind(3, channels[i]);
        add_channel.bind(4, table).bind(5, columns[i]);
        add_channel.run();
      }
      source.parts.push_back(
          {table, first, count, db_.prepare(insert_sql(table, columns, first, count, part > 1))});
    }
    sources_.emplace(id, std::move(source));
    return id;
  }

  void record_gap(int64_t source_id, const SequenceTracker::Observation& seen, uint64_t step,
                  double sim_time) {
    if (!insert_gap_) {
      insert_gap_.emplace(db_.prepare(
          "INSERT INTO gaps(source_id, after_step, next_step, missing, sim_time) VALUES(?,?,?,?,?)"));
    }
    insert_gap_->bind(1, source_id).bind(2, static_cast<int64_t>(seen.previous_step));
    insert_gap_->bind(3, static_cast<int64_t>(step)).bind(4, static_cast<int64_t>(seen.missing));
    insert_gap_->bind(5, sim_time);
    insert_gap_->run();
  }

  void record_switch(int64_t source_id, Source& source, const IncarnationSwitch& s) {
    source.switches.push_back(s);
    if (!insert_switch_)
      insert_switch_.emplace(
          db_.prepare("INSERT INTO incarnations(source_id, first_rowid, incarnation) VALUES(?,?,?)"));
    insert_switch_->bind(1, source_id).bind(2, s.first_rowid).bind(3, static_cast<int64_t>(s.incarnation));
    insert_switch_->run();
  }

  Source& find(int64_t id) {
    auto it = sources_.find(id);
    if (it == sources_.end()) throw std::invalid_argument("unknown source id " + std::to_string(id));
    return it->second;
  }
  const Source& find(int64_t id) const { return const_cast<Impl*>(this)->find(id); }

  // Runs a single-row insert outside the batch (run rows must be visible
  // at once) and returns its rowid.
  int64_t write_now(sql::Statement& insert) {
    commit();
    begin();
    insert.run();
    const int64_t id = db_.last_insert_rowid();
    commit();
    return id;
  }

  void write_batched(sql::Statement& insert) {
    begin();
    insert.run();
    ++pending_rows_;
  }

  void begin() {
    if (in_transaction_) return;
    db_.exec("BEGIN IMMEDIATE");
    in_transaction_ = true;
    batch_started_ = Clock::now();
  }

  void commit() {
    if (!in_transaction_) return;
    write_counters();
    db_.exec("COMMIT");
    in_transaction_ = false;
    pending_rows_ = 0;
  }

  void rollback() {
    if (!in_transaction_) return;
    db_.exec("ROLLBACK");
    in_transaction_ = false;
    pending_rows_ = 0;
  }

  // The counters go with the rows they describe, in the same transaction,
  // so after a crash the sources table matches the data tables.
  void write_counters() {
    for (auto& [id, source] : sources_) {
      if (!source.counters_dirty) continue;
      if (!update_counters_) {
        update_counters_.emplace(db_.prepare(
            "UPDATE sources SET received = ?, gaps = ?, duplicates = ?, restarts = ?, "
            "malformed = ?, first_step = ?, last_step = ?, step_interval = ? WHERE id = ?"));
      }
      const auto& s = source.sequence.stats();
      auto& update = *update_counters_;
      update.bind(1, static_cast<int64_t>(s.received)).bind(2, static_cast<int64_t>(s.gaps));
      update.bind(3, static_cast<int64_t>(s.duplicates)).bind(4, static_cast<int64_t>(s.restarts));
      update.bind(5, static_cast<int64_t>(s.malformed)).bind(6, static_cast<int64_t>(s.first_step));
      update.bind(7, static_cast<int64_t>(s.last_step));
      update.bind(8, static_cast<int64_t>(source.sequence.interval())).bind(9, id);
      update.run();
      source.counters_dirty = false;
    }
  }

  WriterLock lock_;  // first member: released last, after the connections
  sql::Database db_;
  sql::Database checkpointer_;
  std::mutex checkpoint_mutex_;
  static constexpr std::chrono::seconds kCheckpointInterval{1};
  // Guarded by checkpoint_mutex_. The first checkpoint a second after opening: a short run's WAL is
  // copied once, when the store closes, instead of also at its first flush (each costs two syncs).
  Clock::time_point last_checkpoint_ = Clock::now();
  mutable std::mutex mutex_;
  std::unordered_map<int64_t, Source> sources_;
  std::optional<sql::Statement> insert_gap_, update_counters_, insert_switch_;
  bool in_transaction_ = false;
  std::size_t pending_rows_ = 0;
  Clock::time_point batch_started_;
};

namespace {

bool is_busy(int code) {
  const int primary = code & 0xff;
  return primary == SQLITE_BUSY || primary == SQLITE_LOCKED;
}

bool is_not_a_database(int code) {
  const int primary = code & 0xff;
  return primary == SQLITE_NOTADB || primary == SQLITE_CORRUPT;
}

}  // namespace

Store Store::open(const std::string& path) {
  WriterLock lock(path);
  try {
    sql::Database db(path, sql::Database::Mode::read_write_create);
    // Short wait: a database held by another writer is an error to report,
    // not something to hang on.
    sqlite3_busy_timeout(db.handle(), 2000);
    // Making the file (its switch to WAL, the schema) without syncs: six of them, a third of a
    // short run's end-to-end time on a slow disk, and a file cut short by a power cut there holds
    // no frames yet. The first checkpoint syncs the WAL, schema included, before it copies it.
    db.exec("PRAGMA synchronous = OFF");
    db.exec("PRAGMA journal_mode = WAL");
    db.exec("PRAGMA cache_size = -65536");
    db.exec("BEGIN IMMEDIATE");
    schema::create(db);
    db.exec("COMMIT");
    // WAL + NORMAL: a committed batch survives a killed process (not
    // necessarily a power cut), at a fraction of FULL's fsync cost.
    db.exec("PRAGMA synchronous = NORMAL");
    sqlite3_busy_timeout(db.handle(), 5000);
    // Checkpoints run from flush() on their own connection; the automatic
    // one (in the appending thread) is only a safety net against a WAL that
    // grows without bound when nobody calls flush().
    db.exec("PRAGMA wal_autocheckpoint = 20000");
    sql::Database checkpointer(path, sql::Database::Mode::read_write_create);
    return Store(std::make_unique<Impl>(std::move(lock), std::move(db), std::move(checkpointer)));
  } catch (const sql::Error& e) {
    if (is_busy(e.code())) {
      throw std::runtime_error(path + ": database is locked by another process (another logger "
                               "or an open write transaction); detail: " + e.what());
    }
    if (is_not_a_database(e.code())) {
      throw std::runtime_error(path + ": not a SQLite database or corrupt; detail: " + e.what());
    }
    throw std::runtime_error(e.what());
  }
}

Store::Store(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Store::Store(Store&&) noexcept = default;
Store& Store::operator=(Store&&) noexcept = default;
Store::~Store() = default;

int64_t Store::begin_run(const RunMetadata& meta) { return impl_->begin_run(meta); }
int64_t Store::add_source(int64_t run, const std::string& kind, const std::string& name,
                          const std::vector<std::string>& channels, const SourceOptions& options) {
  return impl_->add_source(run, kind, name, channels, options);
}
void Store::append(int64_t source, uint64_t step, double sim_time, const double* values,
                   std::size_t n, uint64_t incarnation) {
  impl_->append(source, step, sim_time, values, n, incarnation);
}
void Store::add_event(int64_t run, const std::string& source, uint64_t step, double sim_time,
                      const std::string& kind, const std::string& text, uint64_t incarnation) {
  impl_->add_event(run, source, step, sim_time, kind, text, incarnation);
}
void Store::add_parameter_change(int64_t run, const std::string& owner, uint64_t step,
                                 double sim_time, const std::string& name, double old_value,
                                 double new_value, const std::string& changed_by) {
  impl_->add_parameter_change(run, owner, step, sim_time, name, old_value, new_value, changed_by);
}
void Store::add_parameters(int64_t run, const std::string& owner, uint64_t step,
                           const std::vector<Parameter>& parameters) {
  impl_->add_parameters(run, owner, step, parameters);
}
void Store::add_robot_geometry(int64_t run, const RobotGeometry& g) {
  impl_->add_scene(run, "robot", g.sim_id, g.robot_id, scene::to_json(g).dump());
}
void Store::add_world_geometry(int64_t run, const WorldGeometry& g) {
  impl_->add_scene(run, "world", g.sim_id, g.world, scene::to_json(g).dump());
}
void Store::flush() { impl_->flush(); }
void Store::end_run(int64_t run, const std::string& ended_at, const std::string& summary_json) {
  impl_->end_run(run, ended_at, summary_json);
}
SourceStats Store::stats(int64_t source) const { return impl_->stats(source); }
std::vector<StepGap> Store::gaps(int64_t source) const { return impl_->gaps(source); }
void Store::for_each_distinct_step(int64_t source, const std::function<void(uint64_t)>& visit) const {
  impl_->for_each_distinct_step(source, visit);
}
std::vector<HeldSteps> Store::steps_by_incarnation(int64_t source) const {
  return impl_->steps_by_incarnation(source);
}
std::vector<SourceReport> Store::report() const { return impl_->report(); }
std::size_t Store::pending_rows() const { return impl_->pending_rows(); }

std::string world_bodies_name(const std::string& sim, const std::string& world) { return sim + "." + world; }

std::vector<std::string> body_pose_channels(const std::vector<std::string>& parts) {
  static const char* const kValues[kPoseValuesPerBody] = {"px", "py", "pz", "qx", "qy", "qz", "qw"};
  std::vector<std::string> channels;
  channels.reserve(parts.size() * kPoseValuesPerBody);
  for (const auto& part : parts)
    for (const char* value : kValues) channels.push_back(part + "." + value);
  return channels;
}

std::vector<std::string> body_part_names(const std::vector<BodyShape>& shapes, uint32_t body_count) {
  std::vector<std::string> names(body_count);
  for (const auto& s : shapes)
    if (s.body < body_count && names[s.body].empty()) names[s.body] = s.name;
  for (uint32_t i = 0; i < body_count; ++i)
    if (names[i].empty()) names[i] = "body" + std::to_string(i);
  return names;
}

std::string from_step_zero_text(const std::string& server, bool sensors, bool motors) {
  std::string text = server + ":";
  if (sensors) text += " sensors";
  if (motors) text += " motors";
  return text;
}

FromStepZero parse_from_step_zero(const std::string& text) {
  FromStepZero f;
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) return f;
  f.server = text.substr(0, colon);
  const std::string streams = " " + text.substr(colon + 1) + " ";
  f.sensors = streams.find(" sensors ") != std::string::npos;
  f.motors = streams.find(" motors ") != std::string::npos;
  return f;
}

std::vector<DriveSpan> spans_of_status(const DriveStatus& status) {
  const auto span = [](const std::string& agent, DriveState state, uint64_t step) {
    const bool driven = state == DriveState::driven && !agent.empty();
    return DriveSpan{step, driven, state == DriveState::lost, driven ? agent : std::string()};
  };
  std::vector<DriveSpan> spans;
  for (const auto& c : status.history) spans.push_back(span(c.agent_id, c.state, c.step));
  if (spans.empty()) spans.push_back(span(status.agent_id, status.state, status.step));
  return spans;
}

namespace {
bool same_span(const DriveSpan& a, const DriveSpan& b) {
  return a.from == b.from && a.driven == b.driven && a.driver_died == b.driver_died && a.driver == b.driver;
}
}  // namespace

std::vector<DriveSpan> merge_drive_spans(const std::vector<DriveSpan>& known, const std::vector<DriveSpan>& told,
                                         std::vector<DriveSpan>* added) {
  if (told.empty()) return known;
  std::vector<DriveSpan> merged;
  for (const auto& s : known)
    if (s.from < told.front().from) merged.push_back(s);
  for (const auto& s : told) {
    merged.push_back(s);
    const bool new_span = std::none_of(known.begin(), known.end(), [&](const DriveSpan& k) { return same_span(k, s); });
    if (new_span && added) added->push_back(s);
  }
  return merged;
}

std::vector<DriveSpan> spans_of_driver(const std::vector<DriveSpan>& robot_spans, const std::string& agent) {
  std::vector<DriveSpan> spans;
  for (std::size_t i = 0; i < robot_spans.size(); ++i) {
    const DriveSpan& s = robot_spans[i];
    const bool ours = s.driven && s.driver == agent;
    const bool we_died = s.driver_died && i > 0 && robot_spans[i - 1].driven && robot_spans[i - 1].driver == agent;
    spans.push_back(DriveSpan{s.from, ours, we_died, ours ? agent : std::string()});
  }
  return spans;
}

namespace {
// Multiples of `interval` in [from, to).
uint64_t due_frames(uint64_t from, uint64_t to, uint32_t interval) {
  if (to <= from) return 0;
  const uint64_t k = interval == 0 ? 1 : interval;
  return (to + k - 1) / k - (from + k - 1) / k;
}
}  // namespace

AbsentFrames absent_driven_steps(const std::vector<DriveSpan>& spans, uint64_t from, uint64_t to,
                                 uint32_t interval) {
  AbsentFrames absent;
  if (to <= from) return absent;
  if (spans.empty()) {
    absent.missing = due_frames(from, to, interval);
    return absent;
  }
  for (std::size_t i = 0; i < spans.size(); ++i) {
    const uint64_t span_from = i == 0 ? 0 : spans[i].from;  // before the first span: as the first
    const uint64_t span_to = i + 1 < spans.size() ? spans[i + 1].from : std::numeric_limits<uint64_t>::max();
    const uint64_t lo = std::max(span_from, from), hi = std::min(span_to, to);
    const uint64_t due = due_frames(lo, hi, interval);
    if (due == 0) continue;
    if (!spans[i].driven) {
      absent.while_free += due;
      continue;
    }
    // Driven. If the absence runs on to this driver's death, its last frames died with it.
    const bool died_at_end = i + 1 < spans.size() && spans[i + 1].driver_died && span_to <= to;
    (died_at_end ? absent.with_dead_driver : absent.missing) += due;
  }
  return absent;
}

std::vector<StepRange> not_held_ranges(const std::vector<HoldMark>& marks) {
  std::vector<StepRange> ranges;
  bool open = false;
  for (const auto& m : marks) {
    if (!m.held && !open) ranges.push_back(StepRange{m.step, UINT64_MAX});
    if (m.held && open) ranges.back().to = std::max(m.step, ranges.back().from);
    open = !m.held;
  }
  return ranges;
}

namespace {
// Calls `part(from, to, not_held)` for the pieces of [from, to) inside and outside the ranges.
template <class Part>
void split_by_ranges(uint64_t from, uint64_t to, const std::vector<StepRange>& ranges, const Part& part) {
  while (from < to) {
    uint64_t next = to;
    bool inside = false;
    for (const auto& r : ranges) {
      if (r.from <= from && from < r.to) {
        inside = true;
        next = std::min(next, r.to);
      } else if (r.from > from) {
        next = std::min(next, r.from);
      }
    }
    part(from, next, inside);
    from = next;
  }
}
}  // namespace

DrivenAccount account_driven_frames(const SourceStats& stats, const std::vector<StepGap>& gaps, uint64_t server_steps,
                                    bool from_step_zero, const std::vector<DriveSpan>& spans, uint32_t interval,
                                    const std::vector<StepRange>& not_held) {
  DrivenAccount account;
  const auto add = [&](uint64_t from, uint64_t to) {
    split_by_ranges(from, to, not_held, [&](uint64_t lo, uint64_t hi, bool not_kept) {
      const AbsentFrames a = absent_driven_steps(spans, lo, hi, interval);
      account.absent.while_free += a.while_free;
      account.absent.with_dead_driver += a.with_dead_driver;
      (not_kept ? account.absent.not_held : account.absent.missing) += a.missing;
    });
  };
  if (stats.received == 0) {
    if (from_step_zero) add(0, server_steps);
  } else {
    if (from_step_zero) add(0, stats.first_step);
    for (const auto& g : gaps) add(g.after_step + 1, g.next_step);
    if (server_steps > stats.last_step + 1) add(stats.last_step + 1, server_steps);
  }
  account.expected = stats.received + account.absent.missing;
  return account;
}

IncarnationSorter::IncarnationSorter(std::vector<IncarnationSwitch> switches) : switches_(std::move(switches)) {
  held_.push_back(HeldSteps{switches_.empty() ? 0 : switches_.front().incarnation, {}});
}

void IncarnationSorter::row(int64_t rowid, uint64_t step) {
  while (next_ < switches_.size() && rowid >= switches_[next_].first_rowid) {
    const uint64_t incarnation = switches_[next_++].incarnation;
    const auto it = std::find_if(held_.begin(), held_.end(), [&](const HeldSteps& h) { return h.incarnation == incarnation; });
    current_ = static_cast<std::size_t>(it - held_.begin());
    if (it == held_.end()) held_.push_back(HeldSteps{incarnation, {}});
  }
  held_[current_].steps.push_back(step);
}

std::vector<HeldSteps> IncarnationSorter::finish() {
  for (auto& h : held_) {
    std::sort(h.steps.begin(), h.steps.end());
    h.steps.erase(std::unique(h.steps.begin(), h.steps.end()), h.steps.end());
  }
  // An incarnation without rows (the first placeholder when the first switch is after row 1) is none.
  held_.erase(std::remove_if(held_.begin(), held_.end(), [](const HeldSteps& h) { return h.steps.empty(); }),
              held_.end());
  return std::move(held_);
}

DrivenAccount account_incarnations(const std::string& kind, bool per_step, uint32_t interval,
                                   const std::vector<HeldSteps>& held,
                                   const std::function<IncarnationBounds(uint64_t incarnation)>& bounds_of) {
  DrivenAccount total;
  const std::vector<HeldSteps> none{HeldSteps{}};  // a stream without frames may still have been due
  for (const auto& h : held.empty() ? none : held) {
    StepGapFinder finder(interval);
    for (uint64_t step : h.steps) finder.observe(step);
    SourceStats stats;
    stats.received = h.steps.size();
    StreamFacts f;
    f.kind = kind;
    f.stats = finder.bounded(stats);
    for (const auto& g : finder.gaps()) f.stats.gaps += (g.next_step - g.after_step) / (interval ? interval : 1) - 1;
    f.gaps = finder.gaps();
    f.per_step = per_step;
    f.interval = interval;
    IncarnationBounds b = bounds_of(h.incarnation);
    f.spans = std::move(b.spans);
    f.server_steps = b.server_steps;
    f.from_step_zero = b.from_step_zero;
    f.not_held = std::move(b.not_held);
    const DrivenAccount a = account_stream(f);
    total.expected += a.expected;
    total.absent.while_free += a.absent.while_free;
    total.absent.with_dead_driver += a.absent.with_dead_driver;
    total.absent.not_held += a.absent.not_held;
    total.absent.missing += a.absent.missing;
  }
  return total;
}

uint64_t expected_frames(const SourceStats& stats, uint64_t server_steps, bool from_step_zero, uint32_t interval) {
  const uint64_t every = interval > 0 ? interval : 1;
  // Frames due at the steps 0, every, 2 every, ... below `end`.
  auto due_below = [every](uint64_t end) { return end == 0 ? 0 : (end - 1) / every + 1; };
  if (stats.received == 0) return from_step_zero ? due_below(server_steps) : 0;
  uint64_t expected = stats.expected();
  if (from_step_zero) expected += due_below(stats.first_step);
  if (server_steps > stats.last_step + 1) expected += due_below(server_steps) - due_below(stats.last_step + 1);
  return expected;
}

DrivenAccount account_stream(const StreamFacts& s) {
  if (s.kind == "motors" && s.per_step && !s.spans.empty())
    return account_driven_frames(s.stats, s.gaps, s.server_steps, s.from_step_zero, s.spans, 1, s.not_held);
  // An agent's internals are due at every interval-th step it drives: between those held, and before the first
  // one if the logger was there from step 0 (after the last, the agent may have ended before its server).
  if (s.kind == "internals" && !s.spans.empty())
    return account_driven_frames(s.stats, s.gaps, 0, s.from_step_zero, s.spans, s.interval, s.not_held);
  DrivenAccount account;
  account.expected =
      s.per_step ? expected_frames(s.stats, s.server_steps, s.from_step_zero, s.interval) : s.stats.expected();
  account.absent.missing = account.expected - std::min(account.expected, s.stats.received);
  if (!s.not_held.empty() && account.absent.missing > 0) {
    // Where the absent frames are (as expected_frames counts them), and which of them were not kept for us.
    const uint32_t every = s.interval > 0 ? s.interval : 1;
    const auto not_kept = [&](uint64_t from, uint64_t to) {
      split_by_ranges(from, to, s.not_held, [&](uint64_t lo, uint64_t hi, bool inside) {
        if (inside) account.absent.not_held += due_frames(lo, hi, every);
      });
    };
    if (s.stats.received == 0) {
      if (s.per_step && s.from_step_zero) not_kept(0, s.server_steps);
    } else {
      if (s.per_step && s.from_step_zero) not_kept(0, s.stats.first_step);
      for (const auto& g : s.gaps) not_kept(g.after_step + 1, g.next_step);
      if (s.per_step && s.server_steps > s.stats.last_step + 1) not_kept(s.stats.last_step + 1, s.server_steps);
    }
    account.absent.not_held = std::min(account.absent.not_held, account.absent.missing);
    account.absent.missing -= account.absent.not_held;
    account.expected -= account.absent.not_held;
  }
  return account;
}

}  // namespace lpz::log
