"""What every command-line entry point shares: bad input ends in one line on
stderr that names the parameter, the value and what is allowed, and exit 2."""
from __future__ import annotations

import sys

from ccpj.errors import ConfigError

EXIT_BAD_INPUT = 2
EXIT_UNSTABLE = 3
EXIT_NOT_HELD = 4


class SimulationError(RuntimeError):
    """A run that went unphysical (blow-up, string out of its bore, beads sinking)."""


class ShapeNotHeld(SimulationError):
    """A finding, not a failure of the model: at rest under its own weight the beam sinks further than a
    jammed beam may (a tension too low to hold it).  The run has no curve, its run.json says "not_held"."""


def run_main(main, argv=None) -> int:
    try:
        return main(argv) or 0
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ShapeNotHeld as exc:
        print(f"not held: {exc}", file=sys.stderr)
        return EXIT_NOT_HELD
    except SimulationError as exc:
        print(f"unstable: {exc}", file=sys.stderr)
        return EXIT_UNSTABLE
