#!/usr/bin/env bash
# The main job: bead meshes, the default study (bending at 40 and 90 deg, 50 N),
# metrics, figures and reports/index.html + reports/summary.csv.
#   ./run_all.sh            default resolution
#   ./run_all.sh --quick    fast resolution (minutes)
#   ./run_all.sh --force    rerun cases whose outputs are complete
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here"
"$here/install_deps.sh" || exit 1
PY=/usr/bin/python3.11
quick=""; force=""
for a in "$@"; do
  case "$a" in
    --quick) quick="--quick" ;;
    --force) force="--force" ;;
    *) echo "run_all.sh: unknown option '$a' (allowed: --quick, --force)" >&2; exit 2 ;;
  esac
done
runs="runs"; [[ -n "$quick" ]] && runs="runs/quick"

echo "== bead meshes"
for a in 40 90; do $PY bead_meshes/generate.py --cone-angle "$a" --out "bead_meshes/bead_a${a}.stl" || exit 1; done

echo "== study ($runs)"
$PY yade_scripts/study.py $quick $force --runs "$runs"
study_rc=$?

echo "== metrics"
ok_runs=()
for d in "$runs"/*/; do
  [[ -f "$d/curve.csv" ]] && ok_runs+=("$d")
done
metrics_rc=0
if [[ ${#ok_runs[@]} -gt 0 ]]; then $PY postprocess/metrics.py "${ok_runs[@]}" || metrics_rc=$?; fi

echo "== report"
$PY postprocess/report.py --runs "$runs" --out reports || exit 1
if [[ $study_rc -ne 0 || $metrics_rc -ne 0 ]]; then
  echo "run_all.sh: some runs failed; see reports/index.html" >&2
  exit 1
fi
