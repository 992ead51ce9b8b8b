"""How well does YADE's integrator damp a mode of frequency omega with the resin's
non-viscous damping, as a function of omega dt?  One degree of freedom, leap-frog
as in NewtonIntegrator (v += dt f (1 - lambda sign(f v)), then x += dt v, with v the
velocity before the update), lambda = pi eta / 2 (ccpj/material_damping.py), started
at unit amplitude; printed: the largest amplitude over the last quarter of 200
periods, against the continuous-time decay exp(-pi eta 200).

The beam's stiffest modes sit at omega_max; with numerics.timestep_safety s they
run at omega_max dt = 2 s.  The figure says up to which omega dt the damping still
removes a vibration as it should (why the safety is 0.5, docs/model.md).

A second table is for a viscous dashpot (a contact law's c v on the relative velocity): the largest
stable omega dt, found by stepping, against leap-frog's closed form 2 (sqrt(1 + zeta^2) - zeta).  A
dashpot that gives a mode omega_max / RATIO the loss factor eta is zeta = eta / 2 x RATIO at omega_max
(RATIO = 200 for the 100 Hz beam mode at today's step: why it is no cure, README status, 90 deg residual).

    /usr/bin/python3.11 benchmarks/damped_leapfrog.py [--loss-factor 0.05] [--ratio 200]
"""
import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from ccpj.material_damping import newton_damping  # noqa: E402

PERIODS = 200


def amplitude_after(omega_dt: float, lam: float) -> float:
    dt, x, v = omega_dt, 1.0, 0.0                  # omega = 1
    steps = int(PERIODS * 2 * math.pi / dt)
    tail = np.empty(steps)
    for n in range(steps):
        f = -x
        v += dt * f * (1.0 - lam * np.sign(f * v))
        x += dt * v
        tail[n] = abs(x)
    return float(tail[-steps // 4:].max())


def viscous_grows(omega_dt: float, zeta: float, steps: int = 20000) -> bool:
    """Leap-frog with a dashpot on the velocity before the update, as a contact law sees it (omega = 1)."""
    dt, x, v = omega_dt, 1.0, 0.0
    for _ in range(steps):
        v += dt * (-x - 2.0 * zeta * v)
        x += dt * v
        if abs(x) > 1e6:
            return True
    return abs(x) > 10.0


def viscous_limit(zeta: float) -> float:
    """The largest omega dt at which the damped oscillator does not grow (bisection on stepping)."""
    lo, hi = 0.0, 2.0
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if viscous_grows(mid, zeta) else (mid, hi)
    return lo


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--loss-factor", type=float, default=0.05, help="bead.loss_factor (default 0.05)")
    ap.add_argument("--ratio", type=float, default=200.0,
                    help="omega_max over the frequency of the mode the dashpot is sized for (default 200)")
    args = ap.parse_args()
    lam = newton_damping(args.loss_factor)
    exact = math.exp(-math.pi * args.loss_factor * PERIODS)
    print(f"loss factor {args.loss_factor} (lambda {lam:.4f}); continuous time after {PERIODS} periods: {exact:.1e}")
    print(f"{'omega dt':>9}{'safety':>8}{'amplitude':>12}")
    for wdt in (0.2, 0.4, 0.6, 0.8, 1.0, 1.1, 1.2, 1.3, 1.4, 1.6, 1.8, 1.9):
        print(f"{wdt:9.1f}{wdt / 2:8.2f}{amplitude_after(wdt, lam):12.2e}")
    sized = 0.5 * args.loss_factor * args.ratio
    print(f"\nviscous dashpot: largest stable omega dt (a dashpot giving a mode {args.ratio:g} times slower the loss "
          f"factor {args.loss_factor} is zeta = {sized:.2f} at omega_max)")
    print(f"{'zeta':>9}{'stepped':>10}{'formula':>10}{'safety':>8}")
    for zeta in sorted({0.0, 0.1, 0.5, 1.0, 2.0, round(sized, 3)}):
        lim = viscous_limit(zeta)
        print(f"{zeta:9.3f}{lim:10.4f}{2 * (math.sqrt(1 + zeta ** 2) - zeta):10.4f}{lim / 2:8.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
