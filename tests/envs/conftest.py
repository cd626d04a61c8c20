"""The scenario's own sampled run, shared by the environments' tests."""

from __future__ import annotations

import pytest
from env_rollouts import NAME, T_FINAL


@pytest.fixture(scope="session")
def sampled_run():
    """The scenario's own sampled run over T_FINAL, recorded at every controller period."""
    import neurotrack as nt

    sc = nt.load_scenario(NAME, ["sim.mode=sampled"])
    st = sc.loop.sim.sample_time
    return nt.run_scenario(NAME, ["sim.mode=sampled", f"sim.sample_time={st}", f"sim.t_final={T_FINAL}",
                                  f"sim.record_dt={st}"])
