"""What every command-line entry point shares: bad input ends in one line on
stderr that names the parameter, the value and what is allowed, and exit 2."""
from __future__ import annotations

import sys

from ccpj.errors import ConfigError

EXIT_BAD_INPUT = 2
EXIT_UNSTABLE = 3
EXIT_NOT_HELD = 4
EXIT_NOT_DEPLOYED = 5
# run.json statuses that are findings of the physics, not failures of the model: a beam that cannot hold its
# shape at rest (ShapeNotHeld), a deployment that ended jammed or with its string caught (DeploymentEnded)
FINDING_STATUSES = ("not_held", "jammed", "string_caught")


class SimulationError(RuntimeError):
    """A run that went unphysical (blow-up, string out of its bore, beads sinking)."""


class ShapeNotHeld(SimulationError):
    """A finding, not a failure of the model: at rest under its own weight the beam sinks further than a
    jammed beam may (a tension too low to hold it).  The run has no curve, its run.json says "not_held"."""


class DeploymentEnded(SimulationError):
    """A finding: the deployment ended in a named state other than deployed (jammed: a joint locked unseated at
    the full tension; string_caught: the cord held in the bores).  run.json says which, with the state; no
    curve."""

    def __init__(self, state: str, message: str):
        super().__init__(message)
        self.state = state


def run_main(main, argv=None) -> int:
    try:
        return main(argv) or 0
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except DeploymentEnded as exc:
        print(f"{exc.state}: {exc}", file=sys.stderr)
        return EXIT_NOT_DEPLOYED
    except ShapeNotHeld as exc:
        print(f"not held: {exc}", file=sys.stderr)
        return EXIT_NOT_HELD
    except SimulationError as exc:
        print(f"unstable: {exc}", file=sys.stderr)
        return EXIT_UNSTABLE
