"""Curves written as testing machines export them, for the import's tests (discrepancy/lab_import/).

Each writer takes one or more specimens (travel in mm >= 0 into the beam, force in N) and writes them in a
vendor's layout, as discrepancy/lab_import/vendors.py describes it: the header lines, the names, the units and
the signs that software writes, in the units the test asks for. They are written here, by hand, after the real
exports read for the layouts; none of those files is copied.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

IN_MM = 25.4
LBF_N = 4.4482216152605
KGF_N = 9.80665


def loop(travel_mm=4.0, n=120, stiffness_N_mm=2.0, drop_N=1.5, seed=0, scale=1.0):
    """A loading-unloading loop like a jammed beam's: a stiff start, a softer rise, an unloading that falls
    fast; sampled every travel/n. Returns (displacement_mm, force_N, time_s)."""
    rng = np.random.default_rng(seed)
    up = np.linspace(0, travel_mm, n + 1)
    down = np.linspace(travel_mm, 0, n + 1)[1:]
    f_up = stiffness_N_mm * travel_mm * np.tanh(up / (0.4 * travel_mm))
    f_down = np.maximum(np.interp(down, up, f_up) - drop_N * np.sqrt((travel_mm - down) / travel_mm), 0.0)
    d = np.r_[up, down]
    f = scale * np.r_[f_up, f_down] + 0.005 * rng.standard_normal(len(d))
    return d, f, np.arange(len(d)) * 0.05


def _fmt(x, decimal=".", digits=6, exp=False):
    s = f"{x:.{digits}e}" if exp else f"{x:.{digits}f}"
    return s.replace(".", ",") if decimal == "," else s


def bluehill2(path: Path, d, f, t, *, inches=True, preload_mm=0.7, label="CCPJ a40 #1") -> Path:
    """Instron Bluehill 2/3 raw data: "Section : key" header, names, units in parentheses, compression
    negative, in inches and pound-force if asked."""
    ku, fu = (IN_MM, LBF_N) if inches else (1.0, 1.0)
    lines = [f'Text Inputs : Specimen label,"{label}"', "General : Start Date,23/12/2026 9:14 AM", "",
             "Time,Extension,Load,Segment ID", f"(sec),({'in' if inches else 'mm'}),({'lbf' if inches else 'N'}),"]
    for x, y, s in zip(d, f, t):
        lines.append(f"{s:.5f},{-(x + preload_mm) / ku:.7f},{-y / fu:.7f},22476")
    path.write_text("\n".join(lines) + "\n")
    return path


def bluehill_universal(path: Path, d, f, t, *, kilonewton=True) -> Path:
    """Instron Bluehill Universal: specimen properties, a results table, then the curve with every value
    quoted and units in parentheses."""
    k = 1e-3 if kilonewton else 1.0
    lines = ['Specimen properties : Specimen label,,"a40-2"', 'Specimen properties : Width,(mm),"15"', "",
             "Results Table 1", ",Specimen label,Maximum Force", ",,(kN)", f'"1","a40-2","{max(f) * k:.5f}"', "",
             "Results Table 2", "", "", "Time,Displacement,Force", f"(s),(mm),({'kN' if kilonewton else 'N'})"]
    for x, y, s in zip(d, f, t):
        lines.append(f'"{s:.4f}","{x:.5f}","{y * k:.7f}"')
    path.write_text("\r\n".join(lines) + "\r\n")
    return path


def zwick(path: Path, specimens, *, english=False, units_row=False, kilonewton=False) -> Path:
    """ZwickRoell testXpert: Latin-1, a "$" path line, a "key   value unit" header padded with spaces, a "$"
    line, then semicolon-separated names padded with spaces, decimal commas in e-notation; no units row
    unless asked (testXpert II's form). Several specimens: one block after another, each with its header."""
    names = (["Deformation", "Standard force", "Time", "Standard travel", "Test time"] if english else
             ["Verformung", "Standardkraft", "Zeit", "Traversenweg", "Prüfzeit"])
    k = 1e-3 if kilonewton else 1.0
    out = []
    for n, (d, f, t) in enumerate(specimens, start=1):
        out += [f"$C:\\ProgramData\\Zwick\\testXpert III\\data\\CCPJ_Biegung_{n}.zs2",
                f"{'Prüfung':<40}Biegung", f"{'Vorkraft':<40}0,05 N", f"{'Prüfgeschwindigkeit':<40}50 mm/min",
                f"{'Probenkennung':<40}a40_{n}", "$",
                ";".join(f"{x:>20}" for x in names)]
        if units_row:
            out.append(";".join(f"{x:>20}" for x in ["mm", "kN" if kilonewton else "N", "s", "mm", "s"]))
        for x, y, s in zip(d, f, t):
            out.append(";".join(f"{_fmt(v, ',', 12, True):>20}" for v in (x, y * k, 30 + s, x + 0.01, s)))
    path.write_bytes(("\r\n".join(out) + "\r\n").encode("latin-1"))
    return path


def mts_testsuite(path: Path, d, f, t, *, decimal_comma=True, quoted_csv=False) -> Path:
    """MTS TestSuite: "File Path:", "Test:", "Test Run:", "Date:" lines, two blank lines, names (with MTS's
    trailing spaces), a units row without brackets; tab-separated with decimal commas, or (quoted_csv) every
    field quoted, comma-separated, with a byte order mark. Compression as MTS reports it: negative."""
    head = ["File Path: C:\\MTS TestSuite\\Data Files\\CCPJ bending\\DAQ- Crosshead, ... - (Timed).txt   ",
            "Test: CCPJ_Bending", "Test Run: a40_50N_3", "Date: 2026-12-23 09:20:10", "", ""]
    names, units = ["Crosshead ", "Load ", "Time "], ["mm", "N", "sec"]
    rows = [[-x, -y, s] for x, y, s in zip(d, f, t)]
    if quoted_csv:
        lines = [f'"{h}"' for h in head] + [",".join(f'"{n}"' for n in names), ",".join(f'"{u}"' for u in units)]
        lines += [",".join(f'"{v:.10g}"' for v in r) for r in rows]
        path.write_bytes(("\ufeff" + "\r\n".join(lines) + "\r\n").encode("utf-8"))
    else:
        dec = "," if decimal_comma else "."
        lines = head + ["\t".join(names), "\t".join(units)]
        lines += ["\t".join(f"{v:.10g}".replace(".", dec) for v in r) for r in rows]
        path.write_text("\n".join(lines) + "\n")
    return path


def plain_side_by_side(path: Path, specimens, *, unit_in_name=True) -> Path:
    """A spreadsheet's CSV: a specimen row, then "Extension (mm),Load (N)" pairs side by side."""
    n = max(len(s[0]) for s in specimens)
    lines = [",".join(f"Specimen {k + 1}," for k in range(len(specimens))).rstrip(","),
             ",".join("Extension (mm),Load (N)" if unit_in_name else "Extension,Load" for _ in specimens)]
    for r in range(n):
        cells = []
        for d, f, _ in specimens:
            cells += [f"{d[r]:.6f}", f"{f[r]:.6f}"] if r < len(d) else ["", ""]
        lines.append(",".join(cells))
    path.write_text("\n".join(lines) + "\n")
    return path


def plain_tsv(path: Path, d, f, t, *, force_unit="kgf") -> Path:
    """A TSV with its units in the names ("Travel_mm", "Force_kgf"-style brackets)."""
    k = {"N": 1.0, "kN": 1e-3, "kgf": 1 / KGF_N, "lbf": 1 / LBF_N}[force_unit]
    lines = [f"time [s]\tdeflection [mm]\tforce [{force_unit}]"]
    lines += [f"{s:.4f}\t{x:.6f}\t{y * k:.8f}" for x, y, s in zip(d, f, t)]
    path.write_text("\n".join(lines) + "\n")
    return path
