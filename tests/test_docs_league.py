"""docs/league.md is the league command's page of docs/league/league.parquet, and the README's and
docs/ablations.md's league blocks are ``outputs.claims`` of the same rows: every number recomputed from the rows."""

from __future__ import annotations

import functools
import json
import re
import sys
from pathlib import Path

import pandas as pd

from neurotrack.workflows.league.outputs import claims, long_run, markdown
from neurotrack.workflows.league.stats import cell_table

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "league"
BLOCK = re.compile(r"<!-- league:[^\n]*-->\n(.*?)<!-- /league -->", re.DOTALL)


@functools.cache  # the committed rows' cells, computed once for the module's tests
def _cells() -> pd.DataFrame:
    return cell_table(pd.read_parquet(DATA / "league.parquet"))


def test_docs_league_md_is_the_commands_page_of_the_committed_rows():
    summary = json.loads((DATA / "league.json").read_text())
    page = (ROOT / "docs" / "league.md").read_text()
    assert markdown(_cells(), summary) in page
    assert summary["spec"]["quick"] is False  # the default league, not --quick
    for name in re.findall(r"\]\(league/(heatmap-[^)]+\.png)\)", page):
        assert (DATA / name).is_file(), name


def test_the_default_league_covers_every_robot_condition_and_reference():
    cells = _cells()
    assert cells["robot"].nunique() == 6
    assert set(cells["condition"]) == {"nominal", "payload", "friction", "wrong-model", "disturbance", "sensing",
                                       "saturation"}
    assert set(cells["reference"]) == {"paper", "circle", "figure-eight", "varying-speed", "step"}


def test_the_readme_and_ablations_quote_the_league():
    block = claims(_cells())
    for path in (ROOT / "README.md", ROOT / "docs" / "ablations.md"):
        m = BLOCK.search(path.read_text())
        assert m is not None, f"{path.name} has no league block"
        assert m.group(1) == block, f"{path.name}: rerun python scripts/league_docs.py"


def test_the_long_runs_section_is_the_long_leagues_rows():
    rows = pd.read_parquet(DATA / "long.parquet")
    assert set(rows["condition"]) == {"long"} and set(rows["reference"]) == {"paper"}
    assert rows["robot"].nunique() == 6 and (rows.groupby("pair").size() == 3).all()  # each pair once, 3 seeds
    page = (ROOT / "docs" / "league.md").read_text()
    assert "\n".join(long_run(cell_table(rows))[3:]) in page   # the table, from the rows alone
    sys.path.insert(0, str(ROOT / "scripts"))
    from league_docs import long_section

    assert long_section(DATA / "long.parquet") in page        # and its findings, computed from the same rows
