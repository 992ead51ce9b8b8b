#!/usr/bin/env bash
# The test command: installs what is missing, then runs the suite (reduced resolutions and beams).
# Fresh clone here, 2 cores, 22 December 2026: 317 tests in 25 min 1 s, of which the discrepancy workflow's
# DEM loop on the reduced beam took 8 min 21 s; that test is marked `long` and left out of this command so that
# the suite keeps its 20-minute budget (README).
#   bash tests/run.sh            the suite, without the tests marked long
#   bash tests/run.sh -m long    the long ones (a later -m replaces the first)
#   bash tests/run.sh -k mesh    any pytest arguments
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
"$here/install_deps.sh"
cd "$here"
# --durations: the slowest tests and their times end the log (the suite must stay under 20 minutes)
exec /usr/bin/python3.11 -m pytest -q -p no:cacheprovider --durations=12 -m "not long" tests "$@"
