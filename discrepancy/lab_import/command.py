"""Read testing-machine exports into one condition folder of the discrepancy workflow.

    /usr/bin/python3.11 -m discrepancy import FILE_OR_FOLDER... --out measured/a40_50N
        [--set test.type=bending --set bead.cone_angle_deg=40 ...] [--conditions condition.toml]
        [--displacement NAME] [--force NAME] [--time NAME]
        [--displacement-unit U] [--force-unit U] [--time-unit U]
        [--sign auto|keep|negate|negate-force|negate-displacement]
        [--zero-travel start|none|contact=F_N] [--zero-force none|start] [--cycle N|last] [--replace]

Every specimen of every file (one after another in a file, side by side, or a file each) becomes a repeat,
repeat1.csv, repeat2.csv, ..., in the order given (a folder's files by name); conditions.toml holds the
--set keys over the keys of --conditions; import.json says, per repeat, the file, its lines, its layout, the
columns, units, factors, signs and offsets taken. A line per repeat says the same on standard output.

Nothing is half-made: every file is read and checked first, the folder is written beside --out under a
temporary name, read back as the workflow reads it (discrepancy/measured.py), and only then renamed to
--out. An --out that exists is refused unless --replace.
"""
from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import tempfile
import tomllib
from pathlib import Path

from ccpj import config as C
from ccpj.errors import ConfigError
from ccpj.io import write_csv, write_json, write_text

from . import specimens as S
from . import vendors as V
from .text_table import read_table

EXPORT_SUFFIXES = {".csv", ".txt", ".tsv", ".dat", ".raw", ".asc"}


def export_files(inputs: list[Path]) -> list[Path]:
    files = []
    for p in inputs:
        if p.is_dir():
            found = sorted(q for q in p.iterdir()
                           if q.is_file() and not q.name.startswith(".") and q.suffix.lower() in EXPORT_SUFFIXES)
            if not found:
                raise ConfigError(f"{p}: no export in this folder (files ending {', '.join(sorted(EXPORT_SUFFIXES))})")
            files += found
        elif p.is_file():
            files.append(p)
        else:
            raise ConfigError(f"{p}: no such file or folder")
    return files


def condition_settings(conditions_file: Path | None, sets: list[str]) -> dict:
    """The condition's flat configuration keys: the TOML's, then the --set ones over them, each checked against
    the schema (a key it does not know, a value out of range) before anything is written."""
    from discrepancy.measured import _flat
    settings = {}
    if conditions_file is not None:
        if not conditions_file.is_file():
            raise ConfigError(f"--conditions {conditions_file}: no such file")
        try:
            settings.update(_flat(tomllib.loads(conditions_file.read_text())))
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"--conditions {conditions_file}: not valid TOML: {exc}") from None
    for s in sets:
        key, value = C.parse_override(s)
        settings[key] = value
    C.load(overrides=dict(settings), overrides_origin="--set/--conditions")
    return settings


def _describe(sp: S.Specimen, layout: str) -> str:
    cols = sp.columns
    parts = [f"displacement {cols['displacement']['name']!r} ({cols['displacement']['unit']}"
             + (f", x{cols['displacement']['factor_to_mm']:.6g} to mm" if cols['displacement']['factor_to_mm'] != 1 else "")
             + ")",
             f"force {cols['force']['name']!r} ({cols['force']['unit']}"
             + (f", x{cols['force']['factor_to_N']:.6g} to N" if cols['force']['factor_to_N'] != 1 else "") + ")"]
    if "time" in cols:
        parts.append(f"time {cols['time']['name']!r} ({cols['time']['unit']})")
    return (f"{sp.source} [{layout}] lines {sp.first_line}-{sp.last_line}" + (f", {sp.label}" if sp.label != "the record" else "")
            + ": " + ", ".join(parts) + ("; " + "; ".join(sp.notes) if sp.notes else ""))


@contextlib.contextmanager
def _staging(out: Path, replace: bool):
    """A folder beside ``out`` to write into; renamed to ``out`` when the block ends without an error, removed
    otherwise."""
    out = out.resolve()
    if out.exists() and not replace:
        raise ConfigError(f"--out {out}: exists; choose a new folder or pass --replace")
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.import-", dir=out.parent))
    # mkdtemp makes the folder 0700; a condition folder is as readable as any other the user makes
    os.chmod(stage, 0o777 & ~_umask())
    try:
        yield stage
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.replaced-", dir=out.parent))
            os.replace(out, old / out.name)
            os.replace(stage, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(stage, out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise


def _umask() -> int:
    from ccpj.io import process_umask
    return process_umask()


def main(argv=None) -> int:
    from discrepancy.features import known_quantities
    from discrepancy.measured import conditions_toml, read_condition, typed_settings

    ap = argparse.ArgumentParser(prog="python3 -m discrepancy import", description=__doc__.split("\n\n")[0])
    ap.add_argument("inputs", nargs="+", type=Path, metavar="FILE_OR_FOLDER", help="exports, or folders of them")
    ap.add_argument("--out", type=Path, required=True, help="the condition folder to write")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a configuration key of the test")
    ap.add_argument("--conditions", type=Path, help="a TOML of the condition's configuration keys")
    ap.add_argument("--displacement", help="the displacement column's name (default: found by name)")
    ap.add_argument("--force", help="the force column's name (default: found by name)")
    ap.add_argument("--time", help="the time column's name (default: found by name, optional)")
    ap.add_argument("--displacement-unit", help="the displacement's unit where the file gives none")
    ap.add_argument("--force-unit", help="the force's unit where the file gives none")
    ap.add_argument("--time-unit", help="the time's unit where the file gives none")
    ap.add_argument("--sign", default="auto", help=f"{' | '.join(S.SIGNS)} (default auto: the loading goes positive)")
    ap.add_argument("--zero-travel", default="start", help="start (default) | none | contact=F_N")
    ap.add_argument("--zero-force", default="none", help="none (default) | start: take the first sample off")
    ap.add_argument("--cycle", help="which load cycle of a record with several: N (from 1) or last")
    ap.add_argument("--replace", action="store_true", help="replace an --out that exists")
    args = ap.parse_args(argv)
    opts = S.Options(args.displacement, args.force, args.time, args.displacement_unit, args.force_unit,
                     args.time_unit, args.sign, args.zero_travel, args.zero_force, args.cycle)
    opts.check()
    settings = condition_settings(args.conditions, args.set)
    files = export_files(args.inputs)

    read = []                            # (specimen, layout, table) of every file, all read before any is written
    for path in files:
        table = read_table(path)
        layout = V.layout(table)
        for sp in S.specimens_of(table, opts):
            read.append((sp, layout, table))
    with _staging(args.out, args.replace) as stage:
        record = {"conditions": typed_settings(settings), "repeats": []}
        for r, (sp, layout, table) in enumerate(read, start=1):
            name = f"repeat{r}.csv"
            write_csv(stage / name, sp.frame())
            record["repeats"].append({
                "file": name, "source": str(sp.source), "lines": [sp.first_line, sp.last_line], "specimen": sp.label,
                "layout": layout, "encoding": table.encoding, "delimiter": table.delimiter, "decimal": table.decimal,
                "columns": sp.columns, "notes": sp.notes, "rows": len(sp.force_N)})
            print(f"{name} <- {_describe(sp, layout)}", flush=True)
        write_text(stage / "conditions.toml", conditions_toml(settings))
        write_json(stage / "import.json", record)
        # the folder must read as the workflow reads it, or it is not made
        try:
            cond = read_condition(stage, known_quantities())
        except ConfigError as exc:
            message = str(exc).replace(str(stage), str(args.out))
            for r, (sp, _, _) in enumerate(read, start=1):
                if f"repeat{r}.csv" in message:
                    message += f" (read from {sp.source}, lines {sp.first_line}-{sp.last_line})"
            raise ConfigError(message) from None
    print(f"{args.out}: {len(cond.curves)} repeat(s), conditions "
          + (", ".join(f"{k}={v}" for k, v in settings.items()) or "none (the base configuration)"), flush=True)
    return 0
