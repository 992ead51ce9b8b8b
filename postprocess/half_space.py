"""Is a failed run's probe overlap elastic or numerical?  Compares each probe's DEM
overlap with the approach two elastic half-spaces of the bead resin would have
under the same contact forces (ccpj.half_space).

    python3 postprocess/half_space.py DIR [--contacts FILE] [--config FILE]

Reads DIR/contacts_at_failure.csv (written by run_test.py when a run stops) and
the configuration from DIR/run.json (else --config, else the defaults); writes
DIR/half_space_check.csv, one row per loaded probe, deepest first, and prints
the deepest ones.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.cli import run_main  # noqa: E402
from ccpj.half_space import check_contacts, summary_line  # noqa: E402
from ccpj.io import read_run_record, write_csv  # noqa: E402

ELASTIC_RATIO = 1.5   # an overlap within 1.5 x the half-space approach is called elastic


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="run folder")
    ap.add_argument("--contacts", type=Path, help="contacts CSV (default DIR/contacts_at_failure.csv)")
    ap.add_argument("--config", type=Path, help="configuration when DIR has no run.json")
    ap.add_argument("--show", type=int, default=8, help="rows to print")
    args = ap.parse_args(argv)
    path = args.contacts or args.run / "contacts_at_failure.csv"
    if not path.is_file():
        raise C.ConfigError(f"--contacts {path}: no such file (run_test.py writes it when a run stops)")
    record = read_run_record(args.run)
    table = check_contacts(pd.read_csv(path), C.from_record(record, args.config))
    if table.empty:
        raise C.ConfigError(f"--contacts {path}: no probe contact with a positive overlap")
    write_csv(args.run / "half_space_check.csv", table)
    if record.get("failure"):
        print(f"failure: {record['failure']}")
    print(table.head(args.show).to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    verdict = "elastic" if table.iloc[0]["overlap_to_elastic"] <= ELASTIC_RATIO else "numerical"
    print(f"{summary_line(table)}, {verdict} "
          f"({'within' if verdict == 'elastic' else 'beyond'} {ELASTIC_RATIO} x the resin's elastic approach)")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
