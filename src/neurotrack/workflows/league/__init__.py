"""``neurotrack league``: which controller for which robot, under what — every valid pair, the classical
baselines included, over named conditions × references × seeds, with bootstrap intervals and a winner only
where it is clear. Conditions and references ship as TOML (``conditions.toml``, ``references.toml``) written in
the plants' uncertainty roles, so that each means the same on every plant.
"""

from neurotrack.workflows.league.plan import plan
from neurotrack.workflows.league.run import LeagueOutcome, run_league
from neurotrack.workflows.league.spec import LeagueSpec, resolve

__all__ = ["LeagueOutcome", "LeagueSpec", "plan", "resolve", "run_league"]
