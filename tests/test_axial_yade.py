"""The tensile and compressive tests (issue 11, item 1) and the string laws inside the
beam (items 3, 5, 6), on a reduced beam (5 beads, fast resolution).  Each YADE scene
runs in its own process, as users run it."""
import json
import math

import pandas as pd
import pytest

from ccpj.string_law import string_area

REDUCED = ["bead.count=5", "numerics.resolution=fast"]
E_STRING = 4.08e9
K_STRING = E_STRING * string_area(0.55e-3) / 0.380      # N/m: the whole 380 mm string, linear law


def run(cli, out, test, *sets):
    args = ["yade_scripts/run_test.py", "--test", test, "--out", out]
    for s in REDUCED + list(sets):
        args += ["--set", s]
    res = cli(*args)
    assert res.returncode == 0, res.stderr[-800:]
    assert cli("postprocess/metrics.py", out).returncode == 0
    return (json.loads((out / "run.json").read_text()), json.loads((out / "metrics.json").read_text()),
            pd.read_csv(out / "curve.csv"))


@pytest.fixture(scope="module")
def tensile(tmp_path_factory):
    from conftest import run_cli
    return run(run_cli, tmp_path_factory.mktemp("t") / "tensile", "tensile", "test.pretension_N=30")


@pytest.fixture(scope="module")
def compressive(tmp_path_factory):
    from conftest import run_cli
    return run(run_cli, tmp_path_factory.mktemp("c") / "compressive", "compressive", "test.pretension_N=30")


def test_tensile_knee_sits_at_the_pretension(tensile):
    rec, m, curve = tensile
    assert m["test_type"] == "tensile" and m["max_displacement_mm"] == pytest.approx(1.0, abs=1e-3)
    assert m["knee"] and m["knee_force_N"] == pytest.approx(30.0, rel=0.1)
    # after the knee only the string resists: its own stiffness, EA / 380 mm
    assert m["final_stiffness_N_per_mm"] * 1e3 == pytest.approx(K_STRING, rel=0.15)
    # before it the beads (closed joints) and the string in parallel: far stiffer
    assert m["initial_stiffness_N_per_mm"] > 50 * m["final_stiffness_N_per_mm"]
    # the string's tension follows the pull once the joints open
    load = curve[curve.phase == "loading"]
    assert load["string_tension_N"].iloc[-1] == pytest.approx(30.0 + K_STRING * 1e-3 * (1.0 - m["knee_displacement_mm"]), rel=0.03)


def test_compression_is_carried_by_the_beads(compressive):
    rec, m, curve = compressive
    assert m["test_type"] == "compressive" and m["max_displacement_mm"] == pytest.approx(0.5, abs=1e-3)
    assert m["initial_stiffness_N_per_mm"] * 1e3 > 100 * K_STRING
    load = curve[curve.phase == "loading"]
    assert load["string_tension_N"].iloc[-1] < load["string_tension_N"].iloc[0]      # the string slackens


@pytest.mark.parametrize("which", ["tensile", "compressive"])
def test_axial_runs_keep_the_beam_record(which, request):
    rec, m, curve = request.getfixturevalue(which)
    assert rec["status"] == "ok" and rec["config"]["test"]["type"] == which
    assert abs(rec["energy_books"]["residual_fraction_of_loading_work"]) < 0.03
    assert {"time_s", "displacement_mm", "force_N", "string_tension_N", "phase", "indenter_work_J",
            "friction_dissipation_J", "damping_dissipation_J", "string_dissipation_J"} <= set(curve.columns)
    assert set(curve.phase) == {"loading", "unloading"} and len(curve) > 300


# ---------------------------------------------------------------- string laws in the beam
BEND90 = ["bead.cone_angle_deg=90", "test.max_displacement_mm=3"]


@pytest.fixture(scope="module")
def bending_laws(tmp_path_factory):
    from conftest import run_cli
    # one thread: the laws are compared to 1e-6, and two threads sum the interaction loop in an order of
    # their own each run (the linear and the lossless hysteretic law on two threads: 3 mN apart on 7.3 N at
    # model version 7; on one thread identical)
    def one_thread(*args):
        return run_cli(*args, threads=1)
    root = tmp_path_factory.mktemp("laws")
    cases = {"linear": [], "hysteretic_0": ["string.axial_law=hysteretic"],
             "hysteretic_0.2": ["string.axial_law=hysteretic", "string.loss_factor=0.2"],
             "ogden": ["string.axial_law=ogden"]}
    return {k: run(one_thread, root / k, "bending", *(BEND90 + v)) for k, v in cases.items()}


def test_zero_string_loss_is_the_linear_string(bending_laws):
    a, b = bending_laws["linear"][2], bending_laws["hysteretic_0"][2]
    assert (a["force_N"] - b["force_N"]).abs().max() < 1e-6 * a["force_N"].abs().max()
    assert b["string_dissipation_J"].abs().max() == 0.0


def test_every_law_holds_the_pretension_at_rest(bending_laws):
    for name, (rec, m, curve) in bending_laws.items():
        assert rec["checks"]["at_rest"]["tension_base_N"] == pytest.approx(50.0, rel=0.005), name


def test_string_hysteresis_damps_the_90deg_loop_in_its_own_books(bending_laws):
    rec0, m0, _ = bending_laws["linear"]
    rec, m, curve = bending_laws["hysteretic_0.2"]
    eb = rec["energy_books"]
    assert eb["string_dissipation_J"] > 0 and m["loss_factor"] > m0["loss_factor"]
    assert abs(eb["residual_fraction_of_loading_work"]) < 0.03
    # the Ogden string is softer than the linear one below 50 N and stiffer above: its pull to 50 N is longer
    assert bending_laws["ogden"][0]["checks"]["pretension"]["anchor_pull_mm"] > 2 * rec0["checks"]["pretension"]["anchor_pull_mm"]
