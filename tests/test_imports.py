"""The floors of the code base: each package imports only the floors below it, and ccpj/, the
ground, holds no circle.  Every import counts, the ones inside functions too (a local import is how
a circle hides).

    ccpj  <-  yade_scripts, theory, bead_meshes, fe_reference  (the engine and the references)
    ccpj  <-  postprocess  <-  sweep  <-  discrepancy, design    (the data flows up; nothing climbs back)
"""
from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("ccpj", "yade_scripts", "theory", "bead_meshes", "fe_reference", "postprocess", "sweep", "discrepancy", "design")
ALLOWED = {
    "ccpj": set(),
    "yade_scripts": {"ccpj"},
    "theory": {"ccpj"},
    "bead_meshes": {"ccpj"},
    "fe_reference": {"ccpj"},
    "postprocess": {"ccpj"},
    "sweep": {"ccpj", "postprocess"},
    "discrepancy": {"ccpj", "postprocess", "sweep"},
    "design": {"ccpj", "postprocess", "sweep"},
}


def imports(path: Path) -> set[str]:
    """The toolkit's modules a file imports, as dotted names (``from a.b import c`` gives a.b and a.b.c)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
    return {n for n in names if n.split(".")[0] in PACKAGES}


def module_of(path: Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts)


def test_each_package_imports_only_the_floors_below_it():
    climbing = []
    for pkg, allowed in ALLOWED.items():
        for path in sorted((ROOT / pkg).rglob("*.py")):
            for name in imports(path):
                other = name.split(".")[0]
                if other != pkg and other not in allowed:
                    climbing.append(f"{module_of(path)} imports {name}")
    assert not climbing, "imports that climb a floor:\n" + "\n".join(climbing)


def test_the_ground_holds_no_circle():
    modules = {module_of(p): p for p in (ROOT / "ccpj").glob("*.py")}
    graph = defaultdict(set)
    for mod, path in modules.items():
        for name in imports(path):
            # "ccpj.config.ConfigError" is the module ccpj.config; "ccpj.config" itself too
            target = name if name in modules else name.rsplit(".", 1)[0]
            if target in modules and target != mod:
                graph[mod].add(target)
    state: dict[str, int] = {}          # 1 on the path being walked, 2 done

    def walk(mod, path):
        state[mod] = 1
        for nxt in sorted(graph[mod]):
            if state.get(nxt) == 1:
                raise AssertionError("import circle in ccpj/: " + " -> ".join(path + [mod, nxt]))
            if nxt not in state:
                walk(nxt, path + [mod])
        state[mod] = 2

    for mod in sorted(modules):
        if mod not in state:
            walk(mod, [])


def test_the_circle_finder_finds_a_circle(tmp_path, monkeypatch):
    """The check above can fail: two modules that import each other are caught."""
    (tmp_path / "ccpj").mkdir()
    (tmp_path / "ccpj" / "a.py").write_text("from ccpj.b import x\n")
    (tmp_path / "ccpj" / "b.py").write_text("def f():\n    from ccpj.a import y\n")
    monkeypatch.setattr(__import__(__name__), "ROOT", tmp_path)
    try:
        test_the_ground_holds_no_circle()
    except AssertionError as exc:
        assert "ccpj.a -> ccpj.b -> ccpj.a" in str(exc)
    else:
        raise AssertionError("a circle went unseen")


def test_every_study_and_benchmark_is_named_where_a_user_finds_it():
    """A script in studies/ or benchmarks/ is run by run_all.sh, read by a test, or named by a page of docs/ or
    the README (the page it writes, or the one that says what it measured): a probe nobody names is a file
    nobody finds."""
    where = [ROOT / "README.md", ROOT / "run_all.sh"] + sorted((ROOT / "docs").glob("*.md")) + sorted(
        (ROOT / "tests").glob("*.py"))
    text = "\n".join(p.read_text() for p in where)
    unnamed = [f"{p.parent.name}/{p.name}" for folder in ("studies", "benchmarks")
               for p in sorted((ROOT / folder).glob("*.py")) if f"{folder}/{p.name}" not in text]
    assert not unnamed, "scripts no doc, test or run_all.sh names: " + ", ".join(unnamed)


def test_studies_write_pages_and_benchmarks_measure():
    """studies/ holds the scripts that write a page: each one's opening lines (its docstring, or a helper's
    header) name the page, docs/<page>.md or a reports/ section or postprocess/report.py's; benchmarks/ holds
    the ones that print a figure beside its baseline."""
    import re
    page = re.compile(r"docs/[\w_]+\.md|reports/|postprocess/report\.py")
    nameless = []
    for p in sorted((ROOT / "studies").glob("*.py")):
        text = p.read_text()
        head = text.split('"""')[1] if text.lstrip().startswith('"""') else text[:400]
        if not page.search(head):
            nameless.append(p.name)
    assert not nameless, "studies whose opening lines name no page they write: " + ", ".join(nameless)
