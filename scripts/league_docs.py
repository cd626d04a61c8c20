"""Run the default league at the shipped gains and write docs/league.md, docs/league/ and the README's quote.

    python scripts/league_docs.py [--out DIR] [--quick]     # DIR: the league's directory, resumed (default
                                                            # .league-cache/default)

docs/league.md is the command's league.md under a header naming the command and the commit; docs/league/ keeps
league.parquet (every number of the page is recomputed from it by tests/test_docs_league.py), league.json and
the heatmaps; the README's and docs/ablations.md's blocks between ``<!-- league: ... -->`` and ``<!-- /league -->``
are ``outputs.claims`` of the same rows.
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
BLOCK = re.compile(r"(<!-- league:[^\n]*-->\n)(.*?)(<!-- /league -->)", re.DOTALL)


def commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=ROOT / ".league-cache" / "default")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    cmd = [sys.executable, "-m", "neurotrack.cli", "league", "--out", str(args.out)] + (["--quick"] if args.quick
                                                                                          else [])
    subprocess.run(cmd, check=True)
    from neurotrack.workflows.league.outputs import claims
    from neurotrack.workflows.league.stats import cell_table

    target = DOCS / "league"
    target.mkdir(exist_ok=True)
    for name in ("league.parquet", "league.json", *[p.name for p in args.out.glob("heatmap-*.png")]):
        shutil.copy2(args.out / name, target / name)
    body = (args.out / "league.md").read_text()
    header = (f"<!-- made by python scripts/league_docs.py at commit {commit()}: the output of the command below; "
              "every number is recomputed from docs/league/league.parquet by tests/test_docs_league.py -->\n\n")
    images = "\n".join(f"![{p.stem}](league/{p.name})" for p in sorted(target.glob("heatmap-*.png")))
    (DOCS / "league.md").write_text(header + body + "\n## Heatmaps\n\n" + images + "\n")
    block = claims(cell_table(pd.read_parquet(target / "league.parquet")))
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
