"""What every command-line entry point shares: bad input ends in one line on
stderr that names the parameter, the value and what is allowed, and exit 2."""
from __future__ import annotations

import sys

from ccpj.errors import ConfigError

EXIT_BAD_INPUT = 2
EXIT_UNSTABLE = 3


class SimulationError(RuntimeError):
    """A run that went unphysical (blow-up, string out of its bore, beads sinking)."""


def run_main(main, argv=None) -> int:
    try:
        return main(argv) or 0
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SimulationError as exc:
        print(f"unstable: {exc}", file=sys.stderr)
        return EXIT_UNSTABLE
