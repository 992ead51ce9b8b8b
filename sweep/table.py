"""A sweep table: one case per row, one configuration key per column.

Two spellings of the same thing are read:

* CSV (``*.csv``): a ``case`` column (the case's name) and one column per
  configuration key, written ``bead.cone_angle_deg`` or, as yade-batch writes
  it, ``bead__cone_angle_deg``. An empty cell means "the default".
* yade-batch's whitespace table (any other suffix): the first non-empty line
  names the columns, ``#`` starts a comment, a value ``=`` repeats the value
  above it, quotes around a value are dropped, and the ``description`` column
  is the case's name (the rules of yade.utils.TableParamReader; without a
  ``description`` column the name is built from the values as it does). An
  ``out`` column (where yade-batch writes) is ignored: a sweep writes
  ``OUT/<case>/``.

Two further columns are not configuration keys: ``quick`` (true/false: the row
belongs to the reduced set that ``--quick`` runs) and yade-batch's
``OMP_NUM_THREADS`` (ignored: every case runs on one thread).  Anything else
must be a key of the schema, and every row must give a valid configuration:
the table is refused in one line that names the file, the row and the key.
"""
from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path

from ccpj import config as C

NAME_COLUMNS = ("case", "description")
IGNORED_COLUMNS = ("out", "OMP_NUM_THREADS")
QUICK_COLUMN = "quick"
_CASE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+=,-]*$")


@dataclass
class Case:
    """One row: its name, the configuration keys it sets (values as written), its place in the table."""
    name: str
    settings: dict[str, str]
    row: int
    quick: bool = False
    source: str = ""
    extra: dict[str, str] = field(default_factory=dict)

    def overrides(self) -> list[str]:
        return [f"{k}={v}" for k, v in self.settings.items()]


def _key(column: str) -> str:
    return column.replace("__", ".")


def _unquote(v: str) -> str:
    v = v.strip()
    if len(v) >= 2 and v[0] == v[-1] and v[0] in "'\"":
        v = v[1:-1]
    return v


def _read_csv(path: Path) -> tuple[list[str], list[tuple[int, dict]]]:
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        if reader.fieldnames is None:
            raise C.ConfigError(f"{path}: empty table; expected a header with 'case' and configuration keys")
        heads = [h.strip() for h in reader.fieldnames]
        rows = []
        for n, raw in enumerate(reader, start=2):
            if None in raw:
                raise C.ConfigError(f"{path}, line {n}: more cells than the {len(heads)} columns of the header")
            row = {h.strip(): _unquote(v or "") for h, v in raw.items()}
            if all(v == "" for v in row.values()):
                continue
            rows.append((n, row))
    if "case" not in heads:
        raise C.ConfigError(f"{path}: missing column 'case' (the case's name); columns are {heads}")
    return heads, rows


def _read_batch(path: Path) -> tuple[list[str], list[tuple[int, dict]]]:
    lines = [re.sub(r"\s*#.*", "", line.rstrip("\n")) for line in path.read_text().splitlines()]
    usable = [(n, line) for n, line in enumerate(lines, start=1) if line.strip()]
    if not usable:
        raise C.ConfigError(f"{path}: empty table; expected a header line of configuration keys")
    (_, head_line), body = usable[0], usable[1:]
    raw_heads = head_line.split()
    bang = [h[:-1] for h in raw_heads if h.endswith("!")]
    heads = [h[:-1] if h.endswith("!") else h for h in raw_heads]
    rows, previous = [], None
    for n, line in body:
        cells = line.split()
        if len(cells) != len(heads):
            raise C.ConfigError(f"{path}, line {n}: {len(cells)} values for the {len(heads)} columns of the header")
        row = {}
        for h, v in zip(heads, cells):
            if v == "=":
                if previous is None:
                    raise C.ConfigError(f"{path}, line {n}: '=' in column {h!r} has no value above it to repeat")
                v = previous[h]
            row[h] = v
        previous = dict(row)
        rows.append((n, {h: _unquote(v) for h, v in row.items()}))
    if "description" not in heads:
        # yade.utils.TableParamReader's name: the (bang, else all) columns as key=value, joined by commas
        named = [h for h in heads if h in bang] or heads
        seen = set()
        for n, row in rows:
            name = ",".join(f"{h}={row[h]}" for h in named)
            if name in seen:
                name += f"__line={n}__"
            seen.add(name)
            row["description"] = name
        heads = heads + ["description"]
    return heads, rows


def _truth(path: Path, n: int, v: str) -> bool:
    if v.strip().lower() in ("", "false", "0", "no"):
        return False
    if v.strip().lower() in ("true", "1", "yes"):
        return True
    raise C.ConfigError(f"{path}, line {n}: {QUICK_COLUMN} = {v!r}; allowed: true or false")


def read_table(path: str | Path, base_config: str | Path | None = None, extra_overrides: list[str] = ()) -> list[Case]:
    """Every case of the table at ``path``, each checked against the schema (over ``base_config``
    and ``extra_overrides``, as the case will run)."""
    path = Path(path)
    if not path.is_file():
        raise C.ConfigError(f"TABLE {path}: no such file")
    heads, rows = (_read_csv if path.suffix.lower() == ".csv" else _read_batch)(path)
    name_col = "case" if "case" in heads else "description"
    keys = {}
    for h in heads:
        if h in NAME_COLUMNS or h in IGNORED_COLUMNS or h == QUICK_COLUMN:
            continue
        k = _key(h)
        if k in C.RETIRED:
            raise C.ConfigError(f"{path}: column {h!r} is no longer a configuration key: {C.RETIRED[k]}")
        if k not in C.PARAMS:
            raise C.ConfigError(f"{path}: column {h!r} is not a configuration key (nor case, description, "
                                f"quick, out); see docs/configuration.md")
        if k in keys.values():
            raise C.ConfigError(f"{path}: the key {k} has two columns")
        keys[h] = k
    if not rows:
        raise C.ConfigError(f"{path}: no cases (the table has a header and no rows)")
    cases, names = [], set()
    for n, row in rows:
        name = row[name_col].strip()
        if not _CASE_NAME.match(name):
            raise C.ConfigError(f"{path}, line {n}: case name {name!r}: allowed are letters, digits and _ . + - = , "
                                f"(it names the case's folder)")
        if name in names:
            raise C.ConfigError(f"{path}, line {n}: case name {name!r} appears twice")
        names.add(name)
        settings = {k: row[h] for h, k in keys.items() if row[h] != ""}
        # the configuration this case will run, checked now: a bad row stops the sweep before anything runs
        try:
            C.load(base_config, [f"{k}={v}" for k, v in settings.items()] + list(extra_overrides),
                   overrides_origin=f"{path.name}, line {n}")
        except C.ConfigError as exc:
            raise (exc if path.name in str(exc) else C.ConfigError(f"{path}, line {n} (case {name}): {exc}")) from None
        cases.append(Case(name, settings, n, _truth(path, n, row.get(QUICK_COLUMN, "")), str(path)))
    return cases


def table_keys(cases: list[Case]) -> list[str]:
    """The configuration keys the table sets, in the order they first appear."""
    seen: dict[str, None] = {}
    for c in cases:
        for k in c.settings:
            seen.setdefault(k, None)
    return list(seen)
