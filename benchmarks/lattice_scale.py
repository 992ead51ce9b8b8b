"""Issue 33: what a lattice deployment costs, one cell against the 2 x 2 x 2 lattice, and where larger ones go.

    /usr/bin/python3.11 benchmarks/lattice_scale.py [--resolution fast] [--runs runs/lattice_scale]
        [--cells 1 2] [--stages deploy] [--docs docs/lattice.md] [--section reports/lattice_section.html]
        [--force] [--mpi]

Runs `yade_scripts/run_test.py --test lattice --set lattice.stages=deploy` for lattice.cells = 1 and 2, one after
the other on every core (nothing else running: the wall times are the figures), and prints for each: bodies,
contacts, the time step, steps, simulated time, wall time (building, and all), steps per second, microseconds
per body and step, and peak memory; then how each grows from one cell to eight, against issue 33's target of
30 min for the 2 x 2 x 2 deployment.  --mpi: also try YADE's MPI parallelism (yade.mpy) on two ranks with a
scene of clumps, the lattice's kind of body, and say what it did.  --docs: write the page, with each run's
figure (postprocess/lattice_figure.py) and its deployment's numbers; --section: an HTML section for
postprocess/report.py.  --stages: what each run does (run_all.sh --quick: the one cell through deploy, load,
collapse and redeploy).
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ccpj.io import write_text  # noqa: E402

PY = "/usr/bin/python3.11"
TARGET_MIN = 30.0                       # issue 33: a 2 x 2 x 2 deployment at fast resolution, at most
MPI_PROBE = ROOT / "benchmarks" / "mpy_clumps_probe.py"


def run(cells: int, resolution: str, runs: Path, force: bool, stages: str) -> dict:
    out = runs / f"cells{cells}"
    rec_path = out / "run.json"
    if rec_path.is_file() and not force:
        rec = json.loads(rec_path.read_text())
        if rec.get("status") == "ok" and rec["config"]["lattice"]["stages"] == stages \
                and rec["config"]["numerics"]["resolution"] == resolution:
            return rec
    args = [PY, "yade_scripts/run_test.py", "--test", "lattice", "--out", str(out),
            "--set", f"lattice.cells={cells}", "--set", f"numerics.resolution={resolution}",
            "--set", f"lattice.stages={stages}"]
    t = time.time()
    res = subprocess.run(args, cwd=ROOT, capture_output=True, text=True)
    print(f"  cells={cells}: exit {res.returncode} in {time.time() - t:.0f} s", flush=True)
    if res.returncode != 0:
        raise SystemExit(f"lattice cells={cells} failed: {res.stderr.strip().splitlines()[-1]}")
    subprocess.run([PY, "postprocess/lattice_figure.py", str(out)], cwd=ROOT, check=True, capture_output=True)
    return json.loads(rec_path.read_text())


def row(rec: dict) -> dict:
    steps, wall = rec["steps"], rec["wall_time_s"]
    run_s = wall - rec["build_wall_s"]
    dep = rec["checks"]["deployment"]
    c = rec["checks"]
    deploy_s = rec["build_wall_s"] + c["loose_start"]["wall_s"] + c["deployment"]["wall_s"]
    return {"cells": rec["lattice"]["cells"], "bodies": rec["bodies"], "beads": rec["beads"], "joints": rec["joints"],
            "contacts": rec["interactions"], "dt_us": rec["dt_s"] * 1e6, "steps": steps,
            "simulated_s": rec["simulated_s"], "build_s": rec["build_wall_s"], "deployment_wall_s": deploy_s,
            "wall_s": wall,
            "steps_per_s": steps / run_s, "us_per_body_step": run_s / steps / rec["bodies"] * 1e6,
            "memory_MB": rec["peak_memory_MB"], "threads": rec.get("omp_threads"),
            "vertex_error_mm": dep["largest_vertex_error_mm"], "seated": f"{dep['interfaces_seated']}/{dep['interfaces']}",
            "tension_N": f"{min(dep['string_tension_N']):.2f}-{max(dep['string_tension_N']):.2f}",
            "books_pct": 100 * dep["books"]["residual_fraction"]}


def mpi_probe() -> str:
    """Two ranks of yade.mpy on loose spheres (the control) and on clumps (benchmarks/mpy_clumps_probe.py):
    what happened, in a line."""
    if shutil.which("mpiexec") is None:
        return "no mpiexec on this machine (Debian's openmpi-bin)"
    found = []
    for kind in ("spheres", "clumps"):
        cmd = ["mpiexec", "--allow-run-as-root", "--oversubscribe", "-n", "2", "yade", "-n", "-x", str(MPI_PROBE), kind]
        try:
            res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
            out = res.stdout + res.stderr
            tail = "" if res.returncode == 0 else f" (exit {res.returncode})"
        except subprocess.TimeoutExpired as exc:
            out = "".join(x.decode(errors="replace") if isinstance(x, bytes) else (x or "")
                          for x in (exc.stdout, exc.stderr))
            tail = " (then hung: killed after 120 s)"
        lines = sorted({ln[len("MPY_PROBE "):] for ln in out.splitlines() if ln.startswith("MPY_PROBE")})
        found.append(f"{kind}: " + ("; ".join(lines) or "no result line") + tail)
    return " | ".join(found)


def model_text() -> list[str]:
    """The model's reading, joints, cords and loose start, from the modules that hold them (one source): their
    docstrings' paragraphs, the indented ones (formulas, tables) as code blocks."""
    from ccpj import joint_geometry, lattice, tendon

    def paras(mod, first, last):
        out = []
        for p in mod.__doc__.split("\n\n")[first:last]:
            out.append("```\n" + p.strip("\n") + "\n```" if p.startswith("    ") else " ".join(p.split()))
        return out
    return paras(lattice, 1, 9) + paras(joint_geometry, 1, 5) + paras(tendon, 1, 4)


def section(path: Path, recs: list, rows: list, args) -> None:
    """The report's lattice section: the runs' table, each one's stages in a line, its figure."""
    import html
    path.parent.mkdir(parents=True, exist_ok=True)
    parts = [f"<h2>The cubic lattice (issue 33)</h2><p>benchmarks/lattice_scale.py --resolution {args.resolution} "
             f"--stages {html.escape(args.stages)}: the deployment from the loosest start the contact model holds, "
             f"then the weight on the top face, the collapse and the redeployment where run (docs/lattice.md).</p>"]
    parts.append("<table class='t'><tr>" + "".join(f"<th>{html.escape(k)}</th>" for k in rows[0]) + "</tr>" + "".join(
        "<tr>" + "".join(f"<td>{v:.4g}</td>" if isinstance(v, float) else f"<td>{html.escape(str(v))}</td>"
                         for v in r.values()) + "</tr>" for r in rows) + "</table>")
    for r in recs:
        c = r["checks"]
        cells = r["lattice"]["cells"]
        lines = [f"deployed: joints within {c['deployment']['largest_vertex_error_mm']:.3f} mm of the cube, "
                 f"{c['deployment']['interfaces_seated']}/{c['deployment']['interfaces']} interfaces seated"]
        if "load" in c:
            lt = c["load"]
            end = (f"beam {lt['gave']['edge']} gave at {lt['gave']['load_N']:.0f} N" if lt["gave"] else
                   f"a contact of beam {lt['contact_limit']['edge']} reached the model's limit at "
                   f"{lt['contact_limit']['load_N']:.0f} N" if lt["contact_limit"] else
                   f"held {lt['load_max_N']:g} N")
            lines.append(f"weight on the top face: {lt['stiffness_N_per_m'] / 1e3:.0f} N/mm; {end}")
        if "collapse" in c:
            lines.append(f"collapsed: {c['collapse']['interfaces_seated']}/{c['collapse']['interfaces']} seated, joints "
                         f"within {c['collapse']['largest_vertex_error_mm']:.2f} mm")
        if "redeployment" in c:
            lines.append(f"redeployed: {c['redeployment']['interfaces_seated']}/{c['redeployment']['interfaces']} "
                         f"seated, joints within {c['redeployment']['largest_vertex_error_mm']:.3f} mm")
        png = args.runs / f"cells{cells}" / "lattice.png"
        dst = path.parent / f"lattice_cells{cells}.png"
        shutil.copyfile(png, dst)
        parts.append(f"<h3>{cells} x {cells} x {cells}</h3><p>" + "; ".join(html.escape(x) for x in lines)
                     + f"</p><img src='{dst.name}' alt='lattice {cells}'>")
    write_text(path, "".join(parts) + "\n")
    print(f"wrote {path}")


def _md(rows: list[dict]) -> str:
    cols = list(rows[0])
    out = ["| " + " | ".join(cols) + " |", "| " + " | ".join("---" for _ in cols) + " |"]
    for r in rows:
        out.append("| " + " | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in r.values()) + " |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="fast", choices=["fast", "default", "fine"])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "lattice_scale")
    ap.add_argument("--docs", type=Path)
    ap.add_argument("--force", action="store_true")
    ap.add_argument("--mpi", action="store_true")
    ap.add_argument("--cells", type=int, nargs="+", default=[1, 2], choices=[1, 2])
    ap.add_argument("--stages", default="deploy")
    ap.add_argument("--section", type=Path)
    args = ap.parse_args(argv)
    recs = [run(c, args.resolution, args.runs, args.force, args.stages) for c in args.cells]
    rows = [row(r) for r in recs]
    print(_md(rows))
    growth, verdict = {}, ""
    if len(rows) == 2:
        one, eight = rows
        growth = {k: eight[k] / one[k] for k in ("bodies", "contacts", "steps", "deployment_wall_s", "wall_s",
                                                 "memory_MB", "us_per_body_step")}
        minutes = eight["deployment_wall_s"] / 60
        verdict = (f"2 x 2 x 2 deployment (building, the loose start's rest and the pull) at {args.resolution} "
                   f"resolution: {minutes:.1f} min against the target of {TARGET_MIN:g} min: "
                   f"{'met' if minutes <= TARGET_MIN else 'NOT met'}; with {args.stages}: {eight['wall_s'] / 60:.1f} min")
        print("from one cell to eight: " + ", ".join(f"{k} x{v:.2f}" for k, v in growth.items()))
        print(verdict)
    mpi = mpi_probe() if args.mpi else "not tried (--mpi)"
    print(f"yade.mpy: {mpi}")
    if args.section:
        section(args.section, recs, rows, args)
    if args.docs:
        figs = args.docs.parent / "figures"
        figs.mkdir(parents=True, exist_ok=True)
        shown = []
        for r in recs:
            src = args.runs / f"cells{r['lattice']['cells']}" / "lattice.png"
            dst = figs / f"lattice_cells{r['lattice']['cells']}.png"
            shutil.copyfile(src, dst)
            shown.append(f"![{dst.stem}](figures/{dst.name})")
        s6 = recs[-1]["checks"]["text_s6"]
        write_text(args.docs, "\n\n".join([
            "# The 2 x 2 x 2 lattice (issue 33)",
            f"Written by `benchmarks/lattice_scale.py --resolution {args.resolution}{' --mpi' if args.mpi else ''}`; "
            "every number below is that run's. The model, its reading of Fig. S16 and what it leaves out: "
            "`ccpj/lattice.py`, `ccpj/joint_geometry.py`, `ccpj/tendon.py`, `yade_scripts/lattice.py`.",
            "## The model", *model_text(),
            "## Cost of a deployment", _md(rows),
            ("From one cell to eight: " + ", ".join(f"{k} x{v:.2f}" for k, v in growth.items()) + ".") if growth else "",
            verdict + "." if verdict else "", f"YADE's MPI parallelism (`yade.mpy`, two ranks, a scene of clumps): {mpi}.",
            f"## Text S6 on the deployed {recs[-1]['lattice']['cells']}-cell-a-side lattice",
            _md([{"": "Text S6 (seed's lattice)", **{k: v for k, v in s6["seed"].items()}},
                 {"": "Text S6's formulas on this model", **s6["formulas_on_model"]}]),
            "The model's own books of the pull (J): " + ", ".join(f"{k} {v:.4g}" for k, v in s6["model_books"].items())
            + ". " + s6["note"] + ".",
            "## Pictures", "\n\n".join(shown)]) + "\n")
        print(f"wrote {args.docs}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
