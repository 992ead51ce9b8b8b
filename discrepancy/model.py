"""Model runs of the workflow: a condition's configuration, maybe with one
effect's key set, run as a sweep case on Dask (sweep/runner.py) and cached by
configuration hash under the cache folder (a rerun costs nothing), and the
features of its curve."""
from __future__ import annotations

from pathlib import Path

from ccpj import config as C
from ccpj.metrics import Curve
from discrepancy.features import curve_features, read_as
from discrepancy.measured import Condition
from sweep.runner import Job, run_jobs
from sweep.table import Case


class Model:
    def __init__(self, client, cache: Path, base_config: Path | None, extra: list[str], progress=print):
        self.client, self.cache, self.base = client, Path(cache), base_config
        self.extra, self.progress = list(extra), progress
        self.runs: dict[str, str] = {}           # config hash -> folder, every run used
        # what the runs cost (workflow.run's stages read the change): simulations run, and runs read back from
        # the cache (a run of an earlier case, or of this one's earlier stage), and the runs' own wall time
        self.cost = {"runs": 0, "from_cache": 0, "run_wall_s": 0.0}
        self.failed: set[str] = set()             # config hashes whose run failed in this workflow

    def overrides(self, cond: Condition, effect_overrides: list[str] = ()) -> list[str]:
        over = cond.overrides()
        if cond.curves and "test.max_displacement_mm" not in cond.settings:
            # the model travels as far as the measured curves did
            travel = max(c.max_displacement for c in cond.curves) * 1e3
            over.append(f"test.max_displacement_mm={travel:.4g}")
        return over + self.extra + list(effect_overrides)

    def config(self, cond: Condition, effect_overrides: list[str] = ()) -> dict:
        return C.load(self.base, self.overrides(cond, effect_overrides))

    def evaluate(self, points: list[tuple[Condition, list[str]]], label: str = "model") -> list[dict | None]:
        """Features of every (condition, effect overrides) point; None where the run failed."""
        jobs, cfgs = [], []
        for cond, eff in points:
            over = self.overrides(cond, eff)
            cfg = C.load(self.base, over)
            h = C.config_hash(cfg)
            cfgs.append(cfg)
            case = Case(h, dict(C.parse_override(o) for o in over), 0)
            jobs.append(Job(case, self.cache / h, label, (), str(self.base) if self.base else None))
        # a configuration that failed once in this workflow fails again (the model is deterministic): not
        # resubmitted by a later stage (a next-test run the checks' batch already failed cost it twice)
        unique = {j.case.name: j for j in jobs if j.case.name not in self.failed}
        results = run_jobs(list(unique.values()), self.client, progress=self.progress) if unique else []
        by_hash = dict(zip(unique, results))
        by_hash.update({h: {"status": "failed", "failure": "failed earlier in this workflow"}
                        for h in {j.case.name for j in jobs} - set(unique)})
        self.failed.update(h for h, res in zip(unique, results) if res.get("status") != "ok")
        for res in results:
            if res.get("skipped") or res.get("reused_from"):
                self.cost["from_cache"] += 1
            else:
                self.cost["runs"] += 1
                self.cost["run_wall_s"] += float(res.get("wall_time_s", 0.0) or 0.0)
        out = []
        for (cond, _), job, cfg in zip(points, jobs, cfgs):
            res = by_hash[job.case.name]
            self.runs[job.case.name] = str(job.out)
            if res.get("status") != "ok":
                out.append(None)
                continue
            out.append(run_features(job.out, cfg, cond.curves[0] if cond.curves else None))
        return out


def run_features(folder: Path, cfg: dict, like: Curve | None = None) -> dict:
    """Features of a model run's curve; with ``like`` (a measured repeat: the first of its condition) read
    at that record's travels, as its instrument would have read the model (discrepancy.features.read_as)."""
    from postprocess.metrics import read_csv
    curve = read_csv(Path(folder) / "curve.csv", "displacement_mm", "force_N", phase_col="phase")
    return curve_features(read_as(curve, like) if like is not None else curve, cfg)

