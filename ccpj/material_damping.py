"""Material damping of the bead resin, as YADE's non-viscous (Cundall) damping.

Why.  The beads are rigid clumps and their elastic energy sits in the contact
springs.  Without damping nothing but friction takes energy out of a
vibration, so every contact switch, slip or indenter bounce rings on for the
rest of the cycle: the undamped fast loading curves chatter by 8-11 % of the
force at about 300 Hz (the beam vibrating against the indenter contact).  A
resin bead loses a fraction of every strain cycle, nearly the same at every
frequency: its loss factor eta (loss tangent), the energy lost per cycle over
2 pi times the peak stored energy.

Model.  YADE's NewtonIntegrator damping lambda scales each body's unbalanced
force component by (1 -+ lambda) against its velocity: a force lambda |F|
opposing the motion, independent of the rate.  In a mode q(t) = A sin(w t)
of modal stiffness k the unbalanced force is -k q, so the energy lost per
cycle is lambda * oint k |q| |dq| = 2 lambda k A^2, against the peak stored
energy k A^2 / 2:

    eta = 2 lambda / pi,        lambda = pi eta / 2,

for every mode at every frequency: a rate-independent (hysteretic) loss, the
kind a glassy polymer has.  Two properties make it a fair stand-in for the
resin here:
  - it takes energy out of vibrations only.  Under quasi-static loading a
    bead is in equilibrium (unbalanced force ~ 0) and the damping force
    vanishes; the resin's own quasi-static hysteresis (eta times the strain
    energy in the beads) is not represented, as in the seed's FE, which has
    no material damping either;
  - its dissipation is known exactly: YADE adds lambda |F_i| |v_i| dt to
    O.energy['nonviscDamp'] for every body and axis.  Two things make that
    tally wrong unless handled (yade_scripts/protocol.py does): YADE counts
    it for bodies whose motion is imposed (the indenter: lambda x the
    indenter's work), and it uses the force *without gravity*, while the
    damping acts on the force *with* gravity (gravity enters as an
    acceleration).  The protocol sets isDamped = False on the imposed bodies
    and applies gravity as a permanent force instead.

It is applied to the strings' nodes too (the nylon's loss factor is of the
same order, and the string is not the subject of this term).

Why it is off by default (bead.loss_factor = 0 since 17 December 2026).  The
first property above does not hold in a bending cycle.  YADE's damping takes
sign(v_i) of each body's *absolute* velocity, and the beads drift with the
bending beam faster than they vibrate: 96.6 % of the dof-steps of a fast
90 deg window (4-6 mm of travel) have the sign of the drift.  So the damping
acts as a drag lambda |F_i| on the drift, F_i the unbalanced force's
high-frequency part, and its work grows with the speed.  Measured
(benchmarks/damping_drift.py, fast, bead.loss_factor 0.05): the tally
lambda sum |F_i| |v_i| dt rebuilt from the beads' and nodes' velocities
(12.0 uJ over the window, YADE's 12.1 uJ) falls to 1.4-5.7 % of itself when
v_i is taken about its running mean over 0.5-10 ms (the vibration's share),
2.9 % at 40 deg; at half the speed the window's tally is 4.7 uJ (x0.39).  It
was 42 % of the fast 90 deg loop and made that loop fall by 26 % with the
speed halved.  The cure of the chatter it was brought in for (issue 10) came
from the model instead (one contact per tip probe, version 5; probes inside
their facets, version 6): undamped, the fast cycles chatter by 0.31 % (40 deg)
and 0.82 % (90 deg), and the 90 deg loop moves by -2.2 % (fast) and -1.8 %
(default) with the speed halved (benchmarks/quasi_static.py).  The resin's loss is real, but this is not it.  The right form
is rate-independent and acts on relative motion; YADE 2023.02 has no such contact law.  A viscous dashpot
is no substitute: sized so that the 100 Hz beam mode loses 0.05, it is ~5 times critical at the top
frequency that sets the step (200 times the mode's), where leap-frog then needs omega dt < 0.2 instead of
today's 1.4 (README status, the 90 deg residual travel).  The term stays, switchable, with its own energy book.
"""
from __future__ import annotations

import math

# Loss tangent of glassy acrylate / methacrylate photopolymer resins (SLA, DLP, PolyJet) at room
# temperature, well below their glass transition (50-80 C), from dynamic mechanical analysis at about
# 1 Hz: 0.03-0.1.  The seed gives none; 0.05 is the middle of that range (the value to set
# bead.loss_factor to when the damping is wanted; the default is 0, see above).
RESIN_LOSS_FACTOR = 0.05


def newton_damping(loss_factor: float) -> float:
    """YADE's NewtonIntegrator.damping lambda that loses the loss factor eta per cycle: pi eta / 2."""
    if not 0.0 <= loss_factor < 2.0 / math.pi:
        raise ValueError(f"loss factor {loss_factor}: must be in [0, 2/pi) (lambda = pi eta / 2 < 1)")
    return 0.5 * math.pi * loss_factor


def loss_factor(newton_damping_lambda: float) -> float:
    """The inverse: eta = 2 lambda / pi."""
    return 2.0 * newton_damping_lambda / math.pi
