# SPDX-License-Identifier: MIT
"""Reading a run's SQLite recording (docs/logging.md), and splitting the
recording of a batch (one logger for many worlds) into one file per run that
looks as if the run had been recorded alone."""

import contextlib
import json
import os
import re
import sqlite3

import numpy as np
import yaml

# The tables beside the per-source data tables; copied (filtered) into a split recording.
META_TABLES = ("runs", "sources", "channels", "gaps", "events", "parameter_changes", "parameters", "scene")
# A batch's robots and agents are r<k> and a<k> (build.batch_config).
BATCH_ID = re.compile(r"\b[ra]\d+\b")


class Source:
    """One source's frames: steps, sim times and a (frames x channels) array; NaN for NULL."""

    def __init__(self, names, steps, times, values):
        self.names, self.steps, self.times, self.values = names, steps, times, values

    def column(self, name):
        return self.values[:, self.names.index(name)]


def connect(db):
    """A read-only connection to the recording at `db`."""
    return sqlite3.connect(f"file:{db}?mode=ro", uri=True)


@contextlib.contextmanager
def _connection(db):
    """`db`: a recording's path (opened for the call) or an open connection (left open)."""
    if isinstance(db, sqlite3.Connection):
        yield db
        return
    con = connect(db)
    try:
        yield con
    finally:
        con.close()


def _source_row(con, kind, name):
    return con.execute("select id, table_name from sources where kind=? and name=? order by id desc limit 1",
                       (kind, name)).fetchone()


def read_source(db, kind, name, keep=None):
    """The frames of `kind:name` ordered by step, or None if the recording has no such source.
    keep: which channels to read (a test of the channel's name; default all); the others are
    left out of the Source (reading fewer columns of a wide source is what saves time)."""
    with _connection(db) as con:
        row = _source_row(con, kind, name)
        if row is None:
            return None
        source_id, table = row
        channels = con.execute("select name, table_name, column_name from channels where source_id=? "
                               "order by position", (source_id,)).fetchall()
        channels = [c for c in channels if keep is None or keep(c[0])]
        names = [c[0] for c in channels]
        parts = sorted({c[1] for c in channels} - {table})
        frames = _read_table(con, table, [c[2] for c in channels if c[1] == table])
        steps, times = frames[:, 0], frames[:, 1]
        values = [frames[:, 2:]]
        for part in parts:  # continuation tables of very wide sources share the rowid
            values.append(_read_table(con, part, [c[2] for c in channels if c[1] == part])[:, 2:])
        values = np.hstack(values) if values[0].size or len(values) > 1 else values[0]
    order = np.argsort(steps, kind="stable")
    return Source(names, steps[order].astype(np.int64), times[order], values[order])


def read_steps(db, kind, name):
    """The steps of `kind:name` in increasing order (its values unread), or None if there is no such source."""
    with _connection(db) as con:
        row = _source_row(con, kind, name)
        if row is None:
            return None
        steps = con.execute(f"select step from {_quote(row[1])} order by step").fetchall()
    return np.array([s for (s,) in steps], dtype=np.int64)


def has_steps(db, kind, name, stop, interval=1):
    """Whether `kind:name` has a frame at each step 0, interval, 2 interval, ... below `stop` and at no other,
    each once: answered by SQLite without reading the frames (False too if there is no such source)."""
    with _connection(db) as con:
        row = _source_row(con, kind, name)
        if row is None:
            return False
        got = con.execute(f"select count(*), count(distinct step), min(step), max(step), sum(step % ? != 0) "
                          f"from {_quote(row[1])}", (interval,)).fetchone()
    n = len(range(0, stop, interval))
    # n distinct multiples of the interval from 0 to (n - 1) x interval: exactly those steps.
    return n > 0 and got == (n, n, 0, (n - 1) * interval, 0)


def _read_table(con, table, columns):
    cols = ", ".join(['step', 'sim_time'] + [_quote(c) for c in columns])
    rows = con.execute(f'select {cols} from {_quote(table)} order by rowid').fetchall()
    return np.array(rows, dtype=float).reshape(len(rows), 2 + len(columns))


def _quote(name):
    return '"' + name.replace('"', '""') + '"'


def source_names(db):
    with _connection(db) as con:
        return con.execute("select kind, name from sources order by id").fetchall()


def split(batch_db, run_db, renames, config_yaml, name):
    """Copies the sources of one run out of a batch recording into `run_db`.

    renames: batch id -> the run's own id (robots and agents). Sources, their
    channels and gaps, the agents' parameters and parameter changes, and the
    run's events are copied; the tables get the names they would have had in a
    recording of the run alone; the run row keeps the batch's metadata with the
    run's own name and config."""
    if os.path.exists(run_db):
        os.remove(run_db)
    con = sqlite3.connect(run_db)
    try:
        con.execute("attach database ? as b", (batch_db,))
        (version,) = con.execute("pragma b.user_version").fetchone()
        for (sql,) in con.execute("select sql from b.sqlite_master where type='table' and name in (%s)"
                                  % ",".join("?" * len(META_TABLES)), META_TABLES).fetchall():
            con.execute(sql)
        con.execute(f"pragma user_version = {int(version)}")
        con.execute("insert into runs select * from b.runs order by id limit 1")
        con.execute("update runs set config_yaml = ?, name = ?", (config_yaml, name))
        (run_id,) = con.execute("select id from runs").fetchone()
        for batch_name, own_name in renames.items():
            _copy_sources(con, batch_name, own_name, run_id, renames)
            for table in ("parameters", "parameter_changes"):
                _copy_owned(con, table, batch_name, own_name)
        _copy_events(con, run_id, renames)
        _copy_scene(con, run_id, renames, config_yaml)
        con.commit()
        con.execute("detach database b")
    finally:
        con.close()


def _copy_sources(con, batch_name, own_name, run_id, renames):
    rows = con.execute("select * from b.sources where name=? and run_id=?", (batch_name, run_id)).fetchall()
    cols = [d[1] for d in con.execute("pragma b.table_info(sources)")]
    for row in rows:
        src = dict(zip(cols, row))
        old_table = src["table_name"]
        src["name"] = own_name
        src["table_name"] = f"{src['kind']}_{own_name}"
        if src.get("robot") in renames:  # internals name the robot their agent drives
            src["robot"] = renames[src["robot"]]
        con.execute(f"insert into sources ({','.join(cols)}) values ({','.join('?' * len(cols))})",
                    [src[c] for c in cols])
        for part in _tables_of(con, src["id"]):
            new_part = src["table_name"] + part[len(old_table):]
            con.execute(f"create table {_quote(new_part)} as select * from b.{_quote(part)}")
        con.execute("insert into channels select source_id, position, name, ? || substr(table_name, ?), column_name "
                    "from b.channels where source_id=?", (src["table_name"], len(old_table) + 1, src["id"]))
        con.execute("insert into gaps select * from b.gaps where source_id=?", (src["id"],))


def _copy_events(con, run_id, renames):
    """The run's events, renamed: those of its robot and agent (e.g. the logger's driver events, whose text is
    the agent), and the server's that name only this run's robot and agent (its attach), or no run of the batch
    at all (its run_end). Events about the batch's other runs stay out."""
    def rename(text):
        return BATCH_ID.sub(lambda m: renames.get(m.group(0), m.group(0)), text)

    for source, step, sim_time, kind, text in con.execute(
            "select source, step, sim_time, kind, text from b.events order by id").fetchall():
        named = set(BATCH_ID.findall(text))
        if source in renames or BATCH_ID.fullmatch(source) is None and named <= set(renames):
            con.execute("insert into events(run_id, source, step, sim_time, kind, text) values (?,?,?,?,?,?)",
                        (run_id, renames.get(source, source), step, sim_time, kind, rename(text)))


def _copy_scene(con, run_id, renames, config_yaml):
    """The geometry of the run's robot and of its world (and its world's obstacle poses) as the run alone records
    them: the robot under its own id, the world under the sim id and world name of the run's own configuration."""
    if con.execute("select 1 from b.sqlite_master where type='table' and name='scene'").fetchone() is None:
        return  # recorded before the scene was
    sim = (yaml.safe_load(config_yaml) or {}).get("sim") or {}
    sim_id = sim.get("id", "sim0")
    world = (sim["worlds"][0].get("name", "w0") if sim.get("worlds") else "w0")
    insert = "insert or replace into scene(run_id, kind, sim, name, json) values (?,?,?,?,?)"
    batch_worlds = set()
    for name, text in con.execute("select name, json from b.scene where kind='robot' and run_id=?", (run_id,)).fetchall():
        if name not in renames:
            continue
        g = json.loads(text)
        batch_worlds.add((g["sim_id"], g["world"]))
        g.update(robot_id=renames[name], sim_id=sim_id, world=world)
        con.execute(insert, (run_id, "robot", sim_id, renames[name], json.dumps(g, separators=(",", ":"))))
    for batch_sim, batch_world in batch_worlds:
        row = con.execute("select json from b.scene where kind='world' and run_id=? and sim=? and name=?",
                          (run_id, batch_sim, batch_world)).fetchone()
        if row is None:
            continue
        g = json.loads(row[0])
        g.update(sim_id=sim_id, world=world)
        con.execute(insert, (run_id, "world", sim_id, world, json.dumps(g, separators=(",", ":"))))
        _copy_sources(con, f"{batch_sim}.{batch_world}", f"{sim_id}.{world}", run_id, renames)  # world_bodies


def _tables_of(con, source_id):
    return [r[0] for r in con.execute("select distinct table_name from b.channels where source_id=? "
                                      "union select table_name from b.sources where id=?", (source_id, source_id))]


def _copy_owned(con, table, batch_name, own_name):
    cols = [d[1] for d in con.execute(f"pragma b.table_info({table})")]
    select = ", ".join("? as owner" if c == "owner" else c for c in cols)
    con.execute(f"insert into {table} select {select} from b.{table} where owner=?", (own_name, batch_name))
