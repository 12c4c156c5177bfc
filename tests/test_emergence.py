"""The seed's central claim, over the real system: Sox with its default
parameters (colored noise 0.05), attached to a robot at rest, makes the
TwoWheeled robot drive and the Barrel roll, in most of several seeds.

Criterion (docs/simulator.md, "Emergence"): the mean speed of the robot's body
(the recorded pose) in every 10 s window from 20 s to 60 s of sim time is at
least MIN_SPEED: 0.1 m/s for the TwoWheeled (its top speed is about 3 m/s),
0.3 m/s for the Barrel. A robot that only jitters stays far below both."""

import math
import sys
import unittest

from lpztest import ProcessTest, default_config, frames
import yaml
import os

from lpztest import SOURCE_DIR

SEEDS = (1, 2, 3)
STEPS = 6000  # 60 s at 100 Hz
WINDOW = 1000


def window_speeds(db, robot):
    _, _, pose = frames(db, "pose", robot)
    speeds = [math.hypot(p[7], p[8]) for p in pose]  # vx, vy
    return [sum(speeds[i:i + WINDOW]) / WINDOW for i in range(0, len(speeds), WINDOW)]


class Emergence(ProcessTest):
    def run_robot(self, config_file, robot, min_speed):
        with open(os.path.join(SOURCE_DIR, "configs", config_file)) as f:
            base = yaml.safe_load(f)
        good = 0
        report = []
        for seed in SEEDS:
            cfg = self.config(steps=STEPS, db=os.path.join(self.tmp, f"{robot}_{seed}.sqlite"))
            cfg["sim"] = base["sim"]
            cfg["agents"] = base["agents"]
            cfg["experiment"]["seed"] = seed
            self.run_loop(cfg, "cyclone", "cyclone")
            speeds = window_speeds(cfg["logger"]["database"], robot)
            sustained = all(v >= min_speed for v in speeds[2:])
            good += sustained
            report.append(f"seed {seed}: " + " ".join(f"{v:.2f}" for v in speeds) + (" ok" if sustained else " NO"))
        print(f"\n{robot} mean body speed [m/s] per 10 s window:\n  " + "\n  ".join(report), file=sys.stderr)
        self.assertGreaterEqual(good, 2, f"{robot}: sustained motion in {good} of {len(SEEDS)} seeds")

    def test_two_wheeled_drives(self):
        self.run_robot("twowheeled_sox.yaml", "nimm2", 0.1)

    def test_barrel_rolls(self):
        self.run_robot("barrel_sox.yaml", "barrel", 0.3)


if __name__ == "__main__":
    unittest.main(argv=sys.argv)
