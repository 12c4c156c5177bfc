# SPDX-License-Identifier: MIT
"""Metrics of one run, computed from its recording: the first agent's robot
(agents[0].robot; without agents the first robot) and that agent's internals.

Per-step series (docs/sweeps.md says why each is computed as it is):
  abs_motor    mean |y| over the motors
  abs_sensor   mean |x| over the sensors
  speed        body speed [m/s]: the planar speed hypot(vx, vy) of the robot's pose source
               (pose:<robot>, recorded when the sim_server publishes poses; not for the
               body-less ShortCircuit, whose poses are zeros); without one,
               estimated from the sensors: TwoWheeled and FourWheeled from
               the wheel-speed sensors (mean wheel rate x max speed x wheel radius),
               Barrel from the rolling angle atan2(axis_x, axis_z); other robots (ShortCircuit,
               snakes, ...) have no body reading in the recording: the speed in sensor space
               |x_{t+1} - x_t| / dt [1/s] stands in
  model_error  squared error of the controller's own forward model, mean over the sensors:
               x_{t+1} - (A_t y_t + S_t x_t + b_t) with A, S, b from the internals at step t
               (S or b left out if the controller has none); a controller without A in its
               internals: the residual of the best linear model x_{t+1} ~ A y_t + S x_t + b
               fitted to the whole run (least squares)
Metrics: the means of the series (mean_abs_motor, ...), and time-to-threshold metrics:
the sim time at which the series, averaged over the last `window` steps, first exceeds `above`.
"""

import functools
import math

import numpy as np

from .recording import connect, has_steps, read_source, read_steps

METRIC_NAMES = ("mean_abs_motor", "mean_abs_sensor", "model_error", "speed")
SERIES_NAMES = ("abs_motor", "abs_sensor", "model_error", "speed")
SERIES_OF_METRIC = {"mean_abs_motor": "abs_motor", "mean_abs_sensor": "abs_sensor",
                    "model_error": "model_error", "speed": "speed"}
SERIES_OF_SENSORS = ("abs_sensor", "model_error", "speed")  # the series that read the sensors' values

WHEELS = {  # kind: (sensor names, wheel radius [m], default max speed [rad/s]), docs/simulator.md
    "TwoWheeled": (("wheel_left", "wheel_right"), 0.255, 12.0),
    "FourWheeled": (("wheel_front_left", "wheel_front_right", "wheel_rear_left", "wheel_rear_right"), 1 / 6, 15.0),
}
BARREL_RADIUS = 0.5


class MetricError(RuntimeError):
    pass


class IncompleteRecording(MetricError):
    """Frames are missing: the metrics would describe another run. Worth a retry
    (the logger can lose frames when it falls behind on a loaded machine)."""


def columns(metrics):
    """The CSV columns the metrics fill, in order."""
    out = []
    for m in metrics:
        name = m if isinstance(m, str) else m["name"]
        out.append(name)
        if name in ("speed", "model_error"):
            out.append(name + "_from")
    return out


def compute(db, config, metrics):
    robot, agent = primary_ids(config)
    wanted = [SERIES_OF_METRIC[m] if isinstance(m, str) else m["series"] for m in metrics]
    series = Series(db, robot, agent, robot_entry(config, robot),
                    sensor_values=any(w in SERIES_OF_SENSORS for w in wanted))
    try:
        check_complete(series, config, robot, agent)
        values = {}
        for m in metrics:
            if isinstance(m, str):
                values[m] = _mean(series.get(SERIES_OF_METRIC[m])[1])
                if m in ("speed", "model_error"):
                    values[m + "_from"] = series.origin[m]
            else:
                values[m["name"]] = time_to_exceed(*series.get(m["series"]), m["above"], m["window"])
        return values
    finally:
        series.close()


def check_complete(series, config, robot, agent):
    """Every step 0..steps-1 of the robot's sensors and motors, and the agent's internals
    every internals_interval-th step: the logger's own count starts at the first frame it got."""
    steps = int(config["experiment"].get("steps") or 0)
    if steps <= 0:
        return
    expected = np.arange(steps)
    for kind, got in (("sensors", series.sensor_steps), ("motors", series.motor_steps)):
        _expect(kind, robot, got, expected)
    if agent is None:
        return
    interval = int(config["agents"][0].get("internals_interval", 1) or 1)
    if series.has_internal_steps(steps, interval):
        return
    internal_steps = series.internal_steps()  # read to say which are missing (or None: no internals)
    if internal_steps is not None:
        _expect("internals", agent, internal_steps, np.arange(0, steps, interval))


def _expect(kind, name, got, expected):
    if not np.array_equal(got, expected):
        def listed(steps):
            return f"{', '.join(map(str, steps[:5]))}{' ...' if len(steps) > 5 else ''}"
        missing = np.setdiff1d(expected, got)
        values, counts = np.unique(got, return_counts=True)
        doubled = values[counts > 1]
        where = "; ".join(([f"missing steps {listed(missing)}"] if len(missing) else []) +
                          ([f"steps recorded twice {listed(doubled)}"] if len(doubled) else [])) or "steps out of order"
        raise IncompleteRecording(f"recording incomplete: {kind} {name} has {len(got)} of {len(expected)} "
                                  f"frames ({where})")


def primary_ids(config):
    agents = config.get("agents") or []
    if agents:
        return agents[0]["robot"], agents[0]["id"]
    robots = all_robots(config)
    if not robots:
        raise MetricError("the experiment has no robots")
    return robots[0]["id"], None


def all_robots(config):
    sim = config.get("sim") or {}
    robots = list(sim.get("robots") or [])
    for world in sim.get("worlds") or []:
        robots += world.get("robots") or []
    return robots


def robot_entry(config, robot_id):
    for r in all_robots(config):
        if r.get("id") == robot_id:
            return r
    raise MetricError(f"robot '{robot_id}' of agents[0] is not in the sim section")


def time_to_exceed(times, values, above, window):
    """Sim time when the trailing mean over `window` values first exceeds `above`; None if never."""
    if len(values) < window:
        return None
    means = np.convolve(np.nan_to_num(values), np.ones(window) / window, mode="valid")
    hits = np.nonzero(means > above)[0]
    return float(times[hits[0] + window - 1]) if hits.size else None


def _mean(values):
    values = values[np.isfinite(values)]
    return float(values.mean()) if values.size else None


def _no_channel(name):
    return False


def _model_channel(name):
    return name.startswith(("A[", "S[", "b[", "B["))


class Series:
    """The per-step series of one robot and its agent; (times, values) each. sensor_values=False:
    the sensors' values are not read (x and sensor_names stay unset), for series that need none."""

    def __init__(self, db, robot, agent, entry, sensor_values=True):
        self._db = connect(db)  # one connection for all of its reads
        try:
            sensors = read_source(self._db, "sensors", robot, keep=None if sensor_values else _no_channel)
            motors = read_source(self._db, "motors", robot)
        except BaseException:
            self.close()
            raise
        if sensors is None or motors is None or not len(sensors.steps) or not len(motors.steps):
            self.close()
            raise MetricError(f"the recording {db} has no sensor or motor frames of robot '{robot}'")
        self.entry = entry
        # The internals and poses are read when a metric needs them (the widest tables of a recording).
        self._agent, self._robot = agent, robot
        self.sensor_steps, self.motor_steps = sensors.steps, motors.steps
        steps = np.intersect1d(sensors.steps, motors.steps)
        self.steps = steps
        self.times = sensors.times[np.searchsorted(sensors.steps, steps)]
        if sensor_values:
            self.x = sensors.values[np.searchsorted(sensors.steps, steps)]
            self.sensor_names = sensors.names
        self.y = motors.values[np.searchsorted(motors.steps, steps)]
        self.origin = {}
        self._cache = {}

    def close(self):
        self._db.close()

    @functools.cached_property
    def internals(self):
        """The internals of the controller's model (A, S, b or B: what model_error reads), the others unread."""
        return read_source(self._db, "internals", self._agent, keep=_model_channel) if self._agent else None

    @functools.cached_property
    def pose(self):
        """The pose's planar velocity (vx, vy: what the speed reads), the other channels unread."""
        return read_source(self._db, "pose", self._robot, keep=lambda name: name in ("vx", "vy"))

    def internal_steps(self):
        """The steps of the agent's internals (without reading their values), or None."""
        if "internals" in self.__dict__:
            return self.internals.steps if self.internals is not None else None
        return read_steps(self._db, "internals", self._agent) if self._agent else None

    def has_internal_steps(self, stop, interval):
        """Whether the agent's internals are there at exactly the steps 0, interval, ... below stop (SQLite counts)."""
        return bool(self._agent) and has_steps(self._db, "internals", self._agent, stop, interval)

    def get(self, name):
        if name not in self._cache:
            self._cache[name] = getattr(self, "_" + name)()
        return self._cache[name]

    def _abs_motor(self):
        return self.times, np.mean(np.abs(self.y), axis=1)

    def _abs_sensor(self):
        return self.times, np.mean(np.abs(self.x), axis=1)

    def _next(self):
        """Rows t whose next step t+1 was recorded too (x_{t+1} is the answer to y_t)."""
        return np.nonzero(np.diff(self.steps) == 1)[0]

    def _speed(self):
        kind = self.entry.get("kind")
        # A ShortCircuit has no body: its poses are zeros.
        if (kind != "ShortCircuit" and self.pose is not None and len(self.pose.steps)
                and {"vx", "vy"} <= set(self.pose.names)):
            self.origin["speed"] = "body pose"
            return self.pose.times, np.hypot(self.pose.column("vx"), self.pose.column("vy"))
        if kind in WHEELS and all(n in self.sensor_names for n in WHEELS[kind][0]):
            names, radius, default_speed = WHEELS[kind]
            wheels = np.stack([self.x[:, self.sensor_names.index(n)] for n in names], axis=1)
            self.origin["speed"] = "wheel sensors"
            return self.times, np.abs(wheels.mean(axis=1)) * float(self.entry.get("speed", default_speed)) * radius
        t = self._next()
        dt = self.times[t + 1] - self.times[t]
        if kind == "Barrel":
            angle = np.unwrap(np.arctan2(self.x[:, self.sensor_names.index("axis_x")],
                                         self.x[:, self.sensor_names.index("axis_z")]))
            self.origin["speed"] = "barrel rolling angle"
            return self.times[t + 1], np.abs(angle[t + 1] - angle[t]) / dt * BARREL_RADIUS
        self.origin["speed"] = "sensor space"
        return self.times[t + 1], np.linalg.norm(self.x[t + 1] - self.x[t], axis=1) / dt

    def _model_error(self):
        model = self._internal_model()
        t = self._next()
        if model is not None:
            self.origin["model_error"] = "internals " + ",".join(model["parts"])
            return self._internal_model_error(model, t)
        self.origin["model_error"] = "linear fit"
        features = np.hstack([self.y[t], self.x[t], np.ones((len(t), 1))])
        target = self.x[t + 1]
        coef, *_ = np.linalg.lstsq(features, target, rcond=None)
        return self.times[t + 1], np.mean((target - features @ coef) ** 2, axis=1)

    def _internal_model(self):
        """A (n x m), S (n x n), b (n) of the controller per internals frame, if it has A."""
        src = self.internals
        n, m = self.x.shape[1], self.y.shape[1]
        if src is None or "A[0,0]" not in src.names:
            return None
        def matrix(name, rows, cols):
            idx = [src.names.index(f"{name}[{i},{j}]") for i in range(rows) for j in range(cols)]
            return src.values[:, idx].reshape(len(src.steps), rows, cols)
        model = {"parts": ["A"], "A": matrix("A", n, m)}
        if f"S[{n - 1},{n - 1}]" in src.names:
            model["parts"].append("S")
            model["S"] = matrix("S", n, n)
        bias = "b" if "b[0]" in src.names else ("B" if "B[0]" in src.names else None)
        if bias:
            model["parts"].append(bias)
            model["b"] = src.values[:, [src.names.index(f"{bias}[{i}]") for i in range(n)]]
        return model

    def _internal_model_error(self, model, t):
        """Errors at the rows t whose internals were recorded at that step."""
        pos = np.searchsorted(self.internals.steps, self.steps[t])
        pos = np.minimum(pos, len(self.internals.steps) - 1)
        have = self.internals.steps[pos] == self.steps[t]
        t, pos = t[have], pos[have]
        pred = np.einsum("tij,tj->ti", model["A"][pos], self.y[t])
        if "S" in model:
            pred += np.einsum("tij,tj->ti", model["S"][pos], self.x[t])
        if "b" in model:
            pred += model["b"][pos]
        return self.times[t + 1], np.mean((self.x[t + 1] - pred) ** 2, axis=1)


def format_value(v):
    """Shortest text that reads back to the same double (exact comparisons between tables)."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    return repr(v) if isinstance(v, float) else str(v)
