"""Which software wrote an export, and the names its columns go by.

The layout is recognised from the header and the names row; it is said in the import's output and in
import.json, and it changes nothing in how the numbers are read (text_table.py finds the delimiter, the decimal
mark, the names and the units by looking). Where each layout was learnt (docs/guide.md says the same):

- Instron Bluehill 2/3 raw data: "Section : key,value" header lines, a blank line, names ("Time,Extension,Load"),
  units in parentheses ("(sec),(mm),(N)"), compression negative. Checked against a real export (a cyclic
  compression Specimen_RawData file published with the R package bluer).
- Instron Bluehill Universal: "Specimen properties : Width,(in),"0.39"" header lines, "Results Table 1" with its
  rows, then the curve with names ("Time,Displacement,Force"), units in parentheses and every value quoted.
  Checked against real exports (the public test fixtures of an open tensile-analysis project).
- ZwickRoell testXpert III: Latin-1, a "$" path line, "key   value unit" lines padded with spaces, a "$" line,
  then semicolon-separated names ("Verformung; Standardkraft; Zeit; Traversenweg; Prüfzeit", or their English
  "Deformation; Standard force; ...; Standard travel"), decimal commas, no units row. Checked against a real
  export (a four-point bending record, same fixtures); the English names were taken from testXpert's
  documentation of its channels, not from a file.
- MTS TestSuite: "File Path: ...", "Test: ...", "Test Run: ...", "Date: ..." lines (quoted, with a byte order mark,
  in the CSV form), blank lines, names ("Crosshead", "Axial Force", "Axial Displacement"), a units row without
  brackets ("mm  N  sec"), tab or comma, decimal commas where Windows says so. Checked against real exports
  (same fixtures).
- Plain CSV or TSV: any names, units in the names ("Load (kN)", "force_N") or a units row.
"""
from __future__ import annotations

import re

from .text_table import Block, ExportTable

# column vocabularies, matched on a name with its unit taken off, lower case, "_" and "-" read as spaces.
# Displacement: a named deflection or extension first (rank 0); the crosshead or actuator position only where
# nothing better is there (rank 1), as a machine's own deflection channel is the one its method reports.
DISPLACEMENT_NAMES = {
    0: ("deflection", "durchbiegung", "displacement", "extension", "verformung", "deformation", "travel",
        "flexure extension", "axial displacement", "deplacement", "déplacement", "allungamento", "elongation",
        "verlängerung"),
    # testXpert's "Standard travel" (Standardweg) is the crosshead's travel, its "Deformation" the measured one
    1: ("crosshead", "traversenweg", "traverse", "standard travel", "standardweg", "crosshead travel",
        "absolute crosshead travel", "position", "stroke", "actuator", "axial position", "corsa", "desplazamiento",
        "deslocamento", "weg"),
}
FORCE_NAMES = {0: ("force", "load", "standard force", "standardkraft", "kraft", "axial force", "force standard",
                   "flexure load", "carico", "forza", "fuerza", "carga", "força", "charge", "effort")}
TIME_NAMES = {0: ("time", "test time", "prüfzeit", "pruefzeit", "zeit", "running time", "elapsed time", "temps",
                  "tempo", "tiempo")}
PHASE_NAMES = {0: ("phase",)}
# a name with one of these words is never a displacement or a force channel: a strain, a stress, a set point
EXCLUDED_WORDS = ("strain", "dehnung", "stress", "spannung", "set point", "setpoint", "sollwert", "command",
                  "rate", "speed", "geschwindigkeit", "velocity", "energy", "energie", "count", "cycle", "zyklus",
                  "segment")


def normalise(name: str) -> str:
    return re.sub(r"\s+", " ", re.sub(r"[_\-]+", " ", name.lower())).strip()


def _layout(table: ExportTable, block: Block) -> str:
    header = [fields[0] for _, fields in block.header if fields]
    names = {normalise(n) for n in block.names}
    wrapped_units = block.units_line and all(u.startswith("(") for u in block.units if u)
    if any(h.startswith("Results Table") for h in header) or (
            wrapped_units and {"displacement", "force"} <= names and any(" : " in h for h in header)):
        return "Instron Bluehill Universal"
    if any(re.match(r"^.+ : .+", h) for h in header) or (wrapped_units and {"extension", "load"} <= names):
        return "Instron Bluehill 2/3"
    if table.first_line.startswith("$") or names & {"standardkraft", "standard force", "standardweg",
                                                     "standard travel", "traversenweg", "prüfzeit"}:
        return "ZwickRoell testXpert"
    if any(h.startswith(("File Path:", "Test Run:", "Test:")) for h in header) or any(
            "axial force" in n or "axial displacement" in n or n.endswith("mts force") for n in names):
        return "MTS TestSuite"
    return "plain CSV" if table.delimiter != "\t" else "plain TSV"


def layout(table: ExportTable) -> str:
    """The software that wrote ``table``, as its first block shows it."""
    return _layout(table, table.blocks[0])


def candidates(names: list[str], vocabulary: dict, excluded=EXCLUDED_WORDS) -> list[tuple[tuple, int]]:
    """The columns whose name is in ``vocabulary``, as ((rank, 0 if exact else 1), column), best first: an
    exact name before one that only contains a vocabulary word ("Displacement" before "Tensile displacement",
    testXpert's "Standard travel", a crosshead, after its "Deformation")."""
    from .units import split_name_unit
    found = []
    for c, name in enumerate(names):
        n = normalise(split_name_unit(name)[0])
        words = f" {n} "
        if any(f" {x} " in words or (" " in x and x in n) for x in excluded):
            continue
        # an exact name in any rank before a name that only contains a word of the vocabulary
        exact = [rank for rank, entries in vocabulary.items() if n in entries]
        contained = [rank for rank, entries in vocabulary.items() if any(f" {e} " in words for e in entries)]
        if exact:
            found.append(((min(exact), 0), c))
        elif contained:
            found.append(((min(contained), 1), c))
    return sorted(found)
