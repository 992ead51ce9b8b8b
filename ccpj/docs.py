"""Regenerate the configuration table of docs/configuration.md from the schema:

    /usr/bin/python3.11 -m ccpj.docs
"""
from pathlib import Path

from ccpj.config import readme_table
from ccpj.io import write_text

BEGIN, END = "<!-- config-table:begin -->", "<!-- config-table:end -->"


def main() -> None:
    readme = Path(__file__).resolve().parents[1] / "docs" / "configuration.md"
    text = readme.read_text()
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    write_text(readme, f"{head}{BEGIN}\n{readme_table()}\n{END}{tail}")


if __name__ == "__main__":
    main()
