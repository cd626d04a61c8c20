"""neurotrack: neuro-adaptive trajectory-tracking control in JAX.

The core API every workflow (compare, sweep, identify, replay, bench) is built on::

    import neurotrack as nt
    sc = nt.load_scenario("wmr-torque-rbf", ["plant.mass_platform=40"])   # the robot heavier, the belief not
    res = nt.run_scenario(sc)                                             # a Result: signals, metrics, files
    runs = nt.run_batch([sc, nt.load_scenario("wmr-torque-rbf")])         # one vmapped program
    table = nt.ResultSet([("heavier", runs[0]), ("nominal", runs[1])]).to_pandas()

Importing it changes nothing global: the XLA host settings are applied by ``configure()``, which the
engine calls before JAX starts (call it yourself first if your program starts JAX before running
neurotrack), and each run chooses its own precision (``sim.precision``).
"""

from neurotrack.host import configure
from neurotrack.result_set import ResultSet
from neurotrack.results import Result
from neurotrack.runner import run_batch, run_scenario
from neurotrack.scenarios import Scenario, list_scenarios, load_scenario

__version__ = "0.1.0"

__all__ = ["Result", "ResultSet", "Scenario", "__version__", "configure", "list_scenarios", "load_scenario",
           "run_batch", "run_scenario"]
