# SPDX-License-Identifier: MIT
# Bash completion for lpz, the lpzdds processes and scripts (installed by cmake --install into
# share/bash-completion/completions under each command's name; in a checkout: source this file).
# Ids after `lpz param|store|load|echo` come from the experiment file given with --config.

_lpzdds_common_options="--config --dds --domain --network --interface --peers --security-dir --identity --steps
 --seed --log-level --version --help"

# The word after `--config`/`-c` on the command line, if any.
_lpzdds_config_file() {
  local i
  for ((i = 1; i < COMP_CWORD; i++)); do
    if [[ ${COMP_WORDS[i]} == --config || ${COMP_WORDS[i]} == -c ]]; then
      echo "${COMP_WORDS[i + 1]}"
      return
    fi
  done
}

# The ids (`id: x`) of the experiment file given with --config: agents, robots, sims.
_lpzdds_ids() {
  local file
  file=$(_lpzdds_config_file)
  [[ -n $file && -r $file ]] || return
  sed -nE 's/.*[{ ,-]id: *([A-Za-z0-9_-]+).*/\1/p; s/^ *id: *([A-Za-z0-9_-]+).*/\1/p' "$file" | sort -u
}

# Completes option values every process shares; returns 0 when it did.
_lpzdds_option_value() {
  local prev=$1 cur=$2
  case $prev in
    --config | -c | --db | --security-dir)
      COMPREPLY=($(compgen -f -- "$cur"))
      compopt -o filenames 2>/dev/null
      return 0 ;;
    --dds) COMPREPLY=($(compgen -W "fastdds cyclone" -- "$cur")); return 0 ;;
    --network) COMPREPLY=($(compgen -W "local hosts" -- "$cur")); return 0 ;;
    --log-level) COMPREPLY=($(compgen -W "trace debug info warn error" -- "$cur")); return 0 ;;
    --domain | --steps | --seed | --interface | --peers | --identity) COMPREPLY=(); return 0 ;;
  esac
  return 1
}

_lpz() {
  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD - 1]}
  _lpzdds_option_value "$prev" "$cur" && return
  local commands="list echo param store load sim console check"
  local command="" sub="" i
  for ((i = 1; i < COMP_CWORD; i++)); do
    case ${COMP_WORDS[i]} in
      -*) ;;
      *)
        if [[ -z $command && " $commands " == *" ${COMP_WORDS[i]} "* ]]; then
          command=${COMP_WORDS[i]}
        elif [[ $command == param && -z $sub ]]; then
          sub=${COMP_WORDS[i]}
        fi ;;
    esac
  done
  if [[ $cur == -* ]]; then
    COMPREPLY=($(compgen -W "$_lpzdds_common_options --timeout --wait --count --channels --rate --sim --quiet" \
      -- "$cur"))
    return
  fi
  case $command in
    "") COMPREPLY=($(compgen -W "$commands" -- "$cur")) ;;
    list) COMPREPLY=($(compgen -W "nodes robots agents" -- "$cur")) ;;
    echo)
      if [[ $prev == echo ]]; then
        COMPREPLY=($(compgen -W "sensors motors pose internals" -- "$cur"))
      else
        COMPREPLY=($(compgen -W "$(_lpzdds_ids)" -- "$cur"))
      fi ;;
    param)
      if [[ -z $sub ]]; then
        COMPREPLY=($(compgen -W "list get set" -- "$cur"))
      elif [[ $prev == "$sub" ]]; then
        COMPREPLY=($(compgen -W "$(_lpzdds_ids)" -- "$cur"))
      fi ;;
    store | load)
      if [[ $prev == "$command" ]]; then
        COMPREPLY=($(compgen -W "$(_lpzdds_ids)" -- "$cur"))
      else
        COMPREPLY=($(compgen -f -- "$cur"))
        compopt -o filenames 2>/dev/null
      fi ;;
    sim) COMPREPLY=($(compgen -W "pause resume step reset quit speed" -- "$cur")) ;;
    check)
      COMPREPLY=($(compgen -f -- "$cur"))
      compopt -o filenames 2>/dev/null ;;
  esac
}

# The processes: the common options and their own.
_lpzdds_process() {
  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD - 1]}
  _lpzdds_option_value "$prev" "$cur" && return
  local own=""
  case ${COMP_WORDS[0]##*/} in
    sim_server) own="--id --free --realtime-factor" ;;
    controller_agent) own="offline --agent --all --id --robot --robot-kind --controller --set --noise --noise-kind
      --tau --internals-interval --state --take-over --attach-timeout" ;;
    logger_service) own="--db --id --follow" ;;
    robot_bridge) own="--id --robot --kind --device --baud --cycle --motor-timeout --connect-timeout" ;;
  esac
  case $prev in
    --agent) COMPREPLY=($(compgen -W "$(_lpzdds_ids)" -- "$cur")); return ;;
    --controller) COMPREPLY=($(compgen -W "sox sos invertmotornstep dep sine constant babbling experts" -- "$cur")); return ;;
    --device | --state) COMPREPLY=($(compgen -f -- "$cur")); compopt -o filenames 2>/dev/null; return ;;
  esac
  COMPREPLY=($(compgen -W "$_lpzdds_common_options $own" -- "$cur"))
}

_lpzdds_sweep() {
  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD - 1]}
  local commands="run list check status cancel merge plot bench bench-slurm"
  case $prev in
    --backend) COMPREPLY=($(compgen -W "local slurm" -- "$cur")); return ;;
    --mode) COMPREPLY=($(compgen -W "batch separate" -- "$cur")); return ;;
    --dds) COMPREPLY=($(compgen -W "fastdds cyclone" -- "$cur")); return ;;
    --out | --build | --lpz | -o) COMPREPLY=($(compgen -f -- "$cur")); compopt -o filenames 2>/dev/null; return ;;
  esac
  if ((COMP_CWORD == 1)); then
    COMPREPLY=($(compgen -W "$commands --help --version" -- "$cur"))
  elif [[ $cur == -* ]]; then
    COMPREPLY=($(compgen -W "--jobs --out --rerun-failed --shard --mode --dds --build --backend --throttle
      --runs-per-task --cpus-per-task --mem --time --partition --dry-run --wait --no-check --lpz --quiet --x --y -o
      --help" -- "$cur"))
  else
    COMPREPLY=($(compgen -f -- "$cur"))
    compopt -o filenames 2>/dev/null
  fi
}

_lpzdds_script() {  # run_experiment.py, plot.py, lpz_log: files and their options
  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD - 1]}
  local options
  case ${COMP_WORDS[0]##*/} in
    run_experiment.py | lpz-run-experiment)
      options="--build --out --dds --sim-dds --agent-dds --logger-dds --domain --steps --db --timeout --plot
        --agents-per-process --version --help" ;;
    plot.py | lpz-plot) options="--db --run --source --channels --heatmap --out --version --help" ;;
    lpz_log)
      if ((COMP_CWORD == 1)); then
        COMPREPLY=($(compgen -W "info check export demo --version --help" -- "$cur"))
        return
      fi
      options="--db --run --format --out --help" ;;
  esac
  case $prev in
    *dds) COMPREPLY=($(compgen -W "fastdds cyclone" -- "$cur")); return ;;
    --format) COMPREPLY=($(compgen -W "csv guilogger" -- "$cur")); return ;;
  esac
  if [[ $cur == -* ]]; then
    COMPREPLY=($(compgen -W "$options" -- "$cur"))
  else
    COMPREPLY=($(compgen -f -- "$cur"))
    compopt -o filenames 2>/dev/null
  fi
}

complete -F _lpz lpz
complete -F _lpzdds_process sim_server controller_agent logger_service robot_bridge viewer
complete -F _lpzdds_sweep lpz-sweep sweep.py
complete -F _lpzdds_script lpz-run-experiment run_experiment.py lpz-plot plot.py lpz_log
