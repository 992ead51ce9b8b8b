#!/usr/bin/env bash
# The main job: bead meshes, the default study (bending at 40 and 90 deg, 50 N),
# the tensile and compressive tests and the string laws (issue 11), Table S2 (issue 10), the sweeps,
# the discrepancy study, metrics, figures and reports/index.html + reports/summary.csv.
#   ./run_all.sh            default resolution
#   ./run_all.sh --quick    fast resolution (minutes)
#   ./run_all.sh --force    rerun cases whose outputs are complete
#   ./run_all.sh --screenshot   also render reports/index.png with headless Chromium
#                               (installs Debian's chromium if it is missing)
#   ./run_all.sh --no-sweeps    skip the seed's parametric sweeps (sweep/tables/, on Dask)
#   ./run_all.sh --no-discrepancy  skip the discrepancy workflow's study (hidden effects, Table S2;
#                               about 2-2.5 h at fast resolution from a fresh cache: eight cases, the
#                               two-effect one about 40 min of it; not part of --quick)
# The sweeps run every row of sweep/tables/*.csv at default resolution (hours
# on 2 cores); --quick runs the rows marked quick at fast resolution.
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here"
"$here/install_deps.sh" || exit 1
PY=/usr/bin/python3.11
quick=""; force=""; screenshot=""; sweeps=1; disc=1
for a in "$@"; do
  case "$a" in
    --quick) quick="--quick" ;;
    --force) force="--force" ;;
    --screenshot) screenshot=1 ;;
    --no-sweeps) sweeps="" ;;
    --no-discrepancy) disc="" ;;
    *) echo "run_all.sh: unknown option '$a' (allowed: --quick, --force, --screenshot, --no-sweeps, --no-discrepancy)" >&2; exit 2 ;;
  esac
done
runs="runs"; [[ -n "$quick" ]] && runs="runs/quick"

echo "== bead meshes"
for a in 40 90; do $PY bead_meshes/generate.py --cone-angle "$a" --out "bead_meshes/bead_a${a}.stl" || exit 1; done

echo "== study ($runs)"
$PY yade_scripts/study.py $quick $force --runs "$runs"
study_rc=$?

res="default"; [[ -n "$quick" ]] && res="fast"
echo "== tensile and compressive tests ($runs/axial, $res resolution)"
$PY benchmarks/axial_physics.py --resolution "$res" --runs "$runs/axial" $force || study_rc=1
echo "== Table S2: 40 deg, 50 N, bead-bead friction 0.10/0.15/0.20 ($runs/table_s2, $res resolution)"
$PY benchmarks/table_s2.py --resolution "$res" --runs "$runs/table_s2" || study_rc=1
echo "== string laws: Fig. S22, the hysteretic string, the laws in the beam ($runs/string_laws)"
$PY benchmarks/string_laws.py --resolution "$res" --runs "$runs/string_laws" || study_rc=1

if [[ -n "$sweeps" ]]; then
  echo "== parametric sweeps ($runs/sweeps, Dask local cluster)"
  $PY -m sweep.studies $quick $force --out "$runs/sweeps" || exit 1
fi

if [[ -n "$disc" && -z "$quick" ]]; then
  echo "== discrepancy workflow study ($runs/discrepancy)"
  $PY -m discrepancy.study --out "$runs/discrepancy" || exit 1
fi

echo "== metrics"
ok_runs=()
for d in "$runs"/*/; do
  [[ -f "$d/curve.csv" ]] && ok_runs+=("$d")   # the sweeps' cases have their metrics already
done
metrics_rc=0
if [[ ${#ok_runs[@]} -gt 0 ]]; then $PY postprocess/metrics.py "${ok_runs[@]}" || metrics_rc=$?; fi

echo "== report"
sections=()
if [[ -d "$runs/sweeps" ]] && ls "$runs"/sweeps/*/results.csv >/dev/null 2>&1; then
  $PY -m sweep.report --sweeps "$runs/sweeps" --out reports --section >/dev/null || exit 1
  sections+=(--section reports/sweeps_section.html)
fi
$PY postprocess/report.py --runs "$runs" --out reports "${sections[@]}" || exit 1
if [[ -n "$screenshot" ]]; then
  echo "== screenshot (reports/index.png)"
  "$here/install_deps.sh" --with-chromium || exit 1
  # the page as a user sees it; no profile, no network, no GPU
  chromium --headless --no-sandbox --disable-gpu --no-first-run --disable-background-networking \
    --disable-component-update --disable-sync --hide-scrollbars --window-size=1280,2600 \
    --user-data-dir="$(mktemp -d)" --screenshot="$here/reports/index.png" "file://$here/reports/index.html" \
    >/dev/null 2>&1 || { echo "run_all.sh: chromium could not render reports/index.html" >&2; exit 1; }
fi
if [[ $study_rc -ne 0 || $metrics_rc -ne 0 ]]; then
  echo "run_all.sh: some runs failed; see reports/index.html" >&2
  exit 1
fi
