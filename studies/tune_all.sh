#!/usr/bin/env bash
# Tune the contact-aware ABSMC-PID and the Cartesian impedance baseline on the wall scenario of
# the thesis arm and every example-robot-data arm the wall fits, with the same budget, seeds and
# payloads, and run each best.toml. Rerunning continues every study (nothing finished runs
# again). ARMS and KINDS (environment) choose a subset.
#
#   studies/tune_all.sh [OUT] [extra tune options, e.g. --trials 40 --workers 2]
#   ARMS="panda ur5" KINDS=aware studies/tune_all.sh OUT --trials 100 --workers 1
#
# OUT defaults to out/tune-all; per arm: OUT/ARM/aware, OUT/ARM/cartesian (the studies) and
# OUT/ARM/aware-best, OUT/ARM/cartesian-best (run best.toml: variable.npz is the tuned law,
# constant.npz the constant c_2 with the thesis gains on the same run).
set -euo pipefail
out=${1:-out/tune-all}
shift || true
here=$(cd "$(dirname "$0")" && pwd)
read -r -a arms <<< "${ARMS:-cool_arm_3dof panda panda_collision ur3 ur3_gripper ur3_limited ur5 ur5_gripper ur5_limited ur10 ur10_limited kinova z1 xarm7 tiago_pro finger_edu}"
read -r -a kinds <<< "${KINDS:-aware cartesian}"
for arm in "${arms[@]}"; do
  for kind in "${kinds[@]}"; do
    file=$here/tune_wall.toml
    [[ $kind == cartesian ]] && file=$here/tune_wall_cartesian.toml
    start=$(date +%s)
    hybrid-impedance tune "$file" --out "$out/$arm/$kind" --set "base.robot=$arm" "$@"
    echo "$arm $kind: tuned in $(( $(date +%s) - start )) s" | tee -a "$out/times.txt"
    if [[ -f $out/$arm/$kind/best.toml ]]; then
      hybrid-impedance run "$out/$arm/$kind/best.toml" --out "$out/$arm/$kind-best"
    fi
  done
done
