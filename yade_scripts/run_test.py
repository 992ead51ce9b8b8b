"""Run one CCPJ beam test in YADE and write its curve.

    yade -n -x yade_scripts/run_test.py --test bending [--config FILE] [--set key=value ...] --out DIR
    /usr/bin/python3.11 yade_scripts/run_test.py ...        (same, without the launcher)

Writes DIR/curve.csv (a row per sample: time_s, displacement_mm, force_N,
string_tension_N, phase, and the energy terms), DIR/run.json (resolved
configuration, versions, wall time, steps, time step, stability checks and
energy books), DIR/config.toml and, with output.vtk = true, DIR/vtk/*.vtu.
A run that goes unstable writes run.json with status "failed", no curve, and
DIR/contacts_at_failure.csv (every probe contact at that moment, for
postprocess/half_space.py), and exits 3; a beam that cannot hold its shape at rest
(too little tension to jam it) is a finding: status "not_held", no curve, exit 4; so is a deployment
(--test deploy, or test.start = deployed) that ends jammed or with its cord caught: status "jammed" or
"string_caught", the state in run.json's checks.deployment, poses.csv, no curve, exit 5.

Under yade-batch the parameters come from the table: columns named like the
configuration keys with '.' written '__' (bead__cone_angle_deg), plus `out`.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

# Under `yade -x script.py` __file__ is the launcher (/usr/bin/yade) and the
# script's own path is sys.argv[0]; under python3 both name this file.
_SCRIPT = __file__ if __file__.endswith("run_test.py") else sys.argv[0]
sys.path.insert(0, str(Path(_SCRIPT).resolve().parent))
import yade_env  # noqa: E402  (sets up sys.path and imports yade)
from yade_env import O, ROOT, yade_log_state, yade_version  # noqa: E402

import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.bead_compliance import check_body  # noqa: E402
from ccpj.cli import DeploymentEnded, ShapeNotHeld, SimulationError, run_main  # noqa: E402
from ccpj.half_space import CONTACT_COLUMNS  # noqa: E402
from ccpj.io import git_commit, write_csv, write_json, write_text  # noqa: E402

IMPLEMENTED_TESTS = ("bending", "tensile", "compressive", "deploy", "lattice", "vibration")


def batch_overrides() -> tuple[list[str], str | None]:
    """Parameters from a yade-batch table (YADE_BATCH is set by yade-batch)."""
    if not os.environ.get("PARAM_TABLE") and not os.environ.get("YADE_BATCH"):
        return [], None
    from yade import utils as yutils
    from yade.params import table
    yutils.readParamsFromTable(noTableOk=True, out="runs/batch")
    over, out = [], None
    for k, v in table.__dict__.items():
        if k.startswith("_"):
            continue
        if k == "out":
            out = str(v)
        elif "__" in k:
            over.append(f"{k.replace('__', '.')}={v}")
    return over, out


def simulate(cfg: dict, out: Path, progress=print) -> tuple:
    """Build, pretension, cycle; returns the run record, the samples (None when the run failed) and the
    contact maps (output.contact_maps; empty when off)."""
    from protocol import make_engines
    from beam_assembly import build_beam
    from bending import BendingTest
    from axial import AxialTest
    from deployment import Deployer, DeploymentTest
    from vibration import VibrationTest
    from ccpj.deployment import loose_poses
    O.reset()
    make_engines(cfg)
    t_wall = time.time()
    deploys = cfg["test"]["type"] == "deploy" or cfg["test"]["start"] == "deployed"
    loose = loose_poses(cfg) if deploys else None
    beam = build_beam(cfg, loose=loose, table=deploys and cfg["deploy"]["pose"] == "lying")
    vtk = None
    if cfg["output"]["vtk"]:
        from yade import export
        (out / "vtk").mkdir(parents=True, exist_ok=True)
        exporter = export.VTKExporter(str(out / "vtk" / "beam"))

        def vtk(phase, d):
            exporter.exportSpheres(what={"mask": "b.mask"})
            exporter.exportFacets()
    kind = {"bending": BendingTest, "deploy": DeploymentTest, "vibration": VibrationTest}.get(beam.si.test_type, AxialTest)
    test = kind(cfg, beam, progress=progress, vtk=vtk)
    record = {"status": "running", "bodies": len(O.bodies), "beads": len(beam.bead_ids),
              "string_nodes": len(beam.node_ids), "checks": test.checks}
    if beam.body_compliance is not None:
        record["body_compliance"] = beam.body_compliance       # the series springs' fit (ccpj/bead_compliance.py)
        if beam.body_compliance["matched"] != "both":
            progress(f"note: the beads' body springs match the FE's bending compliance; the axial one is "
                     f"{beam.body_compliance['axial_mismatch']:+.1%} off (ccpj/bead_compliance.py series_factors)")
    if beam.seating_gaps_mm:
        record["seating_gaps_mm"] = beam.seating_gaps_mm         # per joint, the gap at the rim
    deployer = test.deployer if kind is DeploymentTest else (Deployer(test) if deploys else None)
    try:
        if deployer is not None and kind is not DeploymentTest:
            progress(f"deploying ({cfg['deploy']['pose']}, slack {cfg['deploy']['slack_mm']} mm) to "
                     f"{cfg['test']['pretension_N']} N (dt = {O.dt:.3g} s, {len(O.bodies)} bodies)")
            _check_deployed(deployer.deploy())
            record["deployment_curve"] = [dict(s.__dict__) for s in test.samples]
            deployer.hand_over(test.gravity_axis)
        else:
            progress(f"{'loose start' if deployer else 'pretension'} to {cfg['test']['pretension_N']} N "
                     f"(dt = {O.dt:.3g} s, {len(O.bodies)} bodies)")
            test.pretension()
        progress(f"at rest: sag {test.checks['at_rest']['tip_sag_mm']:.4f} mm, tension "
                 f"{test.checks['at_rest']['tension_base_N']:.2f} N; {cfg['test']['type']} cycle")
        iter0, wall0 = O.iter, time.time()
        samples = test.cycle()
        record["cycle_steps"] = O.iter - iter0
        record["cycle_wall_s"] = time.time() - wall0
        record["energy_books"] = test.energy_books()
        if kind is VibrationTest:
            record["vibration"] = test.vibration       # what the trace says (ccpj/vibration.py)
        if kind is DeploymentTest:
            _check_deployed(test.checks["deployment"])
        record["status"] = "ok"
    except DeploymentEnded as exc:
        # a finding: the deployment's named end state, with the state in checks.deployment; no curve
        record["status"], record["failure"] = exc.state, str(exc)
        samples = None
    except SimulationError as exc:
        # a beam that cannot hold its shape at rest is a finding (ShapeNotHeld), any other stop a failure
        record["status"] = "not_held" if isinstance(exc, ShapeNotHeld) else "failed"
        record["failure"] = str(exc)
        samples = None
        # the state that failed, for diagnosis (postprocess/half_space.py); not a curve
        write_csv(out / "contacts_at_failure.csv",
                  pd.DataFrame(test.mon.probe_contacts(), columns=list(CONTACT_COLUMNS) + ["shear_force_N"]))
    if deployer is not None:
        record["poses"] = deployer.poses
    record.update({"steps": O.iter, "wall_time_s": time.time() - t_wall, "dt_s": O.dt,
                   "interactions": len([i for i in O.interactions if i.isReal])})
    return record, samples, test.contact_maps


def run_lattice(cfg: dict, out: Path, progress) -> int:
    """--test lattice (yade_scripts/lattice.py): curve.csv (a row per sample of every stage), lattice_state.csv
    and lattice_strings.csv (the bodies and the string segments at each recorded state), run.json."""
    from lattice import simulate_lattice
    record, run = simulate_lattice(cfg, out, progress)
    record.update({"config": cfg, "config_hash": C.config_hash(cfg), "model_version": C.MODEL_VERSION,
                   "yade_version": yade_version(), "git_commit": git_commit(), "python": sys.version.split()[0],
                   "omp_threads": O.numThreads, "yade_log": yade_log_state()})
    if record["status"] == "ok":
        write_csv(out / "curve.csv", pd.DataFrame([s.__dict__ for s in run.samples]))
        write_csv(out / "lattice_state.csv", pd.DataFrame([r for st in run.states.values() for r in st["bodies"]]))
        write_csv(out / "lattice_strings.csv", pd.DataFrame([r for st in run.states.values() for r in st["segments"]]))
    write_json(out / "run.json", record)
    if record["status"] != "ok":
        raise SimulationError(record["failure"])
    dep = record["checks"]["deployment"]
    progress(f"done in {record['wall_time_s']:.0f} s ({record['steps']} steps): deployed with vertex errors up to "
             f"{dep['largest_vertex_error_mm']:.3f} mm, {dep['interfaces_seated']}/{dep['interfaces']} interfaces "
             f"seated, tensions {min(dep['string_tension_N']):.1f}-{max(dep['string_tension_N']):.1f} N")
    return 0


def _check_deployed(state: dict) -> None:
    """A deployment that did not end deployed is a finding with its name (ccpj.cli.DeploymentEnded)."""
    if state["state"] != "deployed":
        why = {"jammed": f"joints {state['unseated_joints']} locked unseated at {state['tension_motor_N']:.2f} N",
               "string_caught": f"the cord holds {state['tension_tip_N']:.2f} N at the tip against the motor's "
                                f"{state['tension_motor_N']:.2f} N"}[state["state"]]
        raise DeploymentEnded(state["state"], f"the deployment ended {state['state']}: {why} (largest gap "
                              f"{state['largest_gap_mm']:.3f} mm, angle {state['largest_misalignment_deg']:.2f} deg)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Run one CCPJ beam test in YADE (headless).")
    ap.add_argument("--test", choices=C.TEST_TYPES, help="test type (overrides test.type)")
    ap.add_argument("--config", type=Path, help="TOML configuration file")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override one key")
    ap.add_argument("--out", type=Path, help="output folder")
    ap.add_argument("--vtk", action="store_true", help="write VTK files for ParaView (output.vtk = true)")
    args = ap.parse_args(argv)
    over, batch_out = batch_overrides()
    over += args.set
    if args.test:
        over.append(f"test.type={args.test}")
    if args.vtk:
        over.append("output.vtk=true")
    cfg = C.load(args.config, over)
    check_body(cfg)
    if cfg["test"]["type"] not in IMPLEMENTED_TESTS:
        raise C.ConfigError(f"test.type = {cfg['test']['type']!r}: only {', '.join(IMPLEMENTED_TESTS)} "
                            f"is implemented in the YADE model so far")
    out = args.out or (Path(batch_out) if batch_out else None)
    if out is None:
        raise C.ConfigError("--out: an output folder is required")
    out.mkdir(parents=True, exist_ok=True)
    for stale in ("curve.csv", "run.json", "contacts_at_failure.csv", "contact_maps.csv", "poses.csv",
                  "deployment_curve.csv", "lattice_state.csv", "lattice_strings.csv"):
        (out / stale).unlink(missing_ok=True)
    write_text(out / "config.toml", C.to_toml(cfg))

    def progress(msg):
        print(f"[{out.name}] {msg}", flush=True)

    if cfg["test"]["type"] == "lattice":
        return run_lattice(cfg, out, progress)

    record, samples, contact_maps = simulate(cfg, out, progress)
    record.update({"config": cfg, "config_hash": C.config_hash(cfg), "model_version": C.MODEL_VERSION,
                   "yade_version": yade_version(),
                   "git_commit": git_commit(), "python": sys.version.split()[0], "omp_threads": O.numThreads,
                   "yade_log": yade_log_state(),
                   "loss_factor_convention": "W_D/(pi*W_S)"})
    poses = record.pop("poses", None)
    if poses:
        write_csv(out / "poses.csv", pd.DataFrame(poses))          # every bead's pose at the deployment's frames
    deployment_curve = record.pop("deployment_curve", None)
    if deployment_curve:
        write_csv(out / "deployment_curve.csv", pd.DataFrame(deployment_curve))
    if samples is not None:
        write_csv(out / "curve.csv", pd.DataFrame([s.__dict__ for s in samples]))
        if contact_maps:
            write_csv(out / "contact_maps.csv", pd.DataFrame(contact_maps))
    write_json(out / "run.json", record)
    if record["status"] == "not_held":
        raise ShapeNotHeld(record["failure"])
    if record["status"] in ("jammed", "string_caught"):
        raise DeploymentEnded(record["status"], record["failure"])
    if record["status"] != "ok":
        raise SimulationError(record["failure"])
    eb = record["energy_books"]
    progress(f"done: {record['cycle_steps']} steps in {record['cycle_wall_s']:.1f} s; peak force "
             f"{max(s.force_N for s in samples):.3f} N; energy residual {eb['residual_fraction_of_loading_work'] * 100:.2f} %")
    return 0


if __name__ == "__main__":
    rc = run_main(main)
    sys.stdout.flush()
    os._exit(rc)      # YADE's atexit handlers can hang or abort a headless run
