"""Gain tuning: Optuna studies evaluated as vmapped batches, and gradients through the simulation.

    neurotrack tune wmr-mlp-computed-torque --trials 200 --out runs/tune        # the scenario's [tune] table
    neurotrack tune wmr-mlp-computed-torque --param "controller.gains.K4=loguniform(0.1,100)" \\
        --robust "plant.mass=uniform(8,12)" --robust-samples 16 --risk cvar90 --method grad --out runs/g

``spec`` is what defines a study (the scenario's ``[tune]`` table fills what the command line does not
give), ``space`` parses ``--param``, ``objective`` scores runs and reduces them over the robust set,
``setup`` checks it all against the scenario, ``candidates`` turns a candidate and a robust sample into a
run's scenario, ``evaluate`` runs them as fixed-size ``run_batch`` calls (``distributed``: on Dask),
``study`` is the Optuna backend (batches, rungs, resume), ``differentiable`` and ``grad`` the gradient
backend, ``holdout`` the held-out check, ``outputs`` the files, ``run`` the whole workflow.
"""

from neurotrack.workflows.tune.run import TuneOutcome, default_out, tune
from neurotrack.workflows.tune.setup import TuneSetup
from neurotrack.workflows.tune.spec import TuneSpec

__all__ = ["TuneOutcome", "TuneSetup", "TuneSpec", "default_out", "tune"]
