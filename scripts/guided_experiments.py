#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Guided self-organisation experiments over several seeds, without DDS (lpz_guided_runner).

  snake:  PlanarSnake with Sox, cross-motor teaching (each joint taught its head-side neighbour's
          value 5 steps earlier) against none: travel speed, time to move, joint coordination.
  reward: TwoWheeled with Sox, a reward for forward speed against none: forward speed, travel.
  symmetry: TwoWheeled with Sox, each wheel taught the other's value (symmetry as a soft
          constraint) against none: |difference of the wheel speeds|, travel.
  experts: TwoWheeled with Sox and 8 competing experts (3 min); then every kept expert (won at
          least 2 % of the competitions) replayed alone for 40 s: its forward speed, turning rate
          and motor frequency, its class (forward/backward/in place x left/straight/right) and the
          number of distinct classes, against the experts of an untrained run replayed.

Prints a table per experiment (mean, standard deviation, and every seed) and writes a plot.
Each run is 60 s of sim time and takes well under a second of wall time.

  python3 scripts/guided_experiments.py --build build --seeds 1-8 --plot guided.png
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
COLUMNS = ["seed", "travel", "late_travel", "forward", "coordination", "first_moving", "reward", "asymmetry",
           "late_forward", "yaw_rate", "abs_yaw", "motor_freq", "motor_amp"]

EXPERIMENTS = [
    ("snake", "configs/guided/snake_cross_motor.yaml",
     [("cross-motor teaching", []), ("none", ["--without", "cross_motor"])],
     ["travel", "late_travel", "first_moving", "coordination"]),
    ("reward", "configs/guided/twowheeled_reward.yaml",
     [("reward forward speed", []), ("none", ["--without", "reward"])],
     ["forward", "travel", "late_travel", "reward"]),
    ("symmetry", "configs/guided/twowheeled_symmetry.yaml",
     [("wheels taught each other", []), ("none", ["--without", "cross_motor"])],
     ["asymmetry", "travel", "late_travel"]),
]


EXPERTS_CONFIG = "configs/guided/twowheeled_experts.yaml"
KEPT_SHARE = 0.02      # an expert is kept if it won at least this share of the competitions
REPLAY_STEPS = 4000    # 40 s alone; the measures are over the second half
SPEED_CLASS = 0.2      # m/s: |forward speed| below this is "in place"
TURN_CLASS = 0.5       # rad/s: |turning rate| below this is "straight"
# The competition's parts left out, everything else equal (same seeds): how many primitives remain.
EXPERTS_VARIANTS = [
    ("winner takes most, penalty 5", []),
    ("no penalty", ["--set", "penalty=0"]),
    ("all learn alike (lambda 0)", ["--set", "lambda=0"]),
    ("winner takes all (lambda 50)", ["--set", "lambda=50"]),
]


def seeds_from(text):
    if "-" in text:
        lo, hi = text.split("-")
        return list(range(int(lo), int(hi) + 1))
    return [int(s) for s in text.split(",")]


def run(runner, config, seed, extra, steps):
    cmd = [runner, os.path.join(ROOT, config), "--seed", str(seed)] + extra
    if steps:
        cmd += ["--steps", str(steps)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.split()
    return dict(zip(COLUMNS, [float(v) for v in out]))


def state_vector(path, name):
    """A vector entry of a stored controller state file ("vector <name> <n>", then the values)."""
    with open(path) as f:
        lines = f.read().splitlines()
    for i, line in enumerate(lines):
        if line.split()[:2] == ["vector", name]:
            return [float(v) for v in lines[i + 1].split()]
    sys.exit(f"{path}: no vector '{name}' (not an experts state file?)")


def behaviour_class(r):
    v, w = r["late_forward"], r["yaw_rate"]
    motion = "forward" if v >= SPEED_CLASS else "backward" if v <= -SPEED_CLASS else "in place"
    turn = "left" if w >= TURN_CLASS else "right" if w <= -TURN_CLASS else "straight"
    return f"{motion}, {turn}"


def repertoire(runner, seeds, steps, folder, extra=(), baseline=True):
    """Trains Sox + experts per seed, replays every expert alone; returns rows per seed."""
    results = {}
    for seed in seeds:
        trained = os.path.join(folder, f"experts_{seed}.state")
        untrained = os.path.join(folder, f"untrained_{seed}.state")
        sox = run(runner, EXPERTS_CONFIG, seed, ["--store", trained] + list(extra), steps)
        wins = state_vector(trained, "wins")
        total = sum(wins)
        kept = [k for k, w in enumerate(wins) if w >= KEPT_SHARE * total]
        replays = []
        for k in range(len(wins)):
            r = run(runner, EXPERTS_CONFIG, seed, ["--state", trained, "--set", f"play={k}"], REPLAY_STEPS)
            r.update(expert=k, share=wins[k] / total, kept=k in kept, cls=behaviour_class(r))
            replays.append(r)
        untrained_replays = []
        if baseline:
            run(runner, EXPERTS_CONFIG, seed, ["--store", untrained, "--set", "epsExpert=0"], steps)
            untrained_replays = [run(runner, EXPERTS_CONFIG, seed, ["--state", untrained, "--set", f"play={k}"],
                                     REPLAY_STEPS) for k in range(len(wins))]
        results[seed] = {"sox": sox, "replays": replays, "baseline": untrained_replays}
    return results


def distinct(res):
    return len({r["cls"] for r in res["replays"] if r["kept"]})


def print_variants(variants):
    print("\n| variant | kept (of K) | distinct primitives | per seed (distinct) |")
    print("|---|---|---|---|")
    for label, results in variants:
        seeds = sorted(results)
        kept = [float(sum(r["kept"] for r in results[s]["replays"])) for s in seeds]
        counts = [float(distinct(results[s])) for s in seeds]
        print(f"| {label} | {summary(kept)} | {summary(counts)} | {' '.join(str(int(c)) for c in counts)} |")


def print_repertoire(results):
    seeds = sorted(results)
    print(f"\n## experts: {EXPERTS_CONFIG}, seeds {seeds[0]}..{seeds[-1]} ({len(seeds)})\n")
    print("| seed | kept (of K) | distinct | Sox while training: forward, \\|turn\\| | untrained experts: travel |")
    print("|---|---|---|---|---|")
    for seed in seeds:
        res = results[seed]
        kept = [r for r in res["replays"] if r["kept"]]
        distinct = len({r["cls"] for r in kept})
        sox = res["sox"]
        base = max(r["late_travel"] for r in res["baseline"])
        print(f"| {seed} | {len(kept)} of {len(res['replays'])} | {distinct} | {sox['late_forward']:.2f} m/s, "
              f"{sox['abs_yaw']:.2f} rad/s | at most {base:.3f} m/s |")
    print("\n| seed | expert | won | forward [m/s] | turning [rad/s] | travel [m/s] | motor freq [Hz] | motor amp | class |")
    print("|---|---|---|---|---|---|---|---|---|")
    for seed in seeds:
        for r in results[seed]["replays"]:
            if not r["kept"]:
                continue
            print(f"| {seed} | {r['expert']} | {100 * r['share']:.0f} % | {r['late_forward']:.2f} | {r['yaw_rate']:.2f} | "
                  f"{r['late_travel']:.2f} | {r['motor_freq']:.2f} | {r['motor_amp']:.2f} | {r['cls']} |")
    counts = [len({r["cls"] for r in results[s]["replays"] if r["kept"]}) for s in seeds]
    classes = {r["cls"] for s in seeds for r in results[s]["replays"] if r["kept"]}
    print(f"\ndistinct primitives per seed: {summary([float(c) for c in counts])} (min {min(counts)}, max {max(counts)}); "
          f"classes seen over all seeds: {len(classes)} of 9")


def plot_variants(ax, variants):
    data = [[distinct(results[s]) for s in sorted(results)] for _, results in variants]
    ax.boxplot(data)
    for i, d in enumerate(data):
        ax.plot([i + 1] * len(d), d, "o", alpha=0.5)
    ax.set_xticks(range(1, len(variants) + 1), [label.replace(" (", "\n(").replace(", ", ",\n") for label, _ in variants],
                  fontsize=7)
    ax.set_ylabel("distinct primitives kept")
    ax.set_title("experts: the competition's parts left out")


def plot_repertoire(ax, results):
    for seed in sorted(results):
        kept = [r for r in results[seed]["replays"] if r["kept"]]
        ax.plot([r["late_forward"] for r in kept], [r["yaw_rate"] for r in kept], "o", alpha=0.7, label=f"seed {seed}")
    base = [r for s in results for r in results[s]["baseline"]]
    ax.plot([r["late_forward"] for r in base], [r["yaw_rate"] for r in base], "kx", label="untrained")
    for v in (-SPEED_CLASS, SPEED_CLASS):
        ax.axvline(v, color="grey", lw=0.5)
    for w in (-TURN_CLASS, TURN_CLASS):
        ax.axhline(w, color="grey", lw=0.5)
    ax.set_xlabel("forward speed [m/s]")
    ax.set_ylabel("turning rate [rad/s]")
    ax.set_title(f"experts replayed alone ({len(results)} seeds)")
    ax.legend(fontsize=7)


def summary(values):
    if len(values) < 2:
        return f"{values[0]:.3f}"
    return f"{statistics.mean(values):.3f} ± {statistics.stdev(values):.3f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"), help="build directory")
    ap.add_argument("--seeds", default="1-8", help="e.g. 1-8 or 1,2,5")
    ap.add_argument("--steps", type=int, default=0, help="control steps per run (default: the config's)")
    ap.add_argument("--plot", default="", help="write a PNG with one panel per experiment")
    ap.add_argument("--only", choices=[e[0] for e in EXPERIMENTS] + ["experts"], help="run one experiment")
    args = ap.parse_args()
    runner = os.path.join(args.build, "controller_agent", "lpz_guided_runner")
    if not os.path.exists(runner):
        sys.exit(f"{runner} not found: build it with the target lpz_guided_runner")
    seeds = seeds_from(args.seeds)
    results = {}
    experts = expert_variants = None
    if not args.only or args.only == "experts":
        expert_variants = []
        with tempfile.TemporaryDirectory() as folder:
            for i, (label, extra) in enumerate(EXPERTS_VARIANTS):
                expert_variants.append((label, repertoire(runner, seeds, args.steps, folder, extra, baseline=i == 0)))
        experts = expert_variants[0][1]
        print_repertoire(experts)
        print_variants(expert_variants)
    for name, config, variants, shown in EXPERIMENTS:
        if args.only and name != args.only:
            continue
        print(f"\n## {name}: {config}, seeds {seeds[0]}..{seeds[-1]} ({len(seeds)})\n")
        print("| variant | " + " | ".join(shown) + " | " + " ".join(f"s{s}" for s in seeds) + " (" + shown[0] + ") |")
        print("|---" * (len(shown) + 2) + "|")
        for label, extra in variants:
            rows = [run(runner, config, s, extra, args.steps) for s in seeds]
            results[(name, label)] = rows
            cells = []
            for col in shown:
                vals = [r[col] for r in rows]
                if col == "first_moving":
                    moved = [v for v in vals if v >= 0]
                    cells.append(f"{len(moved)}/{len(vals)} moved" + (f", median {statistics.median(moved):.0f} s" if moved else ""))
                else:
                    cells.append(summary(vals))
            per_seed = " ".join(f"{r[shown[0]]:.3f}" for r in rows)
            print(f"| {label} | " + " | ".join(cells) + f" | {per_seed} |")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        names = sorted({k[0] for k in results}, key=[e[0] for e in EXPERIMENTS].index)
        panels = len(names) + (2 if experts else 0)
        fig, axes = plt.subplots(1, panels, figsize=(5 * panels, 4), squeeze=False)
        if experts:
            plot_repertoire(axes[0][-2], experts)
            plot_variants(axes[0][-1], expert_variants)
        for ax, name in zip(axes[0], names):
            exp = next(e for e in EXPERIMENTS if e[0] == name)
            col = exp[3][0]
            labels = [v[0] for v in exp[2]]
            data = [[r[col] for r in results[(name, l)]] for l in labels]
            ax.boxplot(data)
            ax.set_xticks(range(1, len(labels) + 1), labels)
            for i, d in enumerate(data):
                ax.plot([i + 1] * len(d), d, "o", alpha=0.6)
            ax.set_title(f"{name}: {col} over {len(seeds)} seeds")
            ax.set_ylabel(col)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=100)
        print(f"\nplot: {args.plot}")


if __name__ == "__main__":
    main()
