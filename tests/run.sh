#!/usr/bin/env bash
# The test command: installs what is missing, then runs the whole suite, the tests marked long included
# (reduced resolutions and beams; CI's budget is 30 minutes on a fresh clone here: README, 'Measured').
#   bash tests/run.sh                 every test
#   bash tests/run.sh -m "not long"   quick iteration: without the long ones (a later -m replaces none given)
#   bash tests/run.sh -k mesh         any pytest arguments
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
"$here/install_deps.sh"
cd "$here"
# --durations: the slowest tests and their times end the log (the suite must stay under 30 minutes)
exec /usr/bin/python3.11 -m pytest -q -p no:cacheprovider --durations=15 tests "$@"
