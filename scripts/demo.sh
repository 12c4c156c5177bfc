#!/usr/bin/env bash
# The main job: install what is missing, build, run the default experiment
# headless (sim_server, controller_agent and logger_service as separate
# processes over DDS, loopback only), then write a plot and print a summary.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
exec /usr/bin/python3 scripts/run_experiment.py "${1:-configs/shortcircuit_sox.yaml}" --plot "${@:2}"
