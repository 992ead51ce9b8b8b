"""Finished runs by configuration, so that a job runs no case twice (issue 45, item 4).

A run folder is complete for a configuration when its run.json says ok for that configuration's hash at this
model version and its curve.csv is there (``is_done``, the rule every study has skipped by).  Within one
folder that rule is enough; across folders the same case can stand under two names (the main job's Table S2
friction 0.15 row is the 40 deg bending case of its step 2, 444 s on this machine; the string laws' linear rows
are the bending cases again).  With CCPJ_RUN_INDEX set to a folder (run_all.sh sets RUNS/.by_config), every
finished run is entered there under its configuration hash, and a case about to run whose configuration is
entered with a complete run is copied from it instead: the copy says where it came from (reused_from.txt) and
the caller's log says so.  Without the variable nothing is entered or reused (the tests' runs stay their own).
"""
from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

from ccpj import config as C
from ccpj.io import write_text

ENV = "CCPJ_RUN_INDEX"
REUSED_NOTE = "reused_from.txt"


def is_done(out: Path, cfg: dict) -> bool:
    """DIR holds a finished run of this configuration at this model version."""
    rj = Path(out) / "run.json"
    if not rj.is_file() or not (Path(out) / "curve.csv").is_file():
        return False
    try:
        rec = json.loads(rj.read_text())
    except json.JSONDecodeError:
        return False
    # a run of an older model is not this configuration's result any more
    return (rec.get("status") == "ok" and rec.get("config_hash") == C.config_hash(cfg)
            and rec.get("model_version", 1) == C.MODEL_VERSION)


def index_dir() -> Path | None:
    where = os.environ.get(ENV, "").strip()
    return Path(where) if where else None


def enter(out: Path, cfg: dict) -> None:
    """Enter a finished run under its configuration's hash (nothing without CCPJ_RUN_INDEX, or if not done)."""
    idx = index_dir()
    if idx is None or not is_done(out, cfg):
        return
    idx.mkdir(parents=True, exist_ok=True)
    write_text(idx / f"{C.config_hash(cfg)}.json",
               json.dumps({"path": str(Path(out).resolve()), "model_version": C.MODEL_VERSION}) + "\n")


def reuse(out: Path, cfg: dict) -> Path | None:
    """If a complete run of this configuration is entered elsewhere, copy it into ``out`` (each file through a
    temporary name, so that nothing is half-written) and return where it came from; else None."""
    idx = index_dir()
    if idx is None:
        return None
    entry = idx / f"{C.config_hash(cfg)}.json"
    if not entry.is_file():
        return None
    try:
        src = Path(json.loads(entry.read_text())["path"])
    except (json.JSONDecodeError, KeyError):
        return None
    out = Path(out)
    if src.resolve() == out.resolve() or not is_done(src, cfg):
        return None
    out.mkdir(parents=True, exist_ok=True)
    # run.json last: until it is there, the folder is not done, so a copy cut short is run again
    files = sorted((p for p in src.iterdir() if p.is_file() and not p.name.startswith(".")),
                   key=lambda p: p.name == "run.json")
    for p in files:
        tmp = out / f".{p.name}.tmp"
        shutil.copy2(p, tmp)
        os.replace(tmp, out / p.name)
    for d in (p for p in src.iterdir() if p.is_dir() and not p.name.startswith(".")):
        if not (out / d.name).exists():
            shutil.copytree(d, out / d.name)
    write_text(out / REUSED_NOTE, f"{src}\n")
    return src


def complete(out: Path, cfg: dict) -> tuple[bool, Path | None]:
    """Whether ``out`` need not run: (True, None) when it holds a finished run of ``cfg`` (entered, so that others
    find it), (True, source) when one entered elsewhere was copied into it (reuse), (False, None) otherwise."""
    if is_done(out, cfg):
        enter(out, cfg)
        return True, None
    src = reuse(out, cfg)
    return (True, src) if src is not None else (False, None)
