#!/usr/bin/env bash
# The hand-written estimators against Ceres on real data, as issue #37 measures them:
# homeward-replay learn over a dataset with refinement.solver schur and ceres (and, with
# --pose-refiner, vo.refine.solver analytic and ceres as well), interleaved RUNS times so that
# the machine's load falls on both alike; prints each run's window time and drift, then the
# medians and the speed ratio.
# Usage: scripts/compare_solvers.sh [--pose-refiner] DATASET GROUND_TRUTH [RUNS]
#   e.g. scripts/compare_solvers.sh kitti:../shared/data/kitti_odometry_seq1 \
#          ../shared/data/kitti_odometry_seq1/poses.txt 3
set -euo pipefail
both_refiners=0
if [ "${1:-}" = "--pose-refiner" ]; then
  both_refiners=1
  shift
fi
dataset="$1"
truth="$2"
runs="${3:-3}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
replay="${HOMEWARD_BUILD_DIR:-$root/build}/bin/homeward-replay"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT

solvers=(schur ceres)
for solver in "${solvers[@]}"; do
  refiner=analytic
  [ "$both_refiners" -eq 1 ] && [ "$solver" = ceres ] && refiner=ceres
  printf 'refinement:\n  solver: %s\nvo:\n  refine:\n    solver: %s\n' "$solver" "$refiner" \
    >"$scratch/$solver.yaml"
done

printf '%-6s %-4s %14s %14s %18s %14s\n' solver run "window ms" "window CPU ms" \
  "pose refine ms" "drift %"
for run in $(seq 1 "$runs"); do
  for solver in "${solvers[@]}"; do
    out="$scratch/$solver-$run.txt"
    "$replay" learn --dataset "$dataset" --ground-truth "$truth" --config "$scratch/$solver.yaml" \
      --trajectory "$scratch/$solver-$run.tum" --map "$scratch/map-$solver-$run" >"$out" 2>&1
    # "windowed refinement by the S solver: N runs, median X ms, p99 Y ms, CPU Z ms per window"
    window=$(sed -n 's/.*refinement by the .* solver: .* median \([0-9.]*\) ms, p99.*/\1/p' "$out")
    cpu=$(sed -n 's/.* CPU \([0-9.]*\) ms per window.*/\1/p' "$out")
    pose=$(awk '/^pose refinement / {print $3}' "$out")
    drift=$(sed -n 's/^drift (refined map[^)]*): .*(\([0-9.]*\)%).*/\1/p' "$out" | head -1)
    printf '%-6s %-4s %14s %14s %18s %14s\n' "$solver" "$run" "$window" "$cpu" "$pose" "$drift"
    echo "$solver $window $cpu $pose $drift" >>"$scratch/table"
  done
done

median() { sort -n | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
for column in 2 3 4 5; do
  for solver in "${solvers[@]}"; do
    awk -v s="$solver" -v c="$column" '$1 == s {print $c}' "$scratch/table" | median \
      >"$scratch/median-$solver-$column"
  done
done
printf 'median  schur: window %s ms (CPU %s ms), pose refinement %s ms, drift %s%%\n' \
  "$(cat "$scratch/median-schur-2")" "$(cat "$scratch/median-schur-3")" \
  "$(cat "$scratch/median-schur-4")" "$(cat "$scratch/median-schur-5")"
printf 'median  ceres: window %s ms (CPU %s ms), pose refinement %s ms, drift %s%%\n' \
  "$(cat "$scratch/median-ceres-2")" "$(cat "$scratch/median-ceres-3")" \
  "$(cat "$scratch/median-ceres-4")" "$(cat "$scratch/median-ceres-5")"
awk -v a="$(cat "$scratch/median-ceres-3")" -v b="$(cat "$scratch/median-schur-3")" \
  -v da="$(cat "$scratch/median-ceres-5")" -v db="$(cat "$scratch/median-schur-5")" \
  'BEGIN {printf "the hand-written solver is %.2fx faster per window (CPU); drift differs by %.2f percentage points\n", a / b, (db > da ? db - da : da - db)}'
