"""The YADE beam at reduced (fast) resolution: assembly, pretension at rest,
sanity of the energy terms, refusals and unstable runs.  Each YADE scene runs
in its own process (run_test.py), as users run it."""
import json
import math

import pandas as pd
import pytest

FAST = ["--set", "numerics.resolution=fast"]


def run(cli, tmp_path, *sets, name="run"):
    out = tmp_path / name
    args = ["yade_scripts/run_test.py", "--test", "bending", "--out", out, *FAST]
    for s in sets:
        args += ["--set", s]
    return cli(*args), out


def test_bad_input_is_refused_before_anything_is_written(cli, tmp_path):
    res, out = run(cli, tmp_path, "test.pretension_N=-5")
    assert res.returncode == 2
    lines = [ln for ln in res.stderr.splitlines() if ln.strip() and not ln.startswith("Using python")]
    assert len(lines) == 1 and "test.pretension_N" in lines[0]
    assert not (out / "curve.csv").exists() and not (out / "run.json").exists()


def test_the_yade_launcher_finds_the_project(tmp_path):
    # `yade -x` sets __file__ to the launcher; the script must still find its modules
    import subprocess
    from conftest import ROOT
    res = subprocess.run(["yade", "-n", "-x", "yade_scripts/run_test.py", "--test", "bending", "--out",
                          str(tmp_path / "y"), "--set", "test.pretension_N=-1"], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 2, res.stderr[-500:]
    assert "test.pretension_N" in res.stderr and "ModuleNotFoundError" not in res.stderr


def test_an_unknown_test_type_is_refused(cli, tmp_path):
    res = cli("yade_scripts/run_test.py", "--set", "test.type=torsion", "--out", tmp_path / "t", *FAST)
    assert res.returncode == 2 and "test.type" in res.stderr and "tensile" in res.stderr
    assert not (tmp_path / "t" / "run.json").exists()


def test_sinking_beads_stop_the_run_without_a_curve(cli, tmp_path):
    # a bead 500 times softer than resin lets the probes sink under the pretension
    res, out = run(cli, tmp_path, "bead.youngs_modulus_GPa=0.001", "test.max_displacement_mm=1")
    assert res.returncode == 3
    rec = json.loads((out / "run.json").read_text())
    # the string is threaded at its tension at once (BeamTest._thread_at_tension): the soft beads are struck and
    # one flies off before any sinks far, so the run stops on the speed check; with the tension pulled on slowly
    # (model version 10) it stopped on the overlap check.  Either way: failed, with its reason, and no curve.
    assert rec["status"] == "failed" and (("overlaps its facet" in rec["failure"] and "probe of joint" in rec["failure"])
                                          or "a bead moves at" in rec["failure"]), rec["failure"]
    assert not (out / "curve.csv").exists()
    # the failed state is kept for diagnosis, and the half-space check reads it
    contacts = pd.read_csv(out / "contacts_at_failure.csv")
    assert len(contacts) > 0 and contacts["overlap_mm"].max() > 0.05
    res = cli("postprocess/half_space.py", out)
    assert res.returncode == 0, res.stderr
    assert "half-space approach under the same forces" in res.stdout and (out / "half_space_check.csv").is_file()


def test_a_beam_that_cannot_hold_its_shape_is_a_finding_not_a_failure(cli, tmp_path):
    """Issue 31: with no pretension the beads are not jammed and the cantilever sinks under its weight.  That is
    the physics' answer (status "not_held", exit 4, the sag in the reason), not a failed run (status "failed",
    exit 3), and there is no curve."""
    res, out = run(cli, tmp_path, "test.pretension_N=0", "bead.count=5", "test.max_displacement_mm=1")
    assert res.returncode == 4 and res.stderr.strip().splitlines()[-1].startswith("not held: "), res.stderr[-500:]
    rec = json.loads((out / "run.json").read_text())
    assert rec["status"] == "not_held" and "does not hold its shape" in rec["failure"], rec.get("failure")
    assert rec["checks"]["at_rest"]["tip_sag_mm"] > rec["checks"]["at_rest"]["tip_sag_limit_mm"]
    assert not (out / "curve.csv").exists()


@pytest.fixture(scope="module")
def short_cycle_90(tmp_path_factory):
    """A 90 deg beam, 50 N, with gravity, 1 mm down and back."""
    from conftest import run_cli
    return run(run_cli, tmp_path_factory.mktemp("b90"), "bead.cone_angle_deg=90", "test.max_displacement_mm=1")


@pytest.fixture(scope="module")
def frictionless_90(tmp_path_factory):
    """The same, every friction 0 and no gravity (without friction the flat joints let
    the tip sag 0.56 mm under self-weight, which the at-rest check refuses)."""
    from conftest import run_cli
    return run(run_cli, tmp_path_factory.mktemp("f90"), "bead.cone_angle_deg=90", "test.max_displacement_mm=1",
               "friction.bead_bead=0", "friction.string_bead=0", "friction.indenter_bead=0", "test.gravity=false")


def test_at_rest_the_beam_holds_and_tensions_agree(short_cycle_90):
    res, out = short_cycle_90
    assert res.returncode == 0, res.stderr[-2000:]
    rec = json.loads((out / "run.json").read_text())
    rest = rec["checks"]["at_rest"]
    assert rest["tip_sag_mm"] < 0.5
    assert abs(rest["tension_tip_N"] - rest["tension_base_N"]) < 0.02 * rest["tension_base_N"]
    assert rest["tension_base_N"] == pytest.approx(50, rel=0.01)
    assert rest["max_probe_overlap_mm"] < 0.05


def test_without_friction_nothing_is_dissipated_by_friction(frictionless_90):
    res, out = frictionless_90
    assert res.returncode == 0, res.stderr[-2000:]
    c = pd.read_csv(out / "curve.csv")
    assert set(c["phase"]) == {"loading", "unloading"}
    assert {"time_s", "displacement_mm", "force_N", "string_tension_N", "phase"} <= set(c.columns)
    assert c["friction_dissipation_J"].abs().max() == 0.0
    assert c["force_N"].max() > 0.1                     # the indenter did load the beam
    assert c["displacement_mm"].max() == pytest.approx(1.0, abs=0.01)


def test_energy_books_close(short_cycle_90):
    """The indenter's work is placed: elastic, gravity, kinetic and friction terms.  Until model
    version 7 this was a known defect put down to vibration (~28 % of the loading work left over
    on this 1 mm cycle, -0.23 % on a 20 mm one): it was the work integrated from the averaged force
    paired with the travel half a sample on.  Measured now: -0.05 %."""
    res, out = short_cycle_90
    assert res.returncode == 0
    eb = json.loads((out / "run.json").read_text())["energy_books"]
    assert abs(eb["residual_fraction_of_loading_work"]) < 0.005


def test_the_unloading_slows_over_its_last_stretch(short_cycle_90):
    """numerics.liftoff_slow_zone_mm (2 mm by default; at most a tenth of the stroke: 0.1 mm of this 1 mm
    one) runs at numerics.liftoff_speed_fraction (0.5) of the speed.  The loading and the unloading strokes
    end alike (the same speed ramp, the same last sample taking up what is left), so the slow zone shows as
    the unloading's last 0.1 mm taking longer than the loading's: 1.77 times with the zone entered abruptly
    (18 December), 0.90 without the zone."""
    import numpy as np
    res, out = short_cycle_90
    assert res.returncode == 0, res.stderr[-800:]
    c = pd.read_csv(out / "curve.csv")
    load, unload = c[c.phase == "loading"], c[c.phase == "unloading"]
    d_l, t_l = load.displacement_mm.to_numpy(), load.time_s.to_numpy()
    d_u, t_u = np.r_[d_l[-1], unload.displacement_mm], np.r_[t_l[-1], unload.time_s]
    zone = 0.1 * 1.0
    loading_end = t_l[-1] - np.interp(d_l[-1] - zone, d_l, t_l)
    unloading_end = t_u[-1] - np.interp(-zone, -d_u, t_u)      # travel falls on the way back
    assert unloading_end / loading_end > 1.5, (loading_end, unloading_end)


@pytest.mark.parametrize("angle", ["40"])
def test_the_contacts_time_step_is_the_real_stability_limit(cli, angle):
    """timestep.py's omega_max from the contacts present: 0.9 of 2 / omega_max stays at rest,
    1.1 of it blows up within 1000 steps (leap-frog's limit is omega dt = 2); so the step is
    neither a loose bound nor optimistic by more than 10 %, which numerics.timestep_safety = 0.7 covers.
    (Rigid beads, model versions 10-11: 0.95 held.  Compliant beads, model version 12, fast: 0.95 blows up at
    40 deg and holds at 90 deg, 0.9 and 0.8 hold at 40 deg (22 December 2026): the linearised contacts are
    5-10 % optimistic there.  Model version 13, the string's nodes x400 so that the beads' modes set the step:
    0.95 holds at both angles, 1.0 blows up at 40 deg and holds 1000 steps at 90 deg (23 December).)"""
    def grow(fraction):
        res = cli("tests/yade_probes/timestep_limit.py", fraction, angle)
        assert res.returncode == 0, res.stderr[-800:]
        return json.loads(res.stdout.strip().splitlines()[-1])
    below, above = grow(0.9), grow(1.1)
    assert below["ke_max_J"] < 1e-6, below                     # at rest: micro-joules at most
    assert above["ke_max_J"] > 1e3 * max(below["ke_max_J"], 1e-9), above


def test_every_probe_touches_one_facet_at_rest(cli):
    """After the pretension each probe has one contact: YADE gives every facet a sphere touches a contact
    with the probe's full stiffness, so two would double it.  Until model version 5 the tip ring's probes
    touched 2 facets each at fast (236 contacts for 120 probes) and 3-4 at default, a tip ring 2-4 times
    stiffer than its strip; now each has a triangle and a mask bit of its own."""
    res = cli("tests/yade_probes/contacts_per_probe.py", "40")
    assert res.returncode == 0, res.stderr[-800:]
    out = json.loads(res.stdout.strip().splitlines()[-1])
    from ccpj.contact_layout import TIP_RING_PROBES
    hist = out["contacts_per_probe"]
    assert hist["male_tip_edge"] == {"1": TIP_RING_PROBES * (out["beads"] - 1)}, hist
    for role, h in hist.items():
        assert set(h) <= {"0", "1"} and h.get("1", 0) > 0, (role, h)


LOG_PROBE = """
import sys
sys.path.insert(0, "yade_scripts")
import yade_env, yade.log
print("available", yade_env._LOG_CORE.available, flush=True)
with yade_env.yade_log_off():
    print("-- inside", flush=True)
    yade.log.testAllLevels()
print("-- after", flush=True)
yade.log.testAllLevels()
"""


def test_yade_log_is_off_while_stepping_and_back_after(cli):
    # YADE's C++ log costs ~40 % of a step (yade_env._BoostLogCore): it is off inside yade_log_off only
    res = cli("-c", LOG_PROBE, env={"CCPJ_YADE_LOG": "0"})
    assert res.returncode == 0, res.stderr[-500:]
    out = res.stdout + res.stderr
    assert "available True" in out
    # C++ writes to its own stream: what it printed is counted, not placed
    assert out.count("LOG_3_WARN") == 1 and out.count("LOG_2_ERROR") == 1


def test_the_log_switch_does_not_change_the_curve(cli, tmp_path):
    # the same 1 mm 90 deg cycle on one thread with YADE's log on and off: the curve to the bit
    runs = {}
    for name, env in (("off", {"CCPJ_YADE_LOG": "0"}), ("on", {"CCPJ_YADE_LOG": "1"})):
        out = tmp_path / name
        res = cli("yade_scripts/run_test.py", "--test", "bending", "--out", out, *FAST, "--set", "bead.cone_angle_deg=90",
                  "--set", "test.max_displacement_mm=1", threads=1, env=env)
        assert res.returncode == 0, res.stderr[-500:]
        runs[name] = (out / "curve.csv").read_bytes()
        rec = json.loads((out / "run.json").read_text())
        assert rec["yade_log"] == ("off while stepping" if name == "off" else "on (CCPJ_YADE_LOG)")
    assert runs["off"] == runs["on"]


def test_the_string_nodes_set_the_step_at_x100_and_the_beads_at_x400(cli):
    """Issue 48: at the string's x100 of model version 12 the highest mode is the axial ringing of the 1 mm cord
    segment across each joint (most of its strain in the string's segments, most of its kinetic energy in the
    nodes); at x400 it is a bead rocking on its contacts (fast 40 deg).  top_mode's eigenvector is the same
    system as contacts_omega's, so their omegas agree."""
    def mode(*overrides):
        res = cli("tests/yade_probes/top_mode.py", "40", *overrides)
        assert res.returncode == 0, res.stderr[-800:]
        return json.loads(res.stdout.strip().splitlines()[-1])
    light = mode("numerics.string_density_scale=100")
    heavy = mode("numerics.string_density_scale=400")
    for m in (light, heavy):
        assert m["omega"] == pytest.approx(m["omega_contacts"], rel=1e-9)
        shares = [m[f"{c}_strain_share"] for c in ("bead_bead", "string_segment", "string_bore", "indenter")]
        assert sum(shares) == pytest.approx(1.0, abs=1e-9)
    assert light["string_segment_strain_share"] > 0.9 and light["string_node_kinetic_share"] > 0.5, light
    assert heavy["bead_bead_strain_share"] > 0.5 and heavy["string_node_kinetic_share"] < 0.3, heavy
    assert heavy["bead_rotation_kinetic_share"] > 0.5, heavy
    # the nodes' mode falls with the root of their mass: x4 takes it below the beads' (about 0.7 of x100's)
    assert heavy["omega"] < 0.75 * light["omega"]
