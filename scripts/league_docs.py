"""Run the default league at the shipped gains and write docs/league.md, docs/league/ and the README's quote.

    python scripts/league_docs.py [--out DIR] [--long DIR] [--no-run]   # DIR: a league's directory, resumed
                                                                        # (default .league-cache/default, /long)

docs/league.md is the command's league.md under a header naming the command and the commit; docs/league/ keeps
league.parquet (every number of the page is recomputed from it by tests/test_docs_league.py), league.json and
the heatmaps; the README's and docs/ablations.md's blocks between ``<!-- league: ... -->`` and ``<!-- /league -->``
are ``outputs.claims`` of the same rows. The ``long`` condition (600 s runs: the drift of the error and the growth
of the weights) is a league of its own, ``LONG_ARGS`` into ``--long DIR``, each pair once at the gains the tables
rank it at; its page's section ("Drift over the long run") follows, recomputed from docs/league/long.parquet.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
INTRO = """
## How to read it

- **Robots**: each distinct plant of the bundled scenarios (the two differential drives of the MLP and
  dynamic-NN papers are two robots), running from its first scenario, which fixes its own reference (`paper`)
  and the run's settings. **Pairs**: every law that robot's scenario builds with (`neurotrack list --pairs`).
  **Gains**: each pair twice — at its shipped gains (the law's own scenario on that robot where there is one, its
  paper's; the law's defaults elsewhere) and at its tuned gains (`src/neurotrack/workflows/league/tuned.toml`,
  made by `neurotrack league --tune`: the same budget of 32 Optuna trials for every pair, each gain a decade
  either side of its shipped value, on the training set — the pair's own reference under `nominal` and
  `wrong-model`, seeds of their own — minimizing the steady RMS with a price on the time an input spends at its
  limit). The tables rank each pair once, at its tuned gains; *Tuned against shipped gains* sets the two side by
  side on the training conditions and on the held-out cells (every other reference and condition, none of which
  the study saw), so overfitting shows.
- **Conditions** (`src/neurotrack/workflows/league/conditions.toml`) are written in the plants' uncertainty roles
  (`Plant.uncertain_keys`: mass, inertia, gravity, viscous, coulomb, disturbance, step, limit, initial), so each
  means the same on every robot; a role a robot lacks is left out and its rows say so (`notes` in `league.parquet`:
  the arm's point masses have no inertia of their own, Fukao's wheeled robot has no friction, the pendulum no
  Coulomb friction; `saturation` tightens the robot's own actuator limits, which every robot but the dynamic-NN
  paper's declares: there it sets them). Peaks ("20 % of the peak torque") are the oracle's steady-window peak force
  and input on the nominal robot and that reference. `wrong-model` moves only what the law's model holds: a law that
  reads no model is not hurt by a wrong one, and the oracle has none. Every run starts 0.05 (m or rad) off in each
  coordinate, drawn per seed; `disturbance` is the plant's own sinusoid and a step of as much from t = 5 s
  (`plants.step_disturbance`). A peak term applies only to a key in the coordinates it was measured in (the Mecanum
  robot's per-wheel Coulomb friction gets ×3 alone), and a limit is never looser than the robot's own.
- **The Mecanum robot runs near its supply**: the paper's path takes 11.1 of its 12 V, and its peak force there (295
  N in x and y, the motors' back-EMF included) makes "20 % of the peak" (the sinusoid and the step) a disturbance no
  law rejects within 12 V: on that path every law ends <<MECANUM_RANGE>> m off, the oracle <<MECANUM_ORACLE>> m. That
  cell measures the robot, not the laws; on the league's slower paths most tuned laws reject the same condition to
  millimetres.
- **Times**: the line above is the last run into the league's directory: this league, every group computed
  (nothing resumed, the programs compiled but for what the program store kept), two worker processes on 2 cores,
  2026-12-25 (a job a plant class and law as the engine runs it: a pair's shipped and tuned groups, computed torque
  and its oracle, a law on the two differential drives, in the same batches, `run.run_job`). The tuned gains it
  runs were made by `--tune` (2026-12-24, on the robots with their torque limits): 1548 s
  for the 67 studies (32 trials × 6 training runs each). The shipped gains alone, cold, took 1440 s before the
  engine's loops held one copy of their body (2026-12-23; docs/benchmarks.md); a rerun resumes every study and
  group whose inputs did not change.
- **What the tuning shows**: tuned alike, the classical laws gain the most (a decade or two of steady error on most
  robots), and the tuned `<<LEAD>>` has the lowest median in <<LOWEST>>; no
  neural law beats the best tuned classical law on its own robot at nominal (the block in the README and
  docs/ablations.md). Before the robots had torque limits the observer had the lowest median in 125 columns: a tuned
  gain could buy a decade with a transient of kN m, which the limits now refuse. Overfitting is visible where the
  training set is narrow: on the dynamic-NN paper's robot (`diffdrive:wmr-dnn-indirect`, the one robot without a
  limit) the tuned PID and observer reach <<OVERFIT_TRAIN>> of the shipped gains' error on the training conditions
  and <<OVERFIT_HELD>> of it on the held-out cells (medians, tuned ÷ shipped). `dnn-identifier` identifies, it
  does not track: its gains move nothing the objective sees.
- **Add your own**: `--condition heavy:truth.mass.scale=2,truth.inertia.scale=2` (roles) or
  `--condition noisy:sim.mode=sampled,sim.noise_std=0.01` (any scenario key), and `--reference FILE.toml` with
  forms in `references.toml`'s format (a path form and a joint form reach every pair; a reference asked for that
  fits none of the league's pairs is refused in one line, exit 2, and one that fits some robots only runs on those,
  `league.json`'s `not_applicable` saying why not on the others).
- **References** (`references.toml`): the first form that builds is used (a path on the wheeled robots, joint
  space on the arm and the pendulum); each runs 40 s, the paper's reference its scenario's own length.
- **Cells**: median over seeds of `league.error_rms_steady` (metres of position on the wheeled robots, radians of
  the joint angles on the arm and the pendulum), bootstrap 95 % interval (scipy.stats, percentile method). Seeds
  that agree to every digit (a deterministic steady state after the seeded start) give no interval. A cell with a
  diverged seed reads `diverged k/n` and never wins; **bold** is a winner whose interval clears the runner-up's.
  `league.parquet` holds every run's full result-set row (each signal's RMS, peak, settling time, IAE, effort
  RMS and peak, saturation share, chattering), and `league.json` the peaks and what did not apply.
"""
LONG_ARGS = ["--conditions", "long", "--gains", "tuned", "--seeds", "3"]
BLOCK = re.compile(r"(<!-- league:[^\n]*-->\n)(.*?)(<!-- /league -->)", re.DOTALL)


def commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _ratio(x: float) -> str:
    return f"{x:.2g}×"


def facts(cells: pd.DataFrame) -> dict[str, str]:
    """The figures the prose above quotes, computed from the league's cells (nothing pasted)."""
    from neurotrack.workflows.league.outputs import tuned_vs_shipped
    from neurotrack.workflows.league.stats import HEADLINE, PREFIX, headline

    m = HEADLINE.removeprefix(PREFIX)
    head = headline(cells)
    ranked = head[(head["family"] != "oracle") & (head["diverged"] == 0) & head[f"{m}.median"].notna()]
    best = ranked.sort_values(f"{m}.median", kind="stable").groupby(["robot", "reference", "condition"]).head(1)
    counts = best["controller"].value_counts()
    lead, rest = str(counts.index[0]), ", ".join(f"`{c}` {n}" for c, n in counts.iloc[1:6].items())
    lowest = f"{counts.iloc[0]} of the {len(best)} (robot, reference, condition) columns (then {rest})"
    mec = head[(head["robot"] == "mecanum") & (head["reference"] == "paper") & (head["condition"] == "disturbance")]
    laws = mec[mec["family"] != "oracle"][f"{m}.median"]
    both = tuned_vs_shipped(cells)
    both = both[(both["robot"] == "diffdrive:wmr-dnn-indirect") & both["ok"]]
    med = {(law, t): float(g["ratio"].median()) for (law, t), g in both.groupby(["controller", "train"])}
    return {"LEAD": lead, "LOWEST": lowest, "MECANUM_RANGE": f"{laws.min():.2g}–{laws.max():.2g}",
            "MECANUM_ORACLE": f"{float(mec[mec['family'] == 'oracle'][f'{m}.median'].iloc[0]):.2g}",
            "OVERFIT_TRAIN": f"{_ratio(med['pid', True])} and {_ratio(med['computed-torque-dob', True])}",
            "OVERFIT_HELD": f"{_ratio(med['pid', False])} and {_ratio(med['computed-torque-dob', False])}"}


def intro(cells: pd.DataFrame) -> str:
    text = INTRO
    for name, value in facts(cells).items():
        text = text.replace(f"<<{name}>>", value)
    return text


GROWING = 2.0   # a median ratio above this over 600 s: the error (or the weights) still growing


def _listed(cells: pd.DataFrame, metric: str, above: float, col: str = "median") -> str:
    hit = cells[cells[f"{metric}.{col}"] > above].sort_values(f"{metric}.{col}", ascending=False, kind="stable")
    return ", ".join(f"`{r['controller']}` on {r['robot']} ({r[f'{metric}.{col}']:.3g}×)"
                     for _, r in hit.iterrows()) or "none"


def long_section(rows: Path) -> str:
    """The long league's section: its command line, what its table shows (computed from its rows), then
    ``outputs.long_run`` of its rows."""
    from neurotrack.workflows.league.outputs import long_run
    from neurotrack.workflows.league.stats import cell_table

    cells = cell_table(pd.read_parquet(rows))
    lines = long_run(cells)
    laws = cells[cells["family"] != "oracle"]
    said = [f"`neurotrack league {' '.join(LONG_ARGS)} --out DIR` (docs/league/long.parquet): each pair once, at the "
            "gains the tables above rank it at, 600 s on its own robot's reference, nominal.", "",
            f"- **The error still grows** (median drift above {GROWING:g}): {_listed(laws, 'drift', GROWING)}.",
            f"- **The weights still grow** (median growth above {GROWING:g}): "
            f"{_listed(laws, 'weight_growth', GROWING)}.",
            f"- **A seed that runs away** (the interval's upper end above 10): {_listed(laws, 'drift', 10, 'high')}; "
            f"its weights: {_listed(laws, 'weight_growth', 10, 'high')}.",
            f"- Everywhere else the error over the last minute is at most {GROWING:g} times the second minute's "
            "(below 1: it still shrinks).", ""]
    return "\n".join([*lines[:3], *said, *lines[3:]]) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=ROOT / ".league-cache" / "default")
    ap.add_argument("--long", type=Path, default=ROOT / ".league-cache" / "long")
    ap.add_argument("--no-run", action="store_true", help="use the DIRs as they are (finished leagues)")
    args = ap.parse_args()
    if not args.no_run:
        subprocess.run([sys.executable, "-m", "neurotrack.cli", "league", "--out", str(args.out)], check=True)
        subprocess.run([sys.executable, "-m", "neurotrack.cli", "league", *LONG_ARGS, "--out", str(args.long)],
                       check=True)
    from neurotrack.workflows.league.outputs import claims
    from neurotrack.workflows.league.stats import cell_table

    target = DOCS / "league"
    target.mkdir(exist_ok=True)
    for name in ("league.parquet", "league.json"):
        shutil.copy2(args.out / name, target / name)
    shutil.copy2(args.long / "league.parquet", target / "long.parquet")
    import json

    from neurotrack.workflows.league.outputs import heatmap, markdown

    rows = pd.read_parquet(target / "league.parquet")
    cells = cell_table(rows)
    for old in target.glob("heatmap-*.png"):
        old.unlink()
    for robot in sorted(cells["robot"].unique()):
        heatmap(cells, robot, target)
    summary = json.loads((target / "league.json").read_text())
    body = markdown(cells, summary)  # = the command's league.md
    ran = summary.get("commit") or summary.get("tuning_meta", {}).get("commit") or commit()
    header = (f"<!-- made by python scripts/league_docs.py from a league run at commit {ran}: the output of the "
              "command below; every number is recomputed from docs/league/league.parquet by "
              "tests/test_docs_league.py -->\n\n")
    images = "\n".join(f"![{p.stem}](league/{p.name})" for p in sorted(target.glob("heatmap-*.png")))
    (DOCS / "league.md").write_text(header + body + intro(cells) + long_section(target / "long.parquet")
                                    + "\n## Heatmaps\n\n" + images + "\n")
    block = claims(cells)
    for path in (ROOT / "README.md", DOCS / "ablations.md"):
        text = path.read_text()
        if BLOCK.search(text) is None:
            print(f"{path.name}: no <!-- league: --> block; not rewritten", file=sys.stderr)
            continue
        path.write_text(BLOCK.sub(lambda m: m.group(1) + block + m.group(3), text, count=1))
    print(f"wrote {DOCS / 'league.md'}, {target}/ and the league blocks")
    return 0


if __name__ == "__main__":
    sys.exit(main())
