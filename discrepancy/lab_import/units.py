"""A column's unit as an export writes it -> the factor to the toolkit's units: mm, N, s.

The units library is pint (Debian's python3-pint): what it does not know, or knows as another kind of
quantity (a "%" on an extension, a "kg" on a load), is refused with the column and the units allowed.
"""
from __future__ import annotations

import functools
import re

from ccpj.errors import ConfigError

TARGET = {"displacement": "mm", "force": "N", "time": "s"}
DIMENSION = {"displacement": "[length]", "force": "[force]", "time": "[time]"}
ALLOWED = {"displacement": "a length (mm, m, in, um)", "force": "a force (N, kN, lbf, kgf)",
           "time": "a time (s, ms, min)"}
# how machines write units that pint spells otherwise; "lb" on a load means pound-force (Bluehill writes lbf,
# hand-made sheets often lb), and "kp" is the kilopond of older German frames
ALIASES = {"%": "dimensionless", "sec": "s", "secs": "s", "um": "micrometer", "µm": "micrometer", "μm": "micrometer", "kp": "kgf",
           "in.": "inch", "lbs": "lbf"}
FORCE_ALIASES = {"lb": "lbf"}
# units that may end a column's name ("Force_N", "Time sec", "Extension mm"): only these, so that a name's last
# word is never read as a unit by accident ("Standard force")
NAME_SUFFIX_UNITS = {"mm": "mm", "m": "m", "cm": "cm", "um": "um", "µm": "um", "in": "in", "inch": "in",
                     "n": "N", "kn": "kN", "lbf": "lbf", "kgf": "kgf", "dan": "daN", "s": "s", "sec": "s",
                     "ms": "ms", "min": "min"}
_WRAPPED = re.compile(r"^\s*[\(\[]\s*(.*?)\s*[\)\]]\s*$")
_NAME_WITH_UNIT = re.compile(r"^(.*?)\s*[\(\[]\s*([^\)\]]*?)\s*[\)\]]\s*$")


@functools.lru_cache(maxsize=None)
def registry():
    import pint
    return pint.UnitRegistry()


def bare(text: str) -> str:
    """A unit field without its brackets or parentheses: "(mm)" -> "mm"."""
    m = _WRAPPED.match(text or "")
    return (m.group(1) if m else (text or "")).strip().strip("'\"").strip()


def is_wrapped(text: str) -> bool:
    return bool(_WRAPPED.match(text or "")) and bool(bare(text))


def _quantity(text: str, quantity: str | None):
    u = bare(text)
    u = (FORCE_ALIASES.get(u.lower(), u) if quantity == "force" else u)
    u = ALIASES.get(u.lower(), ALIASES.get(u, u))
    ureg = registry()
    return ureg.Quantity(1, u.replace("^", "**"))


def looks_like_unit(text: str) -> bool:
    """Whether a field of a header row reads as a unit of some dimension ("mm", "(N)", "sec"), not a word."""
    u = bare(text)
    if not u or re.fullmatch(r"[+-]?[\d.,eE+-]+", u):
        return False
    try:
        return not _quantity(u, None).dimensionless
    except Exception:
        return False


def factor(unit_text: str, quantity: str, where: str) -> float:
    """The factor that takes a value in ``unit_text`` to the toolkit's unit for ``quantity``
    (displacement -> mm, force -> N, time -> s); ConfigError naming ``where`` otherwise."""
    try:
        q = _quantity(unit_text, quantity)
    except Exception:
        raise ConfigError(f"{where}: unit {unit_text!r} is not one the units library (pint) knows; "
                          f"the {quantity} needs {ALLOWED[quantity]}") from None
    if not q.check(DIMENSION[quantity]):
        raise ConfigError(f"{where}: unit {unit_text!r} is not {ALLOWED[quantity].split(' (')[0]}; "
                          f"the {quantity} needs {ALLOWED[quantity]}")
    return float(q.to(TARGET[quantity]).magnitude)


def split_name_unit(name: str) -> tuple[str, str | None]:
    """A column name and the unit it carries: "Load (kN)" -> ("Load", "kN"), "Force_N" -> ("Force", "N"),
    "Time sec" -> ("Time", "s"); ("Standard force", None) when it carries none."""
    m = _NAME_WITH_UNIT.match(name or "")
    if m and m.group(2):
        return m.group(1).strip(), m.group(2)
    for sep in ("_", " "):
        if sep in name:
            head, tail = name.rsplit(sep, 1)
            unit = NAME_SUFFIX_UNITS.get(tail.strip().lower())
            if unit and head.strip():
                return head.strip(), unit
    return name.strip(), None
