"""Run a scenario's controller outside the simulator: ``ControllerRuntime`` (one call per sample period).

    from neurotrack.runtime import ControllerRuntime
    rt = ControllerRuntime.from_scenario("wmr-mlp-computed-torque", ["controller.gains.K4=2"])
    u = rt.step({"x": 0.0, "y": 0.0, "theta": 0.0, "v": 0.0, "omega": 0.0}, t=0.0)
"""

from neurotrack.runtime.controller_runtime import ControllerRuntime

__all__ = ["ControllerRuntime"]
