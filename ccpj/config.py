"""The one configuration schema of the toolkit.

Every study describes its beam, its test and its numerics with the keys below.
Defaults come from the seed (the supplementary text of Yan et al., Materials
Horizons 2024) and from ../shared/notes/definitions.md; each key carries its
unit in its name and its source next to its default.

Resolution order: schema defaults <- user TOML file (only the keys it names)
<- ``--set key=value`` overrides.  ``validate`` refuses what cannot exist
with a one-line message naming the key, the value and what is allowed.

Units: the keys are in the units their names say (mm, deg, GPa, N); code that
needs SI calls ``si(cfg)`` once, which returns them typed in metres, radians,
pascals and newtons (``SI``), and passes that down.
"""
from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ccpj.bead_geometry import BeadGeometry
from ccpj.errors import ConfigError, fmt_number as _fmt
from ccpj.si_units import SI, si  # noqa: F401  (re-exported: callers resolve a configuration as C.si(cfg))
from ccpj.string_law import ogden_parameters, string_area


@dataclass(frozen=True)
class Param:
    key: str
    kind: type
    default: Any
    unit: str
    source: str
    doc: str
    choices: tuple = field(default_factory=tuple)
    # (low, high, low_inclusive, high_inclusive); None = unbounded side
    bounds: tuple | None = None


_POS = (0.0, None, False, None)          # > 0
_NONNEG = (0.0, None, True, None)        # >= 0
_POS_INT = (1, None, True, None)         # >= 1

TEST_TYPES = ("bending", "tensile", "compressive", "deploy", "lattice", "vibration")
LATTICE_STAGES = ("deploy", "load", "collapse", "redeploy")
PULL_ORDERS = ("together", "one_by_one")
STARTS = ("ideal", "deployed")
RESOLUTIONS = ("fast", "default", "fine")
STRING_LAWS = ("linear", "ogden", "hysteretic")
STRING_MODELS = ("auto", "chain", "tendon")
ELASTIC_STRING_LAWS = ("linear", "ogden")

# Default travel of each test (definitions.md "Tests"): bending 20 mm (Text S1),
# tensile 1 mm (Fig. S4), compressive 0.5 mm (Fig. S5).
DEFAULT_TRAVEL_MM = {"bending": 20.0, "tensile": 1.0, "compressive": 0.5}

SCHEMA: tuple[Param, ...] = (
    # -- bead (Fig. S1, Table S1, Table S5) --------------------------------
    Param("bead.count", int, 11, "-", "Table S1 (11 beads; the first is the fixed base, Table S5)",
          "number of beads including the fixed base bead", bounds=(2, None, True, None)),
    Param("bead.length_mm", float, 15.0, "mm", "Table S1", "bead length L (axial pitch of seated beads)", bounds=_POS),
    Param("bead.outer_diameter_mm", float, 15.0, "mm", "Table S1", "outer diameter Do", bounds=_POS),
    Param("bead.inner_diameter_mm", float, 0.78, "mm", "Table S1", "bore diameter Di", bounds=_POS),
    Param("bead.cone_angle_deg", float, 40.0, "deg", "Table S1 (proposed design); 90 = flat conventional bead",
          "angle between the conical face and the bead axis", bounds=(0.0, 90.0, False, True)),
    Param("bead.edge_radius_mm", float, 0.05, "mm", "Text S1 (0.05 mm in the 40/90 deg comparisons); Text S2 studies 0.5-1.2",
          "radius Rp of the rounded bead edges (0 = sharp)", bounds=_NONNEG),
    Param("bead.youngs_modulus_GPa", float, 0.571, "GPa", "Table S1 (resin, Text S4)", "Young's modulus of the bead resin", bounds=_POS),
    Param("bead.poisson_ratio", float, 0.4, "-", "Table S1", "Poisson's ratio of the bead resin", bounds=(0.0, 0.5, True, False)),
    Param("bead.density_kg_m3", float, 1000.0, "kg/m3", "Table S5", "density of the bead resin", bounds=_POS),
    Param("bead.loss_factor", float, 0.0, "-",
          "off (issue 10, 17 Dec 2026): glassy photopolymer resins have a loss tangent of 0.03-0.1 (DMA at ~1 Hz; the seed "
          "gives none), but YADE's non-viscous damping applied with it acts on each bead's absolute velocity, and in a "
          "bending cycle 95-98 % of its tally is drag on the beads' drift, not loss of vibration "
          "(benchmarks/damping_drift.py): it made the 90 deg loop depend on the speed; ccpj/material_damping.py",
          "material loss factor of the resin applied as YADE non-viscous damping pi eta / 2 during the cycle; 0 = undamped (the default)",
          bounds=(0.0, 0.6, True, False)),
    Param("bead.body_flexibility", float, 1.0, "-",
          "issue 30: 1 (the default from model version 12) = each joint's contact springs in series with the "
          "body flexibility of one bead from a linear-elastic FE of it between rigid seats (fe_reference/"
          "single_bead, CalculiX; ccpj/bead_compliance.py; a bead not in its stored table is solved on first use); "
          "0 = rigid clumps (model versions 1-11); other values scale that flexibility (a discrepancy study's "
          "bead_compliance effect).  On: Table S2's E_app within 4 % of the seed's FE (rigid: +51 to +60 %; "
          "docs/fidelity.md)",
          "the beads' body compliance, as a multiple of the single-bead FE's axial and bending flexibility, in "
          "series with the contact springs (0 = rigid beads; above 0 the edge-ring probes are at least "
          "1 mm, ccpj/bead_compliance.py COMPLIANT_EDGE_PROBE_RADIUS)", bounds=(0.0, 5.0, True, True)),
    Param("bead.contact_shear_stiffness_ratio", float, 0.0, "-",
          "0 = (1 - nu)/2, the shear to normal stiffness of the Winkler contact layer (G / E'; 0.3 at nu 0.4); "
          "issue 30 (c) tests a stiffer stick, as Abaqus' penalty friction allows about 0.005 of an element's "
          "length of elastic slip",
          "tangential to normal stiffness of every contact spring (bead-bead, bore, indenter); 0 = (1 - nu)/2",
          bounds=(0.0, 100.0, True, True)),
    Param("bead.seating_gap_mm", float, 0.0, "mm",
          "issue 12 (initial_misalignment): Text S2 blames the soft start of the measured curves on beads that are "
          "not perfectly seated (fabrication and assembly imperfection, stronger at low tension); SLA prints of this "
          "size hold about 0.05-0.1 mm; 0 = the seed's FE, faces seated all over",
          "initial misalignment: the largest gap at the rim between the conical faces of a joint, which touch at the "
          "male tip and open linearly towards the rim (each joint's own gap drawn in [half, all] of this, "
          "bead.seating_gap_seed); the beads settle under the pretension", bounds=(0.0, 0.5, True, True)),
    Param("bead.seating_gap_seed", int, 1, "-", "chosen", "random seed of the joints' own gaps",
          bounds=(0, None, True, None)),
    # -- string (Table S1, Texts S4-S5) -------------------------------------
    Param("string.diameter_mm", float, 0.55, "mm", "Table S1", "nylon string diameter", bounds=_POS),
    Param("string.length_mm", float, 380.0, "mm", "Table S1, Text S4",
          "total string length from the tip bead to the force stand", bounds=_POS),
    Param("string.axial_law", str, "linear", "-",
          "issue 11: linear (the Ogden tangent at 50 N), ogden (Text S5, Table S3), hysteretic (an Iwan stack on "
          "string.hysteretic_base_law); ccpj/string_law.py",
          "axial law of the string elements", choices=STRING_LAWS),
    Param("string.model", str, "auto", "-",
          "issue 42: auto = the tendon for a vibration test from the seated start (its frictionless control beam "
          "kept its energy within 0.3 %, the chain's drifted -3.9 / +1.4 / -1.9 % at step safety 0.7 / 0.5 / 0.25: "
          "docs/vibration.md), the chain otherwise; issue 41: chain = model versions 1-13 (yade_scripts/string_elements.py, cylinders held in the bores by "
          "guide spheres); tendon = the lattice's frictionless cord (ccpj/tendon.py), which the open FE beam's cord "
          "is too (fe_reference/beam): at 6 mm of the 5-bead 40 deg beam the chain carried 58.8 N across the base "
          "joint and 54.5 N beyond it against 51.0 N at the base, with its bores frictionless "
          "(docs/beam_fe_reference.md)",
          "how the beam's cord is modelled: a chain of elements held in the bores by guides, or one frictionless "
          "tendon through the bore ends with one tension (bending and vibration tests, linear and Ogden laws); auto "
          "picks (recorded resolved)",
          choices=STRING_MODELS),
    Param("string.hysteretic_base_law", str, "linear", "-", "issue 11 (linear: the default model's law, so that "
          "string.loss_factor = 0 is today's model)",
          "elastic law under the hysteretic string's Iwan stack", choices=ELASTIC_STRING_LAWS),
    Param("string.loss_factor", float, 0.0, "-",
          "issue 11: 0 = no string hysteresis (the seed's FE string, Text S5); Text S2 names the string's material "
          "hysteresis as the damping its FE misses at 90 deg, without a value",
          "loss factor W_D / (pi F_a x_a) of the hysteretic string in a strain cycle of amplitude "
          "string.loss_strain_amplitude about any mean", bounds=(0.0, 0.37, True, False)),
    Param("string.loss_strain_amplitude", float, 1e-3, "-",
          "issue 11: about the half range of the string strain in a 20 mm bending cycle at 50 N (40 deg, fast: "
          "tension 49.9 -> 52.4 N, 0.13 % of strain on the linear string)",
          "strain amplitude at which the hysteretic string's loss factor is string.loss_factor", bounds=(0.0, 0.1, False, True)),
    Param("string.ogden_fit_file", str, "", "-", "Table S3 when empty; a fit by python3 -m ccpj.string_law fit",
          "JSON file with the Ogden law's mu_Pa and alpha (empty: Table S3)"),
    Param("string.youngs_modulus_GPa", float, 4.08, "GPa",
          "tangent modulus at 50 N of the Ogden fit of Table S3 (mu in Pa), computed by ccpj.string_law.ogden_tangent_modulus; tests recompute it",
          "Young's modulus of the linear string law", bounds=_POS),
    Param("string.density_kg_m3", float, 1140.0, "kg/m3", "nylon 6,6 handbook value (the seed gives none)",
          "string density", bounds=_POS),
    # -- friction (Table S2, Text S2) ----------------------------------------
    Param("friction.bead_bead", float, 0.15, "-", "Table S2 (calibrated by the seed's FE)", "bead-bead Coulomb friction", bounds=_NONNEG),
    Param("friction.string_bead", float, 0.1, "-", "Text S2", "string-bead (bore) Coulomb friction", bounds=_NONNEG),
    Param("friction.indenter_bead", float, 0.1, "-", "Text S2", "indenter-bead Coulomb friction", bounds=_NONNEG),
    # -- test protocol (Figs. S17-S18, Text S3, Text S10) --------------------
    Param("test.type", str, "bending", "-", "Figs. S17-S18", "which test to run", choices=TEST_TYPES),
    Param("test.pretension_N", float, 50.0, "N", "Text S1, Table S5", "string tension reached before the string end is held", bounds=_NONNEG),
    Param("test.max_displacement_mm", float, 0.0, "mm",
          "Text S1 (bending 20), Fig. S4 (tensile 1), Fig. S5 (compressive 0.5); 0 = that default for test.type",
          "indenter / crosshead travel", bounds=_NONNEG),
    Param("test.indenter_offset_mm", float, 7.5, "mm", "Text S10",
          "indenter position behind the front edge of the tip bead's outer cylinder", bounds=_NONNEG),
    Param("test.indenter_speed_mm_s", float, 50.0, "mm/s", "chosen: quasi-static check in issue 3 (halving it must change F(20 mm) < 3 %)",
          "indenter speed; the seed's Instron tests are slower, DEM keeps inertia negligible instead", bounds=_POS),
    Param("test.gravity", bool, True, "-", "Text S1 (beam tested against gravity)", "apply gravity (9.81 m/s2, -z)"),
    Param("test.unload", bool, True, "-", "Fig. S19 (loops need the unloading branch); false for Fig. S34's loading curves",
          "unload after loading (false: load only)"),
    Param("test.start", str, "ideal", "-",
          "issue 32: ideal = the seed's FE (\"contact between beads is initiated artificially\"); deployed = the "
          "beam the deploy protocol leaves (yade_scripts/deployment.py)",
          "the state a bending, tensile or compressive test starts from: the beads seated in line, or deployed "
          "from a slack string (deploy.*) by pulling it to test.pretension_N", choices=STARTS),
    # -- self-deployment (issue 32; Movies S1, S6, S8, S9, Fig. S11) ---------
    Param("deploy.pose", str, "hanging", "-", "Movie S6 (hanging against gravity); Movies S1, S8 (lying)",
          "how the loose beads start: hanging from the held base bead under gravity, or lying on a table",
          choices=("hanging", "lying")),
    Param("deploy.slack_mm", float, 5.0, "mm",
          "chosen: 0.5 mm a joint for 11 beads, within the contact model's limit at every cone angle 30-90 deg "
          "(ccpj/deployment.py max_joint_gap; 80 deg allows 0.66 mm)",
          "the cord's extra length inside the beam at the start: every joint opens by slack / (bead.count - 1)",
          bounds=_NONNEG),
    Param("deploy.pull_speed_mm_s", float, 50.0, "mm/s",
          "chosen: the bending test's speed (test.indenter_speed_mm_s); the seed's motor speed (Fig. S11) is not "
          "given, and the deployment sweep varies it",
          "speed of the cord's end, pulled as a motor spool would until test.pretension_N, then held", bounds=_POS),
    Param("deploy.hold_s", float, 0.05, "s", "chosen: five periods of the jammed beam's 100 Hz mode",
          "time the cord is held at the target tension before the deployed state is read", bounds=_NONNEG),
    Param("deploy.table_friction", float, 0.3, "-",
          "literature: 0.2-0.4 for photopolymer resin on a smooth bench (no value in the seed)",
          "bead-table Coulomb friction of the lying start", bounds=_NONNEG),
    Param("deploy.lateral_scatter_mm", float, 0.1, "mm",
          "chosen: within the 40 deg cavity's room at 0.5 mm gaps (0.17 mm; ccpj/deployment.py)",
          "lying start: each bead shifted sideways by its own draw in [-s, s] (the base bead not)", bounds=_NONNEG),
    Param("deploy.scatter_seed", int, 1, "-", "chosen", "random seed of the lying start's lateral shifts",
          bounds=(0, None, True, None)),
    Param("deploy.seated_gap_mm", float, 0.05, "mm",
          "chosen: ten times the resin's give under 50 N (about 6 um body, a few um contact)",
          "a joint counts as seated when it is closed to within this of its seated pitch ...", bounds=_POS),
    Param("deploy.seated_angle_deg", float, 0.2, "deg",
          "chosen: a tenth of a 0.05 mm seating gap's free rotation at 40 deg (BeadGeometry.seating_gap_free_motion)",
          "... and its beads' axes are within this angle", bounds=_POS),
    # -- the cubic lattice (issue 33; Figs. S13-S16, Text S6; ccpj/lattice.py) --
    Param("lattice.cells", int, 2, "-", "Figs. S14-S16 (2 x 2 x 2); 1 = one cubic cell (Fig. S13)",
          "cells along each side of the cubic lattice", bounds=(1, 2, True, True)),
    Param("lattice.beads_per_beam", int, 4, "-",
          "chosen (the seed gives no count): 4 beads and two 12.5 mm joint arms make an 85 mm cell, so that the "
          "2 x 2 x 2 lattice is 170 mm a side, about the 11-bead test beam's 165 mm",
          "beads in each beam between two joints", bounds=(1, 20, True, True)),
    Param("lattice.joint_arm_mm", float, 12.5, "mm",
          "chosen: the outer radius + 5 mm, so that the end beads of two beams at a joint stay apart, and the "
          "female corner keeps a bore of 4 mm at 40 deg between its cavity's apex and the vertex (at least 3: "
          "ccpj/joint_geometry.py CHANNEL_ROOM)",
          "distance from a joint's vertex to the seat plane of each of its corners", bounds=_POS),
    Param("lattice.joint_gap_mm", float, 0.5, "mm",
          "chosen: the beam deployment's 5 mm of slack over 10 joints (deploy.slack_mm); at most half the cone "
          "depth (ccpj/deployment.py max_joint_gap)",
          "the loose start: every interface of every upright beam open by this (ccpj/lattice.py)", bounds=_POS),
    Param("lattice.string_paths", str, "", "-",
          "empty: Fig. S16's 13 strings for 2 cells (../shared/notes/lattice.md's numbering; the unstrung face read "
          "as the base), ours for 1 cell (ccpj/lattice.py)",
          "the strings, each a path of vertex numbers from its fastened end to its free end: '1-2-9-6-7; 13-18-17'"),
    Param("lattice.string_tension_N", float, 40.0, "N", "Fig. S12 (the lattice's beams assembled at 40 N)",
          "the tension every string's free end is pulled to", bounds=_POS),
    Param("lattice.free_string_mm", float, 200.0, "mm",
          "chosen: the beam rig's free string (380 mm less the 165 mm beam) rounded; the motor sits under the board",
          "string from a base joint's exit to its motor (one lumped element, as behind the beam's base bead)",
          bounds=_POS),
    Param("lattice.pull_order", str, "together", "-", "chosen (Movie S11 pulls the strings together)",
          "together: every free end pulled at once, each stopping at its tension; one_by_one: string after string, "
          "each held once it is there", choices=PULL_ORDERS),
    Param("lattice.stages", str, "deploy,load,collapse,redeploy", "-", "Movie S11 (deploy, bear a weight, collapse)",
          "what the lattice run does, in order, comma separated, from: deploy, load, collapse, redeploy"),
    Param("lattice.load_max_N", float, 500.0, "N",
          "chosen: the seed gives no load for Movie S11's weight; the one-cell lattice held 100 N on its uprights "
          "with 0.035 mm of deflection and nothing giving",
          "the largest weight the load test puts on the top face (spread over its joints), if no beam gives first",
          bounds=_POS),
    Param("lattice.load_rate_N_s", float, 5000.0, "N/s",
          "chosen: 0.1 s to 500 N, ten periods of a 100 Hz mode (the jammed beam's) and some eighty of the lattice "
          "on its uprights (one cell: 2.9 N/um under about 0.1 kg, about 800 Hz)",
          "how fast the weight grows", bounds=_POS),
    Param("lattice.give_gap_mm", float, 0.1, "mm", "chosen: twice deploy.seated_gap_mm",
          "a beam gives when one of its interfaces opens by more than this ...", bounds=_POS),
    Param("lattice.give_angle_deg", float, 1.0, "deg", "chosen: five times deploy.seated_angle_deg",
          "... or turns by more than this", bounds=_POS),
    # -- vibration (issue 42; ccpj/vibration.py, yade_scripts/vibration.py) ----
    Param("vibration.excitation", str, "release", "-", "issue 42",
          "how the jammed beam is set ringing: release (the indenter pushes the tip to vibration.amplitude_mm and "
          "is withdrawn at once), hammer (a half-sine force pulse of vibration.impulse_mNs at the indenter's "
          "place), harmonic (a sine force of vibration.force_amplitude_N there, stepped through "
          "vibration.frequencies_Hz)", choices=("release", "hammer", "harmonic")),
    Param("vibration.amplitude_mm", float, 1.0, "mm",
          "chosen: half of E_app's 2 mm window, where the quasi-static curve is still the initial branch",
          "release: how far the indenter pushes the tip before it is withdrawn", bounds=_POS),
    Param("vibration.push_time_ms", float, 100.0, "ms",
          "issue 42: at the bending test's 50 mm/s a 0.2 mm push took 4 ms, a quarter of the 11-bead beam's period, "
          "and threw the beam (the indenter ended the push with no force on it); 100 ms is six periods at 60 Hz",
          "release: how long the push to vibration.amplitude_mm takes (its speed is the amplitude over this, with "
          "the bending stroke's ramps), so that the beam is deflected, not struck", bounds=_POS),
    Param("vibration.impulse_mNs", float, 1.0, "mN s",
          "chosen: J / (m w), about 0.4 mm of tip swing on the 11-bead beam at 50 N (modal mass about 7 g, f1 about 60 Hz), estimated, not measured",
          "hammer: the pulse's impulse", bounds=_POS),
    Param("vibration.pulse_ms", float, 0.5, "ms",
          "chosen: a thirtieth of the 11-bead beam's period (about 17 ms at 50 N), a sixth of the 5-bead beam's (3.3 ms)",
          "hammer: the half-sine pulse's duration", bounds=_POS),
    Param("vibration.periods", int, 20, "-", "issue 42 (a ring-down of 20 periods)",
          "how many periods of the first mode the beam rings after the release or the blow", bounds=_POS_INT),
    Param("vibration.max_time_s", float, 2.0, "s", "chosen: 20 periods of a 10 Hz beam",
          "the ring-down stops here if it has not rung vibration.periods by then (a beam whose joints stick "
          "stops ringing)", bounds=_POS),
    Param("vibration.sample_rate_kHz", float, 10.0, "kHz",
          "chosen: 30 samples a period of the 5-bead beam's first mode (about 300 Hz), 170 of the 11-bead beam's (60 Hz)",
          "rate at which the ring-down and the response are recorded", bounds=_POS),
    Param("vibration.force_amplitude_N", float, 0.2, "N",
          "chosen: a few tenths of a millimetre at resonance on the 5-bead beam", "harmonic: the sine force's amplitude",
          bounds=_POS),
    Param("vibration.frequencies_Hz", str, "", "-", "chosen per beam: round a release run's f1",
          "harmonic: the drive frequencies, comma separated, stepped through in rising order"),
    Param("vibration.cycles_per_frequency", int, 40, "-",
          "chosen: the transient of a 2 % damped mode decays by exp(-2 pi 0.02 30) = 0.02 in 30 cycles",
          "harmonic: drive cycles at each frequency", bounds=_POS_INT),
    Param("vibration.measured_cycles", int, 10, "-", "chosen",
          "harmonic: the last cycles at each frequency from which the amplitude and phase are read", bounds=_POS_INT),
    Param("vibration.timestep_safety", float, 0.35, "-",
          "issue 42: the frictionless control beam (5 beads, tendon, 1 mm release) drifted +2.8 % over 20 periods "
          "at 0.7 and +0.6 % at 0.35 (the error of contacts that open and close within a step, as dt^2)",
          "the vibration test's fraction of the critical time step (it replaces numerics.timestep_safety)",
          bounds=(0.0, 1.0, False, True)),
    Param("vibration.true_mass", bool, True, "-",
          "issue 42: the frequency goes as 1 / sqrt(mass), so the quasi-static tests' mass scaling "
          "(numerics.bead_density_scale 2, the cord's x400, 18 g on the 29 g of the 11 beads) would move it",
          "run with the beads' true mass and rotary inertia and the cord's scaled only to "
          "vibration.cord_mass_fraction (numerics.*_density_scale resolved so, recorded in config.toml)"),
    Param("vibration.cord_mass_fraction", float, 0.01, "-",
          "chosen: a cord mass of 1 % of the beads' lowers f1 by at most 0.5 %; its true mass (0.15 % of the "
          "beads') sets a time step 2.5 times smaller (the 1 mm cord segment's axial mode)",
          "with vibration.true_mass: the chain cord's node masses are scaled up to this fraction of the free "
          "beads' mass (never below the cord's true mass)", bounds=(0.0, 0.1, True, True)),
    # -- numerics ------------------------------------------------------------
    Param("numerics.resolution", str, "default", "-", "issue 2", "probe / facet / string resolution preset", choices=RESOLUTIONS),
    Param("numerics.edge_probe_radius_mm", float, 0.3, "mm",
          "issue 10: ccpj/contact_layout.py (EDGE_PROBE_MIN_RADIUS); the geometric overlap limit (half of it) must "
          "exceed the resin's elastic approach under an edge at 120 N (0.100 mm measured at 40 deg, fast, 23.9 N "
          "on one probe: 0.2 mm stopped that cycle at 7.5 mm)",
          "smallest radius of the rim-ring probe spheres (geometry only: their stiffness is set per probe; the "
          "tip ring's are 1 mm, ccpj/contact_layout.py TIP_PROBE_MIN_RADIUS)",
          bounds=(0.0, 1.0, False, True)),
    Param("numerics.bore_guides_per_ring", int, 12, "-",
          "model version 4 (ccpj/contact_layout.py GUIDES_PER_RING: 12 is the fewest whose spheres overlap, so the "
          "string cannot slip between them); issue 30 (b) tests 24: the bore wall's discretisation",
          "guide spheres in each of the two rings inside each bore end", bounds=(12, 96, True, True)),
    Param("numerics.bore_shear_spring", bool, False, "-",
          "issue 30: false = model versions 4-10, whose bore contacts had no shear spring (YADE's harmonic mean "
          "of the string's Poisson 0), so friction.string_bead acted nowhere (the bore's friction tally 0.000 mJ "
          "at fast, 40 deg, 50 N); true gives them ks / kn of the contact layer (yade_scripts/beam_assembly.py)",
          "give the string-bore contacts a shear spring, so that friction.string_bead acts"),
    Param("numerics.timestep_rule", str, "contacts", "-",
          "issue 10, item 5 (yade_scripts/timestep.py; grounded_bound until then)",
          "how the critical step is found: the assembled stiffness of the contacts present, re-evaluated as they "
          "change (contacts), or a bound from every probe loaded, grounded and doubled (grounded_bound)",
          choices=("contacts", "grounded_bound")),
    Param("numerics.timestep_safety", float, 0.7, "-",
          "issue 48 tried 0.85 (docs/performance.md): the beam's figures held, but the two-bead joint of "
          "yade_scripts/joint_moment.py ran away while it settled (tip tension 57.8 N against 50.1 N at the base, "
          "fast 40 deg, string nodes x400; 0.7 holds), so 0.7 stays; issue 10 (docs/model.md): of the contacts rule's 2 / omega_max, 1.1 blows up and 0.95 holds "
          "(rigid beads; compliant, model version 12: 0.9 holds, 0.95 blows up at 40 deg; tests/test_beam_yade.py). Undamped (bead.loss_factor 0), fast, against 0.5 (0.5 until 17 December, "
          "when the resin damping of the drift made 0.6 and 0.8 ring): 0.7 moved E_app by +0.08 / -0.06 % (40 / 90 "
          "deg), the loop by 0.0 / +0.6 %, the 40 deg residual travel by -0.2 % (0.8: -0.6 %; read at 1 % of the "
          "peak force, ccpj/metrics.py); 0.8 moved the 90 deg F(20 mm) by +6 % (that force moves 1.5 % between one "
          "and two threads: it reads the phase of the beam's undamped 100 Hz mode), so 0.7 keeps a margin; with "
          "bead.loss_factor > 0 use 0.5 (YADE's non-viscous damping loses its grip on the top modes above "
          "omega dt = 1: benchmarks/damped_leapfrog.py)",
          "fraction of the critical time step used", bounds=(0.0, 1.0, False, True)),
    Param("numerics.pretension_speed_mm_s", float, 1000.0, "mm/s",
          "issue 10 (200 until then; the string's waves run at ~190 m/s, the pull slows over its last 20 %)",
          "top speed of the string end while it is pulled to the pretension (not part of the measured cycle)",
          bounds=_POS),
    Param("numerics.liftoff_slow_zone_mm", float, 2.0, "mm",
          "issue 10, item 3 (model version 10; docs/model.md): without it the 40 deg default residual "
          "travel (50 N) moved +3.2 % when the indenter speed was halved (0.527 -> 0.544 mm); with the last "
          "2 mm at half speed it is 0.549 mm, and 0.547 with the speed halved (-0.35 %); E_app, the loop and "
          "F(20 mm) unchanged",
          "the last stretch of the unloading stroke (at most a tenth of the stroke) run at "
          "numerics.liftoff_speed_fraction of the indenter speed, entered over numerics.liftoff_blend_mm with a "
          "smooth blend (ccpj/stroke.py); 0 = off", bounds=_NONNEG),
    Param("numerics.liftoff_blend_mm", float, 1.0, "mm",
          "issue 10, item 3 (0.5 mm left a bump of 0.06 N at 2.3 mm in the 40 deg default unloading at 50 N "
          "against the half-speed cycle; 1 and 2 mm follow it, the largest force change between samples over "
          "1.5-4 mm 0.043 and 0.041 N, as the half-speed cycle's 0.042 N)",
          "travel over which the unloading enters numerics.liftoff_slow_zone_mm (a sin^2 blend from the "
          "indenter speed down to its fraction, ccpj/stroke.py; at most a tenth of the stroke)", bounds=_POS),
    Param("numerics.liftoff_speed_fraction", float, 0.5, "-",
          "issue 10, item 3 (half speed over the last 2 mm gave the quarter-speed cycle's 40 deg residual "
          "within 0.2 %)",
          "indenter speed in numerics.liftoff_slow_zone_mm, as a fraction of test.indenter_speed_mm_s",
          bounds=(0.0, 1.0, False, True)),
    Param("numerics.loading_start_ramp_mm", float, 2.0, "mm", "issue 48 (0.5 mm until then, as every stroke end)",
          "travel over which the loading stroke's speed rises from 5 % to the test's (a quarter sine, ccpj/stroke.py; "
          "at most a tenth of the stroke, the initial slope's window, where the slope is read)",
          bounds=_POS),
    Param("numerics.cruise_speed_factor", float, 3.0, "-",
          "issue 48 (benchmarks/speed.py, docs/performance.md)",
          "the bending strokes' middle runs at this times test.indenter_speed_mm_s (ccpj/stroke.py Cruise); the "
          "initial slope's window, the turnarounds and the liftoff zone keep the test's speed; 1 = off",
          bounds=(1.0, None, True, None)),
    Param("numerics.cruise_slow_start_fraction", float, 0.15, "-",
          "issue 48: the initial slope's window (ccpj/metrics.py initial_slope, 0.1 of the travel) and a margin",
          "the loading stroke's first fraction kept at the test's speed before the cruise",
          bounds=(0.0, 1.0, True, True)),
    Param("numerics.cruise_slow_end_mm", float, 1.0, "mm", "issue 48",
          "travel either side of the turnaround (the loading's end, the unloading's start) kept at the test's speed",
          bounds=_NONNEG),
    Param("numerics.cruise_blend_mm", float, 3.0, "mm", "issue 48 (as numerics.liftoff_blend_mm)",
          "travel over which the speed rises into the cruise and falls out of it (sin^2)", bounds=_POS),
    Param("numerics.max_energy_drift", float, 0.1, "-",
          "issue 10 (a guard against blow-ups, which grow by orders of magnitude; a 20 mm cycle's books close within 0.4 %)",
          "a run stops when its energy books' residual exceeds this fraction of the indenter's loading work "
          "(of at least 5 mJ)", bounds=(0.0, 1.0, False, True)),
    Param("numerics.bead_density_scale", float, 2.0, "-",
          "issue 10, item 5: mass scaling for quasi-static DEM (the string's x100 is the same device). Against the true "
          "mass (benchmarks/quasi_static.py) x2 moved the fast 40 deg E_app by 0.4 %; x4 by 2.2 % and the residual "
          "travel by 24 %, and the string nodes then set the step anyway",
          "mass and inertia of the beads times this (their weight stays the real one): the step grows with its "
          "square root", bounds=(1.0, None, True, None)),
    Param("numerics.bead_rotary_inertia_scale", float, 1.0, "-", "issue 48 (benchmarks/speed.py, docs/performance.md)",
          "the beads' rotary inertia times this on top of numerics.bead_density_scale (their mass not): rotary "
          "inertia scaling, for when a bead's rocking on its contacts sets the step",
          bounds=(1.0, None, True, None)),
    Param("numerics.string_density_scale", float, 400.0, "-",
          "issue 48 (docs/performance.md; x100 until then, yade-facts.md): at x100 the step was set by the axial "
          "ringing of the 1 mm cord segment across each joint (1.05e5 1/s at rest, fast 40 deg); at x400 the beads' "
          "modes set it (7.3e4 / 6.4e4 1/s at 40 / 90 deg) and, with the 2 mm start ramp, E_app, the loss factor, "
          "F(20 mm) and the residual moved by -0.3 %, 0.0000, -0.3 % and -1.0 % against x100 (fast 40 deg); "
          "x1600 moved E_app -5.6 % (with the 0.5 mm start)",
          "mass scaling of the string nodes to lift the time step", bounds=_POS),
    Param("numerics.max_overlap_to_half_space", float, 1.5, "-",
          "issue 10 (replaces the 0.05 mm rule of issue 3): ccpj/half_space.py, docs/model.md",
          "a run stops when a surface probe overlaps its facet by more than this times the approach of two resin "
          "half-spaces under that joint's contact forces (beads sinking faster than elasticity allows; edge-ring "
          "probes are line contacts whose springs give the line-contact approach by construction: "
          "yade_scripts/protocol.py Monitor.overlap_acceptance)", bounds=(1.0, None, True, None)),
    Param("numerics.max_overlap_to_probe_radius", float, 0.5, "-",
          "chosen (docs/model.md): past its radius a probe's centre crosses the facet and the contact normal flips",
          "a run stops when a probe overlaps its facet by more than this fraction of its own radius "
          "(the geometric validity of the sphere-facet contact)", bounds=(0.0, 1.0, False, False)),
    Param("numerics.overlap_ratio_floor_mm", float, 0.01, "mm",
          "chosen: a fifth of the at-rest overlaps at 120 N; below it no probe can be sinking",
          "overlaps below this are not compared with the half-space approach (the ratio of two tiny numbers)", bounds=_NONNEG),
    # -- output --------------------------------------------------------------
    Param("output.sample_every_mm", float, 0.05, "mm", "chosen", "indenter travel between recorded samples", bounds=_POS),
    Param("output.friction_by_pair", bool, False, "-", "issue 30 (the diagnosis of studies/fidelity_gap.py)",
          "estimate friction by contact pair (bead-bead, string-bore, indenter-bead) at every sample, against "
          "YADE's one total (costs a pass over the contacts per sample)"),
    Param("output.contact_maps", bool, False, "-", "issue 30 (do 40 deg joints keep two contact areas, Text S1?)",
          "write contact_maps.csv: every probe contact (joint, role, azimuth, force) at 0, 1/4, 1/2 and all of the "
          "loading stroke and after unloading (postprocess/contact_map.py draws it)"),
    Param("output.vtk", bool, False, "-", "chosen", "write VTK files for ParaView"),
    Param("output.vtk_every_mm", float, 1.0, "mm", "chosen", "indenter travel between VTK snapshots", bounds=_POS),
)

PARAMS: dict[str, Param] = {p.key: p for p in SCHEMA}

# Keys that existed once: a file that still sets one is refused with what replaced it.
RETIRED = {
    "numerics.max_probe_overlap_mm": "the 0.05 mm overlap rule was at the resin's own elastic scale (issue 10); "
                                     "the acceptance is now numerics.max_overlap_to_half_space (1.5 x the elastic "
                                     "approach) and numerics.max_overlap_to_probe_radius (0.5 of the probe radius)",
    "numerics.damping": "replaced by bead.loss_factor (the resin's material loss factor, applied as YADE's "
                        "non-viscous damping pi eta / 2 during the cycle; ccpj/material_damping.py)",
}


# --------------------------------------------------------------------------
# building a configuration
# --------------------------------------------------------------------------

def defaults() -> dict:
    """Nested dict of all defaults, e.g. cfg['bead']['cone_angle_deg']."""
    cfg: dict = {}
    for p in SCHEMA:
        section, name = p.key.split(".", 1)
        cfg.setdefault(section, {})[name] = p.default
    return cfg


def _flatten(nested: dict, prefix: str = "") -> dict:
    flat = {}
    for k, v in nested.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            flat.update(_flatten(v, key + "."))
        else:
            flat[key] = v
    return flat


def _set(cfg: dict, key: str, value: Any) -> None:
    section, name = key.split(".", 1)
    cfg[section][name] = value


def get(cfg: dict, key: str) -> Any:
    section, name = key.split(".", 1)
    return cfg[section][name]


def _coerce(p: Param, value: Any, origin: str) -> Any:
    """Type-check one value; text values (from --set) are parsed."""
    if isinstance(value, str) and p.kind is not str:
        text = value.strip()
        try:
            if p.kind is bool:
                if text.lower() not in ("true", "false"):
                    raise ValueError
                value = text.lower() == "true"
            elif p.kind is int:
                value = int(text)
            else:
                value = float(text)
        except ValueError:
            raise ConfigError(f"{p.key} = {value!r} ({origin}): must be a {p.kind.__name__}") from None
    if p.kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if p.kind is int and isinstance(value, float) and value.is_integer():
        value = int(value)
    if not isinstance(value, p.kind) or (p.kind is not bool and isinstance(value, bool)):
        raise ConfigError(f"{p.key} = {value!r} ({origin}): must be a {p.kind.__name__}")
    if p.kind is float and not math.isfinite(value):
        raise ConfigError(f"{p.key} = {value!r} ({origin}): must be a finite number")
    return value


def _apply(cfg: dict, flat: dict, origin: str) -> None:
    for key, value in flat.items():
        if key in RETIRED:
            raise ConfigError(f"{key} ({origin}) is no longer a key: {RETIRED[key]}; remove it")
        if key not in PARAMS:
            close = [k for k in PARAMS if k.split(".")[-1] == key.split(".")[-1]]
            hint = f"; did you mean {close[0]}?" if close else "; see docs/configuration.md"
            raise ConfigError(f"unknown key {key!r} ({origin}){hint}")
        _set(cfg, key, _coerce(PARAMS[key], value, origin))


def parse_override(text: str) -> tuple[str, str]:
    if "=" not in text:
        raise ConfigError(f"--set {text!r}: expected key=value, e.g. --set bead.cone_angle_deg=90")
    key, value = text.split("=", 1)
    return key.strip(), value.strip().strip('"').strip("'")


def load(path: str | Path | None = None, overrides: list[str] | dict | None = None,
         check: bool = True, overrides_origin: str = "--set") -> dict:
    """Defaults, then the TOML file at ``path``, then overrides; validated."""
    cfg = defaults()
    if path is not None:
        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"--config {path}: no such file")
        try:
            with open(path, "rb") as fh:
                user = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"--config {path}: not valid TOML: {exc}") from None
        _apply(cfg, _flatten(user), str(path))
    if overrides:
        items = overrides.items() if isinstance(overrides, dict) else (parse_override(o) for o in overrides)
        _apply(cfg, dict(items), overrides_origin)
    resolve(cfg)
    if check:
        validate(cfg)
    return cfg


def from_record(record: dict, path: str | Path | None = None) -> dict:
    """The configuration a run used (its run.json record), else the file at ``path``, else the defaults."""
    if "config" in record:
        # a run made before a key was retired still reads back (its value did what it did then)
        flat = {k: v for k, v in _flatten(record["config"]).items() if k not in RETIRED}
        return load(overrides=flat, overrides_origin="run.json")
    return load(path)


def resolve(cfg: dict) -> dict:
    """Fill values whose default depends on other keys (recorded resolved)."""
    if cfg["test"]["max_displacement_mm"] == 0.0 and cfg["test"]["type"] in DEFAULT_TRAVEL_MM:
        cfg["test"]["max_displacement_mm"] = DEFAULT_TRAVEL_MM[cfg["test"]["type"]]
    t, s = cfg["test"], cfg["string"]
    if s["model"] == "auto":
        s["model"] = ("tendon" if t["type"] == "vibration" and t["start"] == "ideal" and s["axial_law"] != "hysteretic"
                      else "chain")
    if t["type"] == "vibration":
        n = cfg["numerics"]
        n["timestep_safety"] = cfg["vibration"]["timestep_safety"]
        if cfg["vibration"]["true_mass"]:
            n["bead_density_scale"], n["bead_rotary_inertia_scale"] = 1.0, 1.0
            n["string_density_scale"] = vibration_cord_scale(cfg)
    return cfg


def vibration_cord_scale(cfg: dict) -> float:
    """vibration.true_mass: the chain cord's mass scale that makes its nodes vibration.cord_mass_fraction of the
    free beads' mass (at least 1, the true mass); rounded to 3 digits so that the recorded value reads back."""
    b, s = cfg["bead"], cfg["string"]
    try:
        geom = BeadGeometry.from_config(cfg)
    except ConfigError:
        return 1.0          # validate() names the impossible geometry
    beads = (b["count"] - 1) * geom.inertia(b["density_kg_m3"])[0]
    cord = s["density_kg_m3"] * string_area(1e-3 * s["diameter_mm"]) * b["count"] * b["length_mm"] * 1e-3
    return float(f"{max(1.0, cfg['vibration']['cord_mass_fraction'] * beads / cord):.3g}")


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------

def _check_bounds(p: Param, v: Any) -> None:
    if p.choices and v not in p.choices:
        raise ConfigError(f"{p.key} = {v!r}: allowed values are {', '.join(map(repr, p.choices))}")
    if p.bounds is None:
        return
    lo, hi, lo_in, hi_in = p.bounds
    ok_lo = lo is None or (v >= lo if lo_in else v > lo)
    ok_hi = hi is None or (v <= hi if hi_in else v < hi)
    if not (ok_lo and ok_hi):
        left = "" if lo is None else ("[" if lo_in else "(") + _fmt(lo)
        right = "" if hi is None else _fmt(hi) + ("]" if hi_in else ")")
        if lo is not None and hi is None:
            allowed = (">= " if lo_in else "> ") + _fmt(lo)
        elif lo is None:
            allowed = ("<= " if hi_in else "< ") + _fmt(hi)
        else:
            allowed = f"in {left}, {right}"
        raise ConfigError(f"{p.key} = {_fmt(v) if isinstance(v, float) else v}: must be {allowed} {p.unit}".rstrip())


def validate(cfg: dict) -> dict:
    """Refuse a configuration that cannot exist; returns cfg unchanged."""
    flat = _flatten(cfg)
    for key in flat:
        if key not in PARAMS:
            raise ConfigError(f"unknown key {key!r}")
    for p in SCHEMA:
        _check_bounds(p, _coerce(p, flat[p.key], "configuration"))
    # cross-key checks: the bead and string geometry must exist
    BeadGeometry.from_config(cfg)
    b, s = cfg["bead"], cfg["string"]
    if s["diameter_mm"] >= b["inner_diameter_mm"]:
        raise ConfigError(f"string.diameter_mm = {_fmt(s['diameter_mm'])}: must be < bead.inner_diameter_mm "
                          f"= {_fmt(b['inner_diameter_mm'])} (the string must pass through the bore)")
    if "ogden" in (s["axial_law"], s["hysteretic_base_law"] if s["axial_law"] == "hysteretic" else None):
        ogden_parameters(s["ogden_fit_file"])          # refuses a missing or malformed fit file
    if s["model"] == "tendon":
        if cfg["test"]["type"] not in ("bending", "vibration") or cfg["test"]["start"] != "ideal":
            raise ConfigError(f"string.model = tendon: only for a bending or vibration test from the seated start (test.type = "
                              f"{cfg['test']['type']}, test.start = {cfg['test']['start']}); use string.model = chain")
        if s["axial_law"] == "hysteretic":
            raise ConfigError("string.model = tendon: the hysteretic law needs the chain's elements; allowed with the "
                              "tendon: string.axial_law = linear or ogden")
    if cfg["test"]["type"] == "deploy" or cfg["test"]["start"] == "deployed":
        from ccpj import deployment
        deployment.check(cfg, BeadGeometry.from_config(cfg))
    if cfg["test"]["type"] == "vibration":
        from ccpj import vibration
        vibration.check(cfg)
    stages = [x.strip() for x in cfg["lattice"]["stages"].split(",") if x.strip()]
    bad = [x for x in stages if x not in LATTICE_STAGES]
    if bad or not stages or stages[0] != "deploy":
        raise ConfigError(f"lattice.stages = {cfg['lattice']['stages']!r}: comma separated from "
                          f"{', '.join(LATTICE_STAGES)}, starting with deploy")
    if cfg["test"]["type"] == "lattice":
        from ccpj import lattice
        lattice.check(cfg, BeadGeometry.from_config(cfg))
    beam_mm = b["count"] * b["length_mm"]
    if s["length_mm"] <= beam_mm:
        raise ConfigError(f"string.length_mm = {_fmt(s['length_mm'])}: must exceed the beam length "
                          f"bead.count x bead.length_mm = {_fmt(beam_mm)} mm")
    return cfg


# --------------------------------------------------------------------------
# output helpers
# --------------------------------------------------------------------------

def to_toml(cfg: dict) -> str:
    """The resolved configuration as TOML (saved next to every result).  A key this schema does not know
    (the record of a run made by an older version: postprocess/report.py shows every run's) is written as a
    comment."""
    lines = ["# resolved CCPJ configuration (every key, defaults included)"]
    for section in cfg:
        lines.append(f"\n[{section}]")
        for name, v in cfg[section].items():
            p = PARAMS.get(f"{section}.{name}")
            if isinstance(v, bool):
                text = "true" if v else "false"
            elif isinstance(v, str):
                text = json.dumps(v)
            else:
                text = repr(v)
            lines.append(f"{name} = {text}  # {p.unit}" if p else f"# {name} = {text}  (not in this version's schema)")
    return "\n".join(lines) + "\n"


# The YADE model's own version: bumped when a change of the model (not of its configuration) changes what a
# run computes, so that runs cached by configuration hash are redone (yade_scripts/study.py is_done).
# 2: the indenter starts on the faceted surface's own height (fast: 0.19 mm of travel in air before).
# 3: receiving skirts: the faces' facets run on past the edges their mating edge rings press near
#    (ccpj/contact_layout.py), so a turning joint's edge ring stays on the face.
# 4: bore guide rings of 12 overlapping spheres instead of 6 with gaps (ccpj/contact_layout.py GUIDES_PER_RING).
# 5: the male-tip ring: 12 probes, each on a receiving triangle and mask bit of its own (ccpj/contact_layout.py
#    TIP_RING_PROBES), instead of 1-2 per facet segment that touched 2-7 of the female face's narrow facets at once.
# 6: the male-surface probes at least 0.2 mm (ccpj/contact_layout.py SURFACE_PROBE_MIN_RADIUS): bands near the
#    bore cut into fewer, wider segments, a band at least 1.6 mm long, instead of 0.10-0.11 mm spheres on the
#    inner band's thin triangles that stopped the 40 deg cycles at 120 N at default and fine resolution.
# 7: the curve pairs the load cell's force, averaged over a sample's steps, with the travel averaged over the
#    same steps, and the indenter's work is that force times the sample's travel (yade_scripts/protocol.py
#    BeamTest._sample); until 6 the force went with the travel at the sample's end, half a sample on, which took
#    0.11 mJ off the fast 90 deg loop and left the books -0.23 % open.  The settling after the pull runs at the
#    step of the contacts the pull has made (BeamTest.pretension), not at the grounded bound's smaller one.
# 8: the outer cylinder's facets under the indenter: an odd number, the middle one centred on the top, so that the
#    indenter presses on a horizontal facet (ccpj/contact_layout.py outer_sector_facets); until 7 the top facet was
#    tilted by a quarter segment and pushed the tip sideways (the fast 90 deg loop 0.84 -> 0.42 mJ).
# (9: a version of 18 December 2026 ran the unloading's last 2 mm at half speed, entered abruptly: a spike in
#  the 40 deg unloading at 1.93 mm, 1.09 -> 1.41 -> 0.92 N.  It was withdrawn; its runs are not reused.)
# 10: the unloading's last 2 mm at half speed (numerics.liftoff_slow_zone_mm, liftoff_speed_fraction), entered
#    over 1 mm with a sin^2 blend (numerics.liftoff_blend_mm, ccpj/stroke.py): the 40 deg residual travel, read
#    where the beam lifts off the indenter, moved +3.2 % when the speed was halved (default, 50 N).  With the
#    slow zone set to 0 the cycle is version 8's to the bit.
# 11: the bore guide rings 1.0 mm inside each bore end, the string's nodes 0.5 mm (ccpj/contact_layout.py
#    GUIDE_INSET, STRING_NODE_INSET; until 10 both 0.5 mm), and the string threaded at its pretension before the
#    pull tops it up (yade_scripts/protocol.py BeamTest._thread_at_tension): a guide no longer sits on a kink
#    of the string.  The Ogden 40 deg cycle (drift guard at 17.6 mm until 10) and the 10 N one (15.1 mm) run
#    through with closed books (fast: -0.00 %); the default 40 deg beam at 50 N: E_app 372.1 -> 361.5 MPa, eta
#    0.099 -> 0.096 (docs/results.md).
# 12: compliant beads by default (bead.body_flexibility = 1; until 11 rigid clumps, now bead.body_flexibility =
#    0): every joint's contact springs in series with the body flexibility of one bead from a linear-elastic FE
#    of it (fe_reference/single_bead), and the edge-ring probes at least 1 mm (ccpj/bead_compliance.py).  At
#    model version 10 it took Table S2's E_app from +51..+60 % to -3.7..-2.0 % of the seed's FE, with the loss
#    factor unchanged near 0.1 (docs/fidelity.md); the numbers of version 12 are in docs/results.md.
# 13: issue 48's numerics (docs/performance.md): the loading starts over a 2 mm ramp (0.5 mm until 12), so that
#    the initial slope is read on a beam no longer ringing from its start (the fast 40 deg E_app of version 12 rose
#    by 3.1 % when its speed was halved); the middle of each stroke runs at three times the test's speed
#    (ccpj/stroke.py Cruise), with the samples at their rate in time; the string's nodes x400 (x100), so that the
#    beads' modes set the step.  Every figure in docs/ measured before this version says so.
MODEL_VERSION = 13


def config_hash(cfg: dict) -> str:
    """Stable hash of a resolved configuration (skips unchanged runs)."""
    return hashlib.sha256(json.dumps(cfg, sort_keys=True).encode()).hexdigest()[:16]


def readme_table() -> str:
    """Markdown table of every parameter (docs/configuration.md is generated from this)."""
    rows = ["| key | unit | default | allowed | source | meaning |", "| --- | --- | --- | --- | --- | --- |"]
    for p in SCHEMA:
        if p.choices:
            allowed = ", ".join(p.choices)
        elif p.bounds:
            lo, hi, lo_in, hi_in = p.bounds
            allowed = ("[" if lo_in else "(") + ("-inf" if lo is None else _fmt(lo)) + ", " + \
                      ("inf" if hi is None else _fmt(hi)) + ("]" if hi_in else ")")
        else:
            allowed = p.kind.__name__
        default = json.dumps(p.default) if isinstance(p.default, (str, bool)) else _fmt(p.default)
        rows.append(f"| `{p.key}` | {p.unit} | {default} | {allowed} | {p.source} | {p.doc} |")
    return "\n".join(rows)

