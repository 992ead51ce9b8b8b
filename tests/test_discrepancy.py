"""The discrepancy workflow (issue 12): the measured-data interface, the
features, the effect library, and the proof on hidden effects.

Proof cases: measured data made by the model itself (discrepancy/synthetic.py)
on the reduced beam of tests/data/discrepancy_base.toml (4 joints, 4 mm of
travel, fast resolution), at 40 and 90 deg, 50 N, with one change hidden,
three repeats with 5 % beam-to-beam force scatter and 0.01 N load-cell noise.
The hidden value is drawn (seeded) within the inner 70 % of the effect's
bounds, away from the model's own value; it must be recovered within RECOVERY_TOL of the bounds' span (on the
log scale for the modulus).  Model runs are cached across the cases."""
import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import PY, ROOT
from ccpj import config as C
from discrepancy import effects as EF
from discrepancy import null as NULL

BASE = ROOT / "tests" / "data" / "discrepancy_base.toml"
CONDITIONS = ["a40:bead.cone_angle_deg=40", "a90:bead.cone_angle_deg=90"]
RECOVERY_TOL = 0.15


def write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def run_discrepancy(measured, out, cache, *extra):
    """The workflow's command line on the reduced beam; no next-test search unless ``extra`` asks for one
    (its runs would add minutes to the suite; its logic is tested on the formulas below)."""
    if "--next-test-conditions" not in extra:
        extra = (*extra, "--next-test-conditions", "0")
    return subprocess.run([PY, "-m", "discrepancy", "--measured", str(measured), "--out", str(out), "--config",
                           str(BASE), "--cache", str(cache), *extra], cwd=ROOT, capture_output=True, text=True)


# ------------------------------------------------------------------ the interface

CURVE = "displacement_mm,force_N\n" + "".join(f"{d:.2f},{f:.3f}\n" for d, f in
                                              zip(np.linspace(0, 4, 21), np.linspace(0, 8, 21))) + \
        "".join(f"{d:.2f},{f:.3f}\n" for d, f in zip(np.linspace(3.8, 0.2, 19), np.linspace(7, 0.2, 19)))


@pytest.mark.parametrize("files, words", [
    ({"c/conditions.toml": "[bead]\ncone_angle_deg = 40\n", "c/r1.csv": "travel,force_N\n0,0\n"}, "missing column 'displacement_mm'"),
    ({"c/conditions.toml": "[bead]\ncone_angel_deg = 40\n", "c/r1.csv": CURVE}, "'bead.cone_angel_deg' is not in the configuration schema"),
    ({"c/conditions.toml": "[test]\npretension_N = -5\n", "c/r1.csv": CURVE}, "test.pretension_N"),
    ({"c/r1.csv": CURVE}, "conditions.toml: missing"),
    ({"c/conditions.toml": "[bead]\ncone_angle_deg = 40\n"}, "no curve"),
    ({"c/conditions.toml": "[bead]\ncone_angle_deg = 40\n",
      "c/r1.csv": "displacement_mm,force_N\n0,0\n1,1\n0.5,1.5\n2,2\n3,3\n4,4\n3,3\n2,2\n"}, "not monotone"),
    ({"c/conditions.toml": "[bead]\ncone_angle_deg = 40\n", "c/summary.csv": "quantity,value,std\nstifness,1,0.1\n"},
     "quantity 'stifness' is not a feature"),
])
def test_bad_measured_data_refused_in_one_line(tmp_path, files, words):
    for name, text in files.items():
        write(tmp_path / "m" / name, text)
    r = run_discrepancy(tmp_path / "m", tmp_path / "o", tmp_path / "cache")
    assert r.returncode == 2, r.stdout + r.stderr
    assert words in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_unknown_effect_refused(tmp_path):
    write(tmp_path / "m/c/conditions.toml", "[bead]\ncone_angle_deg = 40\n")
    write(tmp_path / "m/c/r1.csv", CURVE)
    r = run_discrepancy(tmp_path / "m", tmp_path / "o", tmp_path / "cache", "--effects", "bead_frction")
    assert r.returncode == 2 and "allowed: " in r.stderr, r.stderr


def test_effect_library_is_switchable_and_bounded():
    base = C.load()
    assert {"bead_modulus", "edge_radius", "bead_friction", "bore_friction"} <= set(EF.LIBRARY)
    for e in EF.LIBRARY.values():
        p = C.PARAMS[e.key]
        lo, hi = e.bounds
        assert lo < hi
        for v in (lo, hi, *e.grid(3)):
            C.load(overrides=e.overrides(v))                    # every value it may set is a valid model
        assert lo <= e.off_value(base) <= hi, e.name            # the model as it stands is inside the bounds
        assert p.unit == e.unit


def test_features_toe_and_sampling():
    from discrepancy.features import curve_features
    from ccpj.metrics import Curve
    cfg = C.load()
    d = np.linspace(0, 4e-3, 201)
    stiff = Curve.from_arrays(d, 2000 * d)
    soft = Curve.from_arrays(d, 2000 * np.clip(d - 0.5e-3, 0, None))
    assert abs(curve_features(stiff, cfg)["toe_length_mm"]) < 0.01
    assert curve_features(soft, cfg)["toe_length_mm"] == pytest.approx(0.5, abs=0.02)
    # the initial slope does not depend on where the curve was sampled densely
    dense = np.concatenate([np.linspace(0, 0.1e-3, 200), np.linspace(0.1e-3, 4e-3, 50)[1:]])
    f = 2000 * dense + 3e5 * dense ** 2 * 0
    a = curve_features(Curve.from_arrays(dense, np.where(dense < 0.05e-3, 0, f)), cfg)["apparent_bending_modulus_MPa"]
    u = np.linspace(0, 4e-3, 250)
    b = curve_features(Curve.from_arrays(u, np.where(u < 0.05e-3, 0, 2000 * u)), cfg)["apparent_bending_modulus_MPa"]
    assert a == pytest.approx(b, rel=0.02)


def test_the_model_is_read_at_the_measured_travels():
    """A 1 mm tensile-like cycle whose unloading rises by 0.3 N over its first 8 um (as the model's does) and
    then falls at 1.5 N/mm.  A record sampled every 0.02 mm has no sample inside the rise, so its slope over
    the top 10 % of the unloading (-0.15 N/mm) is not that of the dense samples (0.68 N/mm).  Read at the
    record's travels, the model gives the record's value."""
    from discrepancy.features import curve_features, read_as
    from ccpj.metrics import Curve
    cfg = C.load(overrides=["test.type=tensile"])

    def cycle(up, down):
        rise = np.interp(down, [1e-3 - 8e-6, 1e-3], [0.3, 0.0])      # 0.3 N below the top 8 um
        load = 50 + 52e3 * up
        return np.concatenate([up, down]), np.concatenate([load, 50 + 52 + rise - 1.5e3 * (1e-3 - down)])

    dense_d, dense_f = cycle(np.linspace(0, 1e-3, 400), np.concatenate([np.linspace(1e-3, 0.99e-3, 40),
                                                                        np.linspace(0.99e-3, 0, 200)[1:]]))
    n_up = 400
    model = Curve.from_arrays(dense_d, dense_f, ["loading"] * n_up + ["unloading"] * (len(dense_d) - n_up))
    grid = np.linspace(0, 1e-3, 51)
    rec_d, rec_f = cycle(grid, grid[::-1][1:])
    record = Curve.from_arrays(rec_d, rec_f)
    own = curve_features(model, cfg)["unloading_stiffness_N_per_mm"]
    measured = curve_features(record, cfg)["unloading_stiffness_N_per_mm"]
    read = curve_features(read_as(model, record), cfg)["unloading_stiffness_N_per_mm"]
    assert read == pytest.approx(measured, rel=0.02)
    assert abs(own - measured) > 0.2 * abs(measured), (own, measured)
    # the branches keep their travels and every loading feature is the record's
    again = read_as(model, record)
    assert np.array_equal(again.displacement, record.displacement) and again.loading.sum() == record.loading.sum()
    assert curve_features(again, cfg)["peak_force_N"] == pytest.approx(curve_features(record, cfg)["peak_force_N"])


# ------------------------------------------------------------------ the proof on hidden effects

@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("discrepancy_cache")


def draw(effect, seed):
    """A hidden value within the inner 70 % of the bounds (calibration scale), seeded, and at least 20 % of
    the span away from the model's own value: nearer, the change hides in the 5 % scatter of the repeats
    (bead_modulus 0.529 against 0.571 GPa gave p = 0.024, no significant discrepancy, as it should)."""
    rng = np.random.default_rng(seed)
    scale = (math.log, math.exp) if effect.log_scale else (lambda v: v, lambda v: v)
    lo, hi = (scale[0](b) for b in effect.bounds)
    off = scale[0](effect.off_value(C.load()))
    while True:
        u = lo + (0.15 + 0.7 * rng.random()) * (hi - lo)
        if abs(u - off) >= 0.2 * (hi - lo):
            return float(f"{scale[1](u):.3g}")


def make_measured(tmp_path, cache, hidden, seed=7, conditions=CONDITIONS):
    m = tmp_path / "measured"
    cmd = [PY, "-m", "discrepancy.synthetic", "--out", str(m), "--config", str(BASE), "--cache", str(cache),
           "--seed", str(seed)]
    for c in conditions:
        cmd += ["--condition", c]
    for h in hidden:
        cmd += ["--hidden", h]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    # the folder is what a lab would hand over: conditions and curves, no answer key, no hidden key named
    files = [p for p in m.rglob("*") if p.is_file()]
    assert {p.suffix for p in files} <= {".toml", ".csv"}, files
    assert all(p.parent.parent == m for p in files), files
    for h in hidden:
        key, value = h.split("=")
        said = f"{key.split('.')[-1]} = {value}"
        assert not any(said in p.read_text() for p in files if p.suffix == ".toml"), (h, files)
    return m


def result_of(tmp_path, cache, measured, *extra):
    r = run_discrepancy(measured, tmp_path / "out", cache, *extra)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr
    res = json.loads((tmp_path / "out" / "discrepancy.json").read_text())
    assert (tmp_path / "out" / "model.toml").is_file() and (tmp_path / "out" / "report.html").is_file()
    return res


# string_hysteresis is named on the DEM by test_the_loop_closes_on_the_reduced_beam (from a tensile test added
# to bending, as a second effect, within 15 % of its span): its own case here (a90 + a tensile test, 144 s)
# went to keep the suite under 20 min when that test came (22 December 2026: 22 min 37 s with both)
@pytest.mark.parametrize("name, seed, conditions", [
    ("bead_friction", 11, CONDITIONS), ("bead_modulus", 12, CONDITIONS), ("edge_radius", 13, CONDITIONS),
    ("initial_misalignment", 14, CONDITIONS)])
def test_hidden_effect_is_named_and_recovered(tmp_path, cache, name, seed, conditions):
    effect = EF.LIBRARY[name]
    value = draw(effect, seed)
    measured = make_measured(tmp_path, cache, effect.overrides(value), conditions=conditions)
    for c in conditions:
        # the folders carry nothing of the hidden change
        text = (measured / c.split(":")[0] / "conditions.toml").read_text()
        assert effect.key.split(".")[1] not in text and "hysteretic" not in text
    res = result_of(tmp_path, cache, measured)
    assert res["verdict"] == "explained" and res["named_effect"] == name, (value, res["reason"], res["ranking"])
    got = res["parameters"][effect.key]["value"]
    scale = (lambda v: math.log(v)) if effect.log_scale else (lambda v: v)
    span = scale(effect.bounds[1]) - scale(effect.bounds[0])
    assert abs(scale(got) - scale(value)) <= RECOVERY_TOL * span, (name, value, got)
    assert res["gap_norm_after"] < res["gap_norm_before"] and res["shrink"] > 0.3
    cfg = C.load(tmp_path / "out" / "model.toml")
    assert C.get(cfg, effect.key) == pytest.approx(got)
    # a rerun costs nothing: every model run is cached
    again = run_discrepancy(measured, tmp_path / "out2", cache)
    assert "skipped (complete)" in again.stdout and " ok in " not in again.stdout


def test_negative_control_names_nothing(tmp_path, cache):
    res = result_of(tmp_path, cache, make_measured(tmp_path, cache, [], seed=21))
    assert res["verdict"] == "no significant discrepancy" and res["named_effect"] is None, res["reason"]


def test_change_outside_the_library_is_not_named_confidently(tmp_path, cache):
    """The beams were tensioned to 35 N where the conditions say 50 N (a force stand off by 30 %): no effect
    of the library is that.  (A softer string, 2.0 instead of 4.08 GPa, or a 120 mm string make no significant
    gap on this reduced beam: the tension hardly changes over 4 mm of travel.)

    One effect only (--max-effects 1): the second stage adds 52 reduced runs here (98 in all, 5.5 min of a
    22.5 min suite, 17 December 2026), and the suite must stay under 20 min.  With the second stage this case
    also ends "unexplained", nothing named (edge_radius 0.74 mm + bead_friction 0.134 still leave a significant
    gap; README); forward selection's rule is tested on the model of formulas below, and on the DEM by the
    full-size study (Table S2)."""
    res = result_of(tmp_path, cache, make_measured(tmp_path, cache, ["test.pretension_N=35"], seed=31),
                    "--max-effects", "1")
    assert res["gap_norm_before"] > 2
    assert res["verdict"] != "explained" and res["named_effect"] is None, (res["reason"], res["ranking"])


# A known failure from model version 13 (issue 48) until 24 December 2026: the string's 99 % interval missed the
# truth 0.04 (fits of 0.03975 and 0.05475 on two commits, each under an interval of +-0.002).  It passes again
# since the second stage reads the other effects by superposition and the verifying runs stop at a promised gain
# of one unit of chi^2 (issue 47; xpassed on a fresh clone at b70969d, 185 s).
@pytest.mark.long        # 185 s of the suite's 18.7 min on a fresh clone here (24 December 2026)
def test_the_loop_closes_on_the_reduced_beam(tmp_path, cache):
    """Issue 34, item 4, on the DEM: a bead friction of 0.25 and a hysteretic string of loss factor 0.04
    hidden together, bending at 40 and 90 deg.  Over 4 mm of bending the string's tension moves by a few
    tenths of a newton, so so small a loss sits below the noise (at 0.2 the workflow names both from the
    bending alone, 0.248 and 0.1935, 22 December 2026): the workflow names the friction, lists the string's
    loss as not excluded with a range that holds 0.04 (0.01875-0.06375), and its next test is one the
    string shows in (the tensile test, expected separation 340); that condition's data, made from the same
    hidden truth and added to the measured folder, lead it to name both, each within 15 % of its span
    (0.2473 and 0.0367, interval 0.033-0.0405: 24 December 2026), the string's interval off its off value.  Three candidates (the friction, the string,
    the edge radius) keep the suite's time; the first two conditions' grid runs are the hidden-effect
    tests' own, from the cache.  (With two, friction and string, the string's unexcluded range came out
    0-0.03975: the truth 0.04 a hair outside it, at the 99 % level.)"""
    hidden = ["friction.bead_bead=0.25", "string.axial_law=hysteretic", "string.loss_factor=0.04"]
    effects = ("--effects", "bead_friction,string_hysteresis,edge_radius")
    measured = make_measured(tmp_path, cache, hidden, seed=41)
    r = run_discrepancy(measured, tmp_path / "first", cache, *effects, "--next-test-conditions", "4")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr
    first = json.loads((tmp_path / "first" / "discrepancy.json").read_text())
    assert first["named_effects"] == ["bead_friction"], (first["reason"], first["ranking"])
    row = next((x for x in first["not_excluded"] if x["name"] == "string_hysteresis"), None)
    assert row is not None and row["range"][0] <= 0.04 <= row["range"][1], first["not_excluded"]
    nxt = first["next_test"]
    assert nxt is not None and nxt["expected_separation_chi2"]["string_hysteresis"] > 10, nxt
    # the lab measures the recommended condition on the same beams
    extra = tmp_path / "next"
    over = ",".join(f"{k}={v}" for k, v in nxt["settings"].items())
    make_measured(extra, cache, hidden, seed=42, conditions=[f"{nxt['condition']}:{over}"])
    subprocess.run(["cp", "-r", str(extra / "measured" / nxt["condition"]), str(measured)], check=True)
    again = result_of(tmp_path, cache, measured, *effects)
    assert sorted(again["named_effects"]) == ["bead_friction", "string_hysteresis"], (again["reason"], again["ranking"])
    assert again["parameters"]["friction.bead_bead"]["value"] == pytest.approx(0.25, abs=RECOVERY_TOL * 0.3)
    string = again["parameters"]["string.loss_factor"]
    assert string["value"] == pytest.approx(0.04, abs=RECOVERY_TOL * 0.3)
    assert 0 < string["interval"][0] <= 0.04 <= string["interval"][1], string


# ------------------------------------------------------------------ forward selection, on a model of formulas

class FormulaModel:
    """Stands in for the DEM in the workflow's logic: each feature of each condition a smooth formula of
    the three effects' keys, so that a case costs milliseconds.  The formulas' pattern is what tells the
    effects apart (friction moves the damping, the modulus the stiffness at both angles, the edge radius
    the 90 deg stiffness most)."""
    KEYS = {"friction.bead_bead": "mu", "bead.youngs_modulus_GPa": "E", "bead.edge_radius_mm": "rp"}
    # the formulas stand in for a DEM whose features scatter by 3 % (what the workflow measures from a run
    # at a shorter time step, discrepancy/null.py): the run at a shorter step moves every feature by
    # 3 % sqrt(2) / 1.4826, so that the workflow's robust pooled estimate, 1.4826 median |change| / sqrt(2),
    # reads 3 %.  (Until issue 34 the workflow took a fixed 3 %; these cases were designed at it.)
    SCATTER = 0.03

    def __init__(self, base_overrides=()):
        self.base = list(base_overrides)
        self.cache, self.runs = "formulas", {}

    def config(self, cond, effect_overrides=()):
        return C.load(None, cond.overrides() + self.base + list(effect_overrides))

    def features(self, cond, overrides):
        cfg = self.config(cond, overrides)
        mu = C.get(cfg, "friction.bead_bead") - 0.15
        lg = math.log(C.get(cfg, "bead.youngs_modulus_GPa") / 0.571)
        rp = C.get(cfg, "bead.edge_radius_mm") - 0.5
        if cond.name == "a40":
            return {"apparent_bending_modulus_MPa": 300 * (1 + 0.5 * lg - 0.3 * rp),
                    "loss_factor": 0.10 + 0.6 * mu, "peak_force_N": 5 * (1 + 0.3 * lg + 0.5 * mu),
                    "residual_displacement_mm": 0.4 + 2 * mu + 0.3 * rp, "W_D_J": 0.018 * (1 + 3 * mu)}
        return {"apparent_bending_modulus_MPa": 320 * (1 + 0.2 * lg - 0.8 * rp),
                "loss_factor": 0.01 + 0.1 * mu, "peak_force_N": 3 * (1 + 0.6 * lg - 0.3 * rp),
                "residual_displacement_mm": 0.05 + 0.2 * rp, "W_D_J": 0.001 * (1 + 2 * mu + 0.5 * lg)}

    def evaluate(self, points, label="model"):
        out = []
        for c, o in points:
            f = self.features(c, list(o))
            if C.get(self.config(c, list(o)), "numerics.timestep_safety") != 0.7:
                f = {k: v * (1 + math.sqrt(2) * self.SCATTER / NULL.ROBUST_SIGMA) for k, v in f.items()}
            out.append(f)
        return out


def formula_conditions(hidden, scale=None):
    from discrepancy.measured import Condition
    truth = FormulaModel(hidden)
    conds = []
    for name, angle in (("a40", 40), ("a90", 90)):
        c = Condition(name, Path("."), {"bead.cone_angle_deg": angle})
        f = truth.features(c, [])
        if scale:
            f = {k: v * scale.get(k, 1.0) for k, v in f.items()}
        c.summary = {k: (v, 0.02 * abs(v)) for k, v in f.items()}
        conds.append(c)
    return conds


FORMULA_EFFECTS = ["bead_friction", "bead_modulus", "edge_radius"]


def test_a_second_effect_is_added_by_forward_selection():
    from discrepancy import workflow as W
    res = W.run(formula_conditions(["friction.bead_bead=0.25", "bead.youngs_modulus_GPa=1.2"]),
                EF.select(FORMULA_EFFECTS), FormulaModel(), progress=lambda m: None)
    assert res["verdict"] == "explained" and sorted(res["named_effects"]) == ["bead_friction", "bead_modulus"], \
        (res["reason"], res.get("second_stage", {}).get("ranking"))
    assert res["parameters"]["friction.bead_bead"]["value"] == pytest.approx(0.25, abs=0.15 * 0.5)
    assert math.log(res["parameters"]["bead.youngs_modulus_GPa"]["value"] / 1.2) == pytest.approx(0, abs=0.3)
    assert res["named_effect"] == res["named_effects"][0] and res["second_stage"]["margins"]["vs_first_alone"] >= 10
    # a first that does not beat its runner-up by the margin: the pair is those two
    tie = W.run(formula_conditions(["bead.edge_radius_mm=0.3", "friction.bead_bead=0.1"]), EF.select(FORMULA_EFFECTS),
                FormulaModel(), progress=lambda m: None)
    assert tie["margins"]["vs_runner_up"] < W.MARGIN_RUNNER, tie["ranking"]
    assert tie["verdict"] == "explained" and sorted(tie["named_effects"]) == ["bead_friction", "edge_radius"], tie["reason"]
    assert tie["parameters"]["bead.edge_radius_mm"]["value"] == pytest.approx(0.3, abs=0.05)
    # one effect alone: named, and no second stage tried
    one = W.run(formula_conditions(["friction.bead_bead=0.25"]), EF.select(FORMULA_EFFECTS), FormulaModel(),
                progress=lambda m: None)
    assert one["named_effects"] == ["bead_friction"] and "second_stage" not in one, one["reason"]
    # the same data with the second stage switched off: the first alone leaves a significant gap
    off = W.run(formula_conditions(["friction.bead_bead=0.25", "bead.youngs_modulus_GPa=1.2"]),
                EF.select(FORMULA_EFFECTS), FormulaModel(), progress=lambda m: None, max_effects=1)
    assert off["verdict"] == "unexplained" and off["named_effects"] == [] and "significant gap" in off["reason"]


class CountingFormulaModel(FormulaModel):
    """FormulaModel that counts the points each stage asks for (by the label it passes)."""
    def __init__(self, base_overrides=()):
        super().__init__(base_overrides)
        self.asked = {}

    def evaluate(self, points, label="model"):
        self.asked[label] = self.asked.get(label, 0) + len(points)
        return super().evaluate(points, label)


def test_the_second_stage_runs_only_the_candidates_its_superposition_puts_in_reach(monkeypatch):
    """Issue 47, item 1: the second stage reads every other candidate on top of the first by superposition of
    its first-stage runs, and runs only those in reach.  With the whole library (four of its seven effects move
    nothing in the formulas) it names the same pair at the same values as the full grid of every other
    candidate does, with fewer runs."""
    from discrepancy import pair as P
    from discrepancy import workflow as W
    hidden = ["friction.bead_bead=0.25", "bead.youngs_modulus_GPa=1.2"]

    def second_stage_runs(model):
        return sum(n for label, n in model.asked.items() if label.startswith(("second effect", "pair together")))
    screened = CountingFormulaModel()
    res = W.run(formula_conditions(hidden), EF.select(None), screened, progress=lambda m: None,
                next_test_conditions=0)
    monkeypatch.setattr(P, "second_starts", lambda *a, **k: [])     # every other candidate on its grid
    gridded = CountingFormulaModel()
    grid = W.run(formula_conditions(hidden), EF.select(None), gridded, progress=lambda m: None,
                 next_test_conditions=0)
    assert sorted(res["named_effects"]) == sorted(grid["named_effects"]) == ["bead_friction", "bead_modulus"], \
        (res["reason"], grid["reason"])
    for key, span in (("friction.bead_bead", 0.3), ("bead.youngs_modulus_GPa", 2.25)):
        assert res["parameters"][key]["value"] == pytest.approx(grid["parameters"][key]["value"], abs=0.05 * span)
    read = [r for r in res["second_stage"]["ranking"] if r.get("how", "").startswith("superposition")]
    assert len(read) >= 3, res["second_stage"]["ranking"]         # the effects the formulas ignore are not run
    assert second_stage_runs(screened) < 0.6 * second_stage_runs(gridded), (screened.asked, gridded.asked)


class InteractingModel(FormulaModel):
    """The formulas with the bead friction and the edge radius acting on the same features and on each other
    (a rounder edge lets the joints slide more: friction's share of the damping grows with it), as the hidden
    edge radius and string loss do on the full beam (issue 47: one pass of coordinate descent left the second's
    interval about the first's old value)."""

    def features(self, cond, overrides):
        cfg = self.config(cond, overrides)
        mu = C.get(cfg, "friction.bead_bead") - 0.15
        lg = math.log(C.get(cfg, "bead.youngs_modulus_GPa") / 0.571)
        rp = C.get(cfg, "bead.edge_radius_mm") - 0.5
        if cond.name == "a40":
            return {"apparent_bending_modulus_MPa": 300 * (1 + 0.5 * lg - 0.3 * rp - 0.4 * mu),
                    "loss_factor": 0.10 + 0.6 * mu * (1 + 1.5 * rp), "peak_force_N": 5 * (1 + 0.5 * mu - 0.2 * rp + 0.8 * mu * rp),
                    "residual_displacement_mm": 0.4 + 2 * mu + 0.3 * rp, "W_D_J": 0.018 * (1 + 3 * mu * (1 + rp))}
        return {"apparent_bending_modulus_MPa": 320 * (1 + 0.2 * lg - 0.8 * rp + 0.3 * mu * rp),
                "loss_factor": 0.01 + 0.1 * mu * (1 + 2 * rp), "peak_force_N": 3 * (1 + 0.6 * lg - 0.3 * rp + 0.4 * mu),
                "residual_displacement_mm": 0.05 + 0.2 * rp + 0.5 * mu * rp, "W_D_J": 0.001 * (1 + 2 * mu * (1 + rp))}


def test_a_pair_that_acts_on_each_other_is_refined_together_and_its_intervals_hold_the_truth():
    """Issue 47, item 2: two effects that move the same features and each other's share.  The pair is refined
    together from the runs it has (a Gauss-Newton step by superposition onto its best run) and each value's
    interval is the profile over the other key, checked by runs at its ends with the other where the profile
    puts it.  Noise-free data of the truth: both values must come out at the truth and both intervals hold it."""
    from discrepancy import workflow as W
    from discrepancy.measured import Condition
    truth = InteractingModel(["friction.bead_bead=0.3", "bead.edge_radius_mm=0.7"])
    conds = []
    for name, angle in (("a40", 40), ("a90", 90)):
        c = Condition(name, Path("."), {"bead.cone_angle_deg": angle})
        c.summary = {k: (v, 0.02 * abs(v)) for k, v in truth.features(c, []).items()}
        conds.append(c)
    res = W.run(conds, EF.select(FORMULA_EFFECTS), InteractingModel(), progress=lambda m: None, next_test_conditions=0)
    assert res["verdict"] == "explained" and sorted(res["named_effects"]) == ["bead_friction", "edge_radius"], \
        (res["reason"], res.get("second_stage", {}).get("ranking"))
    assert len(res["second_stage"]["joint"]["path"]) >= 2, res["second_stage"]["joint"]
    # friction alone goes to its bound (0.35) for the edge's share; the edge on top of it, 0.648; the pair, the truth
    for key, true, span in (("friction.bead_bead", 0.3, 0.3), ("bead.edge_radius_mm", 0.7, 1.18)):
        p = res["parameters"][key]
        assert p["value"] == pytest.approx(true, abs=0.02 * span), (key, p, res["second_stage"]["joint"])
        assert p["interval"][0] <= true <= p["interval"][1], (key, p)
        assert p["how"].startswith("profile"), p
        assert p["check_runs"] and all(r["within"] for r in p["check_runs"].values()), (key, p["check_runs"])


def test_a_pair_that_cannot_close_the_gap_is_not_refined():
    """Issue 47, item 1: data that no pair of the library explains (a friction of 0.25 hidden, and the residual
    travel and the loop's area moved in a pattern none of its effects makes): the second stage names nothing, and
    the pair's refinement runs nothing, since its best run and its surface's least both lie past twice the
    largest chi^2 its noise draws reach (70 N hidden on the full beam spent 2 runs there for "unexplained")."""
    from discrepancy import workflow as W
    model = CountingFormulaModel()
    res = W.run(formula_conditions(["friction.bead_bead=0.25"], scale={"residual_displacement_mm": 2.0, "W_D_J": 0.5}),
                EF.select(FORMULA_EFFECTS), model, progress=lambda m: None, next_test_conditions=0)
    assert res["verdict"] == "unexplained" and res["named_effects"] == [], res["reason"]
    joint = res["second_stage"]["joint"]
    assert joint["runs"] == 0 and joint["stopped"].startswith("hopeless"), joint
    assert "pair together" not in model.asked, model.asked


class TieModel(FormulaModel):
    """The formulas with the bead modulus and the edge radius acting alike: every feature depends on them only
    through ln(E / 0.571 GPa) - 0.6 (Rp - 0.5 mm), so that no test these formulas can run tells them apart;
    with ``tensile_tells``, a tensile test sees the modulus alone."""

    def __init__(self, base_overrides=(), tensile_tells=False):
        super().__init__(base_overrides)
        self.tensile_tells = tensile_tells

    def features(self, cond, overrides):
        cfg = self.config(cond, overrides)
        mu = C.get(cfg, "friction.bead_bead") - 0.15
        x = math.log(C.get(cfg, "bead.youngs_modulus_GPa") / 0.571) - 0.6 * (C.get(cfg, "bead.edge_radius_mm") - 0.5)
        if C.get(cfg, "test.type") == "tensile" and self.tensile_tells:
            x = math.log(C.get(cfg, "bead.youngs_modulus_GPa") / 0.571)      # pulled, the edges do not bear
        scale = 1.0 if cond.name == "a40" else 1.1
        return {"apparent_bending_modulus_MPa": 300 * scale * (1 + 0.5 * x), "loss_factor": 0.10 / scale + 0.6 * mu,
                "peak_force_N": 5 * scale * (1 + 0.3 * x + 0.5 * mu), "residual_displacement_mm": 0.4 + 2 * mu - 0.3 * x,
                "W_D_J": 0.018 * (1 + 3 * mu + 0.2 * x)}


def test_two_effects_that_act_alike_are_called_ambiguous_not_unexplained():
    """Issue 47: data that two effects of the library explain equally get the verdict "ambiguous", each effect
    with its value and interval, nothing named; one effect alone on the same model is still named."""
    from discrepancy import workflow as W
    from discrepancy.measured import Condition
    truth = TieModel(["bead.edge_radius_mm=0.8"])
    conds = []
    for name, angle in (("a40", 40), ("a90", 90)):
        c = Condition(name, Path("."), {"bead.cone_angle_deg": angle})
        c.summary = {k: (v, 0.02 * abs(v)) for k, v in truth.features(c, []).items()}
        conds.append(c)
    res = W.run(conds, EF.select(FORMULA_EFFECTS), TieModel(), progress=lambda m: None, max_effects=1)
    assert res["verdict"] == "ambiguous" and res["named_effects"] == [], (res["reason"], res["ranking"])
    tied = {t["name"]: t for t in res["tied_effects"]}
    assert set(tied) == {"bead_modulus", "edge_radius"}, res["tied_effects"]
    assert tied["edge_radius"]["value"] == pytest.approx(0.8, abs=0.1)
    # the modulus that acts as Rp = 0.8 mm on a model whose own Rp is the default (0.05 mm): x equal
    rp0 = C.get(C.load(None, []), "bead.edge_radius_mm")
    e_alike = 0.571 * math.exp(-0.6 * (0.8 - 0.5) + 0.6 * (rp0 - 0.5))
    assert math.log(tied["bead_modulus"]["value"] / e_alike) == pytest.approx(0, abs=0.1)
    for t in tied.values():
        assert t["interval"][0] <= t["value"] <= t["interval"][1]
    assert "explain the data alike" in res["reason"]
    nxt = res["next_test"]
    assert nxt["condition"] is None and "cannot be told apart by the tests the model can run" in nxt["reason"], nxt
    # friction acts on its own: named as before
    one = W.run(formula_conditions(["friction.bead_bead=0.25"]), EF.select(FORMULA_EFFECTS), FormulaModel(),
                progress=lambda m: None)
    assert one["verdict"] == "explained" and one["named_effects"] == ["bead_friction"]


def test_a_tie_is_broken_by_the_test_next_test_proposes_and_by_the_separation_it_promised():
    """Issue 47: the tie of the modulus and the edge radius, where a tensile test sees the modulus alone.
    next_test must propose a tensile test; its data, made from the same truth, name the edge radius; and the
    chi^2 that the modulus (at its tied value) then loses against the edge radius on that test is the
    separation next_test promised."""
    from discrepancy import workflow as W
    from discrepancy.features import chi2, compare
    from discrepancy.measured import Condition
    truth = TieModel(["bead.edge_radius_mm=0.8"], tensile_tells=True)

    def measured_condition(name, settings):
        c = Condition(name, Path("."), settings)
        c.summary = {k: (v, 0.02 * abs(v)) for k, v in truth.features(c, []).items()}
        return c

    conds = [measured_condition("a40", {"bead.cone_angle_deg": 40}), measured_condition("a90", {"bead.cone_angle_deg": 90})]
    model = TieModel(tensile_tells=True)
    res = W.run(conds, EF.select(FORMULA_EFFECTS), model, progress=lambda m: None, max_effects=1)
    assert res["verdict"] == "ambiguous", res["reason"]
    nxt = res["next_test"]
    assert nxt["condition"] is not None and nxt["settings"]["test.type"] == "tensile", nxt
    (pair, promised), = nxt["expected_separation_chi2"].items()
    assert promised > 2 * W.MARGIN_RUNNER, nxt
    new = measured_condition(nxt["condition"], nxt["settings"])
    # what each tied effect, at its tied value, predicts of the new test, read against its data
    from discrepancy.features import measured_features
    tied = {t["name"]: t for t in res["tied_effects"]}
    by = {e.name: e for e in EF.select(FORMULA_EFFECTS)}
    meas = W._with_model_scatter([new], model, {new.name: measured_features([], new.summary, model.config(new))})[0][new.name]
    got = {name: chi2({"n": compare(meas, model.features(new, by[name].overrides(t["value"])))})[0]
           for name, t in tied.items()}
    realized = got["bead_modulus"] - got["edge_radius"]
    assert realized == pytest.approx(promised, rel=0.25), (realized, promised, got)
    again = W.run(conds + [new], EF.select(FORMULA_EFFECTS), model, progress=lambda m: None, max_effects=1)
    assert again["verdict"] == "explained" and again["named_effects"] == ["edge_radius"], again["reason"]


def test_forward_selection_names_no_pair_for_a_change_no_pair_makes():
    from discrepancy import workflow as W
    # the damping doubled at 90 deg only and the 40 deg stiffness down a fifth: no pair of the formulas' effects
    res = W.run(formula_conditions(["friction.bead_bead=0.25"], {"W_D_J": 1.0, "loss_factor": 1.0,
                                                                  "residual_displacement_mm": 1.6}),
                EF.select(FORMULA_EFFECTS), FormulaModel(), progress=lambda m: None)
    assert res["verdict"] != "explained" and res["named_effects"] == [], (res["reason"], res["ranking"])


class SagModel(FormulaModel):
    """The formulas with a seating gap: it softens the start (E_app down, residual travel up), and the
    beam cannot hold a gap above 0.04 mm (its runs fail, as the full 11-bead beam's are refused at rest
    above about 0.025-0.05 mm)."""
    HOLDS_MM = 0.04

    def features(self, cond, overrides):
        cfg = self.config(cond, overrides)
        g = C.get(cfg, "bead.seating_gap_mm")
        if g > self.HOLDS_MM:
            return None
        f = super().features(cond, overrides)
        f["apparent_bending_modulus_MPa"] *= 1 - 6 * g
        f["residual_displacement_mm"] += 6 * g
        return f


def test_a_failed_grid_value_is_halved_towards_the_values_that_ran():
    from discrepancy import workflow as W
    from discrepancy.measured import Condition
    conds = []
    for name, angle in (("a40", 40), ("a90", 90)):
        c = Condition(name, Path("."), {"bead.cone_angle_deg": angle})
        f = SagModel(["bead.seating_gap_mm=0.031"]).features(c, [])
        c.summary = {k: (v, 0.02 * abs(v)) for k, v in f.items()}
        conds.append(c)
    effects = EF.select(["bead_friction", "bead_modulus", "initial_misalignment"])
    # the grid of the gap is 0.05 and 0.1 mm (0, its off value, is the model as it stands): both fail
    assert [v for v in EF.LIBRARY["initial_misalignment"].grid(W.GRID_POINTS) if v > 0] == [0.05, 0.1]
    res = W.run(conds, effects, SagModel(), progress=lambda m: None)
    row = next(r for r in res["ranking"] if r["name"] == "initial_misalignment")
    assert 0.025 in row["values_run"] and all(v <= SagModel.HOLDS_MM or v in (0.05, 0.1) for v in row["values_run"])
    assert res["verdict"] == "explained" and res["named_effect"] == "initial_misalignment", (res["reason"], res["ranking"])
    assert res["parameters"]["bead.seating_gap_mm"]["value"] == pytest.approx(0.031, abs=0.004)
    # halving: the failed value next to those that ran, towards the nearest of them; none when none ran
    from discrepancy import calibration as CAL
    e = EF.LIBRARY["initial_misalignment"]
    assert CAL._toward_feasible(e, [(0.0, {"a": {}}), (0.05, {"a": None}), (0.1, {"a": None})]) == [0.025]
    assert CAL._toward_feasible(e, [(0.05, {"a": None}), (0.1, {"a": None})]) == []


def test_no_significant_discrepancy_still_says_what_the_data_lean_towards():
    """A friction of 0.165 against the model's 0.15 stays inside the uncertainty of these data: nothing is
    named, and the reason says which candidate leads the ranking (a user may want more repeats)."""
    from discrepancy import workflow as W
    res = W.run(formula_conditions(["friction.bead_bead=0.165"]), EF.select(FORMULA_EFFECTS), FormulaModel(),
                progress=lambda m: None)
    assert res["verdict"] == "no significant discrepancy" and res["named_effects"] == [], res["reason"]
    assert res["ranking"][0]["name"] == "bead_friction", res["ranking"]
    assert "the ranking's leader, bead_friction (friction.bead_bead = " in res["reason"] and "not claimed" in res["reason"]
    # with no lean at all, nothing is said of a leader
    none = W.run(formula_conditions([]), EF.select(FORMULA_EFFECTS), FormulaModel(), progress=lambda m: None)
    assert none["verdict"] == "no significant discrepancy" and "leader" not in none["reason"], none["reason"]


# ------------------------------------------------------------------ the gap test with power (issue 34, item 0)

def test_the_leading_effects_likelihood_ratio_sees_what_the_omnibus_chi2_spreads():
    """A friction of 0.19 against the model's 0.15: the omnibus chi^2 over every feature misses it
    (p > 1 %), the likelihood ratio of the leading effect against none, with its null drawn from noise
    of the model itself, does not (p at its floor, 1 / 401), and the effect is named."""
    from discrepancy import workflow as W
    res = W.run(formula_conditions(["friction.bead_bead=0.19"]), EF.select(FORMULA_EFFECTS), FormulaModel(),
                progress=lambda m: None)
    test = res["gap_test"]
    assert test["omnibus_chi2_p"] > W.ALPHA, test
    assert test["leading_effect"]["p_value"] < W.ALPHA, test
    assert res["verdict"] == "explained" and res["named_effect"] == "bead_friction", res["reason"]
    assert res["parameters"]["friction.bead_bead"]["value"] == pytest.approx(0.19, abs=0.02)


def test_the_gap_tests_false_alarm_rate_on_noise_of_the_model_itself():
    """Noise-only data (the model as it stands plus Gaussian noise of the stated sigmas: the summary's 2 %
    and the model's scatter, 3 %, in quadrature, as features.compare divides by; 40 draws): the
    workflow flags a discrepancy in at most 2 ALPHA of them on average (two tests, each at ALPHA); 40
    draws cannot show 2 %, so the bound asserted is 3 of 40 (7.5 %; binomial p of 4 or more at 2 %: 4.6 %).
    The null's own check: its median drop of chi^2 sits near what one parameter buys, below 2."""
    from discrepancy import workflow as W
    rng = np.random.default_rng(5)
    truth = FormulaModel([])
    flagged, medians = 0, []
    for _ in range(40):
        conds = formula_conditions([])
        for c in conds:
            f = truth.features(c, [])
            total = math.hypot(0.02, FormulaModel.SCATTER)
            c.summary = {k: (v + total * abs(v) * rng.standard_normal(), 0.02 * abs(v)) for k, v in f.items()}
        res = W.run(conds, EF.select(FORMULA_EFFECTS), FormulaModel(), progress=lambda m: None)
        flagged += res["verdict"] != "no significant discrepancy"
        medians.append(res["gap_test"]["leading_effect"]["null_quantiles"]["p50"])
    assert flagged <= 3, flagged
    assert 0.3 < float(np.median(medians)) < 2.0, medians


def test_a_calibrated_value_carries_the_interval_its_data_cannot_reject():
    """Issue 34, item 1: friction 0.25 hidden: the named value's interval (chi^2 within chi^2_1(99 %) of its
    least, on the surrogate) holds the truth, is closed on both sides inside the bounds, and the runs at its
    ends agree with the surrogate; for a pair, both values get one."""
    from discrepancy import workflow as W
    res = W.run(formula_conditions(["friction.bead_bead=0.25"]), EF.select(FORMULA_EFFECTS), FormulaModel(),
                progress=lambda m: None)
    p = res["parameters"]["friction.bead_bead"]
    lo, hi = p["interval"]
    assert lo < 0.25 < hi and 0.05 < lo and hi < 0.35 and p["open_at"] == [], p
    assert set(p["check_runs"]) == {"low", "high"} and all(e["within"] for e in p["check_runs"].values()), p
    pair = W.run(formula_conditions(["friction.bead_bead=0.25", "bead.youngs_modulus_GPa=1.2"]),
                 EF.select(FORMULA_EFFECTS), FormulaModel(), progress=lambda m: None)
    assert all("interval" in q for q in pair["parameters"].values()), pair["parameters"]
    lo, hi = pair["parameters"]["bead.youngs_modulus_GPa"]["interval"]
    assert lo < 1.2 < hi


def test_what_the_data_cannot_rule_out_is_listed():
    """Issue 34, item 2: friction 0.165 (inside the noise of these data): nothing is named, and bead_friction
    is listed as not excluded, with a range that holds 0.165 and a run at its far end that agrees; a large
    hidden friction (0.25), named, leaves bead_friction out of the list and keeps the runs it costs counted."""
    from discrepancy import workflow as W
    res = W.run(formula_conditions(["friction.bead_bead=0.165"]), EF.select(FORMULA_EFFECTS), FormulaModel(),
                progress=lambda m: None)
    row = next(x for x in res["not_excluded"] if x["name"] == "bead_friction")
    assert row["range"][0] <= 0.165 <= row["range"][1] and row["check"]["within"], row
    named = W.run(formula_conditions(["friction.bead_bead=0.25"]), EF.select(FORMULA_EFFECTS), FormulaModel(),
                  progress=lambda m: None)
    assert "bead_friction" not in [x["name"] for x in named["not_excluded"]]
    nxt = named["next_test"]["runs"] if named["next_test"] else 0
    assert named["runs_beyond_the_first_stage"]["intervals, not_excluded and next_test"] == \
        2 * len(named["not_excluded"]) + 2 * len(named["parameters"]["friction.bead_bead"]["check_runs"]) + nxt


class TensionFormulaModel(FormulaModel):
    """The formulas, read from each condition's own keys (cone angle, pretension), with the edge radius's
    part scaled by 0.1 (50 N / T)^2: at 50 N it sits below the noise, at 20 N it shows (a low tension shows
    the joints' edges, as a soft start does in Text S2)."""

    def features(self, cond, overrides):
        cfg = self.config(cond, overrides)
        scale = 0.1 * (50.0 / C.get(cfg, "test.pretension_N")) ** 2
        rp = C.get(cfg, "bead.edge_radius_mm")
        shifted = [o for o in overrides if not o.startswith("bead.edge_radius_mm=")]
        shifted.append(f"bead.edge_radius_mm={0.05 + (rp - 0.05) * scale:.6g}")
        from discrepancy.measured import Condition
        as_angle = Condition("a40" if C.get(cfg, "bead.cone_angle_deg") == 40 else "a90", cond.folder, cond.settings)
        return super().features(as_angle, shifted)


def tension_conditions(hidden, extra=()):
    """Measured conditions made by the tension formulas with ``hidden`` (summary std 2 %); ``extra``: more
    (name, settings) conditions, as a lab would add them."""
    from discrepancy.measured import Condition
    truth = TensionFormulaModel(hidden)
    conds = []
    for name, settings in [("a40", {"bead.cone_angle_deg": 40}), ("a90", {"bead.cone_angle_deg": 90})] + list(extra):
        c = Condition(name, Path("."), dict(settings))
        f = truth.features(c, [])
        c.summary = {k: (v, 0.02 * abs(v)) for k, v in f.items()}
        conds.append(c)
    return conds


def test_the_loop_closes_the_next_test_shows_what_the_first_data_could_not():
    """Issue 34, items 3 and 4, on the tension formulas: friction 0.25 and an edge radius of 0.6 mm hidden
    together; at 50 N the edge radius sits below the noise.  The workflow names bead_friction, lists
    edge_radius as not excluded with a range holding 0.6, and its next test is a 20 N bending condition;
    that condition's data (the same hidden truth) added, it names both, each within 15 % of its span."""
    from discrepancy import workflow as W
    hidden = ["friction.bead_bead=0.25", "bead.edge_radius_mm=0.6"]
    first = W.run(tension_conditions(hidden), EF.select(FORMULA_EFFECTS), TensionFormulaModel(), progress=lambda m: None)
    assert first["named_effects"] == ["bead_friction"], (first["reason"], first["ranking"])
    row = next((x for x in first["not_excluded"] if x["name"] == "edge_radius"), None)
    assert row is not None and row["range"][0] <= 0.6 <= row["range"][1], first["not_excluded"]
    nxt = first["next_test"]
    assert nxt["settings"]["test.pretension_N"] == 20 and nxt["settings"]["test.type"] == "bending", nxt
    assert "pretension_N = 20" in nxt["conditions_toml"] and nxt["expected_separation_chi2"]["edge_radius"] > 10
    assert first["runs_beyond_the_first_stage"]["intervals, not_excluded and next_test"] <= \
        0.5 * first["runs_beyond_the_first_stage"]["first_stage"], first["runs_beyond_the_first_stage"]
    again = W.run(tension_conditions(hidden, [(nxt["condition"], nxt["settings"])]), EF.select(FORMULA_EFFECTS),
                  TensionFormulaModel(), progress=lambda m: None)
    assert sorted(again["named_effects"]) == ["bead_friction", "edge_radius"], (again["reason"], again["ranking"])
    assert again["parameters"]["friction.bead_bead"]["value"] == pytest.approx(0.25, abs=0.15 * 0.3)
    assert again["parameters"]["bead.edge_radius_mm"]["value"] == pytest.approx(0.6, abs=0.15 * 1.18)


def test_the_next_test_is_never_one_the_measured_set_holds():
    """A measured folder's conditions.toml reads 40.0 and 20.0 where the candidate says 40 and 20: the same
    test, so it is not searched again (until 22 December 2026 it was recommended a second time)."""
    from discrepancy import next_test as NT
    from discrepancy.measured import Condition
    held = Condition("bending_a40_20N", Path("."), {"test.type": "bending", "bead.cone_angle_deg": 40.0,
                                                    "test.pretension_N": 20.0})
    names = [c.name for c in NT.candidates([held], n=len(NT.CANDIDATES))]
    assert "bending_a40_20N" not in names and "bending_a90_20N" in names, names
