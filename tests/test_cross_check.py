"""theory/cross_check.py on synthetic DEM run folders (the real ones take an hour of YADE)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ccpj import config as C  # noqa: E402

SCRIPT = ROOT / "theory" / "cross_check.py"


def _fake_run(runs: Path, E: float, knee_N: float, drop_col: str | None = None) -> None:
    out = runs / f"E{E:g}"
    out.mkdir(parents=True)
    cfg = C.load(None, [f"bead.youngs_modulus_GPa={E}", "test.max_displacement_mm=2", "test.unload=false"])
    (out / "run.json").write_text(json.dumps({"status": "ok", "config": cfg}))
    d = np.linspace(0, 2.0, 201)
    k1 = 2.0 * E                                           # N/mm, stiffer beads break earlier in travel
    f = np.where(d * k1 < knee_N, d * k1, knee_N + 0.05 * (d - knee_N / k1))
    c = pd.DataFrame({"phase": "loading", "displacement_mm": d, "force_N": f})
    if drop_col:
        c = c.drop(columns=[drop_col])
    c.to_csv(out / "curve.csv", index=False)


def test_cross_check_tables_the_breaking_forces(tmp_path):
    runs = tmp_path / "runs"
    for E, knee in ((0.571, 1.0), (5.0, 2.0), (20.0, 2.5)):
        _fake_run(runs, E, knee)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, str(SCRIPT), "--runs", str(runs), "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    tab = pd.read_csv(out / "breaking_forces.csv")
    dem = tab[tab["source"] == "DEM"].sort_values("bead_modulus_GPa")
    assert np.allclose(dem["breaking_force_N"], [1.0, 2.0, 2.5], rtol=0.03)
    model = tab[tab["source"] == "model, Table S5"].iloc[0]
    assert model["breaking_force_N"] == pytest.approx(3.028, rel=1e-3)
    s = json.loads((out / "summary.json").read_text())
    assert s["dem_below_bound"]["model, Table S5"] is True and s["dem_breaking_force_rises_with_modulus"] is True
    assert (out / "fig_s34.png").stat().st_size > 0
    assert {"source", "bead_modulus_GPa", "deflection_mm", "force_N"} <= set(pd.read_csv(out / "curves.csv").columns)


def test_cross_check_names_a_missing_column(tmp_path):
    runs = tmp_path / "runs"
    _fake_run(runs, 5.0, 2.0, drop_col="force_N")
    r = subprocess.run([sys.executable, str(SCRIPT), "--runs", str(runs), "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "force_N" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_cross_check_says_how_to_make_the_runs(tmp_path):
    r = subprocess.run([sys.executable, str(SCRIPT), "--runs", str(tmp_path / "none"), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "study.py --study fig_s34" in r.stderr
