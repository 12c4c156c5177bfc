# SPDX-License-Identifier: MIT
"""lpzsweep: parameter sweeps over lpzdds experiments (docs/sweeps.md).

Modules:
  spec       the sweep file: parsing, checks, the grid of runs
  paths      dotted paths (agents[0].controller.params.epsC) into an experiment
  lines      the line of a key in a YAML file, for file:line messages
  check      every run's experiment checked by `lpz check` before anything runs
  build      the experiment file of one run, and of a batch of runs in one sim_server
  domains    DDS domain ids for concurrent process sets, held by lock files
  launch     the processes of one run or batch (or the one process of a run), watched until they end
  recording  reading a run's SQLite recording; splitting a batch recording per run
  metrics    the metrics of a run computed from its recording
  results    per-run status files, results.csv, merging shards
  scheduler  the sweep: what to run, in parallel, with progress and resume
  summary    the summary plot
  bench      simulated seconds per wall second: worker, container, separate and batch mode
  slurm      the Slurm backend: the sweep as a job array, status, cancel, the task's body
  slurmspec  the sweep file's slurm: section (resources per task) and its command-line overrides
  minicluster  a one-node Slurm in a folder, for the tests and bench-slurm
  benchslurm   wall time of a sweep: local backend vs job arrays on a one-node Slurm
"""
