"""One sweep case, run on a Dask worker: the function ``run_case`` is shipped to
the worker by value (cloudpickle), so a worker started anywhere (``dask worker
tcp://...``) needs only the project at the same path, not on its sys.path.

The case runs as its own headless YADE process through the in-process path
(``/usr/bin/python3.11 yade_scripts/run_test.py``), which opens no socket;
YADE's launcher (``yade -x``) would open a Python prompt and an XML-RPC server
on all interfaces, so it is never used here.

Safety of resuming (``sweep`` killed and started again):
* a case whose run.json says ok for the configuration hash it would run now is
  not run again (ccpj/run_index.py's rule), nor, with CCPJ_RUN_INDEX set, one finished under another name
  (it is copied from there, and its row says reused_from);
* a case holds an exclusive lock (``OUT/<case>/.sweep.lock``, flock) while it
  runs, shared with its YADE process: a second sweep that reaches the same case
  waits for the first and then finds it done instead of running it twice;
* the YADE process dies with the worker thread that started it
  (``setpriv --pdeathsig KILL``), so a killed sweep leaves no orphan writing
  into a case folder.
"""
from __future__ import annotations


def run_case(root: str, python: str, name: str, overrides: list, base_config, out: str, force: bool,
             threads: int = 1, env: dict | None = None) -> dict:
    """Run (or skip) one case; returns its result row: name, status, skipped, wall time, failure, metrics.
    ``threads``: YADE's OpenMP threads (1: cases share the machine, two at a time on two cores); ``env``:
    more environment for the run (benchmarks/speed.py: CCPJ_YADE_LOG=1 for the stepping before issue 10)."""
    import fcntl
    import os
    import shutil
    import socket
    import subprocess
    import sys
    import time
    from pathlib import Path

    if root not in sys.path:
        sys.path.insert(0, root)
    if str(Path(root) / "yade_scripts") not in sys.path:
        sys.path.insert(0, str(Path(root) / "yade_scripts"))
    from ccpj import config as C
    from ccpj.cli import FINDING_STATUSES
    from ccpj.io import read_run_record, write_json
    from ccpj import run_index

    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = C.load(base_config, overrides)
    row = {"case": name, "status": "failed", "skipped": False, "wall_time_s": 0.0, "failure": "",
           "config_hash": C.config_hash(cfg), "host": socket.gethostname(), "metrics": {}}
    lock = open(out_dir / ".sweep.lock", "a+")
    waited_s, t_wait = 0.0, time.time()
    while True:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            break
        except BlockingIOError:           # another sweep runs this case now: wait for it, then look again
            time.sleep(1.0)
    waited_s = time.time() - t_wait
    try:
        done, reused = (False, None) if force else run_index.complete(out_dir, cfg)
        if done:
            row["skipped"] = True
            if reused is not None:
                row["reused_from"] = str(reused)     # the same resolved configuration, finished elsewhere
            rec = read_run_record(out_dir)
            row["wall_time_s"] = float(rec.get("wall_time_s", 0.0))
        else:
            cmd = [python, str(Path(root) / "yade_scripts" / "run_test.py"), "--out", str(out_dir)]
            if base_config:
                cmd += ["--config", str(base_config)]
            for o in overrides:
                cmd += ["--set", o]
            if shutil.which("setpriv"):
                cmd = ["setpriv", "--pdeathsig", "KILL"] + cmd
            env = dict(os.environ, **(env or {}), OMP_NUM_THREADS=str(int(threads)))
            t0 = time.time()
            with open(out_dir / "log.txt", "w") as log:
                rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=root,
                                     pass_fds=(lock.fileno(),))
            row["wall_time_s"] = time.time() - t0
            rec = read_run_record(out_dir)
            if rc != 0 and rec.get("status") not in ("failed",) + FINDING_STATUSES:
                tail = (out_dir / "log.txt").read_text().strip().splitlines()[-1:] or [""]
                row["failure"] = f"exit {rc}: {tail[0][:300]}"
                return row
        rec = read_run_record(out_dir)
        run_index.enter(out_dir, cfg)
        row["status"] = rec.get("status", "failed")
        row["failure"] = rec.get("failure", "") if row["status"] != "ok" else ""
        # a deployment that ended jammed or with its string caught is a finding with a state to read
        if row["status"] == "ok" or row["status"] in FINDING_STATUSES[1:]:
            metrics_path = out_dir / "metrics.json"
            import json
            metrics = json.loads(metrics_path.read_text()) if metrics_path.is_file() else {}
            from ccpj.metrics import METRICS_VERSION
            if (not row["skipped"] or metrics.get("config_hash") != row["config_hash"]
                    or metrics.get("metrics_version") != METRICS_VERSION):
                from postprocess.metrics import run_dir_metrics
                metrics = run_dir_metrics(out_dir, None, 0.1)
                write_json(metrics_path, metrics)
            row["metrics"] = metrics
        row["waited_s"] = waited_s
        return row
    except C.ConfigError as exc:            # a run folder whose metrics cannot be read
        row["failure"] = str(exc)
        return row
    finally:
        fcntl.flock(lock, fcntl.LOCK_UN)
        lock.close()
