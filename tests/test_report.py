"""The postprocess chain on a synthetic run folder: metrics.json, figures, report, study skip."""
import json

import numpy as np
import pandas as pd

from ccpj import config as C


def fake_run(root, name, angle, status="ok"):
    d = root / name
    d.mkdir(parents=True)
    cfg = C.load(overrides=[f"bead.cone_angle_deg={angle}"])
    rec = {"status": status, "config": cfg, "config_hash": C.config_hash(cfg), "model_version": C.MODEL_VERSION,
           "energy_books": {}}
    if status != "ok":
        rec["failure"] = "a probe overlaps a facet by 0.06 mm"
    else:
        up = np.linspace(0, 20, 101)
        dn = up[::-1]
        df = pd.DataFrame({"time_s": np.arange(202) * 1e-3, "phase": ["loading"] * 101 + ["unloading"] * 101,
                           "displacement_mm": np.concatenate([up, dn]),
                           "force_N": np.concatenate([0.59 * up, 0.59 * dn - 0.5]),
                           "string_tension_N": 50 + 0.05 * np.concatenate([up, dn]),
                           "friction_dissipation_J": np.linspace(0, 0.01, 202),
                           "bead_contact_energy_J": 0.001, "string_energy_J": 0.49})
        df.to_csv(d / "curve.csv", index=False)
    (d / "run.json").write_text(json.dumps(rec))
    return d


def test_metrics_and_report_from_run_folders(tmp_path, cli):
    runs = tmp_path / "runs"
    a = fake_run(runs, "bending_a40_50N", 40)
    fake_run(runs, "bending_a90_50N", 90, status="failed")
    fake_run(runs / "quick", "bending_a40_50N", 40)     # run_all.sh --quick's own runs: not in this report
    res = cli("postprocess/metrics.py", a)
    assert res.returncode == 0, res.stderr
    m = json.loads((a / "metrics.json").read_text())
    assert abs(m["apparent_bending_modulus_MPa"] - 229.9) < 1.5
    assert m["tension_change_N"] == 1.0 and m["loss_factor_convention"] == "W_D/(pi*W_S)"
    res = cli("postprocess/report.py", "--runs", runs, "--out", tmp_path / "rep")
    assert res.returncode == 0, res.stderr
    html = (tmp_path / "rep" / "index.html").read_text()
    assert "Failed runs" in html and "overlaps a facet" in html and "loops.png" in html
    s2 = pd.read_csv(tmp_path / "rep" / "table_s2.csv")
    assert set(s2["quantity"]) == {"apparent_bending_modulus_MPa", "loss_factor"}
    assert (tmp_path / "rep" / "loops.png").stat().st_size > 1000
    assert len(pd.read_csv(tmp_path / "rep" / "summary.csv")) == 2


def test_study_skips_a_complete_case_with_the_same_configuration(tmp_path):
    from ccpj.run_index import is_done
    cfg = C.load(overrides=["bead.cone_angle_deg=40"])
    d = fake_run(tmp_path, "c", 40)
    assert is_done(d, cfg)
    assert not is_done(d, C.load(overrides=["bead.cone_angle_deg=40", "test.pretension_N=70"]))
    assert not is_done(fake_run(tmp_path, "f", 40, status="failed"), cfg)
    # a run of an older model is redone
    old = fake_run(tmp_path, "old", 40)
    rec = json.loads((old / "run.json").read_text())
    rec["model_version"] = C.MODEL_VERSION - 1
    (old / "run.json").write_text(json.dumps(rec))
    assert not is_done(old, cfg)


def test_table_s2_keeps_a_failed_40_deg_run_with_no_model_value(tmp_path, cli):
    runs = tmp_path / "runs"
    fake_run(runs, "bending_a40_50N", 40, status="failed")
    res = cli("postprocess/report.py", "--runs", runs, "--out", tmp_path / "rep")
    assert res.returncode == 0, res.stderr
    s2 = pd.read_csv(tmp_path / "rep" / "table_s2.csv")
    assert len(s2) == 2 and (s2["status"] == "failed").all() and s2["this_model"].isna().all()
    assert "Table S2" in (tmp_path / "rep" / "index.html").read_text()


def test_a_failed_run_with_contacts_gets_the_half_space_diagnosis(tmp_path, cli):
    runs = tmp_path / "runs"
    d = fake_run(runs, "bending_a40_50N", 40, status="failed")
    pd.DataFrame([{"probe_id": 7, "joint": 0, "role": "male_surface", "azimuth_deg": 94.0, "overlap_mm": 0.06,
                   "normal_force_N": 12.0, "kn_N_per_m": 2.4e5, "x_mm": 21.3, "y_mm": 0.0, "z_mm": 2.1}]
                 ).to_csv(d / "contacts_at_failure.csv", index=False)
    res = cli("postprocess/report.py", "--runs", runs, "--out", tmp_path / "rep")
    assert res.returncode == 0, res.stderr
    assert "half-space approach under the same forces" in (tmp_path / "rep" / "index.html").read_text()


def test_the_results_page_reads_the_main_jobs_outputs_and_names_what_is_missing(tmp_path, cli):
    """studies/results.py (docs/results.md): a finished 40 deg run's figures beside the seed's, a failed 90 deg
    run as failed, and every part the job did not write as missing, with where it was looked for."""
    runs = tmp_path / "runs"
    a = fake_run(runs, "bending_a40_50N", 40)
    fake_run(runs, "bending_a90_50N", 90, status="failed")
    rec = json.loads((a / "run.json").read_text())
    rec["energy_books"] = {"friction_dissipation_J": 0.0177, "residual_fraction_of_loading_work": -1e-5}
    (a / "run.json").write_text(json.dumps(rec))
    assert cli("postprocess/metrics.py", a).returncode == 0
    res = cli("studies/results.py", "--runs", runs, "--reports", tmp_path / "rep", "--out", tmp_path / "results.md")
    assert res.returncode == 0, res.stderr
    page = (tmp_path / "results.md").read_text()
    e_app = json.loads((a / "metrics.json").read_text())["apparent_bending_modulus_MPa"]
    assert f"| bending, 40 deg, 50 N: E_app (MPa) | {e_app:.1f} | FE 242.6, exp. 229.9 |" in page
    assert "| bending, 90 deg, 50 N | failed: a probe overlaps a facet" in page
    for part in ("Table S2 | missing", "tensile and compressive tests | missing", "string laws: Fig. S22 | missing",
                 "rigid-bead model (Text S8) | missing"):
        assert part in page, part
    assert cli("studies/results.py", "--runs", tmp_path / "nowhere").returncode == 2
