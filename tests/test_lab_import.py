"""Testing-machine exports read into condition folders (issue 46; discrepancy/lab_import/).

Each layout is written by tests/lab_exports.py in the shape of the real exports read for it (vendors.py says
which), in the units, signs and locale a lab has: inches and pound-force, kilonewtons, compression negative,
decimal commas, Latin-1, several specimens in one file. The import must give back the curve that was written,
to the file's own rounding, and every bad file must be refused in one line naming it and its line, with nothing
left behind."""
import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import lab_exports as X
from conftest import PY, ROOT

SET = ["--set", "test.type=bending", "--set", "bead.cone_angle_deg=40", "--set", "test.pretension_N=50"]


def run_import(*args):
    return subprocess.run([PY, "-m", "discrepancy", "import", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True)


def leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


SPECIMENS = [X.loop(seed=1), X.loop(seed=2, scale=1.04)]

# (writer, the curves it holds, extra arguments, what the output must say, the rounding the layout writes at)
LAYOUTS = {
    "bluehill2_inch_lbf": (lambda p: X.bluehill2(p / "Specimen_RawData_1.csv", *SPECIMENS[0]), 1, [],
                           ["Instron Bluehill 2/3", "(in, x25.4 to mm)", "(lbf, x4.44822 to N)", "displacement negated",
                            "force negated", "travel zeroed at its first sample (0.7 mm)"], 3e-6),
    "bluehill_universal_kN": (lambda p: X.bluehill_universal(p / "firstsample_1.csv", *SPECIMENS[0]), 1, [],
                              ["Instron Bluehill Universal", "(kN, x1000 to N)"], 6e-5),
    "zwick_german_two_blocks": (lambda p: X.zwick(p / "Biegung.TXT", SPECIMENS), 2,
                                ["--displacement-unit", "mm", "--force-unit", "N"],
                                ["ZwickRoell testXpert", "block 2", "'Verformung'", "'Standardkraft'"], 1e-9),
    "zwick_english_units_row_kN": (lambda p: X.zwick(p / "bending.TXT", SPECIMENS[:1], english=True,
                                                      units_row=True, kilonewton=True), 1, [],
                                   ["'Deformation'", "(kN, x1000 to N)"], 1e-9),
    "mts_testsuite_tab_decimal_comma": (lambda p: X.mts_testsuite(p / "DAQ.txt", *SPECIMENS[0]), 1, [],
                                        ["MTS TestSuite", "'Crosshead'", "displacement negated"], 1e-8),
    "mts_testsuite_quoted_bom": (lambda p: X.mts_testsuite(p / "DAQ.csv", *SPECIMENS[0], quoted_csv=True), 1, [],
                                 ["MTS TestSuite"], 1e-8),
    "plain_side_by_side": (lambda p: X.plain_side_by_side(p / "sheet.csv", SPECIMENS), 2, [],
                           ["plain CSV", "specimen 2 of 2 side by side"], 1e-6),
    "plain_tsv_kgf": (lambda p: X.plain_tsv(p / "curve.tsv", *SPECIMENS[0]), 1, [],
                      ["plain TSV", "(kgf, x9.80665 to N)"], 1e-6),
}


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_each_layout_gives_back_the_curve_it_holds(tmp_path, layout):
    write, count, extra, said, rounding = LAYOUTS[layout]
    export = write(tmp_path)
    out = tmp_path / "measured" / "a40_50N"
    r = run_import(export, "--out", out, *SET, *extra)
    assert r.returncode == 0, r.stderr
    for words in said:
        assert words in r.stdout, (words, r.stdout)
    files = sorted(p.name for p in out.iterdir())
    assert files == ["conditions.toml", "import.json"] + [f"repeat{k + 1}.csv" for k in range(count)], files
    for k in range(count):
        d, f, _ = SPECIMENS[k]
        got = pd.read_csv(out / f"repeat{k + 1}.csv")
        assert list(got.columns[:3]) == ["displacement_mm", "force_N", "phase"]
        assert np.abs(got["displacement_mm"] - d).max() < rounding * 10
        assert np.abs(got["force_N"] - f).max() < rounding * 10 + 1e-6
        # split at the turnaround: the written loop loads to 4 mm over its first 121 samples
        assert (got["phase"] == "loading").sum() == 121 and got["phase"].iloc[-1] == "unloading"
    record = json.loads((out / "import.json").read_text())
    assert record["conditions"] == {"test.type": "bending", "bead.cone_angle_deg": 40.0, "test.pretension_N": 50.0}
    assert len(record["repeats"]) == count and record["repeats"][0]["source"] == str(export)
    assert "cone_angle_deg = 40.0" in (out / "conditions.toml").read_text()
    assert leftovers(out.parent) == []


def test_a_folder_of_exports_gives_a_repeat_each_and_the_outputs_keep_the_umask(tmp_path):
    folder = tmp_path / "Sample.is_flex_RawData"
    folder.mkdir()
    for k, sp in enumerate(SPECIMENS, start=1):
        X.bluehill2(folder / f"Specimen_RawData_{k}.csv", *sp, inches=False)
    (folder / "notes.docx").write_text("not an export")
    out = tmp_path / "m" / "a40"
    r = subprocess.run([PY, "-c", "import os, sys, runpy; os.umask(0o027); sys.argv = sys.argv[1:]; "
                        "runpy.run_module('discrepancy', run_name='__main__')", "discrepancy", "import",
                        str(folder), "--out", str(out), *SET], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("<- ") == 2 and "Specimen_RawData_2.csv" in r.stdout
    # the umask, not mkstemp's 0600: a group folder can read what was written
    assert {oct(p.stat().st_mode & 0o777) for p in out.iterdir()} == {oct(0o640)}
    assert oct(out.stat().st_mode & 0o777) == oct(0o750)


def test_atomic_writes_keep_the_umask(tmp_path):
    sys.path.insert(0, str(ROOT))
    from ccpj.io import write_text
    old = os.umask(0o022)
    try:
        write_text(tmp_path / "a.txt", "x")
        os.umask(0o077)
        write_text(tmp_path / "b.txt", "x")
    finally:
        os.umask(old)
    assert oct((tmp_path / "a.txt").stat().st_mode & 0o777) == oct(0o644)
    assert oct((tmp_path / "b.txt").stat().st_mode & 0o777) == oct(0o600)


def test_signs_offsets_and_cycles_are_done_as_asked_and_said(tmp_path):
    d, f, t = SPECIMENS[0]
    # three training cycles, a preload of 0.3 N and 0.5 mm of approach before the indenter touches
    approach = np.linspace(-0.5, 0, 11)[:-1]
    dd = np.r_[approach, d, d[1:], d[1:]] + 0.5
    ff = np.r_[np.zeros(len(approach)), f, f[1:], f[1:]] + 0.3
    export = X.plain_tsv(tmp_path / "cycles.tsv", dd, ff, np.arange(len(dd)) * 0.05, force_unit="N")
    r = run_import(export, "--out", tmp_path / "o1", *SET)
    assert r.returncode == 2 and "3 load cycles" in r.stderr and "--cycle" in r.stderr, r.stderr
    r = run_import(export, "--out", tmp_path / "o2", *SET, "--cycle", "last", "--zero-force", "start")
    assert r.returncode == 0, r.stderr
    assert "cycle 3 of 3 (--cycle last)" in r.stdout
    # the last cycle starts at the valley that ends the second: its force there is the new zero
    assert f"force zeroed at its first sample ({f[-1] + 0.3:.4g} N taken off)" in r.stdout, r.stdout
    got = pd.read_csv(tmp_path / "o2" / "repeat1.csv")
    assert len(got) == len(d) and np.abs(got["force_N"].to_numpy() - (np.r_[f[-1], f[1:]] - f[-1])).max() < 1e-6
    r = run_import(export, "--out", tmp_path / "o3", *SET, "--cycle", "1", "--zero-travel", "contact=0.05")
    assert r.returncode == 0, r.stderr
    assert "travel zeroed at first contact" in r.stdout and "row(s) before it dropped" in r.stdout
    got = pd.read_csv(tmp_path / "o3" / "repeat1.csv")
    assert got["displacement_mm"].iloc[0] == 0 and got["force_N"].iloc[0] - 0.3 >= 0.05
    r = run_import(X.bluehill2(tmp_path / "b.csv", d, f, t, inches=False), "--out", tmp_path / "o4", *SET,
                   "--sign", "keep")
    assert r.returncode == 2 and "away from the beam" in r.stderr, r.stderr     # compression left negative
    assert leftovers(tmp_path) == []


def _cut_mid_line(p):
    text = p.read_text()
    p.write_text(text[: text.rindex("\n", 0, len(text) - 1) + 9])
    return p


def _with_row(p, line_no, row):
    lines = p.read_text().splitlines()
    lines[line_no - 1] = row
    p.write_text("\n".join(lines) + "\n")
    return p


def _without_rows(p, first, last):
    lines = p.read_text().splitlines()
    p.write_text("\n".join(lines[: first - 1] + lines[last:]) + "\n")
    return p


def _text(p, text):
    (p / "s.csv").write_text(text)
    return p / "s.csv"


def _bh(p):
    return X.bluehill2(p / "s.csv", *SPECIMENS[0], inches=False)


BAD = {
    "empty": (lambda p: _text(p, ""), "s.csv: empty file"),
    "header_no_data": (lambda p: _text(p, "Time,Extension,Load\n(s),(mm),(N)\n"), "s.csv: a header with no data"),
    "unknown_unit": (lambda p: _with_row(_bh(p), 5, "(sec),(mm),(furlongz),"),
                     "s.csv:5: column 'Load': unit 'furlongz' is not one the units library (pint) knows"),
    "text_in_a_column": (lambda p: _with_row(_bh(p), 40, "1.70000,-1.8,n/a,22476"),
                         "s.csv:40: 'n/a' in column 'Load' is not a number"),
    "travel_jumps": (lambda p: _without_rows(_bh(p), 30, 60), "s.csv:30: the record: the travel jumps by"),
    "two_lengths_in_one_block": (lambda p: X.plain_side_by_side(p / "s.csv", [SPECIMENS[0], X.loop(n=100)]),
                                 "specimens of different lengths in one block"),
    "cut_off_mid_line": (lambda p: _cut_mid_line(_bh(p)), "the file looks cut off mid-line"),
    "two_candidate_columns": (lambda p: _text(p, "Extension (mm),Deflection (mm),Load (N)\n" + "".join(
        f"{x},{x},{y}\n" for x, y in zip(*SPECIMENS[0][:2]))),
        "2 columns could be the displacement ('Extension (mm)', 'Deflection (mm)'); name one with --displacement"),
    "no_unit": (lambda p: X.zwick(p / "s.csv", SPECIMENS[:1]), "column 'Verformung' has no unit"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_files_are_refused_in_one_line_and_nothing_is_left(tmp_path, case):
    write, words = BAD[case]
    src = tmp_path / "src"
    src.mkdir()
    export = write(src)
    out = tmp_path / "measured" / "a40"
    r = run_import(export, "--out", out, *SET)
    assert r.returncode == 2, r.stdout + r.stderr
    assert words in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert str(export) in r.stderr
    assert not out.exists() and (not out.parent.exists() or list(out.parent.iterdir()) == [])


@pytest.mark.parametrize("args, words", [
    (["--set", "test.pretension_N=-5"], "test.pretension_N"),
    (["--set", "bead.cone_angel_deg=40"], "bead.cone_angel_deg"),
    (["--sign", "up"], "--sign 'up': allowed auto"),
    (["--zero-travel", "contact=-1"], "--zero-travel 'contact=-1'"),
    (["--force", "Kraft"], "--force 'Kraft' names no column; the columns are 'Time', 'Extension', 'Load'"),
])
def test_bad_arguments_are_refused_in_one_line(tmp_path, args, words):
    r = run_import(_bh(tmp_path), "--out", tmp_path / "o", *args)
    assert r.returncode == 2 and words in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "o").exists()


def test_an_out_that_exists_is_kept_unless_replace(tmp_path):
    export = _bh(tmp_path)
    out = tmp_path / "o"
    assert run_import(export, "--out", out, *SET).returncode == 0
    before = (out / "repeat1.csv").read_text()
    r = run_import(export, "--out", out, *SET)
    assert r.returncode == 2 and "exists; choose a new folder or pass --replace" in r.stderr
    assert (out / "repeat1.csv").read_text() == before
    r = run_import(X.bluehill2(tmp_path / "t.csv", *SPECIMENS[1], inches=False), "--out", out, *SET, "--replace")
    assert r.returncode == 0 and (out / "repeat1.csv").read_text() != before
    assert leftovers(tmp_path) == []


# ------------------------------------------------------------------ through the workflow, on the reduced beam

BASE = ROOT / "tests" / "data" / "discrepancy_base.toml"
WORKFLOW = ["--config", BASE, "--effects", "bead_friction", "--grid-points", "2", "--max-effects", "1",
            "--next-test-conditions", "0"]


@pytest.fixture(scope="module")
def model_repeats(tmp_path_factory):
    """Three repeats of the reduced beam's 40 deg bending (the model's own curve with 5 % beam-to-beam scatter
    and load-cell noise, discrepancy/synthetic.py), written as the workflow reads them, and the workflow's
    answer on that folder; the model runs are cached for the imports below."""
    root = tmp_path_factory.mktemp("lab_import_dem")
    direct = root / "direct"
    r = subprocess.run([PY, "-m", "discrepancy.synthetic", "--out", direct, "--config", BASE, "--cache",
                        root / "runs", "--condition", "a40:bead.cone_angle_deg=40", "--repeats", "3", "--seed", "3"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([PY, "-m", "discrepancy", "--measured", direct, "--out", root / "out_direct", "--cache",
                        root / "runs", *WORKFLOW], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    curves = [pd.read_csv(p) for p in sorted((direct / "a40").glob("repeat*.csv"))]
    return root, curves, json.loads((root / "out_direct" / "discrepancy.json").read_text())


# each: (the repeats -> the exports written, the import's extra flags)
WORKFLOW_LAYOUTS = {
    "bluehill2_inch_lbf": (lambda p, sp: [X.bluehill2(p / f"Specimen_RawData_{k}.csv", *s) for k, s in enumerate(sp, 1)], []),
    "bluehill_universal_kN": (lambda p, sp: [X.bluehill_universal(p / f"s_{k}.csv", *s) for k, s in enumerate(sp, 1)], []),
    "zwick_german_one_file": (lambda p, sp: [X.zwick(p / "Biegung.TXT", sp)],
                              ["--displacement-unit", "mm", "--force-unit", "N"]),
    "mts_testsuite": (lambda p, sp: [X.mts_testsuite(p / f"DAQ_{k}.txt", *s) for k, s in enumerate(sp, 1)], []),
    "mts_testsuite_quoted": (lambda p, sp: [X.mts_testsuite(p / f"DAQ_{k}.csv", *s, quoted_csv=True)
                                            for k, s in enumerate(sp, 1)], []),
    "plain_side_by_side": (lambda p, sp: [X.plain_side_by_side(p / "sheet.csv", sp)], []),
}


@pytest.mark.parametrize("layout", sorted(WORKFLOW_LAYOUTS))
def test_the_workflow_reads_an_imported_export_as_the_folder_it_was_made_from(model_repeats, layout, tmp_path):
    root, curves, direct = model_repeats
    write, extra = WORKFLOW_LAYOUTS[layout]
    # 50 mm/s, the model's indenter speed, sampled every 0.02 mm as discrepancy/synthetic.py resamples
    repeats = [(c["displacement_mm"].to_numpy(), c["force_N"].to_numpy(), np.arange(len(c)) * 0.0004) for c in curves]
    exports = write(tmp_path, repeats)
    measured = tmp_path / "measured"
    r = run_import(*exports, "--out", measured / "a40", "--set", "bead.cone_angle_deg=40", *extra)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("<- ") == 3
    r = subprocess.run([PY, "-m", "discrepancy", "--measured", measured, "--out", tmp_path / "out", "--cache",
                        root / "runs", *WORKFLOW], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    got = json.loads((tmp_path / "out" / "discrepancy.json").read_text())
    assert got["verdict"] == direct["verdict"]
    assert got["gap_norm_before"] == pytest.approx(direct["gap_norm_before"], rel=1e-3)
    for feature, gap in direct["gap_before"]["a40"].items():
        assert got["gap_before"]["a40"][feature]["measured"] == pytest.approx(gap["measured"], rel=1e-3, abs=1e-6), feature


def test_the_conditions_come_from_a_toml_with_set_over_it(tmp_path):
    toml = tmp_path / "a40.toml"
    toml.write_text('[test]\ntype = "bending"\npretension_N = 20\n[bead]\ncone_angle_deg = 40\n')
    out = tmp_path / "m" / "a40"
    r = run_import(_bh(tmp_path), "--out", out, "--conditions", toml, "--set", "test.pretension_N=50")
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "import.json").read_text())["conditions"] == {
        "test.type": "bending", "test.pretension_N": 50.0, "bead.cone_angle_deg": 40.0}
    toml.write_text("[test]\npretension_N = -20\n")
    r = run_import(_bh(tmp_path), "--out", tmp_path / "m" / "b", "--conditions", toml)
    assert r.returncode == 2 and "test.pretension_N" in r.stderr and len(r.stderr.strip().splitlines()) == 1
