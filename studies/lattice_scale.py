"""Issue 33: what a lattice deployment costs, one cell against the 2 x 2 x 2 lattice, and where larger ones go.

    /usr/bin/python3.11 studies/lattice_scale.py [--resolution fast] [--runs runs/lattice_scale]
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
MPI_PROBE = ROOT / "studies" / "mpy_clumps_probe.py"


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
    """Two ranks of yade.mpy on loose spheres (the control) and on clumps (studies/mpy_clumps_probe.py):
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


def energy_reading(s6: dict) -> str:
    """The model's strain energy against Text S6's, in words and numbers."""
    b, f = s6["model_books"], s6["formulas_on_model"]
    return (f"On the same tensions and heights, the beads' contacts store {b['strain_energy_beads_J']:.3g} J where "
            f"Text S6's F^2 L / (2 E A) gives {f['strain_energy_J']:.3g} J ({b['strain_energy_beads_J'] / f['strain_energy_J']:.2g}"
            f" times: joints are softer than a solid resin rod); the cords store {b['strain_energy_string_J']:.3g} J, "
            f"{b['strain_energy_string_J'] / b['strain_energy_beads_J']:.0f} times the beads, which Text S6 does not "
            f"count: of the motors' {b['motor_work_J']:.3g} J, friction took {b['friction_J'] * 1e3:.3g} mJ. Text S6's "
            f"potential energy on this model ({f['potential_energy_J']:.3g} J against the seed's "
            f"{s6['seed']['potential_energy_J']:g} J) weighs solid beads of {s6['bead_area_mm2']:.0f} mm^2; the seed's "
            f"lattice has hollow ones (Fig. S14).")


def mpi_reading(mpi: str, rows: list[dict]) -> str:
    """What the probe's finding means for lattices larger than one machine runs in good time."""
    if "clumps: mpirun with clumps ran" in mpi:
        return ("yade.mpy runs clumps here: a larger lattice could be split into subdomains by vertex layers "
                "(not written).")
    if "not tried" in mpi:
        return ""
    cost = rows[-1]["us_per_body_step"]
    return (f"So yade.mpy, which works here on loose spheres, is no path for this model: its bodies are clumps. "
            f"A larger lattice runs on one machine's OpenMP threads at the cost measured above ({cost:.2f} us "
            f"per body and step on 2 threads, growing x{rows[-1]['us_per_body_step'] / rows[0]['us_per_body_step']:.2f}"
            f" from one cell to eight), and many lattices (a sweep of tensions or cone angles) spread over "
            f"machines as cases, with sweep/ on a Dask cluster by address.") if len(rows) > 1 else ""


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


def stage_lines(rec: dict) -> list[str]:
    """What one run found, a line per stage."""
    c = rec["checks"]

    def state(name, d, precision=3):
        return (f"{name}: joints within {d['largest_vertex_error_mm']:.{precision}f} mm of the cube's shape "
                f"({d['largest_placement_error_mm']:.{precision}f} mm of its place), {d['interfaces_seated']}/"
                f"{d['interfaces']} interfaces seated (largest gap {d['largest_gap_mm']:.3f} mm, angle "
                f"{d['largest_angle_deg']:.2f} deg), {len(d['joints_unseated'])} joints unseated, strings at "
                f"{min(d['string_tension_N']):.2f}-{max(d['string_tension_N']):.2f} N")
    lines = [state("loose start, at rest", c["loose_start"], 2), state("deployed", c["deployment"])]
    if "load" in c:
        lt = c["load"]
        end = (f"beam {lt['gave']['edge']} gave at {lt['gave']['load_N']:.0f} N (interface {lt['gave']['interface']})"
               if lt["gave"] else
               f"a contact of beam {lt['contact_limit']['edge']} reached the model's limit at "
               f"{lt['contact_limit']['load_N']:.0f} N" if lt["contact_limit"] else
               f"it held {lt['load_max_N']:g} N (lattice.load_max_N) with nothing giving, the top down "
               f"{lt['top_deflection_at_largest_load_mm']:.3f} mm")
        lines.append(f"weight on the top face: {lt['stiffness_N_per_m'] / 1e3:.0f} N/mm; {end}")
    if "collapse" in c:
        lines.append(state("collapsed (cords paid out)", c["collapse"], 2))
    if "redeployment" in c:
        lines.append(state("redeployed", c["redeployment"]))
    return lines


def section(path: Path, recs: list, rows: list, args) -> None:
    """The report's lattice section: the runs' table, each one's stages in a line, its figure."""
    import html
    path.parent.mkdir(parents=True, exist_ok=True)
    parts = [f"<h2>The cubic lattice (issue 33)</h2><p>studies/lattice_scale.py --resolution {args.resolution} "
             f"--stages {html.escape(args.stages)}: the deployment from the loosest start the contact model holds, "
             f"then the weight on the top face, the collapse and the redeployment where run (docs/lattice.md).</p>"]
    parts.append("<table class='t'><tr>" + "".join(f"<th>{html.escape(k)}</th>" for k in rows[0]) + "</tr>" + "".join(
        "<tr>" + "".join(f"<td>{v:.4g}</td>" if isinstance(v, float) else f"<td>{html.escape(str(v))}</td>"
                         for v in r.values()) + "</tr>" for r in rows) + "</table>")
    for r in recs:
        cells = r["lattice"]["cells"]
        lines = stage_lines(r)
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
    mpi = "not tried (--mpi)"
    if args.mpi:           # the probe's finding is kept beside the runs, and reused as they are (--force: again)
        cached = args.runs / "mpy_probe.txt"
        if cached.is_file() and not args.force:
            mpi = cached.read_text().strip()
        else:
            mpi = mpi_probe()
            write_text(cached, mpi + "\n")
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
            f"Written by `studies/lattice_scale.py --resolution {args.resolution} --stages {args.stages}"
            f"{' --mpi' if args.mpi else ''}`; "
            "every number below is that run's. The model, its reading of Fig. S16 and what it leaves out: "
            "`ccpj/lattice.py`, `ccpj/joint_geometry.py`, `ccpj/tendon.py`, `yade_scripts/lattice.py`.",
            "## The model", *model_text(),
            "## Cost of a deployment", _md(rows),
            ("From one cell to eight: " + ", ".join(f"{k} x{v:.2f}" for k, v in growth.items()) + ".") if growth else "",
            verdict + "." if verdict else "", f"YADE's MPI parallelism (`yade.mpy`, two ranks, loose spheres as the "
            f"control and a scene of clumps, studies/mpy_clumps_probe.py): {mpi}.", mpi_reading(mpi, rows),
            "## What the runs found",
            *[f"**{r['lattice']['cells']} x {r['lattice']['cells']} x {r['lattice']['cells']}.** "
              + "; ".join(stage_lines(r)) + "." for r in recs],
            f"## Text S6 on the deployed {recs[-1]['lattice']['cells']} x {recs[-1]['lattice']['cells']} x "
            f"{recs[-1]['lattice']['cells']} lattice",
            _md([{"": "Text S6 (seed's lattice)", **{k: v for k, v in s6["seed"].items()}},
                 {"": "Text S6's formulas on this model", **s6["formulas_on_model"]}]),
            "The model's own books of the pull (J): " + ", ".join(f"{k} {v:.4g}" for k, v in s6["model_books"].items()
                                                                  if k != "strain_energy_guides_J")
            + ". " + s6["note"][0].upper() + s6["note"][1:] + ".", energy_reading(s6),
            "## Pictures", "\n\n".join(shown)]) + "\n")
        print(f"wrote {args.docs}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
