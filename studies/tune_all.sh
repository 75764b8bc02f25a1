#!/usr/bin/env bash
# Tune the contact-aware ABSMC-PID and the Cartesian impedance baseline on the wall scenario of
# the thesis arm and every arm the README lists, with the same budget, seeds and payloads, and
# run each best.toml. Rerunning continues every study (nothing finished runs again).
#
#   studies/tune_all.sh [OUT] [extra tune options, e.g. --trials 40 --workers 2]
#
# OUT defaults to out/tune-all; per arm: OUT/ARM/aware, OUT/ARM/cartesian (the studies) and
# OUT/ARM/aware-best, OUT/ARM/cartesian-best (run best.toml: variable.npz is the tuned law,
# constant.npz the constant c_2 with the thesis gains on the same run).
set -euo pipefail
out=${1:-out/tune-all}
shift || true
here=$(cd "$(dirname "$0")" && pwd)
arms=(cool_arm_3dof panda ur5 kinova z1 xarm7 ur10)
for arm in "${arms[@]}"; do
  for kind in aware cartesian; do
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
