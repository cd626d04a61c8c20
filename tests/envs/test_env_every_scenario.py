"""Every bundled scenario: a zero residual reproduces its sampled run, and its env passes check_env (slow)."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from env_rollouts import rollout
from gymnasium.utils.env_checker import check_env

import neurotrack as nt
from neurotrack.envs import TrackingEnv, env_id

# wmr-dnn-indirect's fast identifier diverges in sampled mode at the default 10 ms, in the run as in the env
SAMPLE = {"wmr-dnn-indirect": 0.001, "wmr-dnn-indirect-paper-gains": 0.001}
T = 0.5


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n, _ in nt.list_scenarios() if not n.endswith("-tuned")])  # -tuned: other gains
def test_every_scenario_zero_residual_is_its_sampled_run_and_passes_check_env(name):
    st = SAMPLE.get(name, nt.load_scenario(name).loop.sim.sample_time)
    over = [f"sim.t_final={T}", f"sim.sample_time={st}"]
    res = nt.run_scenario(name, ["sim.mode=sampled", f"sim.record_dt={st}", *over])
    assert not res.diverged
    env = TrackingEnv(name, overrides=over)
    plant = env.functional.episodes.base.loop.plant
    ro = rollout(env, [np.zeros(len(plant.input_names))] * 100000)
    assert ro["truncated"][-1]
    np.testing.assert_allclose(ro["x"], np.stack([res[n] for n in plant.state_names], 1), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ro["u"], np.stack([res[n] for n in plant.input_names], 1)[:-1], rtol=1e-12,
                               atol=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(gymnasium.make(env_id(name), overrides=over).unwrapped)
