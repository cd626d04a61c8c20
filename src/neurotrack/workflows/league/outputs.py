"""A league's files: ``league.parquet`` (one row per pair × reference × condition × seed: the result-set row and
the ``league.*`` columns), ``league.md`` (per robot and reference, controllers × conditions), one heatmap PNG per
robot and ``league.json``. Every number in ``league.md`` is ``stats.cell_table`` of ``league.parquet``,
formatted by ``fmt_interval`` (a test recomputes them).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from neurotrack.workflows.league.catalog import LONG, shipped
from neurotrack.workflows.league.metrics import HEADLINE, METRICS, PREFIX
from neurotrack.workflows.league.stats import (
    SHIPPED,
    TUNED,
    against_best_classical,
    best_of,
    cell_table,
    headline,
    winners,
)
from neurotrack.workflows.league.tuning import TRAINING_CONDITIONS
from neurotrack.workflows.sweep.store import atomic_write

HEAD = HEADLINE.removeprefix(PREFIX)
EFFORT = ("error_peak", "settling_time", "iae", "effort_rms", "effort_peak", "saturation", "chattering")
ORACLE_MARK = " (oracle)"
DECADES = 2.0  # the heatmap's colour scale: 100× the best and worse look alike


def fmt(x: float) -> str:
    return "—" if not math.isfinite(x) else f"{x:.3g}"


def fmt_interval(rec: Any, metric: str = HEAD) -> str:
    """A cell as league.md prints it: ``median [low, high]``, or ``diverged k/n``."""
    if rec["diverged"]:
        return f"diverged {rec['diverged']}/{rec['n']}"
    med, lo, hi = rec[f"{metric}.median"], rec[f"{metric}.low"], rec[f"{metric}.high"]
    return fmt(med) if lo == hi == med or not math.isfinite(med) else f"{fmt(med)} [{fmt(lo)}, {fmt(hi)}]"


def write_outputs(out: Path, rows: pd.DataFrame, summary: dict[str, Any], plots: bool = True) -> list[Path]:
    parquet = out / "league.parquet"
    table = pa.Table.from_pandas(rows, preserve_index=False)
    atomic_write(parquet, lambda fh: pq.write_table(table, fh))
    cells = cell_table(rows)
    md = out / "league.md"
    atomic_write(md, lambda fh: fh.write(markdown(cells, summary).encode()))
    files = [parquet, md]
    if plots:
        files += [heatmap(cells, robot, out) for robot in sorted(cells["robot"].unique())]
    summary = {**summary, "winners": {" | ".join(k): v for k, v in winners(headline(cells)).items()}}
    js = out / "league.json"
    atomic_write(js, lambda fh: fh.write(json.dumps(summary, indent=2, default=str).encode()))
    return [*files, js]


def markdown(cells: pd.DataFrame, summary: dict[str, Any]) -> str:
    """The whole league.md (each pair ranked once, at its tuned gains where it has them: ``stats.headline``)."""
    spec = summary["spec"]
    every, cells = cells, headline(cells)
    tuned = bool((every["gains"] == TUNED).any())
    gains = (f"Gains: each pair's tuned ones where it has them ({_tuning_words(summary)}), its shipped ones "
             "otherwise (the `gains` column); the section *Tuned against shipped gains* sets the two side by side, "
             "on the training set and on what it held out." if tuned else "Gains: the shipped ones (untuned).")
    lines = ["# League", "", f"`{command_line(spec)}`", "",
             f"{cells['controller'].nunique()} laws on {cells['robot'].nunique()} robots, "
             f"{len(summary['conditions'])} conditions, references: {', '.join(_ordered(cells, 'reference'))}; "
             f"{spec['seeds']} seed(s) a cell, {summary['cells']} runs. Each cell: the median over seeds of the steady "
             "tracking RMS (`league.error_rms_steady`: position in m on the wheeled robots, joint angles in rad on "
             "the arms) with its bootstrap 95 % interval; **bold** the winner, declared only where its interval "
             "clears the runner-up's. " + gains + " The oracle is handed the true plant: listed for reference, never "
             "ranked.", "", "| condition | what it changes |", "| --- | --- |"]
    lines += [f"| {n} | {a} |" for n, a in summary["conditions"].items()]
    win = winners(cells)
    best_n, best_c = best_of(cells, "neural"), best_of(cells, "classical")
    conds = _ordered(cells, "condition")
    for plant in _ordered(cells, "robot"):
        lines += ["", f"## {plant}", ""]
        pc = cells[cells["robot"] == plant]
        for ref in _ordered(pc, "reference"):
            rc = pc[pc["reference"] == ref]
            lines += ["", f"### {plant} · {ref}", "", "| controller | family | gains | " + " | ".join(conds) + " |",
                      "| --- | --- | --- |" + " --- |" * len(conds)]
            for law in _ordered(rc, "controller"):
                lc = rc[rc["controller"] == law].set_index("condition")
                fam = lc["family"].iloc[0]
                texts = []
                for c in conds:
                    if c not in lc.index:
                        texts.append("n/a")
                        continue
                    t = fmt_interval(lc.loc[c])
                    texts.append(f"**{t}**" if win.get((plant, ref, c)) == law else t)
                name = law + (ORACLE_MARK if fam == "oracle" else "")
                lines.append(f"| {name} | {fam} | {lc['gains_from'].iloc[0]} | " + " | ".join(texts) + " |")
            ratio = []
            for c in conds:
                n, k = best_n.get((plant, ref, c)), best_c.get((plant, ref, c))
                ratio.append(f"{n[1] / k[1]:.3g}× ({n[0]} vs {k[0]})" if n and k and k[1] > 0 else "—")
            lines.append("| best neural ÷ best classical | | | " + " | ".join(ratio) + " |")
        lines += ["", f"Effort and transient on {plant}, condition nominal (medians):", "",
                  "| reference | controller | " + " | ".join(EFFORT) + " |", "| --- | --- |" + " --- |" * len(EFFORT)]
        nom = pc[pc["condition"] == conds[0]]
        for _, rec in nom.iterrows():
            lines.append(f"| {rec['reference']} | {rec['controller']} | "
                         + " | ".join(fmt(rec[f"{m}.median"]) for m in EFFORT) + " |")
    lines += neural_against_classical(cells)
    lines += long_run(cells)
    if tuned:
        lines += tuned_against_shipped(every, summary)
    if summary.get("not_applicable"):
        lines += ["", "## Not applicable", ""]
        lines += [f"- {k}: {v}" for k, v in sorted(summary["not_applicable"].items())]
    t, n = summary["times_s"], summary.get("workers", 1)
    lines += ["", f"Times: {t['total']:.0f} s in all, {t['compile']:.0f} s of it compiling (summed over {n} worker "
              f"processes); {summary['groups_computed']} groups computed, {summary['groups_resumed']} resumed.", ""]
    return "\n".join(lines)


def neural_against_classical(cells: pd.DataFrame) -> list[str]:
    """Each neural law against the best deployable classical law of each cell: where the network's law helps."""
    vs = against_best_classical(cells)
    if not len(vs):
        return []
    lines = ["", "## Each neural law against the best classical law", "",
             "Per robot and reference, each neural law's median steady error ÷ the best deployable classical law's "
             "in the same cell (below 1: the neural law tracks better), and in how many cells it is better, tied or "
             "worse (better/worse: the two intervals do not overlap).", "",
             "| law on robot | reference | " + " | ".join(_ordered(vs, "condition")) + " | better / tie / worse |",
             "| --- | --- |" + " --- |" * (vs["condition"].nunique() + 1)]
    for (plant, law, ref), g in vs.groupby(["robot", "controller", "reference"], sort=False):
        g = g.set_index("condition")
        texts = [("diverged" if g.loc[c, "verdict"] == "diverged" else f"{g.loc[c, 'ratio']:.3g}×")
                 if c in g.index else "—" for c in _ordered(vs, "condition")]
        n = g["verdict"].value_counts()
        lines.append(f"| {law} on {plant} | {ref} | " + " | ".join(texts)
                     + f" | {n.get('better', 0)} / {n.get('tie', 0)} / {n.get('worse', 0) + n.get('diverged', 0)} |")
    return lines


def long_run(cells: pd.DataFrame) -> list[str]:
    """The ``long`` condition's drift of the error and growth of the weight norms, per pair (medians, intervals)."""
    lc = cells[cells["condition"] == LONG]
    if not len(lc):
        return []
    lines = ["", "## Drift over the long run", "",
             "Under `long` (600 s on the pair's own reference): `league.drift`, the error's RMS over the last tenth of "
             "the run ÷ over its second tenth (above 1: it grows), and `league.weight_growth`, the same ratio of the "
             "learned weights' norms (— where the law records none).", "",
             "| robot | controller | drift | weight growth |", "| --- | --- | --- | --- |"]
    for _, rec in lc.iterrows():
        lines.append(f"| {rec['robot']} | {rec['controller']} | {fmt_interval(rec, 'drift')} | "
                     f"{fmt_interval(rec, 'weight_growth')} |")
    return lines


def _tuning_words(summary: dict[str, Any]) -> str:
    meta = summary.get("tuning_meta", {})
    made = f"`{meta['command']}` at {meta.get('commit', 'unknown')}" if meta.get("command") else "a tuned-gains file"
    return f"{made}: the same budget of trials for every pair on the training set"


def _versus(t: Any, s: Any) -> str:
    """'better', 'worse' or 'tie' of a tuned cell against the shipped one (a diverged side loses; the intervals
    decide otherwise)."""
    if t["diverged"] or s["diverged"]:
        return "tie" if t["diverged"] and s["diverged"] else "worse" if t["diverged"] else "better"
    if t[f"{HEAD}.high"] < s[f"{HEAD}.low"]:
        return "better"
    return "worse" if t[f"{HEAD}.low"] > s[f"{HEAD}.high"] else "tie"


def tuned_vs_shipped(cells: pd.DataFrame) -> pd.DataFrame:
    """Each cell run at both gains, side by side (the shipped side's columns suffixed ``_s``), with ``ratio`` = the
    median steady error tuned ÷ shipped, ``train`` (a training cell: the paper's reference under a training
    condition) and ``ok`` (neither side diverged)."""
    key = ["robot", "controller", "reference", "condition"]
    both = cells[cells["gains"] == TUNED].merge(cells[cells["gains"] == SHIPPED], on=key, suffixes=("", "_s"))
    return both.assign(ratio=both[f"{HEAD}.median"] / both[f"{HEAD}.median_s"],
                       train=both["reference"].eq("paper") & both["condition"].isin(TRAINING_CONDITIONS),
                       ok=(both["diverged"] == 0) & (both["diverged_s"] == 0))


def tuned_against_shipped(cells: pd.DataFrame, summary: dict[str, Any]) -> list[str]:
    """Per pair with tuned gains: the training objective before and after (what the study saw), and the league's
    median steady error tuned ÷ shipped on the training conditions (fresh seeds) and on the held-out cells (every
    other reference and condition): overfitting shows as a gain in training that the held-out cells lose."""
    studies = summary.get("tuning", {})
    lines = ["", "## Tuned against shipped gains", "",
             "Training objective J (what the study minimized, \"diverged\" where a training run diverged: "
             + summary.get("tuning_meta", {}).get("objective", "")
             + ") at the shipped gains and at the tuned ones; then the league's median steady error at the tuned "
             "gains ÷ at the shipped ones (below 1: tuning helped), as the median over the cells of the training "
             f"conditions ({', '.join(TRAINING_CONDITIONS)} on the paper's reference, fresh seeds) and over the "
             "held-out cells (every other reference and condition), and in how many held-out cells the tuned gains "
             "are better, tied or worse (the intervals; a diverged side loses).", "",
             "| law on robot | trials | training J: shipped → tuned | training conditions: tuned ÷ shipped | "
             "held-out: tuned ÷ shipped | held-out better / tie / worse |", "| --- | --- | --- | --- | --- | --- |"]
    for (robot, law), g in tuned_vs_shipped(cells).groupby(["robot", "controller"], sort=True):
        st = studies.get(f"{law}@{robot}", {})
        train, ratio, ok = g["train"], g["ratio"], g["ok"]
        verdicts = [_versus(_side(r, ""), _side(r, "_s")) for _, r in g[~train].iterrows()]
        j = f"{_objective(st['training_shipped'])} → {_objective(st['training_tuned'])}" if st else "—"
        lines.append(f"| {law} on {robot} | {st.get('trials', '—')} | {j} | {_median(ratio[train & ok])} | "
                     f"{_median(ratio[~train & ok])} | {verdicts.count('better')} / {verdicts.count('tie')} / "
                     f"{verdicts.count('worse')} of {len(verdicts)} |")
    return lines


def _objective(j: float) -> str:
    return "diverged" if j == math.inf else fmt(j)


def _side(rec: Any, suffix: str) -> dict[str, Any]:
    return {k: rec[k + suffix] for k in ("diverged", f"{HEAD}.low", f"{HEAD}.high")}


def _median(values: pd.Series) -> str:
    v = values[np.isfinite(values)]
    return f"{fmt(float(np.median(v)))}×" if len(v) else "—"


def command_line(spec: dict[str, Any]) -> str:
    parts = ["neurotrack league"]
    for key, opt in (("plants", "--plants"), ("controllers", "--controllers"), ("conditions", "--conditions"),
                     ("references", "--references")):
        if spec.get(key):
            parts.append(f"{opt} {','.join(spec[key])}")
    parts += [f"--condition '{c}'" for c in spec.get("user_conditions", ())]
    parts += [f"--reference '{r}'" for r in spec.get("user_references", ())]
    parts.append(f"--seeds {spec['seeds']}")
    if spec.get("seed"):
        parts.append(f"--seed {spec['seed']}")
    if spec.get("quick"):
        parts.append("--quick")
    if spec.get("tune"):
        parts.append(f"--tune --budget {spec['budget']}")
    if spec.get("gains", "both") != "both":
        parts.append(f"--gains {spec['gains']}")
    return " ".join(parts) + " --out DIR"


def _ordered(df: pd.DataFrame, col: str) -> list[str]:
    """The column's values in the catalog's order (conditions and references as shipped, the user's after), else
    as they come."""
    seen = list(dict.fromkeys(df[col].tolist()))
    if col not in ("condition", "reference"):
        return seen
    cat = shipped()
    known = list(cat.conditions if col == "condition" else cat.references)
    return [n for n in known if n in seen] + [n for n in seen if n not in known]


def heatmap_name(robot: str) -> str:
    return f"heatmap-{robot.replace(':', '--')}.png"


def heatmap(cells: pd.DataFrame, plant: str, out: Path) -> Path:
    """Controllers × (reference · condition): log10 of the median steady error over the column's best
    deployable one (0, dark: the best; grey: diverged or not applicable), each cell annotated with its median."""
    from neurotrack.results.plotting import plt  # the headless backend, selected there

    cells = headline(cells)
    pc = cells[cells["robot"] == plant]
    cols = [(r, c) for r in _ordered(pc, "reference") for c in _ordered(pc, "condition")]
    laws = _ordered(pc, "controller")
    grid = np.full((len(laws), len(cols)), np.nan)
    for j, (r, c) in enumerate(cols):
        col = pc[(pc["reference"] == r) & (pc["condition"] == c)]
        ok = col[(col["diverged"] == 0) & (col["family"] != "oracle")][f"{HEAD}.median"]
        best = ok.min() if len(ok) else math.nan
        for _, rec in col.iterrows():
            if rec["diverged"] == 0 and best > 0:
                grid[laws.index(rec["controller"]), j] = math.log10(rec[f"{HEAD}.median"] / best)
    fig, ax = plt.subplots(figsize=(max(6.0, 2.6 + 0.5 * len(cols)), max(3.0, 1.6 + 0.36 * len(laws))))
    im = ax.imshow(np.ma.masked_invalid(np.minimum(grid, DECADES)), cmap="viridis", aspect="auto", vmin=0.0,
                   vmax=DECADES)
    ax.set_facecolor("0.85")
    for j, (r, c) in enumerate(cols):  # each cell's median, or why it has none
        col = pc[(pc["reference"] == r) & (pc["condition"] == c)].set_index("controller")
        for i, law in enumerate(laws):
            if law in col.index:
                rec = col.loc[law]
                text = "div" if rec["diverged"] else fmt(rec[f"{HEAD}.median"])
                light = not np.isfinite(grid[i, j]) or grid[i, j] < 0.5 * DECADES
                ax.text(j, i, text, ha="center", va="center", fontsize=5.5, color="k" if not light else "w")
    ax.set_xticks(range(len(cols)), [f"{r} · {c}" for r, c in cols], rotation=60, ha="right", fontsize=7)
    ax.set_yticks(range(len(laws)), [law + (ORACLE_MARK if (pc[pc["controller"] == law]["family"] == "oracle").any()
                                            else "") for law in laws], fontsize=7)
    fig.colorbar(im, ax=ax, label="log10(error ÷ best)", fraction=0.03, pad=0.01)
    ax.set_title(f"{plant}: median steady error (dark: the best deployable law; grey: diverged)", fontsize=8)
    fig.tight_layout()
    path = out / heatmap_name(plant)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["METRICS", "claims", "fmt_interval", "markdown", "write_outputs"]


def claims(cells: pd.DataFrame) -> str:
    """The README's quote of a league: each neural law on each plant against the best deployable classical law of
    each cell — in how many cells it is better, tied or worse, the median ratio, and the nominal cell on the
    plant's own reference."""
    vs = against_best_classical(headline(cells))
    lines = ["| neural law on robot | cells better / tie / worse than the best classical | median ratio | "
             "own reference, nominal |", "| --- | --- | --- | --- |"]
    for (plant, law), g in vs.groupby(["robot", "controller"], sort=True):
        n = g["verdict"].value_counts()
        finite = g["ratio"][np.isfinite(g["ratio"])]
        nom = g[(g["reference"] == "paper") & (g["condition"] == "nominal")]
        own = (f"{nom['ratio'].iloc[0]:.3g}× vs {nom['classical'].iloc[0]} ({nom['verdict'].iloc[0]})"
               if len(nom) and np.isfinite(nom["ratio"].iloc[0]) else "diverged" if len(nom) else "—")
        lines.append(f"| {law} on {plant} | {n.get('better', 0)} / {n.get('tie', 0)} / "
                     f"{n.get('worse', 0) + n.get('diverged', 0)} of {len(g)} | "
                     f"{fmt(float(np.median(finite))) if len(finite) else '—'}× | {own} |")
    lines += ["", "Ratio: the neural law's median steady error ÷ the best classical law's in the same cell (below 1: "
              "the network's law tracks better); better/worse: the bootstrap intervals do not overlap; a diverged "
              "run counts as worse. The oracle is not among the classical laws.", ""]
    return "\n".join(lines)
