"""``neurotrack ablate``: does the network do the work? A controller's standard ablations side by side.

Each controller declares its ablations (``Controller.ablations``: ``learning-off``, ``network-removed``,
``robust-off``, ``adaptation-off``, ``baseline``, and any of its own), so a new controller gets the study for
free. ``ablate`` runs them, with ``full``, at every uncertainty level (``levels``: nominal, unmodelled
dynamics × K, the controller's model ± P % wrong in mass and inertia) and ``--robust N`` drawn samples per
cell, as few vmapped batches as the structures allow, and reports the network contribution
= error(learning-off) / error(full) per level.
"""

from neurotrack.workflows.ablate.levels import DEFAULT_LEVELS, Level, parse_level, parse_levels
from neurotrack.workflows.ablate.markdown import markdown_tables
from neurotrack.workflows.ablate.plan import AblationPlan, Cell, make_plan
from neurotrack.workflows.ablate.run import ablate, run_plan
from neurotrack.workflows.ablate.table import Ablation

__all__ = ["DEFAULT_LEVELS", "Ablation", "AblationPlan", "Cell", "Level", "ablate", "make_plan",
           "markdown_tables", "parse_level", "parse_levels", "run_plan"]
