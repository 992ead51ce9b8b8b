"""OUT/report.html of the discrepancy workflow: for every condition the
measured curves against the model before and after, the gap per feature
before and after (z = difference over uncertainty), and the ranking."""
from __future__ import annotations

import html
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.io import save_figure, write_text  # noqa: E402


def _model_curve(model, cond, overrides):
    folder = model.cache / C.config_hash(model.config(cond, overrides))
    path = folder / "curve.csv"
    return pd.read_csv(path) if path.is_file() else None


def figure_condition(result, cond, model, out: Path, after_overrides) -> str:
    fig, (ax, az) = plt.subplots(1, 2, figsize=(11, 3.8), gridspec_kw={"width_ratios": [1.2, 1]})
    for k, c in enumerate(cond.curves):
        ax.plot(c.displacement * 1e3, c.force, color="0.45", lw=1, label="measured" if k == 0 else None)
    before = _model_curve(model, cond, [])
    if before is not None:
        ax.plot(before["displacement_mm"], before["force_N"], color="tab:red", lw=1.4, label="model, before")
    if after_overrides:
        after = _model_curve(model, cond, after_overrides)
        if after is not None:
            ax.plot(after["displacement_mm"], after["force_N"], color="tab:blue", lw=1.4, label="model, after")
    ax.set_xlabel("travel (mm)")
    ax.set_ylabel("force (N)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    gb, ga = result["gap_before"][cond.name], result["gap_after"][cond.name]
    names = [n for n in gb if "_at_" not in n]
    y = range(len(names))
    az.barh([i + 0.2 for i in y], [gb[n]["z"] for n in names], height=0.4, color="tab:red", label="before")
    az.barh([i - 0.2 for i in y], [ga.get(n, {"z": 0})["z"] for n in names], height=0.4, color="tab:blue", label="after")
    az.set_yticks(list(y), names, fontsize=7)
    az.axvline(-2, color="0.6", ls=":")
    az.axvline(2, color="0.6", ls=":")
    az.set_xlabel("z = (model - measured) / uncertainty")
    az.legend(fontsize=8)
    fig.suptitle(f"{cond.name}", fontsize=10)
    fig.tight_layout()
    name = f"condition_{cond.name}.png"
    save_figure(fig, out / name)
    return name


def _with_unit(value: float, unit: str) -> str:
    """0.1095 for a dimensionless value (unit "-"), 0.02 mm otherwise."""
    return f"{value:.4g}" if unit in ("", "-") else f"{value:.4g} {unit}"


def _ranking_table(ranking: list) -> str:
    rk = pd.DataFrame([{"candidate": r["name"], "parameters": ", ".join(f"{k} = {_with_unit(v['value'], v['unit'])}"
                                                                         for k, v in r["parameters"].items()),
                        "chi2": r["chi2"], "BIC": r["bic"], "gap norm": r["gap_norm"], "runs": r["runs"]}
                       for r in ranking])
    return rk.to_html(index=False, float_format=lambda v: f"{v:.4g}")


def _next_test_section(result: dict, out: Path) -> str:
    """The next test (discrepancy/next_test.py): the searched conditions with their separations, the chosen
    one's conditions.toml, and its predicted curves, the named model's and each alternative's."""
    nxt = result.get("next_test")
    if nxt and not nxt.get("condition") and nxt.get("reason"):
        return f"<h2>The next test</h2><p>None recommended: {html.escape(nxt['reason'])}.</p>"
    if not nxt or not nxt.get("condition"):
        return ""
    rows = pd.DataFrame([{"condition": r["condition"], **{f"separation from {k}": v for k, v in (r.get("separation") or {}).items()},
                          "smallest": r["min_separation"]} for r in nxt["searched"]])
    parts = [f"<h2>The next test: {html.escape(nxt['condition'])}</h2>",
             f"<p>It separates the named model from what these data cannot rule out best ({html.escape(nxt['rule'])}); "
             f"{nxt['runs']} runs searched {len(nxt['searched'])} conditions.</p>",
             (f"<p>No searched condition separates {html.escape(', '.join(nxt['not_separated_by_any']))} "
              f"(expected chi<sup>2</sup> below 1 in every one): these tests cannot see it, and the choice is made "
              f"on the others.</p>" if nxt.get("not_separated_by_any") else ""),
             rows.to_html(index=False, float_format=lambda v: f"{v:.4g}", na_rep="-"),
             f"<p>conditions.toml of the folder to measure:</p><pre>{html.escape(nxt['conditions_toml'])}</pre>"]
    folders = {k: v for k, v in nxt.get("predicted_runs", {}).items() if v and (Path(v) / "curve.csv").is_file()}
    if folders:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for label, folder in folders.items():
            c = pd.read_csv(Path(folder) / "curve.csv")
            ax.plot(c["displacement_mm"], c["force_N"], lw=1.2, label="named model" if label == "named" else f"+ {label}")
        ax.set_xlabel("travel (mm)")
        ax.set_ylabel("force (N)")
        ax.set_title(f"predicted: {nxt['condition']}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        save_figure(fig, out / "next_test.png")
        parts.append("<img src='next_test.png'>")
    return "\n".join(parts)


def _gap_test_line(result: dict) -> str:
    """The two gap tests of the first stage (workflow.leading_effect_test beside the omnibus chi^2)."""
    t = result.get("gap_test")
    if not t:
        return ""
    lr = t["leading_effect"]
    return (f"<p>gap tests, each at p &lt; {t['alpha_each']:g}: omnibus chi<sup>2</sup> p = {t['omnibus_chi2_p']:.3g}; "
            f"the leading effect's chi<sup>2</sup> drop {lr['lambda']:.3g} has p = {lr['p_value']:.3g} against "
            f"{lr['draws']} noise draws of the model (their 99th percentile {lr['null_quantiles']['p99']:.3g})</p>")


def _noise_line(readings: dict) -> str:
    """What a condition's gaps were divided by (discrepancy/features.py): the mean's common force scale, the
    independent part and the model's measured scatter, each as a median fraction of the value."""
    rs = [r for r in readings.values() if r[0]]
    scale = max((r[4] for r in rs), default=0.0)
    own = float(np.median([r[1] / abs(r[0]) for r in rs])) if rs else float("nan")
    model_scatter = float(np.median([r[2] for r in rs])) if rs else float("nan")
    return ("noise: " + (f"the repeats' common force scale {scale:.2%} (standard error of the mean; the force "
                         "features' z's below move together along it, and chi2 counts that direction once); " if scale else
                         "no common force scale (no repeats); ")
            + f"the independent part {own:.2%} of the value (median); the model's scatter {model_scatter:.2%} (median, "
            "measured at a shorter time step)")


def write_report(result: dict, conditions, model, out: Path) -> Path:
    from discrepancy.effects import named_overrides
    named = " + ".join(result["named_effects"])
    after = named_overrides(result["parameters"])
    parts = ["<!doctype html><meta charset='utf-8'><title>CCPJ-DEM discrepancy</title>",
             "<style>body{font-family:sans-serif;max-width:1150px;margin:2em auto;color:#222}table{border-collapse:collapse;"
             "font-size:13px}td,th{padding:3px 8px;border-bottom:1px solid #ddd}img{max-width:100%}</style>",
             f"<h1>Discrepancy: {html.escape(result['verdict'])}"
             + (f": {html.escape(named)}" if named else "") + "</h1>",
             f"<p>{html.escape(result['reason'])}</p>",
             _gap_test_line(result),
             f"<p>gap norm (RMS z) before {result['gap_norm_before']:.3g}, after {result['gap_norm_after']:.3g} "
             f"(shrink {result['shrink']:.1%}); measured data {html.escape(result['measured_folder'])}</p>"]
    for t in result.get("tied_effects", []):      # verdict "ambiguous": each effect that explains the data alike
        iv = f", the data cannot reject {t['interval'][0]:.4g} to {t['interval'][1]:.4g}" if t.get("interval") else ""
        parts.append(f"<p>explains the data as well as the others listed ({html.escape(t['name'])}): "
                     f"<b>{html.escape(t['key'])} = {html.escape(_with_unit(t['value'], t['unit']))}</b>{iv} "
                     f"(BIC {t['bic_behind_leader']:.3g} behind the leader; not applied: nothing is named)</p>")
    for key, p in result["parameters"].items():
        iv = (f"; the data cannot reject {p['interval'][0]:.4g} to {p['interval'][1]:.4g} at {p['level']:.0%}"
              + (" (with the other named key at its best for each value)" if "other_at" in p else "")
              + "".join(f", run at {e['value']:.4g}: chi2 {e['chi2']:.3g} against the bound {e['chi2_bound']:.3g} "
                        f"({e.get('reading', 'agrees' if e['within'] else 'does not agree')})"
                        for e in p.get("check_runs", {}).values())
              + ("; the surrogate between the runs rejects the calibrated value itself, so the interval is "
                 "stretched to it and is not the model's" if p.get("surrogate_rejects_value") else "")) \
            if "interval" in p else ""
        parts.append(f"<p>calibrated ({html.escape(p['effect'])}): <b>{html.escape(key)} = "
                     f"{html.escape(_with_unit(p['value'], p['unit']))}</b> (bounds {p['bounds'][0]:g} to "
                     f"{p['bounds'][1]:g}{html.escape(iv)})</p>")
    listed = result.get("not_excluded") or []
    if listed:
        rows = "".join(f"<li><b>{html.escape(x['name'])}</b>: {html.escape(x['key'])} from {x['range'][0]:.4g} to "
                       f"{x['range'][1]:.4g} {html.escape(x['unit'])} (off value {x['off_value']:.4g}; run at "
                       f"{x['check']['value']:.4g}: chi2 {x['check']['chi2']:.3g}, "
                       f"{'within' if x['check']['within'] else 'outside'} the bound {x['check']['chi2_bound']:.3g})</li>"
                       for x in listed if "check" in x)
        parts.append("<h2>Not excluded by these data</h2><p>Effects that, added on top of the model above at a value "
                     "away from their off value, keep the fit within the noise (the values its chi2 cannot reject "
                     f"at {listed[0]['level']:.0%}):</p><ul>{rows}</ul>")
    left_out = result.get("effects_left_out") or {}
    if left_out:
        parts.append("<h2>Candidates left out</h2><ul>" + "".join(
            f"<li><b>{html.escape(k)}</b>: {html.escape(v)}</li>" for k, v in left_out.items()) + "</ul>")
    parts.append(_next_test_section(result, out))
    parts.append("<h2>Ranking (BIC = chi2 + k ln n)</h2>" + _ranking_table(result["ranking"]))
    if "second_stage" in result:
        st = result["second_stage"]
        parts.append(f"<h2>A second effect on top of {html.escape(st['first']['name'])} (forward selection)</h2>"
                     + _ranking_table(st["ranking"]))
    for cond in conditions:
        fig = figure_condition(result, cond, model, out, after)
        parts.append(f"<h2>{html.escape(cond.name)}</h2><p>{html.escape(str(cond.settings))}</p>"
                     f"<p>{html.escape(_noise_line(result['measured'][cond.name]))}</p><img src='{fig}'>")
        rows = [{"feature": n, "measured": g["measured"], "sigma": g["sigma"], "model before": g["model"],
                 "z before": g["z"], "model after": result["gap_after"][cond.name].get(n, {}).get("model"),
                 "z after": result["gap_after"][cond.name].get(n, {}).get("z")}
                for n, g in result["gap_before"][cond.name].items() if "_at_" not in n]
        parts.append(pd.DataFrame(rows).to_html(index=False, float_format=lambda v: f"{v:.4g}", na_rep="-"))
    target = out / "report.html"
    write_text(target, "\n".join(parts))
    return target
