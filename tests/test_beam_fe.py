"""The open FE beam (fe_reference/beam/beam_fe.py, issue 41): it runs at a coarse mesh and its books close, its
stored results hold what the comparison reads, and bad input is refused with the parameter named."""
import json

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT

from ccpj import config as C
from ccpj.io import read_override_lines

SCRIPT = "fe_reference/beam/beam_fe.py"
STORED = ROOT / "fe_reference" / "beam" / "results"
COLUMNS = {"displacement_mm", "force_N", "phase", "cord_path_lengthening_mm", "tension_N", "bead_strain_energy_J",
           "cord_energy_J", "potential_energy_J"}


def loop_work(curve: pd.DataFrame) -> tuple[float, float]:
    d, f = curve["displacement_mm"].to_numpy() * 1e-3, curve["force_N"].to_numpy()
    seg = np.diff(d) * 0.5 * (f[1:] + f[:-1])
    i = int(np.where(curve["phase"] == "loading")[0][-1])
    return float(seg[:i].sum()), float(seg.sum())


@pytest.fixture(scope="module")
def coarse(tmp_path_factory):
    from conftest import run_cli
    out = tmp_path_factory.mktemp("beam_fe") / "a40"
    res = run_cli(SCRIPT, "--mesh-size-mm", "3", "--fine-mm", "1", "--travel-mm", "2", "--increment-mm", "0.5",
                  "--out", out, env={"OMP_NUM_THREADS": "1"})
    assert res.returncode == 0, res.stdout[-1500:] + res.stderr[-800:]
    return out


def check_folder(out):
    curve = pd.read_csv(out / "curve.csv")
    assert COLUMNS <= set(curve.columns)
    phases = curve["phase"].tolist()
    assert phases[0] == "loading" and phases[-1] == "unloading"
    assert phases == sorted(phases)                                     # loading, then unloading, once
    assert curve["displacement_mm"].iloc[0] == pytest.approx(0.0, abs=1e-9)
    energy = json.loads((out / "energy.json").read_text())
    w_load, w_loop = loop_work(curve)
    assert energy["loading_work_J"] == pytest.approx(w_load, rel=1e-6)
    assert energy["loop_area_J"] == pytest.approx(w_loop, rel=1e-6)
    assert 0 < energy["returned_work_J"] < energy["loading_work_J"]
    top = energy["at_largest_travel"]
    # the cord's springs hold T0 + k (elongation): their energy is about T0 times the path's lengthening
    t0 = curve["tension_N"].iloc[0]
    path = energy["cord_path_lengthening_at_largest_travel_mm"] * 1e-3
    assert path > 0
    assert top["cord_energy_J"] == pytest.approx(t0 * path, rel=0.05)
    assert top["bead_strain_energy_J"] > 0
    # friction takes energy, never gives it: the balance leaves a positive remainder over the cycle
    assert energy["at_the_end"]["friction_J"] > 0
    assert top["friction_J"] > 0
    over = read_override_lines(out / "dem_overrides.txt")
    cfg = C.load(None, over)                                           # the DEM reads every line
    cost = json.loads((out / "cost.json").read_text())
    assert cost["wall_s"] > 0 and cost["nodes"] > 0
    return curve, energy, cfg


def test_the_fe_runs_at_a_coarse_mesh_and_its_books_close(coarse):
    curve, energy, cfg = check_folder(coarse)
    assert cfg["bead"]["count"] == 5 and cfg["test"]["max_displacement_mm"] == 2
    load = curve[curve["phase"] == "loading"]
    assert load["displacement_mm"].max() == pytest.approx(2.0, abs=0.05)
    assert (np.diff(load["force_N"]) > 0).all()                         # a bending beam resists more as it goes


@pytest.mark.parametrize("angle", ["a40", "a90"])
def test_the_stored_results_hold_what_the_comparison_reads(angle):
    out = STORED / angle
    curve, energy, cfg = check_folder(out)
    assert cfg["bead"]["cone_angle_deg"] == float(angle[1:])
    # what the study found, kept true: the cord holds most of the loading work, as in the DEM (issue 41)
    assert energy["at_largest_travel"]["cord_energy_J"] > 0.5 * energy["loading_work_J"]


@pytest.mark.parametrize("args, key", [(["--beads", "1"], "--beads"), (["--mesh-size-mm", "0"], "--mesh-size-mm"),
                                       (["--travel-mm", "-2"], "--travel-mm"), (["--angle", "95"], "--angle")])
def test_bad_input_is_refused_naming_the_parameter(cli, tmp_path, args, key):
    res = cli(SCRIPT, *args, "--out", tmp_path / "x")
    assert res.returncode != 0
    assert key in res.stderr
    assert not (tmp_path / "x").exists()


# ------------------------------------------------------------------------- the DEM of the same beam (issue 41)
def dem_of(tmp_path, angle, *extra):
    from conftest import run_cli
    over = read_override_lines(STORED / angle / "dem_overrides.txt")
    out = tmp_path / angle
    args = ["yade_scripts/run_test.py", "--out", out]
    for o in over + list(extra):
        args += ["--set", o]
    res = run_cli(*args, threads=1)
    assert res.returncode == 0, res.stdout[-1500:] + res.stderr[-800:]
    res = run_cli("postprocess/metrics.py", out)
    assert res.returncode == 0, res.stderr[-800:]
    return json.loads((out / "metrics.json").read_text()), pd.read_csv(out / "curve.csv")


def fe_metrics(angle):
    from postprocess.metrics import curve_metrics
    from ccpj import metrics as M
    c = pd.read_csv(STORED / angle / "curve.csv")
    over = read_override_lines(STORED / angle / "dem_overrides.txt")
    curve = M.Curve.from_arrays(c["displacement_mm"] * 1e-3, c["force_N"], c["phase"])
    return curve_metrics(curve, C.load(None, over))


@pytest.mark.long
@pytest.mark.parametrize("angle", ["a40", "a90"])
def test_the_tendon_dem_meets_the_open_fe_on_force_and_damping(tmp_path, angle):
    """Issue 41's bar on the stored FE beams: F at the largest travel within 10 %, loss factor within 0.03, for
    the DEM with the frictionless tendon cord.  (The chain of elements misses it at 40 deg: F +30.3 % against the
    1.0 mm FE, docs/beam_fe_reference.md.)"""
    m, curve = dem_of(tmp_path, angle, "string.model=tendon")
    fe = fe_metrics(angle)
    assert abs(m["force_at_max_displacement_N"] / fe["force_at_max_displacement_N"] - 1) <= 0.10
    assert abs(m["loss_factor"] - fe["loss_factor"]) <= 0.03
    # one tension along the tendon, at every sample
    assert np.allclose(curve["string_tension_N"], curve["tip_tension_N"])
