# SPDX-License-Identifier: MIT
"""The experiment file of one run, and of a batch: several runs as independent
worlds of one sim_server, one agent per world, one logger."""

import copy
import json
import os

import yaml

WORLD_KEYS = ("ground", "arena", "obstacles", "walls", "terrain")  # a world's environment (docs/simulator.md)
DATABASE = "run.sqlite"
BATCH_DATABASE = "batch.sqlite"


def skip_start_check(sim):
    """A sweep runs each process set in a DDS domain it holds (domains.py), so no other run of a sweep can be
    in it: the sim's start check (2 s listening for a server of the same robots) is skipped unless the base
    experiment asks for it."""
    sim.setdefault("start_check", 0)


def run_config(run, base_dir):
    """The run's experiment, self-contained in its folder: the recording goes
    to run.sqlite beside it, files named by the base are made absolute."""
    config = copy.deepcopy(run.config)
    absolutize_files(config, base_dir)
    config["logger"] = dict(config.get("logger") or {"id": "log0"}, database=DATABASE)
    skip_start_check(config["sim"])
    return config


# libyaml's emitter when PyYAML has it (Debian's does): a run's file is written at each start.
DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def write(config, path):
    with open(path, "w") as f:
        yaml.dump(config, f, Dumper=DUMPER, sort_keys=False)


def absolutize_files(config, base_dir):
    """Wall layouts, height maps and controller state files are looked up beside
    the config file, which now lives in the run's folder: point at the originals."""
    def visit(node):
        if isinstance(node, dict):
            for key, value in node.items():
                if key in ("file", "state") and isinstance(value, str) and not os.path.isabs(value):
                    candidate = os.path.join(base_dir, value)
                    if os.path.exists(candidate):
                        node[key] = candidate
                else:
                    visit(value)
        elif isinstance(node, list):
            for item in node:
                visit(item)
    visit(config.get("sim"))
    visit(config.get("agents"))


def the_world(sim):
    """(environment, robots) of a sim section with one world, else None."""
    if "worlds" in sim:
        if len(sim["worlds"]) != 1:
            return None
        world = sim["worlds"][0]
        return {k: v for k, v in world.items() if k not in ("name", "robots")}, world.get("robots") or []
    return {k: sim[k] for k in WORLD_KEYS if k in sim}, sim.get("robots") or []


def batchable(config):
    """One world with one robot, one agent naming it: it can share a sim_server."""
    world = the_world(config["sim"])
    agents = config.get("agents") or []
    return (world is not None and len(world[1]) == 1 and len(agents) == 1
            and agents[0].get("robot") == world[1][0].get("id"))


def batch_key(config):
    """Runs with equal keys can be batched: same steps, DDS and server/physics settings."""
    sim = {k: v for k, v in config["sim"].items() if k not in WORLD_KEYS + ("robots", "worlds")}
    return json.dumps([config["experiment"].get("steps"), config.get("dds"), sim], sort_keys=True, default=str)


def batch_config(name, run_configs):
    """One experiment for several runs. Robots become r<k> and agents a<k> (ids are
    unique per domain, at most 11 characters); returns (config, renames per run),
    renames mapping batch ids back to each run's own ids."""
    first = run_configs[0]
    sim = {k: v for k, v in first["sim"].items() if k not in WORLD_KEYS + ("robots", "worlds")}
    sim["worlds"] = []
    skip_start_check(sim)
    agents, renames = [], []
    for k, config in enumerate(run_configs):
        environment, (robot,) = the_world(config["sim"])
        (agent,) = config["agents"]
        robot = dict(robot, id=f"r{k}")
        sim["worlds"].append(dict(environment, name=f"w{k}", robots=[robot]))
        agents.append(dict(agent, id=f"a{k}", robot=f"r{k}"))
        renames.append({f"r{k}": config["agents"][0]["robot"], f"a{k}": config["agents"][0]["id"]})
    batch = {
        "experiment": dict(first["experiment"], name=name),
        "dds": first.get("dds") or {},
        "sim": sim,
        "agents": agents,
        "logger": {"id": "log0", "database": BATCH_DATABASE},
    }
    if not batch["dds"]:
        del batch["dds"]
    return batch, renames
