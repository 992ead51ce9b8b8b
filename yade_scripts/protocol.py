"""The shared core of the seed's tests, run as YADE simulations.

    engines  ->  pretension (pull the string end to test.pretension_N, hold)
             ->  settle under gravity (damped, until at rest)
             ->  the test's own strokes (bending.py: the indenter 20 mm down and back;
                 axial.py: the crosshead on the tip bead, tensile 1 mm out, compressive 0.5 mm in)

What the state is (energies, contacts, overlaps, the string in the bores, friction by pair) is read by
monitor.py; this file drives.  The simulation is driven from Python in chunks of steps: between chunks the
protocol sets the prescribed velocities, records a sample and runs the
stability checks.  A check that fails raises SimulationError: the caller
writes no curve.  A string law other than linear is applied after every step
(string_elements.py).

Energy books of the cycle (all in J, from the start of loading):
    W_load = dU_bead_contacts + dU_string + dU_guides_indenter + dU_gravity
             + D_friction + D_damping + D_string + dK
W_load (column indenter_work_J: the indenter's, or the crosshead's) is the sum over
samples of the force averaged over a sample's steps times the travel over them (each
step's force times its move: the integrator's own work); elastic energies are 0.5 F^2 / k summed over the contacts
(the string law's own potential for a non-linear string); D_friction is YADE's
plastDissip, D_string the hysteretic string's.
"""
from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass

import numpy as np

from yade_env import O, wrapper, yade_log_off

from ccpj.cli import ShapeNotHeld, SimulationError
from beam_assembly import GRAVITY, Beam
from ccpj.stroke import Cruise, cruise_speed, stroke_speed
from ccpj.material_damping import newton_damping
from ccpj.string_law import axial_law
from string_elements import StringElements, needs_string_update
from timestep import TimeStep
from monitor import PAIR_CLASSES, FrictionByPair, Monitor

from yade.minieigenHP import Vector3 as V3  # noqa: E402

# stability limits (issue 3)
MAX_TIP_SAG = 0.5e-3                 # m, after pretension under self-weight
MAX_TENSION_MISMATCH = 0.02          # tip vs base, at rest
PULL_DAMPING = 0.3                   # NewtonIntegrator's damping while the string is pulled and the beam settles
PULL_TOLERANCE = 0.002               # the pretension pull ends within this fraction of the target ...
REST_TOLERANCE = 0.005               # ... and resumes, at most TOP_UPS times, when the settled beam's tension is
TOP_UPS = 2                          # farther than this from it (chosen: 0.25 N at 50 N, a motor's force control)
MAX_BEAD_SPEED = 2.0                 # m/s: anything faster is a blow-up here
TIMESTEP_RECHECK_SAMPLES = 10       # samples between re-evaluations of the step (timestep.py): ~0.5 mm of travel ...
TIMESTEP_RECHECK_TRAVEL = 0.5e-3     # m: ... or this much travel, whichever comes first (the cruise's samples lie farther apart)
# the loading stroke's fractions at which output.contact_maps records every probe contact (20 mm: 0, 5, 10, 20 mm)
CONTACT_MAP_FRACTIONS = (0.0, 0.25, 0.5, 1.0)
ENERGY_DRIFT_FLOOR = 5e-3            # J: below this much loading work the books' relative residual is noise (a 1 mm cycle: ~1 mJ)


def make_engines(cfg: dict) -> None:
    """The explicit engine list (set before any string connection is created)."""
    O.engines = [
        wrapper.ForceResetter(),
        wrapper.InsertionSortCollider([wrapper.Bo1_Sphere_Aabb(), wrapper.Bo1_Facet_Aabb(),
                                       wrapper.Bo1_GridConnection_Aabb()], verletDist=0.1e-3),
        wrapper.InteractionLoop(
            [wrapper.Ig2_Facet_Sphere_ScGeom(), wrapper.Ig2_GridNode_GridNode_GridNodeGeom6D(),
             wrapper.Ig2_Sphere_GridConnection_ScGridCoGeom()],
            [wrapper.Ip2_FrictMat_FrictMat_FrictPhys(),
             wrapper.Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, setCohesionOnNewContacts=False)],
            [wrapper.Law2_ScGeom_FrictPhys_CundallStrack(sphericalBodies=False),  # torques from the contact point: facets are not spheres
             wrapper.Law2_ScGeom6D_CohFrictPhys_CohesionMoment(),
             wrapper.Law2_ScGridCoGeom_FrictPhys_CundallStrack()]),
        # gravity comes as permanent forces (Beam.set_gravity), damping as the resin's loss factor (cycle)
        wrapper.NewtonIntegrator(gravity=V3(0, 0, 0), damping=0.0, label="newton"),
    ]


def newton():
    return [e for e in O.engines if isinstance(e, wrapper.NewtonIntegrator)][0]


# ---------------------------------------------------------------- state
@dataclass
class Sample:
    time_s: float
    phase: str
    displacement_mm: float
    force_N: float
    string_tension_N: float
    tip_tension_N: float
    tip_deflection_mm: float
    max_probe_overlap_mm: float
    max_overlap_to_half_space: float
    max_overlap_to_probe_radius: float
    bead_contact_energy_J: float
    string_energy_J: float
    other_elastic_energy_J: float
    gravity_energy_J: float
    kinetic_energy_J: float
    friction_dissipation_J: float
    damping_dissipation_J: float
    string_dissipation_J: float = 0.0
    indenter_work_J: float = 0.0
    probes_on_two_facets: int = 0      # probes with more than one contact (each is built to have one)
    # output.friction_by_pair: friction by contact pair, estimated sample by sample (FrictionByPair); nan when off
    friction_bead_bead_J: float = math.nan
    friction_string_bore_J: float = math.nan
    friction_indenter_bead_J: float = math.nan


# ------------------------------------------------------------ protocol
class BeamTest:
    """What every test shares: the time step, the string law, pretension and settling,
    the strokes of a driven body, the samples with their checks, the energy books.
    A test names the body it drives and how (``drive``), and its strokes (``cycle``)."""

    gravity_axis = 2                 # -z: the cantilever of the bending rig
    drift_floor = ENERGY_DRIFT_FLOOR  # J: the smallest loading work the drift guard measures against
    # tip against base tension at rest: a cord threaded straight through seated beads; a deployed one has slid
    # through the bores round its kinks and keeps their capstan loss (deployment.py sets its own)
    tension_mismatch_limit = MAX_TENSION_MISMATCH

    def __init__(self, cfg: dict, beam: Beam, progress=None, vtk=None):
        self.cfg, self.beam = cfg, beam
        self.si = beam.si                   # the SI values the run reads (cfg: the string law's own section)
        self.mon = Monitor(beam)
        self.progress = progress or (lambda msg: None)
        self.vtk = vtk
        self.checks: dict = {}
        self.samples: list[Sample] = []
        self.contact_maps: list[dict] = []      # output.contact_maps (BeamTest._contact_map)
        self._maps_done: set = set()            # the states already mapped
        self.string = None
        if needs_string_update(cfg["string"]):
            self.string = StringElements(beam, planned_tension_N=self.si.pretension)
            self.mon.string_elements = self.string
        self.timestep = TimeStep(beam)          # sets O.dt
        self.checks["timestep"] = self.timestep.record
        self.tip_rest = self.mon.tip_height(self.gravity_axis)    # retaken once the string is pulled
        self.anchor_x0 = beam.cord.anchor_x0 if beam.cord is not None else O.bodies[beam.anchor_id].state.pos[0]
        # the load cell: which body, along which world axis, moving which way (set by drive())
        self.driven, self.axis, self.direction = beam.indenter_id, 2, -1.0
        self._travel_end = 0.0          # the driven body's travel at the last sample's end (its work's start)
        self._since_recheck, self._recheck_at = 0, 0.0     # samples and travel since the step was last re-evaluated
        self.energy0: dict = {}         # YADE's energy tallies at the cycle's start (start_cycle)
        # a force on a body besides the contacts, the cord and gravity (vibration.py's hammer and shaker): its
        # apply() sets it before each step, after_step() books its work over the step
        self.external_load = None

    def drive(self, body_id: int, axis: int, direction: float) -> None:
        self.driven, self.axis, self.direction = body_id, axis, direction

    # ------------------------------------------------------ helpers
    def _run(self, steps: int) -> tuple[float, float]:
        """Run steps; returns the driven body's load-cell force averaged over them (what a load
        cell reads: positive when the beam resists the motion) and the driven body's position
        along the load axis averaged over the same steps, the travel that averaged force belongs
        to.  A step's force is computed from the positions before its move (YADE's interaction
        loop runs before NewtonIntegrator), so the pair is the force at each step's start
        position, averaged."""
        # O.step() in a loop: O.run(n, True) costs ~40 ms of thread hand-over per call
        n, f_sum, x_sum, body, ax = max(1, int(steps)), 0.0, 0.0, self.driven, self.axis
        string, cord, load = self.string, self.beam.cord, self.external_load
        driven = O.bodies[body].state
        with yade_log_off():        # YADE's debug log costs 30-40 % of a step (yade_env._BoostLogCore)
            for _ in range(n):
                x_sum += driven.pos[ax]
                if cord is not None:
                    cord.apply()        # the tendon's forces from the positions the step starts from
                if load is not None:
                    load.apply()        # on top of what the tendon has just set
                O.step()
                if load is not None:
                    load.after_step()
                if string is not None:
                    string.update()
                f_sum += O.forces.f(body)[ax]
        if not all(math.isfinite(x) for x in O.bodies[self.beam.tip_id].state.pos):
            raise SimulationError("tip bead position is not finite (numerical blow-up)")
        v = self.mon.max_bead_speed()
        if v > MAX_BEAD_SPEED:
            raise SimulationError(f"a bead moves at {v:.3g} m/s (> {MAX_BEAD_SPEED} m/s): energy blow-up; "
                                  f"lower numerics.timestep_safety")
        return -self.direction * f_sum / n, x_sum / n

    def _check_bore(self, when: str) -> float:
        off, k = self.mon.string_out_of_bore()
        limit = self.beam.geom.inner_radius
        if off > limit:
            raise SimulationError(f"{when}: the string left the bore of bead {k} (axis {off * 1e3:.3f} mm off, "
                                  f"bore radius {limit * 1e3:.3f} mm)")
        return off

    def tip_displacement(self) -> float:
        """The tip's travel the test reports, m (bending: its deflection, down)."""
        return self.tip_rest - self.mon.tip_height(self.gravity_axis)

    # ------------------------------------------------------ pretension
    def pretension(self) -> None:
        """Thread the string at the target tension (_thread_at_tension), pull the anchor (-x) until the base
        tension has held at the target, then hold."""
        target = self.si.pretension
        nw = newton()
        nw.damping = PULL_DAMPING           # the pull is not part of the measured cycle
        # As in the seed's FE, the beads start aligned and the string is pulled first;
        # gravity comes on once the beam is jammed (a loose chain would just fall).
        cord = self.beam.cord
        anchor = O.bodies[self.beam.anchor_id] if cord is None else None
        k_string = cord.stiffness() if cord is not None else \
            1.0 / sum(1.0 / O.interactions[a, b].phys.kn for a, b in self.beam.segment_pairs())
        v_max = self.si.pretension_speed
        chunk = max(1, int(2e-4 / O.dt))
        t0 = O.time
        threaded_mm = self._thread_at_tension(target) * 1e3 if target > 0 else 0.0

        def pull() -> None:
            while True:
                T = self.mon.tension_base()
                err = target - T
                if abs(err) < PULL_TOLERANCE * target:
                    break
                # proportional approach: the last 20 % of the force slows the pull
                v = v_max * float(np.clip(err / (0.2 * target), -1, 1))
                if cord is not None:
                    cord.pull_speed = v
                else:
                    anchor.state.vel = V3(-v, 0, 0)
                self._run(chunk)
                self.mon.check_overlap(self.mon.contacts(), f"pretension at {T:.2f} N")
                if O.time - t0 > 5 * target / k_string / v_max + 0.5:
                    raise SimulationError(f"pretension: reached {T:.2f} N of {target:.2f} N in {O.time - t0:.2f} s")
            if cord is not None:
                cord.pull_speed = 0.0
            else:
                anchor.state.vel = V3(0, 0, 0)
        if target > 0:
            pull()
        # the sag under self-weight is measured from the jammed beam (the pull seats and shortens it)
        self.tip_rest = self.mon.tip_height(self.gravity_axis)
        self.beam.set_gravity(GRAVITY if self.si.gravity else 0.0, self.gravity_axis)
        anchor_x = cord.tendon.anchor[0] if cord is not None else anchor.state.pos[0]
        travel_mm = (self.anchor_x0 - anchor_x) * 1e3
        # anchor_pull_mm: the end displacement of Fig. S22, the pull the threaded strain stands for plus the
        # anchor's own travel (the beads' seating and the law's non-linearity)
        self.checks["pretension"] = {"anchor_pull_mm": threaded_mm + travel_mm, "threaded_stretch_mm": threaded_mm,
                                     "anchor_travel_mm": travel_mm,
                                     "tension_N": self.mon.tension_base(), "time_s": O.time - t0}
        # the pull has jammed the beam: its own contacts set the step of the settling (until model
        # version 6 the settling ran at the grounded bound's step, 0.68 of the contacts' at safety 0.5,
        # and took 62 % of the steps before the cycle); settle() lowers it if gravity closes stiffer
        # contacts, and re-evaluates it at rest
        if target > 0:
            self.timestep.update(allow_raise=True)
        self.settle()
        # as the motor does before a test: the settled beam's tension back to the target when settling took it
        # out of REST_TOLERANCE (a hysteretic string unloads as the beads seat under gravity: 49.73 N of 50 at
        # rest, default 90 deg, loss factor 0.2, model version 13)
        for _ in range(TOP_UPS):
            if target <= 0 or abs(self.mon.tension_base() - target) < REST_TOLERANCE * target:
                break
            nw.damping = PULL_DAMPING           # settle() left the cycle's own (none): the top-up is damped as the pull
            pull()
            self.checks["pretension"]["top_ups"] = self.checks["pretension"].get("top_ups", 0) + 1
            self.settle()

    def misalignment_sag(self) -> float:
        """m: how far the tip may move along gravity when every joint's seating gap closes
        (BeadGeometry.seating_gap_free_motion), on top of the seated beam's MAX_TIP_SAG.  Across the
        beam (bending) each joint's free rotation times its lever to the tip bead's centroid; along
        it (the axial rig) the joints' free axial travels add up.  An upper bound: the pretension
        closes part of the gaps before gravity comes on, and the resin's give is in MAX_TIP_SAG."""
        b = self.beam
        if not b.seating_gaps_mm:
            return 0.0
        L, n = b.geom.length, len(b.bead_ids)
        tip_x = (n - 1) * L + b.centroid_x
        total = 0.0
        for j, gap_mm in enumerate(b.seating_gaps_mm):             # joint j: between beads j and j + 1
            rotation, axial = b.geom.seating_gap_free_motion(gap_mm * 1e-3)
            total += axial if self.gravity_axis == 0 else rotation * (tip_x - (j + 1) * L)
        return total

    def _thread_at_tension(self, tension: float) -> float:
        """Give every string element the strain of ``tension`` (the law's) where it was built, as if the
        cord had been threaded through the held beads at that tension; returns the stretch it stands for
        (m).  Pulling it there instead slides the string 9 mm (linear law) to 21 mm (Ogden) through the
        base beads' bores, past their guide rings, and leaves its nodes wherever the pull stops: on a
        guide, where a hand-over at a kink makes energy (ccpj/contact_layout.py GUIDE_INSET).  Threaded,
        the nodes stay 0.5 mm from the rings; the pull that follows only makes up the beads' seating.
        The element's force is kn (un - unp) (YADE's CohFrictPhys; negative in tension): the linear law's
        offset unp moves by the stretch; a law of string_elements.py moves its stress-free reference.
        All at once: in 20 increments a pull chunk apart, the fast 10 N beam's books drifted 10.0 % at
        19.91 mm (the seating history moves the cycle: the default 40 deg E_app 370.5 MPa that way against
        361.5 at once); at once, 50 N strikes beads 500 times softer than the resin so hard that one flies
        off at 2.1 m/s, and the run stops on the speed check."""
        if self.beam.cord is not None:
            return self.beam.cord.thread_at_tension(tension)
        if self.string is not None:
            law = self.string.law
        else:       # YADE's own linear law: a hysteretic string of zero loss on it is the linear model to the bit
            law = axial_law(self.cfg["string"])
            law = getattr(law, "elastic", law)
        eps = float(law.strain_at_tension(tension))
        stretch = 0.0
        for j, (a, b) in enumerate(self.beam.segment_pairs()):
            rest = (O.bodies[a].state.pos - O.bodies[b].state.pos).norm()
            stretch += eps * rest
            if self.string is None:
                O.interactions[a, b].phys.unp += eps * rest
            else:
                self.string.un0[j] += eps * rest
        if self.string is not None:
            self.string.update()
        return stretch

    def settle(self, max_time: float = 0.3) -> None:
        """Damped rest under gravity and the held string; then the stability checks."""
        t0 = O.time
        for n in itertools.count():
            self._run(max(1, int(2e-3 / O.dt)))
            if n % 5 == 4:
                self.timestep.update()
            ke = self.mon.kinetic_energy()
            if ke < 1e-9 and O.time - t0 > 0.02:
                break
            if O.time - t0 > max_time:
                break
        newton().damping = newton_damping(self.si.bead_loss_factor)
        self.timestep.update(allow_raise=True)      # the jammed beam's own contacts set the step from here
        c = self.mon.contacts()
        sag = self.tip_rest - self.mon.tip_height(self.gravity_axis)      # along gravity: bending z, axial x
        gap_sag = self.misalignment_sag()
        sag_limit = MAX_TIP_SAG + gap_sag
        tb, tt = self.mon.tension_base(), self.mon.tension_tip()
        mismatch = abs(tt - tb) / max(tb, 1e-9) if tb > 0 else 0.0
        self.checks["at_rest"] = {
            "tip_sag_mm": sag * 1e3, "tip_sag_limit_mm": sag_limit * 1e3,
            "tip_sag_from_seating_gaps_mm": gap_sag * 1e3,
            "tension_base_N": tb, "tension_tip_N": tt, "tension_mismatch": mismatch,
            "tension_mismatch_limit": self.tension_mismatch_limit,
            "max_probe_overlap_mm": c["max_pen"] * 1e3, "kinetic_energy_J": self.mon.kinetic_energy(),
            "settle_time_s": O.time - t0, "string_offset_mm": self._check_bore("after pretension") * 1e3,
        }
        acc = self.mon.check_overlap(c, "after pretension")
        self.checks["at_rest"].update({k: acc[k] for k in ("max_overlap_to_half_space", "max_overlap_to_probe_radius")})
        if sag > sag_limit:
            gaps = f" + {gap_sag * 1e3:.3f} mm its seating gaps allow" if self.beam.seating_gaps_mm else ""
            raise ShapeNotHeld(f"after pretension the tip sinks {sag * 1e3:.3f} mm under self-weight "
                               f"(> {MAX_TIP_SAG * 1e3} mm{gaps}): the beam does not hold its shape")
        if self.si.pretension > 0 and mismatch > self.tension_mismatch_limit:
            raise SimulationError(f"at rest the tip tension {tt:.2f} N differs from the base {tb:.2f} N by "
                                  f"{mismatch * 100:.1f} % (> {self.tension_mismatch_limit * 100:.0f} %)")

    # ------------------------------------------------------ the cycle
    def _sample(self, phase: str, d: float, base: dict, force: float, d_force: float | None = None,
                load_work: float | None = None, kind=Sample) -> Sample:
        """Record the state at travel d (the end of the sample's steps) with the load cell's force
        averaged over those steps and d_force, the travel averaged over the same steps (BeamTest._run):
        the curve pairs force with d_force.  (Until model version 7 it paired the averaged force with
        d, half a sample further on: the loading curve lay half a sample to the right, the unloading
        half a sample to the left, the loop lost each branch's force range times half a sample (0.11 mJ
        of the fast 90 deg 0.84 mJ), and the work integrated from those pairs left the books that much
        short.)  ``load_work``: the loads' work since the last sample when it is not the driven body's force
        times its travel (an external load's, vibration.py); ``kind``: a Sample with more columns."""
        d_force = d if d_force is None else d_force
        c = self.mon.contacts()
        acc = self.mon.check_overlap(c, f"{phase} at {d * 1e3:.2f} mm")
        self._check_bore(f"{phase} at {d * 1e3:.2f} mm")
        en, en0 = O.energy, self.energy0
        s = kind(
            time_s=O.time - base["t"], phase=phase, displacement_mm=d_force * 1e3,
            force_N=force,
            string_tension_N=self.mon.tension_base(), tip_tension_N=self.mon.tension_tip(),
            tip_deflection_mm=(self.tip_displacement() - base["tip"]) * 1e3,
            max_probe_overlap_mm=c["max_pen"] * 1e3,
            max_overlap_to_half_space=acc["max_overlap_to_half_space"],
            max_overlap_to_probe_radius=acc["max_overlap_to_probe_radius"],
            bead_contact_energy_J=c["bead"], string_energy_J=c["string"], other_elastic_energy_J=c["other"],
            gravity_energy_J=self.mon.gravity_energy(), kinetic_energy_J=self.mon.kinetic_energy(),
            friction_dissipation_J=(float(en["plastDissip"]) - en0.get("plastDissip", 0.0)) if "plastDissip" in en.keys() else 0.0,
            damping_dissipation_J=(float(en["nonviscDamp"]) - en0.get("nonviscDamp", 0.0)) if "nonviscDamp" in en.keys() else 0.0,
            string_dissipation_J=(self.string.dissipated_energy() - base["string_dissipation"]) if self.string else 0.0,
            probes_on_two_facets=acc["probes_on_two_facets"],
        )
        fbp = self.mon.friction_by_pair
        if fbp is not None:
            fbp.update()
            s.friction_bead_bead_J, s.friction_string_bore_J, s.friction_indenter_bead_J = (
                fbp.total[k] for k in PAIR_CLASSES)
        if self.samples:
            # the work of the sample's steps: each step's force times that step's move (the leap-frog's
            # own work), i.e. the averaged force times the travel over the sample
            s.indenter_work_J = self.samples[-1].indenter_work_J + (
                force * (d - self._travel_end) if load_work is None else load_work)
        self._travel_end = d
        self.samples.append(s)
        self._check_drift(s)
        self._since_recheck += 1
        if self._since_recheck >= TIMESTEP_RECHECK_SAMPLES or abs(d - self._recheck_at) >= TIMESTEP_RECHECK_TRAVEL:
            self._since_recheck, self._recheck_at = 0, d
            self.timestep.update()
        return s

    def start_cycle(self) -> dict:
        """Take the baselines the cycle's books start from: YADE's tallies as they stand (not cleared: a law that
        has tallied once keeps its entry's index, and O.energy.clear() drops the name, so a cycle after a
        deployment's pull read no friction at all) and the elastic, gravity and kinetic energies."""
        O.trackEnergy = True
        self.energy0 = {k: float(O.energy[k]) for k in O.energy.keys()}
        if self.cfg["output"]["friction_by_pair"]:
            self.mon.friction_by_pair = FrictionByPair(self.beam)
            self.mon.friction_by_pair.update()          # the contacts' state at the cycle's start
        self.w_load_max = 0.0           # the largest loading work so far (the drift guard's scale)
        c0 = self.mon.contacts()
        self.base_energy = {"bead": c0["bead"], "string": c0["string"], "other": c0["other"],
                            "gravity": self.mon.gravity_energy(), "kinetic": self.mon.kinetic_energy()}
        return {"t": O.time, "tip": self.tip_displacement(),
                "string_dissipation": self.string.dissipated_energy() if self.string else 0.0}

    def strokes(self, d_max: float, speed: float, sample_every: float, base: dict,
                unload: bool | None = None) -> list[Sample]:
        """Move the driven body d_max out along its direction and back (test.unload), with
        the speed of ccpj.stroke (quarter-sine ramps over the first and last 0.5 mm of each stroke, the
        loading's first over numerics.loading_start_ramp_mm; the unloading stroke's last
        numerics.liftoff_slow_zone_mm, at most a tenth of the stroke, at numerics.liftoff_speed_fraction of the
        speed, entered over numerics.liftoff_blend_mm; between the stretches the figures are read, the cruise at
        numerics.cruise_speed_factor times the speed), sampling every ``sample_every`` of travel at the test's
        speed (farther apart in the cruise, at the same rate in time)."""
        body = O.bodies[self.driven]
        x0 = body.state.pos[self.axis]
        self._sample("loading", 0.0, base, 0.0)
        ramp = min(0.5e-3, 0.1 * d_max)
        start_ramp = min(self.si.loading_start_ramp, 0.1 * d_max)     # the initial slope's window: ccpj/metrics.py
        slow_zone = min(self.si.liftoff_slow_zone, 0.1 * d_max)
        blend = min(self.si.liftoff_blend, 0.1 * d_max)
        cruise = Cruise(self.si.cruise_speed_factor, self.si.cruise_slow_start_fraction * d_max,
                        self.si.cruise_slow_end, self.si.cruise_blend)
        wall0, last_report = time.time(), 0.0
        vtk_next = 0.0
        unload = self.si.unload if unload is None else unload
        strokes = (("loading", 1.0), ("unloading", -1.0)) if unload else (("loading", 1.0),)
        for phase, sign in strokes:
            while True:
                d = self.direction * (body.state.pos[self.axis] - x0)
                togo = d_max - d if sign > 0 else d
                if togo <= 1e-9 * max(1.0, d_max * 1e3):
                    break
                done = d if sign > 0 else d_max - d
                v_test = cruise_speed(speed, togo, sign < 0, blend, slow_zone, self.si.liftoff_speed_fraction)
                v = stroke_speed(speed, done, togo, sign < 0, ramp, slow_zone, self.si.liftoff_speed_fraction, blend,
                                 cruise, start_ramp if sign > 0 else None)
                # sample_every of travel at the test's speed: the samples keep their rate in time through the
                # cruise (as a load cell's), and come that much farther apart there (O.dt may have been lowered)
                n = max(1, int(round(sample_every / v_test / O.dt)))
                # The stroke's last sample takes up what is left when less than half a sample would remain:
                # a load cell averages over its sample interval, and a remainder of a few steps read the
                # force of one instant of vibration (the fast 90 deg F(20 mm) came out 2.93 N between
                # samples of 3.10 N, and moved 5.6 % when the speed was halved).
                if togo < 1.5 * v * n * O.dt:       # (also when this sample would overshoot)
                    n = max(1, int(math.ceil(togo / (v * O.dt))))
                    v = togo / (n * O.dt)
                vel = V3(0, 0, 0)
                vel[self.axis] = self.direction * sign * v
                body.state.vel = vel
                f_mean, x_mean = self._run(n)
                body.state.vel = V3(0, 0, 0)
                d = self.direction * (body.state.pos[self.axis] - x0)
                self._sample(phase, d, base, f_mean, self.direction * (x_mean - x0))
                self._contact_map(phase, d, d_max)
                if self.vtk is not None and (sign > 0 and d >= vtk_next or sign < 0 and d <= d_max - vtk_next):
                    self.vtk(phase, d)
                    vtk_next += self.si.vtk_every
                if time.time() - last_report > 10:
                    last_report = time.time()
                    self.progress(f"{phase} {d * 1e3:6.3f}/{d_max * 1e3:.1f} mm  F={self.samples[-1].force_N:7.3f} N  "
                                  f"T={self.samples[-1].string_tension_N:6.2f} N  wall {time.time() - wall0:5.0f} s")
            vtk_next = 0.0
        return self.samples

    def _contact_map(self, phase: str, d: float, d_max: float) -> None:
        """output.contact_maps: every probe contact (joint, role, azimuth, force) at the first sample at or past
        each of CONTACT_MAP_FRACTIONS of the loading stroke, and at the unloading's end (contact_maps.csv,
        postprocess/contact_map.py): which parts of each joint carry the load as the beam bends."""
        if not self.cfg["output"]["contact_maps"]:
            return
        done = self._maps_done
        marks = [(f"loading {f * d_max * 1e3:g} mm", phase == "loading" and d >= f * d_max * (1 - 1e-6))
                 for f in CONTACT_MAP_FRACTIONS]
        marks.append(("after unloading", phase == "unloading" and d <= 1e-9 * max(1.0, d_max * 1e3)))
        for label, due in marks:
            if due and label not in done:
                done.add(label)
                self.contact_maps += [{"state": label, "travel_mm": d * 1e3, **row} for row in self.mon.probe_contacts()]

    # ------------------------------------------------------ energy books
    def _books(self, last: Sample) -> tuple:
        """(residual, elastic, gravity, kinetic changes) of the books from the start of loading to ``last``."""
        b = self.base_energy
        d_el = (last.bead_contact_energy_J - b["bead"]) + (last.string_energy_J - b["string"]) + (last.other_elastic_energy_J - b["other"])
        d_g = last.gravity_energy_J - b["gravity"]
        d_k = last.kinetic_energy_J - b["kinetic"]
        residual = last.indenter_work_J - (d_el + d_g + d_k + last.friction_dissipation_J + last.damping_dissipation_J
                                           + last.string_dissipation_J)
        return residual, d_el, d_g, d_k

    def _check_drift(self, s: Sample) -> None:
        """A time step too large for the contacts shows as energy the books cannot place: stop."""
        self.w_load_max = max(self.w_load_max, s.indenter_work_J)
        residual = self._books(s)[0]
        scale = max(self.w_load_max, self.drift_floor)
        limit = self.si.max_energy_drift
        if abs(residual) > limit * scale:
            raise SimulationError(f"{s.phase} at {s.displacement_mm:.2f} mm: the energy books drift by {residual * 1e3:.3f} mJ, "
                                  f"{abs(residual) / scale * 100:.1f} % of the loading work (> {limit * 100:g} %, "
                                  f"numerics.max_energy_drift): energy the books cannot place. If a lower "
                                  f"numerics.timestep_safety moves where it starts, the step was too large; if not, a "
                                  f"contact force is not a function of the positions (as the string's guide hand-overs "
                                  f"were until model version 11: docs/history.md)")

    def energy_books(self) -> dict:
        s = self.samples
        last = s[-1]
        residual, d_el, d_g, d_k = self._books(last)
        w = last.indenter_work_J
        w_load = max(x.indenter_work_J for x in s)
        peak_k = max(x.kinetic_energy_J for x in s if x.phase == s[0].phase)      # the first stroke: loading, pull
        return {
            "indenter_work_J": w, "indenter_work_loading_J": w_load,
            "delta_elastic_J": d_el, "delta_gravity_J": d_g, "delta_kinetic_J": d_k,
            "friction_dissipation_J": last.friction_dissipation_J, "damping_dissipation_J": last.damping_dissipation_J,
            "string_dissipation_J": last.string_dissipation_J,
            "residual_J": residual, "residual_fraction_of_loading_work": residual / w_load if w_load > 0 else float("nan"),
            "peak_kinetic_fraction_of_loading_work": peak_k / w_load if w_load > 0 else float("nan"),
            "damping_fraction_of_loop": (last.damping_dissipation_J / w) if w > 0 else float("nan"),
            "string_fraction_of_loop": (last.string_dissipation_J / w) if w > 0 else float("nan"),
            "loss_factor_resin": self.si.bead_loss_factor,
            **({f"friction_{k}_J": getattr(last, f"friction_{k}_J") for k in PAIR_CLASSES}
               if self.mon.friction_by_pair is not None else {}),
        }
