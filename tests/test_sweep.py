"""Sweeps (issue 13): tables, the Dask runner (local and by address), resuming
after a kill, failures recorded, no listening socket in a case, trend rules.

The YADE cases are a reduced beam (4 beads, 2 mm of travel, fast resolution:
a few seconds each)."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from conftest import PY, ROOT
from ccpj import config as C
from sweep import trends as T
from sweep.table import read_table

TINY = ["bead.count=4", "test.max_displacement_mm=2", "numerics.resolution=fast"]


def sweep_cmd(table, out, *extra):
    cmd = [PY, "-m", "sweep", str(table), "--out", str(out)]
    for o in TINY:
        cmd += ["--set", o]
    return cmd + list(extra)


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


# ------------------------------------------------------------------ tables

def test_csv_table_both_spellings(tmp_path):
    t = write(tmp_path / "t.csv", "case,bead.cone_angle_deg,test__pretension_N,quick\n"
                                  "a,40,50,true\nb,90,,false\n")
    cases = read_table(t)
    assert [c.name for c in cases] == ["a", "b"]
    assert cases[0].settings == {"bead.cone_angle_deg": "40", "test.pretension_N": "50"}
    assert cases[1].settings == {"bead.cone_angle_deg": "90"}        # empty cell: the default
    assert [c.quick for c in cases] == [True, False]


def test_yade_batch_table(tmp_path):
    t = write(tmp_path / "t.txt", "description bead__cone_angle_deg test__pretension_N out   # yade-batch\n"
                                  "'a40'      40   50  'runs/a'\n\n# a comment\n"
                                  "a90        90   =   'runs/b'\n")
    cases = read_table(t)
    assert [(c.name, c.settings) for c in cases] == [
        ("a40", {"bead.cone_angle_deg": "40", "test.pretension_N": "50"}),
        ("a90", {"bead.cone_angle_deg": "90", "test.pretension_N": "50"})]


def test_yade_batch_names_without_description(tmp_path):
    t = write(tmp_path / "t.txt", "bead__cone_angle_deg! test__pretension_N\n40 50\n90 50\n")
    assert [c.name for c in read_table(t)] == ["bead__cone_angle_deg=40", "bead__cone_angle_deg=90"]


@pytest.mark.parametrize("text, words", [
    ("name,bead.cone_angle_deg\na,40\n", "missing column 'case'"),
    ("case,bead.cone_angel_deg\na,40\n", "'bead.cone_angel_deg' is not a configuration key"),
    ("case,bead.cone_angle_deg\na,20\n", "bead.cone_angle_deg = 20"),
    ("case,test.pretension_N\na,-5\n", "test.pretension_N"),
    ("case,bead.count\na,4\na,5\n", "appears twice"),
    ("case,bead.count\na b,4\n", "case name 'a b'"),
    ("case,bead.count\n", "no cases"),
    ("case,numerics.max_probe_overlap_mm\na,0.1\n", "no longer a configuration key"),
])
def test_bad_tables_refused_in_one_line(tmp_path, text, words):
    t = write(tmp_path / "bad.csv", text)
    r = subprocess.run([PY, "-m", "sweep", str(t), "--out", str(tmp_path / "o")], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert words in r.stderr and "bad.csv" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "o").exists()


def test_shipped_tables_read_and_feed_every_trend():
    from sweep.studies import shipped_tables
    tables = shipped_tables()
    for name, path in tables.items():
        cases = read_table(path)
        assert any(c.quick for c in cases), name
    for t in T.TRENDS:
        assert set(t.tables) <= set(tables), t.trend


# ------------------------------------------------------------------ trend rules

def _frame(x_key, xs, ys, col=T.E, status=None):
    return pd.DataFrame({"case": [f"c{i}" for i in range(len(xs))], x_key: xs, col: ys,
                         "status": status or ["ok"] * len(xs)})


def test_monotone_rule():
    import numpy as np
    assert T.monotone(np.array([100.0, 110.0, 120.0]), +1)[0]
    assert not T.monotone(np.array([100.0, 102.0, 104.0]), +1)[0]          # under RISE_MIN
    assert not T.monotone(np.array([100.0, 130.0, 120.0]), +1)[0]          # a step back of 7.7 %
    assert T.monotone(np.array([120.0, 100.0]), -1)[0]


def _chart(rows):
    """A tunability chart's results: (angle, tension, start, E_app, eta, status) a row."""
    return pd.DataFrame([{"case": f"c{i}", "bead.cone_angle_deg": a, "test.pretension_N": t, "test.start": s,
                          "apparent_bending_modulus_MPa": e, "loss_factor": eta, "status": st}
                         for i, (a, t, s, e, eta, st) in enumerate(rows)])


def test_pretension_trend_and_tunability_judged_from_numbers():
    df = _frame("test.pretension_N", [10, 50, 120], [10.0, 200.0, 400.0])
    res = {j.trend: j for j in T.judge({"fig_s38_pretension_a40": df})}
    assert res["higher pretension is stiffer"].held is True
    # the claims read the chart: x40 only from the deployed beam, x8 from the seated one at 10 N
    chart = _chart([(40, 5, "ideal", 20.0, 0.10, "not_held"), (40, 10, "ideal", 50.0, 0.10, "ok"),
                    (40, 140, "ideal", 400.0, 0.14, "ok"), (40, 5, "deployed", 10.0, 0.05, "ok"),
                    (90, 10, "ideal", 100.0, 0.01, "ok"), (90, 140, "ideal", 300.0, 0.012, "ok")])
    res = {j.trend: j for j in T.judge({"tunability_chart": chart})}
    tun = res["E_app is tunable over more than 35 times by the pretension"]
    assert tun.held is True and "from seated, 10 N: x8.0 at 40 deg" in tun.numbers
    assert "from deployed, softest: x40.0 at 40 deg" in tun.numbers
    damp = res["the pretension changes the damping capability by over 50 %"]
    assert damp.held is True and "+180%" in damp.numbers            # 0.05 deployed at 5 N -> 0.14 at 140 N
    tame = chart[chart["test.start"] == "ideal"]
    res = {j.trend: j for j in T.judge({"tunability_chart": tame})}
    assert res[tun.trend].held is False and res[damp.trend].held is False     # x8, +40 %


def test_trend_not_judged_when_cases_failed():
    df = _frame("bead.length_mm", [10, 15, 25], [1.0, 2.0, 3.0], status=["ok", "failed", "failed"])
    (j,) = T.judge({"fig_s36_bead_length_a40": df})
    assert j.held is None and "only 1 case" in j.numbers


def test_modulus_saturation_rule():
    df = _frame("bead.youngs_modulus_GPa", [0.571, 5, 20, 100], [200.0, 600.0, 800.0, 850.0], col=T.E_INITIAL)
    (j,) = T.judge({"fig_s26c_modulus_a40": df})
    assert j.held is True
    lin = _frame("bead.youngs_modulus_GPa", [0.571, 5, 20, 100], [10.0, 87.6, 350.0, 1751.0], col=T.E_INITIAL)
    (j2,) = T.judge({"fig_s26c_modulus_a40": lin})
    assert j2.held is False


def test_the_beads_stiffness_trends_are_judged_on_the_initial_tangent_not_on_e_app():
    """Issue 41: E_app's 10 % window reads the plateau; the modulus trend is judged on the initial tangent, and a
    table without that column (runs older than METRICS_VERSION 7) is not judged."""
    xs = [0.571, 5, 20]
    df = _frame("bead.youngs_modulus_GPa", xs, [242.3, 414.8, 314.1])          # E_app falls at 20 GPa
    df[T.E_INITIAL] = [430.1, 2167.1, 3526.3]                                    # the initial tangent rises
    (j,) = T.judge({"fig_s26c_modulus_a40": df})
    assert j.held is True and "initial E_app" in j.numbers
    (j2,) = T.judge({"fig_s26c_modulus_a40": _frame("bead.youngs_modulus_GPa", xs, [242.3, 414.8, 314.1])})
    assert j2.held is None


# ------------------------------------------------------------------ runs

def listening_inodes() -> dict:
    """inode -> local address of every TCP socket in LISTEN state on this machine."""
    out = {}
    for f in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(f).read_text().splitlines()[1:]:
            p = line.split()
            if p[3] == "0A":
                out[p[9]] = p[1]
    return out


def sockets_of(pid: int, listening: dict) -> list[str]:
    found = []
    try:
        for fd in os.listdir(f"/proc/{pid}/fd"):
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
            if link.startswith("socket:[") and link[8:-1] in listening:
                found.append(listening[link[8:-1]])
    except OSError:
        pass
    return found


def descendants(pid: int) -> list[int]:
    kids = []
    for p in filter(str.isdigit, os.listdir("/proc")):
        try:
            ppid = int(Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        if ppid == pid:
            kids += [int(p)] + descendants(int(p))
    return kids


def case_processes(root_pid: int) -> list[int]:
    out = []
    for p in descendants(root_pid):
        try:
            if "run_test.py" in Path(f"/proc/{p}/cmdline").read_text():
                out.append(p)
        except OSError:
            pass
    return out


def is_loopback(addr: str) -> bool:
    host = addr.split(":")[0]
    return host in ("0100007F", "00000000000000000000000001000000") or host.endswith("0100007F")


def test_sweep_runs_records_failure_skips_and_opens_no_socket(tmp_path):
    table = write(tmp_path / "t.csv", "case,bead.cone_angle_deg,numerics.max_overlap_to_probe_radius\n"
                                      "a90,90,\na40,40,\nstrict,90,0.0001\n")
    out = tmp_path / "out"
    proc = subprocess.Popen(sweep_cmd(table, out, "--workers", "2"), cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    seen_cases, case_socks, sweep_socks = 0, [], []
    while proc.poll() is None:
        listening = listening_inodes()
        kids = case_processes(proc.pid)
        seen_cases = max(seen_cases, len(kids))
        for k in kids:
            case_socks += sockets_of(k, listening)
        sweep_socks += sockets_of(proc.pid, listening)
        time.sleep(0.1)
    log = proc.stdout.read()
    assert proc.returncode == 1, log                     # one case failed, the others ran
    assert seen_cases >= 1, log
    assert case_socks == [], f"a case process listens on {case_socks}"
    assert all(is_loopback(a) for a in sweep_socks), f"the sweep listens beyond loopback: {sweep_socks}"
    res = pd.read_csv(out / "results.csv")
    assert list(res["case"]) == ["a90", "a40", "strict"]
    st = dict(zip(res["case"], res["status"]))
    assert st == {"a90": "ok", "a40": "ok", "strict": "failed"}, res[["case", "status", "failure"]]
    assert "numerics.max_overlap_to_probe_radius" in res.set_index("case").loc["strict", "failure"]
    for col in ("bead.cone_angle_deg", "wall_time_s", "apparent_bending_modulus_MPa", "loss_factor", "W_D_J"):
        assert col in res.columns
    assert res.set_index("case").loc["a90", "apparent_bending_modulus_MPa"] > 0
    assert (out / "a90" / "metrics.json").is_file() and (out / "a90" / "curve.csv").is_file()
    # again: the ok cases are skipped and untouched, the failed one is tried again
    stamp = (out / "a90" / "run.json").stat().st_mtime_ns
    r = subprocess.run(sweep_cmd(table, out), cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 1 and (out / "a90" / "run.json").stat().st_mtime_ns == stamp, r.stdout
    res2 = pd.read_csv(out / "results.csv")
    assert list(res2["skipped"]) == [True, True, False]


def test_killed_sweep_resumes_without_loss_or_repeat(tmp_path):
    table = write(tmp_path / "t.csv", "case,bead.cone_angle_deg,friction.bead_bead\n"
                                      "k1,90,0.10\nk2,90,0.15\nk3,90,0.20\nk4,90,0.12\n")
    out = tmp_path / "out"
    proc = subprocess.Popen(sweep_cmd(table, out, "--workers", "1"), cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 240
    done_first = None
    while time.time() < deadline:
        oks = [c for c in ("k1", "k2", "k3", "k4") if (out / c / "run.json").is_file()]
        if oks and case_processes(proc.pid):          # one case finished and the next one is running
            done_first = oks
            break
        time.sleep(0.05)
    assert done_first, "no case finished in time"
    running = case_processes(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)                 # the sweep only, not its process group
    proc.wait()
    time.sleep(1.0)
    orphans = [p for p in running if Path(f"/proc/{p}").exists()
               and "run_test.py" in Path(f"/proc/{p}/cmdline").read_text(errors="ignore")]
    assert orphans == [], "a case outlived the killed sweep"
    stamps = {c: (out / c / "run.json").stat().st_mtime_ns for c in done_first}
    r = subprocess.run(sweep_cmd(table, out, "--workers", "1"), cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    res = pd.read_csv(out / "results.csv")
    assert sorted(res["case"]) == ["k1", "k2", "k3", "k4"] and set(res["status"]) == {"ok"}
    for c in done_first:
        assert (out / c / "run.json").stat().st_mtime_ns == stamps[c], f"{c} ran twice"
        assert bool(res.set_index("case").loc[c, "skipped"])


def test_sweep_on_a_scheduler_given_by_address(tmp_path):
    """A cluster in another process, reached by address; its worker has no project path of its own."""
    sched = subprocess.Popen(["dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"],
                             cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    worker = None
    try:
        address = None
        t0 = time.time()
        while address is None and time.time() - t0 < 60:
            line = sched.stdout.readline()
            if "Scheduler at:" in line:
                address = line.split("Scheduler at:")[1].strip()
        assert address, "the Dask scheduler did not start"
        worker = subprocess.Popen(["dask", "worker", address, "--nthreads", "1", "--nworkers", "1",
                                   "--no-dashboard", "--host", "127.0.0.1"], cwd=tmp_path,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                  env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
        table = write(tmp_path / "t.csv", "case,bead.cone_angle_deg\nremote90,90\n")
        out = tmp_path / "out"
        r = subprocess.run(sweep_cmd(table, out, "--scheduler", address), cwd=ROOT, capture_output=True,
                           text=True, timeout=300)
        assert r.returncode == 0, r.stdout + r.stderr
        assert address in r.stdout
        res = pd.read_csv(out / "results.csv")
        assert list(res["status"]) == ["ok"]
    finally:
        for p in (worker, sched):
            if p is not None:
                p.terminate()
                p.wait(timeout=30)


def test_unreachable_scheduler_is_one_line(tmp_path):
    table = write(tmp_path / "t.csv", "case,bead.cone_angle_deg\na,90\n")
    r = subprocess.run([PY, "-m", "sweep", str(table), "--out", str(tmp_path / "o"), "--scheduler",
                        "tcp://127.0.0.1:1"], cwd=ROOT, capture_output=True, text=True, timeout=120,
                       env={**os.environ, "CCPJ_SCHEDULER_TIMEOUT_S": "2"})
    assert r.returncode == 2 and "--scheduler tcp://127.0.0.1:1" in r.stderr, r.stderr


def _deployments(angles, states, **cols):
    n = len(angles)
    return pd.DataFrame({"case": [f"a{a}" for a in angles], "bead.cone_angle_deg": angles,
                         "status": ["ok" if s == "deployed" else s for s in states], "state": states, **cols})


def test_deployment_trends_are_judged_from_the_deployed_cases_only():
    lying = _deployments([40, 90], ["deployed", "deployed"], tip_lateral_error_mm=[0.05, 0.4], largest_offset_mm=[0.01, 0.2],
                         tension_all_seated_N=[12.0, 30.0])
    hanging = _deployments([40, 90], ["deployed", "jammed"], tip_lateral_error_mm=[0.3, None], tension_lifted_N=[25.0, None],
                           loose_tip_drop_mm=[46.0, 60.0], tension_all_seated_N=[17.0, None])
    res = {j.trend: j for j in T.judge({"deploy_cone_angle_lying": lying, "deploy_cone_angle_hanging": hanging})}
    align = res["angled beads facilitate alignment when the beam deploys"]
    assert align.held is True and "40: 0.05" in align.numbers
    lifts = res["the cantilever lifts itself from hanging against gravity"]
    assert lifts.held is False and "90 deg: not lifted" in lifts.numbers and "90: jammed" in lifts.numbers
    assert res["every joint seats before the motor reaches 50 N"].held is False
    # flat beads that end straighter than cones: the alignment claim is not held
    lying.loc[1, "tip_lateral_error_mm"] = 0.02
    res = {j.trend: j for j in T.judge({"deploy_cone_angle_lying": lying})}
    assert res["angled beads facilitate alignment when the beam deploys"].held is False
    # a jammed 40 deg case: not judged, with the states said
    stuck = _deployments([40, 90], ["jammed", "deployed"], tip_lateral_error_mm=[None, 0.3], largest_offset_mm=[None, 0.1])
    (j,) = [j for j in T.judge({"deploy_cone_angle_lying": stuck}) if "alignment" in j.trend]
    assert j.held is None and "40: jammed" in j.numbers
