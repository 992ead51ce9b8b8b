#!/usr/bin/env bash
# The main job: the core reproduction of the seed's numerical side, then the report.
#   ./run_all.sh            the core at default resolution (about 20 min here): bead meshes, bending at
#                           40 and 90 deg (50 N), the tensile and compressive tests, Table S2, the string
#                           laws, the rigid-bead model and its cross-check with the 40 deg DEM beam
#   ./run_all.sh --quick    the core at fast resolution, the self-deployment study at 50 N, one cubic cell of
#                           the lattice through every stage, and the quick rows of the sweeps
#   ./run_all.sh --full     the core, then the seed's parametric sweeps at default resolution, Fig. S34's
#                           DEM runs, the 2x2x2 lattice and the discrepancy workflow's study (hours: it says
#                           how many first)
#   --force                 rerun cases whose outputs are complete (otherwise they are reused)
#   --screenshot            also render reports/index.png with headless Chromium (installs it if missing)
#   --no-sweeps, --no-discrepancy   leave those parts out of --full (or the sweeps out of --quick)
# One line per step on the terminal (step k of n, elapsed, about how long is left); each step's own
# output goes to reports/logs/<step>.log.  Exit status: 0 when every case ran, 1 when any failed (after
# the report is written; its last line says how many and where to look), 2 on a bad option.
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here"
PY=/usr/bin/python3.11
quick=""; force=""; screenshot=""; full=""; sweeps=1; disc=1
for a in "$@"; do
  case "$a" in
    --quick) quick="--quick" ;;
    --full) full=1 ;;
    --force) force="--force" ;;
    --screenshot) screenshot=1 ;;
    --no-sweeps) sweeps="" ;;
    --no-discrepancy) disc="" ;;
    *) echo "run_all.sh: unknown option '$a' (allowed: --quick, --full, --force, --screenshot, --no-sweeps, --no-discrepancy)" >&2; exit 2 ;;
  esac
done
if [[ -n "$quick" && -n "$full" ]]; then
  echo "run_all.sh: --quick and --full exclude each other (--quick: fast resolution; --full: default, with the long parts)" >&2; exit 2
fi
"$here/install_deps.sh" || exit 1
[[ -n "$screenshot" ]] && { "$here/install_deps.sh" --with-chromium || exit 1; }

runs="runs"; res="default"
[[ -n "$quick" ]] && { runs="runs/quick"; res="fast"; }
logs="reports/logs"; mkdir -p "$logs"
# a case finished by one step under one name is read by the next that needs it (ccpj/run_index.py)
export CCPJ_RUN_INDEX="$runs/.by_config"

# The steps, each "name|expected seconds|command".  The expected times are this machine's (2 cores),
# measured on a fresh clone (README); they only scale the estimate of the time left.
steps=()
add() { steps+=("$1|$2|$3"); }
if [[ -n "$quick" ]]; then e=(5 90 200 120 200 60); else e=(5 80 140 160 530 55); fi
add "bead meshes" "${e[0]}" "for a in 40 90; do $PY bead_meshes/generate.py --cone-angle \$a --out bead_meshes/bead_a\$a.stl || exit 1; done"
add "bending at 40 and 90 deg, 50 N ($runs)" "${e[1]}" "$PY yade_scripts/study.py $quick $force --runs $runs"
add "tensile and compressive tests ($runs/axial)" "${e[2]}" "$PY studies/axial_physics.py --resolution $res --runs $runs/axial $force"
add "Table S2: 40 deg, 50 N, bead friction 0.10/0.15/0.20 ($runs/table_s2)" "${e[3]}" "$PY studies/table_s2.py --resolution $res --runs $runs/table_s2"
add "string laws: Fig. S22 and the laws in the beam ($runs/string_laws)" "${e[4]}" "$PY studies/string_laws.py --resolution $res --runs $runs/string_laws"
add "rigid-bead model (Text S8) against the 40 deg DEM beam (reports/rigid_cross_check)" "${e[5]}" \
    "$PY theory/cross_check.py --run $runs/bending_a40_50N --out reports/rigid_cross_check"
rm -f reports/deployment_section.html        # written again below when this job deploys
if [[ -n "$quick" || -n "$full" ]]; then
  add "self-deployment at 40 and 90 deg, hanging and lying; bending from the deployed beam ($runs/deployment)" \
      "$([[ -n "$quick" ]] && echo 600 || echo 5400)" \
      "$PY studies/deployment.py --resolution $res ${quick:+--quick} $force --runs $runs/deployment --section reports/deployment_section.html"
fi
rm -f reports/lattice_section.html           # written again below when this job runs the lattice
if [[ -n "$quick" || -n "$full" ]]; then
  # --quick: one cubic cell through every stage; --full: one cell and the 2x2x2 lattice (issue 33)
  add "cubic lattice: deploy, weight, collapse, redeploy ($runs/lattice)" "$([[ -n "$quick" ]] && echo 150 || echo 3600)" \
      "$PY studies/lattice_scale.py --resolution fast --cells 1 ${full:+2} --stages deploy,load,collapse,redeploy $force --runs $runs/lattice --section reports/lattice_section.html"
fi
# issue 42: the main job and --quick ring the tuning table's quick rows (20, 50, 120 N, 1 mm, fast: its page in
# reports/), --full the whole table and the stepped sine (docs/vibration.md)
if [[ -n "$full" ]]; then
  add "vibration: ring-downs, the cord's tuning, the frequency response ($runs/vibration)" 1800 \
      "$PY studies/vibration.py --runs $runs/vibration --section reports/vibration_section.html"
else
  add "vibration: the tuning table's quick rows ($runs/vibration_quick)" 400 \
      "$PY studies/vibration.py --quick --runs $runs/vibration_quick --docs reports/vibration_quick.md --section reports/vibration_section.html"
fi
# issue 44: the main job and --quick write the design chart's page from the stored fast chart (its runs are
# studies/tunability.py's, about 30 min); --full runs the chart at default resolution
rm -f reports/tunability_section.html
if [[ -n "$full" ]]; then
  add "the tunability chart at default resolution ($runs/tunability, reports/tunability_default.md)" 3000 \
      "$PY studies/tunability.py --resolution default --skip-validation --runs $runs/tunability --docs reports/tunability_default.md --section reports/tunability_section.html"
else
  add "the tunability chart and the inverse design, from the stored fast chart (reports/tunability.md)" 190 \
      "$PY studies/tunability.py --stored --docs reports/tunability.md --section reports/tunability_section.html"
fi
if [[ -n "$quick" && -n "$sweeps" ]]; then
  add "parametric sweeps, quick rows at fast resolution ($runs/sweeps, Dask local cluster)" 500 \
      "$PY -m sweep.studies --quick $force --out $runs/sweeps"
fi
if [[ -n "$full" ]]; then
  # what they cost here (README): every sweep row at default resolution on 2 cores, Fig. S34's four DEM
  # runs, the discrepancy study's eight cases at fast resolution from a fresh cache
  [[ -n "$sweeps" ]] && add "parametric sweeps, every row at default resolution ($runs/sweeps, Dask local cluster)" 14400 \
      "$PY -m sweep.studies $force --out $runs/sweeps"
  add "Fig. S34: the 40 deg beam at bead moduli 0.571-100 GPa, against the rigid-bead model (runs/fig_s34)" 2400 \
      "$PY yade_scripts/study.py --study fig_s34 --quick $force --runs runs/fig_s34 && $PY theory/cross_check.py --runs runs/fig_s34 --out reports/fig_s34"
  [[ -n "$disc" ]] && add "discrepancy workflow study ($runs/discrepancy)" 8400 "$PY -m discrepancy.study --out $runs/discrepancy"
  # the stored open FE beams (fe_reference/beam/results) against the DEM of each, chain and tendon cords
  add "the open FE beam against the DEM of the same beam (runs/beam_fe_reference, docs/beam_fe_reference.md)" 400 \
      "$PY studies/beam_fe_reference.py --runs runs/beam_fe_reference"
fi
add "metrics and report (reports/index.html)" 55 "report"

n=${#steps[@]}
total=0; for s in "${steps[@]}"; do IFS='|' read -r _ sec _ <<<"$s"; total=$((total + sec)); done
if [[ -n "$full" ]]; then
  echo "run_all.sh --full: $n steps, about $((total / 3600)) h $(((total % 3600) / 60)) min here from a fresh cache (the sweeps ~4 h, Fig. S34 ~40 min, the discrepancy study ~2.3 h); cached cases are reused"
else
  echo "run_all.sh${quick:+ --quick}: $n steps, about $(((total + 59) / 60)) min here from a fresh cache"
fi

report() {
  ok_runs=()
  for d in "$runs"/*/; do
    [[ -f "$d/curve.csv" ]] && ok_runs+=("$d")   # the sweeps' and benchmarks' cases have their metrics already
  done
  if [[ ${#ok_runs[@]} -gt 0 ]]; then $PY postprocess/metrics.py "${ok_runs[@]}" || return 1; fi
  sections=()
  if ls "$runs"/sweeps/*/results.csv >/dev/null 2>&1; then
    $PY -m sweep.report --sweeps "$runs/sweeps" --out reports --section || return 1
    sections+=(--section reports/sweeps_section.html)
  fi
  [[ -f reports/deployment_section.html ]] && sections+=(--section reports/deployment_section.html)
  [[ -f reports/lattice_section.html ]] && sections+=(--section reports/lattice_section.html)
  [[ -f reports/vibration_section.html ]] && sections+=(--section reports/vibration_section.html)
  [[ -f reports/tunability_section.html ]] && sections+=(--section reports/tunability_section.html)
  $PY postprocess/report.py --runs "$runs" --out reports "${sections[@]}" || return 1
  # the headline table the README links to is the default run's; a quick run's stays in reports/
  results="docs/results.md"; [[ -n "$quick" ]] && results="reports/results.md"
  $PY studies/results.py --runs "$runs" --reports reports --out "$results" || return 1
  if [[ -n "$screenshot" ]]; then
    # the page as a user sees it; no profile, no network, no GPU
    chromium --headless --no-sandbox --disable-gpu --no-first-run --disable-background-networking \
      --disable-component-update --disable-sync --hide-scrollbars --window-size=1280,2600 \
      --user-data-dir="$(mktemp -d)" --screenshot="$here/reports/index.png" "file://$here/reports/index.html" \
      || { echo "chromium could not render reports/index.html"; return 1; }
  fi
}

t0=$(date +%s); done_expected=0; failed_steps=()
clock() { printf '%d:%02d' $(($1 / 60)) $(($1 % 60)); }
k=0
for s in "${steps[@]}"; do
  k=$((k + 1))
  IFS='|' read -r name sec cmd <<<"$s"
  now=$(($(date +%s) - t0))
  # time left: the expected seconds still to go, scaled by how this run has kept to the expectations so far
  left=$((total - done_expected))
  # (once a minute of the expected work is done: the first seconds say nothing of the machine's pace)
  if [[ $done_expected -ge 60 && $now -gt 0 ]]; then left=$((left * now / done_expected)); fi
  log="$logs/$(printf '%02d' "$k")_$(echo "$name" | tr -cs 'A-Za-z0-9' '_' | cut -c1-40 | sed 's/_$//').log"
  echo "[$k/$n] $name | elapsed $(clock "$now") | about $(clock "$left") left | log $log"
  if [[ "$cmd" == "report" ]]; then report >"$log" 2>&1; else bash -c "$cmd" >"$log" 2>&1; fi
  rc=$?
  [[ $rc -ne 0 ]] && { failed_steps+=("$name"); echo "      step failed (exit $rc): see $log"; }
  done_expected=$((done_expected + sec))
done

# The cases: every run.json in the folders this job writes ("failed": a run the model could not complete,
# a blow-up, the drift guard, a string out of its bore).  The discrepancy study's own model runs are not
# counted: its calibration probes values a beam may not hold, and says so in its result.
case_dirs=("$runs/bending_a40_50N" "$runs/bending_a90_50N" "$runs/axial" "$runs/table_s2" "$runs/string_laws")
[[ -n "$sweeps" && ( -n "$quick" || -n "$full" ) ]] && case_dirs+=("$runs/sweeps")
[[ -n "$full" ]] && case_dirs+=("runs/fig_s34")
[[ -n "$quick" || -n "$full" ]] && case_dirs+=("$runs/deployment")
summary=$($PY - "${case_dirs[@]}" <<'EOF'
import json, sys
from pathlib import Path
sys.path.insert(0, ".")
from ccpj.cli import FINDING_STATUSES
recs = sorted(p for d in sys.argv[1:] if Path(d).is_dir() for p in Path(d).rglob("run.json"))
failed, findings = [], []
for p in recs:
    try:
        st = json.loads(p.read_text()).get("status")
    except (OSError, ValueError):
        st = "unreadable"
    if st in FINDING_STATUSES:      # cannot hold its shape at rest, or a jammed deployment: a result, in the report
        findings.append(str(p.parent))
    elif st != "ok":
        failed.append(f"{p.parent} ({st})")
print(len(recs), len(failed), len(findings))
for f in failed[:20]:
    print(f)
EOF
)
read -r n_cases n_failed n_findings <<<"$(head -1 <<<"$summary")"
[[ "$n_findings" != "0" ]] && echo "run_all.sh: $n_findings finding(s): beams that cannot hold their shape at rest, deployments that jam (not failed runs: the report lists them)"
elapsed=$(($(date +%s) - t0))
if [[ ${#failed_steps[@]} -gt 0 || "$n_failed" != "0" ]]; then
  tail -n +2 <<<"$summary" | sed 's/^/  failed: /'
  echo "run_all.sh: $n_failed of $n_cases cases failed and ${#failed_steps[@]} of $n steps failed in $(clock "$elapsed"); see reports/index.html (Failed runs) and reports/logs/"
  exit 1
fi
echo "run_all.sh: all $n_cases cases ran and all $n steps ok in $(clock "$elapsed"); report: reports/index.html"
