"""Inverse design over the tunability chart (issue 44): targets parsed and refused, the known answer of a
synthetic chart found, an impossible target answered in one line, the interpolant's stated uncertainty
measured on the stored chart (leave one out) and on the stored held-out designs, and one design run in YADE."""
import json
import math
import subprocess

import numpy as np
import pandas as pd
import pytest

from conftest import PY, ROOT
from ccpj.errors import ConfigError
from design.search import Target, parse_fix, parse_target, rank
from design.surrogate import Surrogate
from sweep.chart import ANGLE, FIGURES, TENSION

STORED = ROOT / "sweep" / "tables" / "tunability" / "chart_fast.csv"
VALIDATION = ROOT / "sweep" / "tables" / "tunability" / "design_validation_fast.csv"


def synthetic_chart(path=None) -> pd.DataFrame:
    """A chart on the real grid from closed forms: E_app = 40 (T / 5 N)^0.5 (90 / angle)^0.7 MPa and
    eta = 0.02 + 0.1 (90 - angle) / 60, plus figures the design needs to carry."""
    rows = []
    for a in (30, 40, 50, 60, 75, 90):
        for t in (5, 10, 20, 35, 50, 70, 100, 140):
            e = 40.0 * (t / 5.0) ** 0.5 * (90.0 / a) ** 0.7
            rows.append({"case": f"a{a}_T{t}N", ANGLE: a, TENSION: t, "test.start": "ideal", "status": "ok",
                         "apparent_bending_modulus_MPa": e, "apparent_bending_modulus_initial_MPa": 2 * e,
                         "loss_factor": 0.02 + 0.1 * (90 - a) / 60, "force_at_max_displacement_N": e / 60,
                         "residual_displacement_mm": 0.01 * (90 - a)})
    df = pd.DataFrame(rows)
    if path is not None:
        df.to_csv(path, index=False)
        path.with_suffix(".json").write_text(json.dumps({"overrides": ["numerics.resolution=fast"]}))
    return df


def test_targets_are_parsed_and_bad_ones_refused_in_one_line():
    assert parse_target("E_app_MPa=150") == Target("E_app_MPa", "equal", 150.0)
    assert parse_target("loss_factor_min=0.08").kind == "min"
    assert parse_target("residual_mm_max=0.5").bounds() == (-math.inf, 0.5)
    assert parse_fix("bead.cone_angle_deg=40") == (ANGLE, 40.0)
    for bad, words in (("stiffness=3", "not a figure of the chart"), ("E_app_MPa=abc", "not a number"),
                       ("E_app_MPa=-5", "allowed: a value > 0"), ("E_app_MPa", "expected FIGURE=VALUE")):
        with pytest.raises(ConfigError, match=words):
            parse_target(bad)
    with pytest.raises(ConfigError, match="not an axis of the chart"):
        parse_fix("bead.length_mm=20")


def test_the_design_finds_the_known_answer_of_a_synthetic_chart():
    sur = Surrogate(synthetic_chart())
    # at 45 deg, E_app = 150 MPa needs T = 5 (150 / (40 (2)^0.7))^2 = 27.0 N
    t_exact = 5.0 * (150.0 / (40.0 * 2.0 ** 0.7)) ** 2
    (best, *_) = rank(sur, [parse_target("E_app_MPa=150")], {ANGLE: 45.0}, 3)
    assert best.angle_deg == 45.0
    e_there = 40.0 * (best.tension_N / 5.0) ** 0.5 * 2.0 ** 0.7
    p = best.predicted["E_app_MPa"]
    assert p.low <= e_there <= p.high, (p, e_there)
    assert abs(e_there / 150.0 - 1) <= 0.05 and abs(best.tension_N / t_exact - 1) < 0.1
    # a bound: loss factor at least 0.1 exists only below 42 deg
    designs = rank(sur, [parse_target("loss_factor_min=0.1"), parse_target("E_app_MPa=100")], {}, 5)
    assert designs and all(d.angle_deg <= 42 for d in designs)


def test_an_impossible_target_gets_one_line_naming_the_nearest_and_exit_6(tmp_path):
    synthetic_chart(tmp_path / "chart.csv")
    res = subprocess.run([PY, "-m", "design", "--chart", str(tmp_path / "chart.csv"), "--target", "E_app_MPa=5000",
                          "--target", "loss_factor_min=0.05", "--no-run", "--out", str(tmp_path / "d")],
                         capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 6, res.stderr
    line, = res.stderr.strip().splitlines()
    assert "nearest attainable" in line and "E_app_MPa" in line and "spans" in line
    assert not (tmp_path / "d").exists()


def test_bad_chart_and_fix_give_one_line_and_exit_2(tmp_path):
    df = synthetic_chart().drop(columns=[TENSION])
    df.to_csv(tmp_path / "c.csv", index=False)
    (tmp_path / "c.json").write_text("{}")
    res = subprocess.run([PY, "-m", "design", "--chart", str(tmp_path / "c.csv"), "--target", "E_app_MPa=100",
                          "--no-run"], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 2 and "missing column 'test.pretension_N'" in res.stderr
    synthetic_chart(tmp_path / "ok.csv")
    res = subprocess.run([PY, "-m", "design", "--chart", str(tmp_path / "ok.csv"), "--target", "E_app_MPa=100",
                          "--fix", "bead.cone_angle_deg=120", "--no-run"], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1 and "outside the chart" in res.stderr


def test_the_stated_uncertainty_holds_for_the_chart_runs_left_out():
    """Each interior seated run of the stored chart (between others, as a design is) predicted from all the others,
    the sigma scale from the others alone: 80 % inside the stated interval, for the figures a design targets
    most (the issue's bar)."""
    loo = Surrogate(pd.read_csv(STORED)).leave_one_out(("E_app_MPa", "loss_factor", "F_max_N"), interior_only=True)
    for figure in ("E_app_MPa", "loss_factor", "F_max_N"):
        g = loo[(loo["figure"] == figure) & loo["interior"]]
        assert len(g) >= 10 and g["inside"].mean() >= 0.8, (figure, g[~g["inside"]])


def test_the_stored_held_out_designs_came_from_this_interpolant_and_landed_inside():
    val = pd.read_csv(VALIDATION)
    ok = val[val["status"] == "ok"]
    assert len(ok) >= 10 and ok["targeted_inside"].mean() >= 0.8
    sur = Surrogate(pd.read_csv(STORED))
    runs = {(a, t) for a, t in zip(sur.runs[ANGLE], sur.runs[TENSION])}
    for r in ok.to_dict("records"):
        assert (r[ANGLE], r[TENSION]) not in runs                  # held out: never a run of the chart
        p = sur.predict(r[ANGLE], r[TENSION])
        for name in ("E_app_MPa", "loss_factor"):
            assert np.isclose(p[name][0].mean, r[f"{name}_predicted"], rtol=1e-3)
            assert r[f"{name}_inside"] == bool(r[f"{name}_low"] <= r[f"{name}_achieved"] <= r[f"{name}_high"])


@pytest.mark.long
def test_the_best_design_is_run_in_yade_and_read_back(tmp_path):
    """A target between the chart's runs at 40 deg, proposed and run (fast, about 20 s): the achieved E_app is the
    run's own metrics.json, and it lands inside the interval stated for it."""
    res = subprocess.run([PY, "-m", "design", "--target", "E_app_MPa=260", "--fix", "bead.cone_angle_deg=40",
                          "--out", str(tmp_path / "d")], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stdout + res.stderr
    rec = json.loads((tmp_path / "d" / "design.json").read_text())
    run = rec["run"]
    assert run["status"] == "ok" and "numerics.resolution=fast" in run["overrides"]
    metrics = json.loads((tmp_path / "d" / run["case"] / "metrics.json").read_text())
    v = {x["figure"]: x for x in rec["verdicts"]}
    assert v["E_app_MPa"]["achieved"] == metrics[FIGURES["E_app_MPa"][0]]
    assert v["E_app_MPa"]["inside_interval"], v["E_app_MPa"]
