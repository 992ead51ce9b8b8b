"""Blocks of an export -> specimens: the toolkit's curve (displacement_mm >= 0 into the beam, force_N, phase,
time_s), with a note for everything done to the numbers on the way.

- Columns: named by the user (--displacement "Extension"), else found by name (vendors.py); two columns that
  fit equally well are refused, naming both. The same names repeated along a row ("Extension, Load,
  Extension, Load") are specimens side by side; blocks one after another are specimens too.
- Units: the units row, else the unit in the name, else the user's --displacement-unit / --force-unit; a column
  with none of them is refused (testXpert writes no units row).
- Sign: "auto" turns the travel so that the loading goes positive (away from where the record starts, to the
  sample farthest from it) and the force so that it grows there; or as the user says.
- Cycle: a record of several load cycles (training cycles before the one recorded) needs --cycle.
- Zero offsets: the travel from its first sample by default ("start"), or from the first sample whose force
  has risen by F above the first ("contact=F", F in N; the rows before it are dropped); the force as it is,
  or less its first sample ("--zero-force start", a preload taken off).
- Loading and unloading: the file's phase column, else split at the largest travel.
- Refused: an empty cell in a column read, a specimen of a side-by-side block that ends before the others, a
  travel that jumps (a step over JUMP_SHARE of the travel's range and JUMP_FACTOR times the median step).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ccpj.errors import ConfigError

from . import units as U
from . import vendors as V
from .text_table import Block, ExportTable, number

JUMP_SHARE = 0.02
JUMP_FACTOR = 20.0
# a reversal of the travel by this share of its range ends a load cycle (smaller back-steps are encoder jitter)
CYCLE_REVERSAL_SHARE = 0.1
SIGNS = ("auto", "keep", "negate", "negate-force", "negate-displacement")


@dataclass
class Options:
    displacement: str | None = None
    force: str | None = None
    time: str | None = None
    displacement_unit: str | None = None
    force_unit: str | None = None
    time_unit: str | None = None
    sign: str = "auto"
    zero_travel: str = "start"           # start | none | contact=F_N
    zero_force: str = "none"             # none | start
    cycle: str | None = None             # None: one cycle expected; "N" (from 1) or "last"

    def check(self) -> None:
        if self.sign not in SIGNS:
            raise ConfigError(f"--sign {self.sign!r}: allowed {', '.join(SIGNS)}")
        if self.zero_force not in ("none", "start"):
            raise ConfigError(f"--zero-force {self.zero_force!r}: allowed none, start")
        if self.zero_travel not in ("none", "start"):
            threshold = self.contact_threshold_N()
            if threshold is None or not threshold > 0:
                raise ConfigError(f"--zero-travel {self.zero_travel!r}: allowed none, start, contact=F "
                                  f"(F in N, > 0: the force rise that marks first contact)")
        if self.cycle is not None and self.cycle != "last" and not (self.cycle.isdigit() and int(self.cycle) >= 1):
            raise ConfigError(f"--cycle {self.cycle!r}: allowed a cycle number from 1, or last")

    def contact_threshold_N(self) -> float | None:
        if not self.zero_travel.startswith("contact="):
            return None
        try:
            return float(self.zero_travel.split("=", 1)[1])
        except ValueError:
            return None


@dataclass
class Specimen:
    source: Path
    label: str                           # "block 2", "specimen 3 of the block", ...
    first_line: int
    last_line: int
    displacement_mm: np.ndarray
    force_N: np.ndarray
    phase: list[str]
    time_s: np.ndarray | None
    columns: dict                        # quantity -> {"name", "unit", "factor"}
    notes: list[str] = field(default_factory=list)

    def frame(self):
        import pandas as pd
        d = {"displacement_mm": self.displacement_mm, "force_N": self.force_N, "phase": self.phase}
        if self.time_s is not None:
            d["time_s"] = self.time_s
        return pd.DataFrame(d)


def _named(block: Block, wanted: str, flag: str, path: Path) -> list[int]:
    w = wanted.strip().lower()
    hits = [c for c, n in enumerate(block.names)
            if n.strip().lower() == w or U.split_name_unit(n)[0].strip().lower() == w]
    if not hits:
        raise ConfigError(f"{path}:{block.names_line}: {flag} {wanted!r} names no column; the columns are "
                          f"{', '.join(repr(n) for n in block.names)}")
    return hits


def _found(block: Block, vocabulary: dict, quantity: str, flag: str, path: Path, required: bool) -> list[int]:
    found = V.candidates(block.names, vocabulary)
    if not found:
        if not required:
            return []
        raise ConfigError(f"{path}:{block.names_line or block.lines[0]}: no column reads as the {quantity}; the "
                          f"columns are {', '.join(repr(n) for n in block.names)}: name it with {flag}")
    best = [c for score, c in found if score == found[0][0]]
    if len(best) > 1 and len({V.normalise(U.split_name_unit(block.names[c])[0]) for c in best}) > 1:
        if not required:
            return best[:1]
        raise ConfigError(f"{path}:{block.names_line}: {len(best)} columns could be the {quantity} "
                          f"({', '.join(repr(block.names[c]) for c in best)}); name one with {flag}")
    return best


def _columns(block: Block, opts: Options, path: Path) -> list[dict]:
    """The columns of each specimen of ``block``: [{"displacement": c, "force": c, "time": c | None,
    "phase": c | None}, ...], side by side in the order of the row."""
    d = (_named(block, opts.displacement, "--displacement", path) if opts.displacement
         else _found(block, V.DISPLACEMENT_NAMES, "displacement", "--displacement", path, True))
    f = (_named(block, opts.force, "--force", path) if opts.force
         else _found(block, V.FORCE_NAMES, "force", "--force", path, True))
    t = (_named(block, opts.time, "--time", path) if opts.time
         else _found(block, V.TIME_NAMES, "time", "--time", path, False))
    p = _found(block, V.PHASE_NAMES, "phase", "--phase", path, False)
    if len(d) != len(f):
        raise ConfigError(f"{path}:{block.names_line}: {len(d)} displacement column(s) "
                          f"({', '.join(repr(block.names[c]) for c in d)}) but {len(f)} force column(s) "
                          f"({', '.join(repr(block.names[c]) for c in f)}); name them with --displacement and --force")
    specimens = []
    for k, (dc, fc) in enumerate(zip(d, f)):
        specimens.append({"displacement": dc, "force": fc,
                          "time": t[k] if len(t) == len(d) else (t[0] if len(t) == 1 else None),
                          "phase": p[k] if len(p) == len(d) else (p[0] if len(p) == 1 else None)})
    return specimens


def _unit(block: Block, c: int, quantity: str, flag_unit: str | None, flag: str, path: Path) -> tuple[str, float]:
    written = U.bare(block.units[c]) if block.units_line else ""
    in_name = U.split_name_unit(block.names[c])[1]
    unit = written or in_name
    where = f"{path}:{block.units_line or block.names_line}: column {block.names[c]!r}"
    if unit and flag_unit and U.factor(unit, quantity, where) != U.factor(flag_unit, quantity, flag):
        raise ConfigError(f"{where} is in {unit!r} by the file, in {flag_unit!r} by {flag}; drop {flag} or fix the file")
    unit = unit or flag_unit
    if not unit:
        raise ConfigError(f"{where} has no unit (no units row, none in its name); give {flag} "
                          f"({U.ALLOWED[quantity]})")
    return unit, U.factor(unit, quantity, where)


def _values(block: Block, c: int, n: int, decimal: str, path: Path) -> np.ndarray:
    """Column ``c`` of the block's first ``n`` rows as numbers; a cell that is not one is refused."""
    out = np.empty(n)
    for k in range(n):
        v = number(block.rows[k][c], decimal)
        if v is None or not np.isfinite(v):
            line = block.lines[k]
            raise ConfigError(f"{path}:{line}: {block.rows[k][c]!r} in column {block.names[c]!r} is not a number"
                              + ("; the file looks cut off mid-line: export it again" if line == block.cut_off_line
                                 else "; a column of text cannot be read as a curve: fix or delete that row, or "
                                      "name the columns to read with --displacement and --force"))
        out[k] = v
    return out


def _extent(block: Block, cols: list[int], path: Path, label: str) -> int:
    """How many rows the specimen's columns fill; an empty cell before that is refused."""
    filled = np.array([[bool(row[c]) for c in cols] for row in block.rows])
    last = int(np.flatnonzero(filled.any(axis=1))[-1]) + 1 if filled.any() else 0
    gaps = np.flatnonzero(~filled[:last].all(axis=1))
    if len(gaps):
        k = int(gaps[0])
        c = next(c for c, ok in zip(cols, filled[k]) if not ok)
        raise ConfigError(f"{path}:{block.lines[k]}: {label}: empty cell in column {block.names[c]!r}; "
                          f"fix or delete that row")
    return last


def _turning_points(d: np.ndarray) -> list[tuple[int, str]]:
    """The record's reversals of travel by more than CYCLE_REVERSAL_SHARE of its range, as (index, "peak" |
    "valley"); a record that ends on its way up ends with its last peak."""
    h = CYCLE_REVERSAL_SHARE * float(d.max() - d.min())
    points, direction, extreme = [], 0, 0
    for k in range(1, len(d)):
        if direction == 0:
            if abs(d[k] - d[0]) > h:
                direction, extreme = (1 if d[k] > d[0] else -1), k
        elif direction > 0:
            if d[k] > d[extreme]:
                extreme = k
            elif d[extreme] - d[k] > h:
                points.append((extreme, "peak"))
                direction, extreme = -1, k
        else:
            if d[k] < d[extreme]:
                extreme = k
            elif d[k] - d[extreme] > h:
                points.append((extreme, "valley"))
                direction, extreme = 1, k
    if direction > 0:
        points.append((extreme, "peak"))
    return points


def _choose_cycle(d: np.ndarray, opts: Options, where: str) -> tuple[slice, str | None]:
    points = _turning_points(d)
    peaks = [k for k, kind in points if kind == "peak"]
    if len(peaks) <= 1:
        return slice(0, len(d)), None
    valleys = [k for k, kind in points if kind == "valley"]
    if opts.cycle is None:
        raise ConfigError(f"{where}: {len(peaks)} load cycles (turnarounds at "
                          f"{', '.join(f'{d[k]:.4g}' for k in peaks)} mm); choose one with --cycle 1..{len(peaks)} "
                          f"or --cycle last")
    n = len(peaks) if opts.cycle == "last" else int(opts.cycle)
    if n > len(peaks):
        raise ConfigError(f"--cycle {opts.cycle}: {where} has {len(peaks)} load cycles")
    start = max([v for v in valleys if v < peaks[n - 1]], default=0)
    stop = min([v for v in valleys if v > peaks[n - 1]], default=len(d) - 1) + 1
    return slice(start, stop), f"cycle {n} of {len(peaks)}"


def specimens_of(table: ExportTable, opts: Options) -> list[Specimen]:
    path, out = table.path, []
    for b, block in enumerate(table.blocks):
        groups = _columns(block, opts, path)
        for s, cols in enumerate(groups):
            label = (f"block {b + 1}" if len(table.blocks) > 1 else "") + \
                    ((" " if len(table.blocks) > 1 else "") + f"specimen {s + 1} of {len(groups)} side by side"
                     if len(groups) > 1 else "")
            label = label.strip() or "the record"
            read = [cols["displacement"], cols["force"]] + [cols[k] for k in ("time", "phase") if cols[k] is not None]
            n = _extent(block, read, path, label)
            out.append((block, cols, label, n))
    lengths = {}
    for block, cols, label, n in out:
        lengths.setdefault(id(block), []).append((n, label))
    for (block_id, ns) in lengths.items():
        if len({n for n, _ in ns}) > 1:
            block = next(b for b, *_ in out if id(b) == block_id)
            (n_short, short), (n_long, long_) = min(ns), max(ns)
            raise ConfigError(f"{path}:{block.lines[n_short - 1]}: {short} ends here, {long_} goes on to line "
                              f"{block.lines[n_long - 1]}: specimens of different lengths in one block; export "
                              f"each specimen to its own file or block")
    return [_specimen(table, block, cols, label, n, opts) for block, cols, label, n in out]


def _specimen(table: ExportTable, block: Block, cols: dict, label: str, n: int, opts: Options) -> Specimen:
    path = table.path
    where = f"{path}:{block.lines[0]}-{block.lines[n - 1]} ({label})"
    notes, columns = [], {}
    du, dk = _unit(block, cols["displacement"], "displacement", opts.displacement_unit, "--displacement-unit", path)
    fu, fk = _unit(block, cols["force"], "force", opts.force_unit, "--force-unit", path)
    d = _values(block, cols["displacement"], n, table.decimal, path) * dk
    f = _values(block, cols["force"], n, table.decimal, path) * fk
    columns["displacement"] = {"name": block.names[cols["displacement"]], "unit": du, "factor_to_mm": dk}
    columns["force"] = {"name": block.names[cols["force"]], "unit": fu, "factor_to_N": fk}
    t = None
    if cols["time"] is not None:
        try:
            tu, tk = _unit(block, cols["time"], "time", opts.time_unit, "--time-unit", path)
            t = _values(block, cols["time"], n, table.decimal, path) * tk
            columns["time"] = {"name": block.names[cols["time"]], "unit": tu, "factor_to_s": tk}
        except ConfigError as exc:
            if opts.time:
                raise
            reason = "it has no unit, give --time-unit to keep it" if "has no unit" in str(exc) else str(exc)
            notes.append(f"time column {block.names[cols['time']]!r} left out ({reason})")
    phase = ([block.rows[k][cols["phase"]].lower() for k in range(n)] if cols["phase"] is not None else None)
    lines = np.array(block.lines[:n])

    # sign: the loading goes positive, the force grows with it
    far = int(np.argmax(np.abs(d - d[0])))
    flip_d = opts.sign in ("negate", "negate-displacement") or (opts.sign == "auto" and d[far] < d[0])
    flip_f = opts.sign in ("negate", "negate-force") or (opts.sign == "auto" and f[far] < f[0])
    if flip_d:
        d = -d
        notes.append("displacement negated" + (f" (the travel goes from {-d[0] + 0:.4g} to {-d[far] + 0:.4g} mm)"
                                               if opts.sign == "auto" else " (--sign)"))
    if d[far] < d[0]:
        raise ConfigError(f"{where}: with --sign {opts.sign} the travel goes from {d[0] + 0:.4g} to {d[far] + 0:.4g} mm, "
                          f"away from the beam; the toolkit reads travel into the beam as positive: use --sign auto "
                          f"or negate the displacement")
    if flip_f:
        f = -f
        notes.append("force negated" + (f" ({-f[far] + 0:.4g} N at the farthest travel, {-f[0] + 0:.4g} N at the start)"
                                        if opts.sign == "auto" else " (--sign)"))

    if phase is None:
        cycle, said = _choose_cycle(d, opts, where)
        if said:
            notes.append(f"{said} (--cycle {opts.cycle}), lines {lines[cycle][0]}-{lines[cycle][-1]}")
        d, f, lines = d[cycle], f[cycle], lines[cycle]
        t = t[cycle] if t is not None else None

    _check_jumps(d, lines, path, label)

    threshold = opts.contact_threshold_N()
    if threshold is not None:
        risen = np.flatnonzero(f - f[0] >= threshold)
        if not len(risen):
            raise ConfigError(f"{where}: --zero-travel {opts.zero_travel}: the force never rises {threshold:g} N "
                              f"above its first sample ({f[0]:.4g} N; largest {f.max():.4g} N)")
        k = int(risen[0])
        notes.append(f"travel zeroed at first contact, line {lines[k]} ({d[k]:.4g} mm, the force {f[k] - f[0]:.4g} N "
                     f"above the first sample); {k} row(s) before it dropped")
        d, f, lines = d[k:] - d[k], f[k:], lines[k:]
        t = t[k:] if t is not None else None
        phase = phase[k:] if phase is not None else None
    elif opts.zero_travel == "start":
        if d[0] != 0:
            notes.append(f"travel zeroed at its first sample ({d[0]:.4g} mm)")
        d = d - d[0]
    if opts.zero_force == "start":
        notes.append(f"force zeroed at its first sample ({f[0]:.4g} N taken off)")
        f = f - f[0]
    elif abs(f[0]) > 0.05 * max(float(np.abs(f).max()), 1e-12):
        notes.append(f"the force starts at {f[0]:.4g} N (a preload? --zero-force start takes it off)")

    if phase is None:
        turn = int(np.argmax(d))
        phase = ["loading" if k <= turn else "unloading" for k in range(len(d))]
        notes.append(f"loading to {d[turn]:.4g} mm (line {lines[turn]}), {len(d) - turn - 1} unloading rows"
                     if turn < len(d) - 1 else f"loading only, to {d[turn]:.4g} mm")
    return Specimen(path, label, int(lines[0]), int(lines[-1]), d, f, phase, t, columns, notes)


def _check_jumps(d: np.ndarray, lines: np.ndarray, path: Path, label: str) -> None:
    steps = np.abs(np.diff(d))
    moving = steps[steps > 0]
    if not len(moving):
        return
    span = float(d.max() - d.min())
    limit = max(JUMP_SHARE * span, JUMP_FACTOR * float(np.median(moving)))
    big = np.flatnonzero(steps > limit)
    if len(big):
        k = int(big[0])
        raise ConfigError(f"{path}:{lines[k + 1]}: {label}: the travel jumps by {steps[k]:.4g} mm from the row "
                          f"before (line {lines[k]}; the median step is {np.median(moving):.3g} mm, a jump is over "
                          f"{limit:.3g} mm): rows are missing or the travel was re-zeroed; export the record whole")
