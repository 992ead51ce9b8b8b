"""An export's text as blocks of numbers, each with its names row, its units row and the line of every row.

Nothing here knows a vendor: the layouts the machines write differ in what this module finds by looking.
- The encoding: UTF-8 (with or without a byte order mark, as MTS TestSuite writes), else Latin-1
  (ZwickRoell testXpert).
- The delimiter and the decimal mark: the pair under which the most fields read as numbers, over the file's
  first SNIFF_LINES lines (tab, semicolon or comma; a decimal comma only with a tab or a semicolon).
  Thousands separators ("1,234.5" in a quoted Bluehill field) are read.
- The blocks: runs of at least MIN_BLOCK_ROWS rows of numbers. Shorter runs (a results table's row) are header
  material. Above a block stand its names row and, when the line between looks like units ("(mm)", "mm",
  "[N]"), its units row; everything above that, back to the previous block, is the block's header (the
  preamble of test and specimen fields).
- Faults, each refused with its line: a file with no block, a last row with fewer fields and no line end (cut
  off mid-line), a text line with numbers in it right under the rows. Text in a cell of a column that is read
  is refused by specimens.py, which knows the columns.
"""
from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path

from ccpj.errors import ConfigError

from . import units as U

MIN_BLOCK_ROWS = 5
SNIFF_LINES = 5000
PHASE_WORDS = ("loading", "unloading", "pretension")
# the (delimiter, decimal) pairs tried, in the order a tie goes
DIALECTS = (("\t", "."), ("\t", ","), (";", "."), (";", ","), (",", "."))
_NUMBER = re.compile(r"^[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?$")
_THOUSANDS = re.compile(r"^[+-]?\d{1,3}(,\d{3})+(\.\d*)?$")


def number(text: str, decimal: str) -> float | None:
    """A field as a number under the decimal mark, or None when it is not one."""
    s = text.strip()
    if decimal == ",":
        if "," in s:
            s = s.replace(".", "").replace(",", ".")
    elif _THOUSANDS.match(s):
        s = s.replace(",", "")
    return float(s) if _NUMBER.match(s) else None


@dataclass
class Block:
    names: list[str]                     # a name per column ("column 3" where the file gives none)
    units: list[str]                     # the units row's field per column ("" where none)
    rows: list[list[str]]                # the fields as written, stripped
    lines: list[int]                     # the file's line number (from 1) of each row
    names_line: int                      # 0: the file names no columns
    units_line: int                      # 0: no units row
    header: list[tuple[int, list[str]]] = field(default_factory=list)   # the lines above, back to the last block
    cut_off_line: int = 0                # the block's last line, when the file ends there with no line end


@dataclass
class ExportTable:
    path: Path
    encoding: str
    delimiter: str
    decimal: str
    blocks: list[Block]
    first_line: str


def _decode(path: Path, raw: bytes) -> tuple[str, str]:
    try:
        return raw.decode("utf-8-sig"), "utf-8"
    except UnicodeDecodeError:
        return raw.decode("latin-1"), "latin-1"


def _split(line: str, delimiter: str) -> list[str]:
    fields = next(csv.reader([line], delimiter=delimiter, quotechar='"', skipinitialspace=True), [])
    fields = [f.strip() for f in fields]
    while fields and not fields[-1]:
        fields.pop()
    return fields


def _kind(fields: list[str], decimal: str) -> tuple[str, int]:
    """("blank" | "numeric" | "text", how many fields read as numbers)."""
    filled = [f for f in fields if f]
    if not filled:
        return "blank", 0
    numeric = sum(number(f, decimal) is not None for f in filled)
    words = sum(f.lower() in PHASE_WORDS for f in filled)
    # a row of numbers may hold some text (a label column, or a bad cell, which specimens.py refuses where it
    # sits in a column it reads); a header line holds mostly words
    if numeric >= 2 and 2 * (numeric + words) >= len(filled):
        return "numeric", numeric
    return "text", numeric


def _sniff(lines: list[str]) -> tuple[str, str]:
    best, best_score = DIALECTS[-1], -1
    for delimiter, decimal in DIALECTS:
        score = 0
        for line in lines[:SNIFF_LINES]:
            kind, n = _kind(_split(line, delimiter), decimal)
            if kind == "numeric":
                score += n
        if score > best_score:
            best, best_score = (delimiter, decimal), score
    return best


def read_table(path: Path) -> ExportTable:
    path = Path(path)
    raw = path.read_bytes()
    if not raw.strip():
        raise ConfigError(f"{path}: empty file; export the test's raw data (a names row and the rows of numbers)")
    text, encoding = _decode(path, raw)
    lines = text.splitlines()
    cut_off = not text.endswith(("\n", "\r"))
    delimiter, decimal = _sniff(lines)
    parsed = [_split(line, delimiter) for line in lines]
    kinds = [_kind(f, decimal) for f in parsed]

    runs, i = [], 0                      # [start, stop) of each run of numeric rows
    while i < len(lines):
        if kinds[i][0] == "numeric":
            j = i
            while j < len(lines) and kinds[j][0] == "numeric":
                j += 1
            runs.append((i, j))
            i = j
        else:
            i += 1
    data_runs = [(a, b) for a, b in runs if b - a >= MIN_BLOCK_ROWS]
    if not data_runs:
        where = ("no row of numbers" if not runs else
                 f"at most {max(b - a for a, b in runs)} rows of numbers together, delimiter {delimiter!r}, "
                 f"decimal {decimal!r}")
        raise ConfigError(f"{path}: a header with no data ({where}; a curve needs at least {MIN_BLOCK_ROWS} rows "
                          f"with two or more numbers each)")

    blocks, previous_end = [], 0
    for a, b in data_runs:
        width = len(parsed[a])
        # a text line right after the rows: the file's last, with no line end, is a row cut off mid-line; one with
        # numbers in it and as many fields is a row with text among its numbers
        if b < len(lines) and kinds[b][0] == "text":
            if b == len(lines) - 1 and cut_off:
                raise ConfigError(f"{path}:{b + 1}: {lines[b].strip()!r} after the rows of numbers, and no line end: "
                                  f"the file looks cut off mid-line; export it again")
            if kinds[b][1] >= 1 and len(parsed[b]) >= width - 1:
                bad = next((f for f in parsed[b] if f and number(f, decimal) is None), parsed[b][-1])
                raise ConfigError(f"{path}:{b + 1}: {bad!r} among the numbers of the rows above; a column of text "
                                  f"cannot be read as a curve: fix or delete that row")
        # a last row with fewer fields than the one above it, and no line end: the export was cut off there
        # (shorter rows elsewhere are padded: specimens.py says which column of which specimen ends early)
        if b == len(lines) and cut_off and b - a >= 2 and len(parsed[b - 1]) < len(parsed[b - 2]):
            raise ConfigError(f"{path}:{b}: {len(parsed[b - 1])} fields where the row above has {len(parsed[b - 2])}, "
                              f"and no line end: the file looks cut off mid-line; export it again")
        width = max(len(parsed[k]) for k in range(a, b))
        names_line = units_line = 0
        h = a - 1
        if h >= previous_end and kinds[h][0] == "text":
            above = h - 1
            units_like = [f for f in parsed[h] if f]
            if (above >= previous_end and kinds[above][0] == "text" and kinds[above][1] == 0
                    and (all(U.is_wrapped(f) for f in units_like)
                         or sum(U.looks_like_unit(f) for f in units_like) * 2 >= len(units_like))):
                units_line, names_line = h + 1, above + 1
            else:
                names_line = h + 1
        names = parsed[names_line - 1] if names_line else []
        unit_fields = parsed[units_line - 1] if units_line else []
        names = [(names[c] if c < len(names) and names[c] else f"column {c + 1}") for c in range(width)]
        unit_fields = [(unit_fields[c] if c < len(unit_fields) else "") for c in range(width)]
        top = (names_line or a + 1) - 1
        header = [(k + 1, parsed[k]) for k in range(previous_end, top) if kinds[k][0] != "blank"]
        rows = [parsed[k] + [""] * (width - len(parsed[k])) for k in range(a, b)]
        blocks.append(Block(names, unit_fields, rows, list(range(a + 1, b + 1)), names_line, units_line, header,
                            b if b == len(lines) and cut_off else 0))
        previous_end = b
    return ExportTable(path, encoding, delimiter, decimal, blocks, lines[0] if lines else "")
