#!/usr/bin/env bash
# The test command: installs what is missing, then runs the whole suite
# (reduced resolutions; 22 min 37 s here on 2 cores, fresh clone, 22 December 2026, before a 2.4 min case went; see README).
#   bash tests/run.sh            all tests
#   bash tests/run.sh -k mesh    any pytest arguments
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
"$here/install_deps.sh"
cd "$here"
# --durations: the slowest tests and their times end the log (the suite must stay under 20 minutes)
exec /usr/bin/python3.11 -m pytest -q -p no:cacheprovider --durations=12 tests "$@"
