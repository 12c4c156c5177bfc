# SPDX-License-Identifier: MIT
"""The sweep file: a base experiment, the values to sweep, seeds, metrics and
how to run. Every mistake is reported as `file: key: what is wrong`.

    name: sox_eps                     # optional, default: the file name without .yaml
    base: ../shortcircuit_sox.yaml    # experiment file (relative to this file), or inline mapping
    set: {experiment.steps: 300}      # optional fixed overrides of the base
    grid:                             # every combination of these values
      agents[0].controller.params.epsC: [0.05, 0.1, 0.2]
      agents[0].wiring.strength: {range: {start: 0, stop: 0.1, step: 0.05}}
    seeds: [1, 2, 3]                  # or {count: 5, start: 1}
    metrics: [mean_abs_motor, ..., {name: t_fast, series: speed, above: 0.2, window: 20}]
    jobs: 2                           # runs at the same time (default: cores; worker mode 2, container mode 4 per core)
    mode: worker                      # worker | container | separate | batch (default worker)
    batch_size: 4                     # worlds per sim_server in batch mode (default: jobs)
    timeout: 600                      # wall seconds per run (batch: per batch)
    retries: 2                        # runs again a run whose recording lost frames
    plot: {x: agents[0].controller.params.epsC, y: mean_abs_motor}
    slurm: {cpus_per_task: 1, mem: 2G, time: "0:20:00", throttle: 8}   # scripts/sweep.py run --backend slurm

An experiment file with a `sweep:` section holding these keys (without `base`) works too:
the rest of the file is the base.
"""

import copy
import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass, field

import yaml

from . import lines, paths, slurmspec
from .metrics import METRIC_NAMES, SERIES_NAMES

SWEEP_KEYS = ("name", "base", "set", "grid", "seeds", "metrics", "jobs", "mode", "batch_size", "timeout", "retries",
              "plot", "slurm")
MODES = ("worker", "container", "separate", "batch")
# One sim_server --worker per job, running run after run, each hosting its agents and logger: the fastest
# way (docs/sweeps.md).
DEFAULT_MODE = "worker"
MAX_RUNS = 100000  # more runs than this in one sweep file is a typo (a range step, a seed count), not a plan


class SweepError(ValueError):
    """`file:line: key: message` (the line of the key when the file has it)."""

    def __init__(self, file, key, message):
        where = lines.located(file, key) if os.path.isfile(str(file)) else file
        super().__init__(f"{where}: {key}: {message}" if key else f"{where}: {message}")


@dataclass
class Run:
    index: int          # position in the full grid (shards keep it)
    run_id: str
    params: dict        # swept path -> value
    seed: int
    config: dict        # the run's experiment (domain and database are set at launch)


@dataclass
class Sweep:
    file: str
    name: str
    base: dict
    base_dir: str       # where the base's relative file names are looked up
    grid: dict          # path -> list of values, in file order
    seeds: list
    metrics: list       # metric names and threshold dicts
    jobs: int
    mode: str
    batch_size: int
    timeout: float
    retries: int
    plot: dict
    fixed: dict = field(default_factory=dict)
    runs: list = field(default_factory=list)
    base_source: tuple = ("", "")  # (file, key prefix) where the base's keys are written, for messages
    slurm: slurmspec.Resources = field(default_factory=slurmspec.Resources)  # the Slurm backend's resources
    jobs_given: bool = True  # jobs came from the file or the command line (else: the cores)


def load(path, jobs=None):
    try:
        with open(path) as f:
            doc = yaml.safe_load(f)
    except OSError as e:
        raise SweepError(path, None, f"cannot read the sweep file ({e.strerror})")
    except yaml.YAMLError as e:
        raise SweepError(path, None, f"not valid YAML: {e}")
    if not isinstance(doc, dict):
        raise SweepError(path, None, "expected a mapping of sweep keys (name, base, grid, seeds, ...)")
    if "sweep" in doc and "experiment" in doc:  # an experiment file with a sweep section
        options = doc["sweep"]
        if not isinstance(options, dict):
            raise SweepError(path, "sweep", "expected a mapping")
        if "base" in options:
            raise SweepError(path, "sweep.base", "the file itself is the base; remove 'base'")
        options = dict(options, base={k: v for k, v in doc.items() if k != "sweep"})
        sweep = _parse(path, options, "sweep.", jobs)
        sweep.base_source = (path, "")
        return sweep
    sweep = _parse(path, doc, "", jobs)
    base = doc["base"]
    if isinstance(base, str):  # a file, named relative to the sweep file
        sweep.base_source = (os.path.join(os.path.dirname(path), base), "")
    else:  # inline, under base:
        sweep.base_source = (path, "base.")
    return sweep


def _parse(path, doc, prefix, jobs):
    def fail(key, message):
        raise SweepError(path, prefix + key if key else None, message)

    unknown = [k for k in doc if k not in SWEEP_KEYS]
    if unknown:
        fail(str(unknown[0]), f"unknown key (allowed: {', '.join(SWEEP_KEYS)})")
    if "base" not in doc:
        fail(None, "'base' is missing: the experiment file to sweep (a path, or the experiment inline)")
    base, base_dir = _load_base(path, doc["base"], fail)
    name = doc.get("name") or os.path.splitext(os.path.basename(path))[0]
    if not isinstance(name, str) or not name.replace("_", "").replace("-", "").isalnum():
        fail("name", f"'{name}' must be letters, digits, '_' and '-' (it names the sweep's folder)")

    fixed = _parse_set(doc.get("set") or {}, base, fail)
    for key, value in fixed.items():
        paths.put(base, key, value)
    grid = _parse_grid(doc.get("grid"), base, fail)
    seeds = _parse_seeds(doc.get("seeds"), base, fail)
    runs = math.prod(len(values) for values in grid.values()) * len(seeds)
    if runs > MAX_RUNS:
        fail("grid", f"{runs} runs (grid x seeds); at most {MAX_RUNS} in one sweep")
    metrics = _parse_metrics(doc.get("metrics"), fail)
    jobs_given = bool(jobs) or "jobs" in doc
    jobs = jobs or _positive_int(doc.get("jobs", os.cpu_count() or 1), "jobs", fail)
    mode = doc.get("mode", DEFAULT_MODE)
    if mode not in MODES:
        fail("mode", f"'{mode}' is not a mode (allowed: {', '.join(MODES)})")
    batch_size = _positive_int(doc.get("batch_size", jobs), "batch_size", fail)
    timeout = doc.get("timeout", 600)
    if not isinstance(timeout, (int, float)) or timeout <= 0:
        fail("timeout", f"expected seconds > 0, found {timeout!r}")
    retries = doc.get("retries", 2)
    if not isinstance(retries, int) or isinstance(retries, bool) or retries < 0:
        fail("retries", f"expected an integer >= 0, found {retries!r}")
    plot = _parse_plot(doc.get("plot"), grid, metrics, fail)
    slurm = slurmspec.parse(doc.get("slurm"), fail)
    sweep = Sweep(path, name, base, base_dir, grid, seeds, metrics, jobs, mode, batch_size, float(timeout),
                  retries, plot, fixed, slurm=slurm, jobs_given=jobs_given)
    sweep.runs = expand(sweep)
    return sweep


def _load_base(path, value, fail):
    here = os.path.dirname(os.path.abspath(path))
    if isinstance(value, dict):
        base, base_dir = copy.deepcopy(value), here
    elif isinstance(value, str):
        base_path = value if os.path.isabs(value) else os.path.join(here, value)
        try:
            with open(base_path) as f:
                base = yaml.safe_load(f)
        except OSError as e:
            fail("base", f"cannot read the experiment file {base_path} ({e.strerror})")
        except yaml.YAMLError as e:
            fail("base", f"{base_path} is not valid YAML: {e}")
        base_dir = os.path.dirname(os.path.abspath(base_path))
    else:
        fail("base", "expected the path of an experiment file or an inline experiment mapping")
    if not isinstance(base, dict) or "experiment" not in base or "sim" not in base:
        fail("base", "the base experiment needs at least the sections 'experiment' and 'sim'")
    return base, base_dir


def _parse_set(value, base, fail):
    if not isinstance(value, dict):
        fail("set", "expected a mapping of path: value")
    for key in value:
        _check_path(key, base, "set", fail)
    return dict(value)


def _check_path(key, base, section, fail):
    try:
        paths.check(base, key)
    except paths.PathError as e:
        fail(f"{section}.{key}", f"not in the base experiment: {e}")


def _parse_grid(value, base, fail):
    if value is None:
        return {}
    if not isinstance(value, dict):
        fail("grid", "expected a mapping of path: [values] or path: {range: {start, stop, step}}")
    grid = {}
    for key, values in value.items():
        _check_path(key, base, "grid", fail)
        grid[key] = _grid_values(values, f"grid.{key}", fail)
    return grid


def _grid_values(values, key, fail):
    if isinstance(values, dict):
        if set(values) != {"range"} or not isinstance(values["range"], dict):
            fail(key, "expected a list of values or {range: {start, stop, step}}")
        return _expand_range(values["range"], key + ".range", fail)
    if not isinstance(values, list):
        fail(key, f"expected a list of values or {{range: ...}}, found {values!r} (put a fixed value under 'set')")
    if not values:
        fail(key, "the list of values is empty")
    return values


def _expand_range(r, key, fail):
    """start, start+step, ... below stop (stop excluded, as Python's range)."""
    unknown = set(r) - {"start", "stop", "step"}
    if unknown or "stop" not in r:
        fail(key, "expected {start, stop, step} (start 0 and step 1 by default; stop excluded)")
    start, stop, step = r.get("start", 0), r["stop"], r.get("step", 1)
    for k, v in (("start", start), ("stop", stop), ("step", step)):
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            fail(f"{key}.{k}", f"expected a finite number, found {v!r}")
    if step == 0 or (stop - start) * step <= 0:
        fail(key, f"start {start}, stop {stop}, step {step} give no values")
    count = math.ceil((stop - start) / step - 1e-9)
    if count > MAX_RUNS:
        fail(key, f"start {start}, stop {stop}, step {step} give {count} values; at most {MAX_RUNS}")
    if all(isinstance(v, int) for v in (start, stop, step)):
        return [start + i * step for i in range(count)]
    return [round(start + i * step, 12) for i in range(count)]


def _parse_seeds(value, base, fail):
    if value is None:
        return [int(base["experiment"].get("seed", 1))]
    if isinstance(value, dict):
        unknown = set(value) - {"count", "start"}
        if unknown or "count" not in value:
            fail("seeds", "expected a list of seeds or {count: n, start: s}")
        count = _positive_int(value["count"], "seeds.count", fail)
        if count > MAX_RUNS:
            fail("seeds.count", f"{count} seeds; at most {MAX_RUNS}")
        start = value.get("start", 1)
        if not isinstance(start, int) or start < 0:
            fail("seeds.start", f"expected an integer >= 0, found {start!r}")
        return list(range(start, start + count))
    if not isinstance(value, list) or not value:
        fail("seeds", "expected a non-empty list of seeds or {count: n, start: s}")
    for s in value:
        if not isinstance(s, int) or isinstance(s, bool) or s < 0:
            fail("seeds", f"a seed is an integer >= 0, found {s!r}")
    if len(set(value)) != len(value):
        fail("seeds", "a seed is listed twice")
    return value


def _parse_metrics(value, fail):
    if value is None:
        return list(METRIC_NAMES)
    if not isinstance(value, list) or not value:
        fail("metrics", "expected a non-empty list")
    out = []
    for i, m in enumerate(value):
        key = f"metrics[{i}]"
        if isinstance(m, str):
            if m not in METRIC_NAMES:
                fail(key, f"unknown metric '{m}' (allowed: {', '.join(METRIC_NAMES)})")
            out.append(m)
        elif isinstance(m, dict):
            out.append(_parse_threshold(m, key, fail))
        else:
            fail(key, "expected a metric name or {name, series, above, window}")
    return out


def _parse_threshold(m, key, fail):
    unknown = set(m) - {"name", "series", "above", "window"}
    if unknown:
        fail(f"{key}.{sorted(unknown)[0]}", "unknown key (allowed: name, series, above, window)")
    for k in ("name", "series", "above"):
        if k not in m:
            fail(key, f"'{k}' is missing (a time-to-threshold metric: name, series, above, window)")
    if m["series"] not in SERIES_NAMES:
        fail(f"{key}.series", f"unknown series '{m['series']}' (allowed: {', '.join(SERIES_NAMES)})")
    if not isinstance(m["above"], (int, float)):
        fail(f"{key}.above", f"expected a number, found {m['above']!r}")
    window = _positive_int(m.get("window", 1), f"{key}.window", fail)
    return {"name": str(m["name"]), "series": m["series"], "above": float(m["above"]), "window": window}


def _parse_plot(value, grid, metrics, fail):
    names = [m if isinstance(m, str) else m["name"] for m in metrics]
    default = {"x": next(iter(grid), None), "y": names[0]}
    if value is None:
        return default
    if not isinstance(value, dict) or set(value) - {"x", "y"}:
        fail("plot", "expected {x: <swept path>, y: <metric>}")
    plot = dict(default, **value)
    if plot["x"] is not None and not isinstance(plot["x"], str):
        fail("plot.x", f"expected a swept path, found {plot['x']!r}")
    if plot["x"] is not None and plot["x"] not in grid:
        fail("plot.x", f"'{plot['x']}' is not swept (grid: {', '.join(grid) or 'empty'})")
    if plot["y"] not in names:
        fail("plot.y", f"'{plot['y']}' is not a metric of this sweep ({', '.join(names)})")
    return plot


def _positive_int(v, key, fail):
    if not isinstance(v, int) or isinstance(v, bool) or v < 1:
        fail(key, f"expected an integer >= 1, found {v!r}")
    return v


def run_id(index, params, seed):
    """Index for order, a hash of the values so that a changed grid never reuses a folder."""
    digest = hashlib.sha1(json.dumps([params, seed], sort_keys=True, default=str).encode()).hexdigest()[:6]
    return f"r{index:04d}-{digest}"


def expand(sweep):
    """Every combination of the grid's values times every seed, in file order."""
    keys = list(sweep.grid)
    runs = []
    for index, (combo, seed) in enumerate(itertools.product(itertools.product(*sweep.grid.values()), sweep.seeds)):
        params = dict(zip(keys, combo))
        config = copy.deepcopy(sweep.base)
        for key, value in params.items():
            paths.put(config, key, value)
        apply_seed(config, seed)
        runs.append(Run(index, run_id(index, params, seed), params, seed, config))
    return runs


def apply_seed(config, seed):
    """The seed of the run and of each of its agents: a batch shares one
    experiment seed, so each agent carries its run's seed explicitly."""
    config["experiment"]["seed"] = seed
    for agent in config.get("agents") or []:
        agent["seed"] = seed


def shard(runs, spec):
    """'i/N': every N-th run starting with the i-th (1 <= i <= N)."""
    try:
        i, n = (int(x) for x in spec.split("/"))
    except ValueError:
        raise SweepError("--shard", None, f"expected i/N (e.g. 1/2), found '{spec}'")
    if n < 1 or not 1 <= i <= n:
        raise SweepError("--shard", None, f"'{spec}': i must be 1..N")
    return [r for r in runs if r.index % n == i - 1]
