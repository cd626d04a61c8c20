"""The engine: batched equals single, sampled at a tiny period equals continuous, divergence stops cleanly."""

from __future__ import annotations

import dataclasses
import importlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack.controllers.base import Controller
from neurotrack.description import param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.plants.base import Plant
from neurotrack.references.paths import Line
from neurotrack.registry import register
from neurotrack.results.result import Result
from neurotrack.results.runner import run_scenario
from neurotrack.scenarios import load_scenario
from neurotrack.sim import ClosedLoop, SimSettings, simulate

SHORT = ["sim.t_final=3.0", "sim.record_dt=0.01"]


@pytest.mark.slow
def test_sampled_at_tiny_period_equals_continuous():
    cont = run_scenario("wmr-mlp-computed-torque", SHORT)

    def gap(period: float) -> float:
        samp = run_scenario("wmr-mlp-computed-torque", [*SHORT, "sim.mode=sampled", f"sim.dt={period}",
                                                         f"sim.sample_time={period}"])
        return max(np.max(np.abs(samp[n] - cont[n])) for n in ("x", "y", "theta", "v", "omega"))

    fine, coarse = gap(2.5e-4), gap(1e-3)
    # zero-order hold with Euler controller updates converges to the continuous loop at first order
    assert fine < 1e-3
    assert 2.5 < coarse / fine < 6.0


def test_sampled_mode_holds_the_input():
    res = run_scenario("wmr-mlp-computed-torque", ["sim.t_final=1.0", "sim.mode=sampled", "sim.sample_time=0.05",
                                                   "sim.record_dt=0.05"])
    assert res.t[1] - res.t[0] == pytest.approx(0.05)
    assert len(res.t) == 21


@register("plant", "test-exploding")
@system
class Exploding(Plant):
    """ẋ = a·x²: finite-time blow-up at t = 1/(a x0)."""

    a: float = param(1.0)
    state_names = ("x",)
    input_names = ("u",)
    tracked_names = ("x",)

    def initial_state(self):
        return jnp.ones(1)

    def dynamics(self, x, u, t):
        return self.a * x**2 + u

    def tracking_errors(self, x, ref):
        return {"x": -x[0]}


@register("controller", "test-zero")
@system
class Zero(Controller):
    def initial_state(self, y0):
        return {}

    def step(self, c, y, ref):
        return jnp.zeros(1), {}, {}


def test_divergence_is_detected_and_the_run_keeps_what_it_had():
    loop = ClosedLoop(plant=Exploding(a=0.5), controller=Zero(), reference=Line(),
                      sim=SimSettings(t_final=5.0, dt=1e-3, record_dt=0.01))
    raw = simulate(loop)

    sc = type("Sc", (), {"name": "exploding", "loop": loop, "to_toml": lambda self: ""})()
    res = Result.from_raw(raw, sc)
    assert res.diverged
    assert 1.9 < res.t_diverged < 2.05          # blow-up at t = 2
    assert np.all(np.isfinite(res["x"])) and res.t[-1] < res.t_diverged
    assert res.metrics()["diverged"] is True


def test_noise_and_jitter_perturb_sampled_runs_reproducibly():
    base = [*SHORT, "sim.mode=sampled", "sim.sample_time=0.01"]
    clean = run_scenario("wmr-mlp-computed-torque", base)
    noisy = run_scenario("wmr-mlp-computed-torque", [*base, "sim.noise_std=0.01", "sim.jitter=0.5"])
    again = run_scenario("wmr-mlp-computed-torque", [*base, "sim.noise_std=0.01", "sim.jitter=0.5"])
    other = run_scenario("wmr-mlp-computed-torque", [*base, "sim.noise_std=0.01", "sim.jitter=0.5",
                                                     "sim.noise_seed=1"])
    np.testing.assert_array_equal(noisy["x"], again["x"])              # seeded: replayable
    assert 1e-5 < np.max(np.abs(noisy["x"] - clean["x"])) < 0.2       # perturbed, still tracking
    assert np.max(np.abs(other["x"] - noisy["x"])) > 1e-6
    with pytest.raises(Exception, match="sim.noise_std: needs sim.mode = 'sampled'"):
        load_scenario("wmr-mlp-computed-torque", ["sim.noise_std=0.1"])


def test_float32_runs_agree_with_float64():
    f64 = run_scenario("wmr-mlp-computed-torque", SHORT)
    f32 = run_scenario("wmr-mlp-computed-torque", [*SHORT, "sim.precision=float32"])
    for name in ("x", "y", "theta"):
        np.testing.assert_allclose(f32[name], f64[name], atol=5e-5)  # seen: 4.7e-6
        assert f32.metrics()["tracking"][name]["rms"] == pytest.approx(f64.metrics()["tracking"][name]["rms"],
                                                                       rel=2e-5, abs=1e-7)
    assert not np.array_equal(f32["x"], f64["x"])   # really computed in single precision


def test_split_pads_with_the_last_run_and_merge_undoes_it():
    from neurotrack.sim.simulate import _merge, _split

    a = np.arange(7 * 3.0).reshape(7, 3)
    parts = _split(a, (2, 1, 4))
    assert parts.shape == (2, 1, 4, 3) and np.array_equal(parts[1, 0, -1], a[-1])   # padded with the last run
    np.testing.assert_array_equal(_merge(parts, 3)[:7], a)
    assert _merge(_split(np.zeros((5, 0)), (2, 3)), 2).shape == (6, 0)


@pytest.mark.parametrize("devices", [1, 2, 3, 16])
def test_batch_layout_covers_every_run_with_less_than_one_padded_run_per_block(monkeypatch, devices):
    engine = importlib.import_module("neurotrack.sim.simulate")   # the module; neurotrack.sim.simulate is the function
    if jax.default_backend() != "cpu":
        pytest.skip("an accelerator runs a batch as one block")
    monkeypatch.setattr(engine, "host_devices", lambda: devices)
    for n in [*range(1, 300), 1000, 4099, 10_000]:
        layout = engine.batch_layout(n)
        *lead, block = layout
        used = min(devices, n)
        assert (len(layout) == 3 and layout[0] == used) or (len(layout) == 2 and used == 1), (n, layout)
        assert n <= np.prod(layout) < n + np.prod(lead), (n, layout)   # every run, < 1 padded run per block
        assert block <= engine.CPU_BLOCK, (n, layout)
        share = -(-n // used)                                          # one device's runs
        assert (lead[-1] - 1) * engine.CPU_BLOCK < share, (n, layout)  # no more blocks than needed


def test_a_padded_batch_returns_each_run_as_run_alone():
    from neurotrack.sim.simulate import batch_layout, simulate_batch

    # the smallest batch this machine pads (3 on two cores, 65 = 2 blocks of 33 on one); SHORT shares the
    # compiled single run with the other tests here and the compiled batch with the bench's (compiling is the cost)
    n = next((k for k in range(3, 200) if np.prod(batch_layout(k)) > k), 3)
    loops = [load_scenario("wmr-mlp-computed-torque", [*SHORT, f"plant.mass={8.0 + 4.0 * i / (n - 1)}",
                                                       f"controller.network.seed={i}"]).loop for i in range(n)]
    raw = simulate_batch(loops)
    assert raw.diverged.shape == (n,) and not raw.diverged.any() and raw.diverged_record.shape == (n,)
    assert all(v.shape == (n, 301) for v in raw.records.values())
    assert all(np.shape(a)[0] == n for a in jax.tree_util.tree_leaves(raw.final))
    for i in sorted({0, n // 2, n - 2, n - 1}):
        alone = simulate(loops[i])
        assert set(raw.records) == set(alone.records)
        for name, v in alone.records.items():   # batched RK4 stages run as a loop: equal to rounding (seen 3e-14)
            np.testing.assert_allclose(raw.records[name][i], v, rtol=1e-12, atol=1e-12, err_msg=name)
        for got, want in zip(jax.tree_util.tree_leaves(raw.final), jax.tree_util.tree_leaves(alone.final),
                             strict=True):
            np.testing.assert_allclose(got[i], want, rtol=1e-12, atol=1e-12)
    # the last run is itself, not a copy of its neighbour, and no two runs coincide
    assert np.max(np.abs(raw.records["tau_r"][-1] - raw.records["tau_r"][-2])) > 1e-4
    finals = raw.final["plant"]
    assert min(np.max(np.abs(finals[i] - finals[j])) for i in range(n) for j in range(i)) > 1e-6


@register("plant", "test-forced")
@system
class Forced(Exploding):
    """ẋ = −x + cos t + u, x(0) = 1: x(t) = (cos t + sin t)/2 + e^{−t}/2."""

    def dynamics(self, x, u, t):
        return -x + jnp.cos(t) + u


def _forced(t):
    return 0.5 * (np.cos(t) + np.sin(t)) + 0.5 * np.exp(-t)


def test_a_continuous_run_is_rk4_recorded_at_every_instant_up_to_the_last():
    """The derivative carried from step to step is the one at the step's own state and time, and the last
    record (the chunk whose steps are dropped) is at t_final: RK4's 1e-12 error, not a step's O(dt)."""
    loop = ClosedLoop(plant=Forced(), controller=Zero(), reference=Line(),
                      sim=SimSettings(t_final=2.0, dt=1e-2, record_dt=0.05))
    raw = simulate(loop)
    t = raw.records["t"]
    assert len(t) == 41 and t[-1] == pytest.approx(2.0, abs=1e-12)
    np.testing.assert_allclose(raw.records["x"], _forced(t), rtol=0, atol=1e-9)
    np.testing.assert_allclose(raw.final["plant"], [_forced(2.0)], rtol=0, atol=1e-9)
    assert raw.records["x"][-1] == raw.final["plant"][0] and not raw.diverged


def _calls(jaxpr, name: str) -> int:
    """Calls of the nested jit ``name`` in a jaxpr, its loops and jits included (not inside the calls)."""
    count = 0
    for eqn in jaxpr.eqns:
        if eqn.primitive.name in ("jit", "pjit") and eqn.params["name"] == name:
            count += 1
            continue
        for p in eqn.params.values():
            for sub in (p if isinstance(p, tuple | list) else (p,)):
                inner = getattr(sub, "jaxpr", sub)
                if hasattr(inner, "eqns"):
                    count += _calls(inner, name)
    return count


@pytest.mark.parametrize("stage_loop", [False, True])
def test_the_continuous_program_holds_the_derivative_once_and_one_record(stage_loop):
    """One call, in the loop over a step's four stages (unrolled when lowered or not), the first step's k1 kept
    for the record; no derivative before the scan or for the next step's k1 (before: 3), no recorded first step
    nor last record outside the loop (before that: 5 and 2). The program's size is what XLA compiles and what a
    warm start waits for while it is loaded."""
    simulate_mod = importlib.import_module("neurotrack.sim.simulate")
    loop = load_scenario("wmr-mlp-computed-torque", SHORT).loop
    with jax.enable_x64(True):
        jaxpr = jax.make_jaxpr(lambda lp: simulate_mod.run_loop(lp, stage_loop=stage_loop))(loop).jaxpr
    assert _calls(jaxpr, "_derivative") == 1
    assert _calls(jaxpr, "_record") == 1


def test_a_latency_of_one_period_applies_each_input_one_period_late():
    from neurotrack.sim.period import hold_period

    sampled = ["sim.mode=sampled", "sim.sample_time=0.01", "sim.t_final=1.0"]
    late = load_scenario("arm-pid", [*sampled, "sim.latency=1.0"]).loop
    prompt = load_scenario("arm-pid", sampled).loop
    s = {"plant": late.plant.initial_state(), "ref": late.reference.initial_state(), "hold": jnp.array([3.0, -2.0])}
    u = jnp.array([50.0, 40.0])
    k = jnp.asarray(7)
    delayed = hold_period(late, s, u, k)
    as_if_held = hold_period(prompt, s, s["hold"], k)  # the last period's input over the whole period
    np.testing.assert_array_equal(delayed["plant"], as_if_held["plant"])
    assert not np.allclose(hold_period(prompt, s, u, k)["plant"], delayed["plant"])
    np.testing.assert_array_equal(delayed["hold"], u)  # and the new input holds over the next one


@pytest.mark.parametrize(("sets", "needle"), [(["sim.latency=0.5"], "sim.latency: needs sim.mode = 'sampled'"),
                                              (["sim.mode=sampled", "sim.latency=1.5"], "in [0, 1], got 1.5")])
def test_latency_is_checked(sets, needle):
    with pytest.raises(ConfigError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        load_scenario("arm-pid", sets)


def _random_in_loops(jaxpr, inside: bool = False) -> tuple[int, int]:
    """(random primitives outside any loop, inside one) in a jaxpr, its jits and loops included."""
    out = loops = 0
    for eqn in jaxpr.eqns:
        if eqn.primitive.name.startswith("random_") or eqn.primitive.name == "threefry2x32":
            loops, out = (loops + 1, out) if inside else (loops, out + 1)
        in_loop = inside or eqn.primitive.name in ("scan", "while")
        for p in eqn.params.values():
            for sub in (p if isinstance(p, tuple | list) else (p,)):
                inner = getattr(sub, "jaxpr", sub)
                if hasattr(inner, "eqns"):
                    o, i = _random_in_loops(inner, in_loop)
                    out, loops = out + o, loops + i
    return out, loops


def test_the_sampled_program_holds_one_period_and_draws_its_random_numbers_before_its_loop():
    """One record a chunk, the periods one loop over one copy of the period (before: the recorded first apart, and
    the last record outside the loop), and no random number drawn in a loop (their generation, repeated in the
    loop's program, lengthened its compile: docs/benchmarks.md)."""
    simulate_mod = importlib.import_module("neurotrack.sim.simulate")
    loop = load_scenario("arm-pid", ["sim.mode=sampled", "sim.sample_time=0.01", "sim.record_dt=0.02",
                                     "sim.t_final=0.2", "sim.noise_std=0.01", "sim.jitter=0.5"]).loop
    with jax.enable_x64(True):
        jaxpr = jax.make_jaxpr(lambda lp: simulate_mod.run_loop(lp, stage_loop=True))(loop).jaxpr
    assert _calls(jaxpr, "_record") == 1
    outside, inside = _random_in_loops(jaxpr)
    assert outside > 0 and inside == 0


def test_the_numbers_drawn_ahead_are_each_periods_own():
    """``_run_draws`` makes, in one pass, what each period draws from its keys (``period_draws``): bit for bit; but
    the last record's measurement (the last chunk's first period), drawn as zeros: the run ends measured clean."""
    from neurotrack.sim.period import period_draws

    simulate_mod = importlib.import_module("neurotrack.sim.simulate")
    loop = load_scenario("arm-pid", ["sim.mode=sampled", "sim.sample_time=0.01", "sim.record_dt=0.02",
                                     "sim.t_final=0.2", "sim.noise_std=0.01", "sim.jitter=0.5"]).loop
    s0 = loop.initial_state()
    y = loop.plant.measure(s0["plant"])
    with jax.enable_x64(True):
        noise, jitter = jax.jit(simulate_mod._run_draws)(loop, s0)
        one = jax.jit(lambda k: period_draws(loop, k, y))
        assert jitter.shape == (11, 2)  # n_records + 1 chunks of two periods
        for j, i in ((0, 0), (3, 1), (10, 1)):
            n_k, u_k = one(jnp.int32(2 * j + i))
            assert float(u_k) == float(jitter[j, i])
            for a, b in zip(jax.tree_util.tree_leaves(n_k), jax.tree_util.tree_leaves(noise), strict=True):
                np.testing.assert_array_equal(a, b[j, i])
        last, _ = one(jnp.int32(2 * 10))
        assert all(np.any(np.asarray(a) != 0) for a in jax.tree_util.tree_leaves(last))  # it would have drawn
        for b in jax.tree_util.tree_leaves(noise):
            np.testing.assert_array_equal(b[10, 0], 0.0)


def test_runs_that_differ_only_in_what_the_run_does_not_read_share_one_program():
    """The steady window (read by the metrics after the run) and a continuous run's sample_time are not the
    program: a run that differs only there is compiled once, records the same, and is still judged on its own
    window; a sampled run's sample_time is the program."""
    base = ["sim.t_final=0.3", "sim.record_dt=0.01", "sim.dt=0.005"]
    first = run_scenario("arm-pid", base)
    other = run_scenario("arm-pid", [*base, "sim.steady_fraction=0.5", "sim.sample_time=0.02"])
    assert other.compile_time_s == 0.0  # the in-process cache's: the same program
    np.testing.assert_array_equal(other["q1"], first["q1"])
    assert other.steady_window == (0.15, 0.3) and first.steady_window != other.steady_window
    run_scenario("arm-pid", [*base, "sim.mode=sampled", "sim.sample_time=0.01"])
    # a sampled run's period is its program: compiled, not the in-process cache's 0.0
    assert run_scenario("arm-pid", [*base, "sim.mode=sampled", "sim.sample_time=0.005"]).compile_time_s > 0.0


def test_the_run_view_of_the_settings_keeps_every_count_the_run_reads():
    sim = load_scenario("wmr-mlp-computed-torque", ["sim.t_final=2.7", "sim.record_dt=0.03"]).loop.sim
    run = sim.as_run()
    assert (run.n_records, run.steps_per_record, run.substeps, run.dt, run.mode) == \
        (sim.n_records, sim.steps_per_record, sim.substeps, sim.dt, sim.mode)
    assert run.steady_fraction == 1.0 / 3.0 and run.sample_time == sim.dt


def test_a_run_without_its_lyapunov_record_records_the_rest_alike_from_a_smaller_program():
    """``sim.record_lyapunov = false`` drops V (a diagnostic on the true plant the law never reads) from the
    records and from the program; every other record is the same, bit for bit; V̇ without V is refused."""
    simulate_mod = importlib.import_module("neurotrack.sim.simulate")
    base = ["sim.t_final=0.5", "sim.record_dt=0.01"]
    with_v = run_scenario("wmr-mlp-computed-torque", base)
    without = run_scenario("wmr-mlp-computed-torque", [*base, "sim.record_lyapunov=false"])
    assert "lyapunov" in with_v.signals and "lyapunov" not in without.signals
    assert set(without.signals) == set(with_v.signals) - {"lyapunov"}
    for name in without.signals:
        np.testing.assert_array_equal(without[name], with_v[name])

    def equations(overrides):
        loop = load_scenario("wmr-mlp-computed-torque", [*base, *overrides]).loop
        return len(str(jax.make_jaxpr(lambda lp, s: simulate_mod.run_loop(lp, s, stage_loop=True))(
            loop, loop.initial_state())).splitlines())

    assert equations(["sim.record_lyapunov=false"]) < 0.9 * equations([])
    with pytest.raises(ConfigError, match=r"sim\.lyapunov_rate: needs sim\.record_lyapunov"):
        load_scenario("wmr-mlp-computed-torque", ["sim.record_lyapunov=false", "sim.lyapunov_rate=true"])


def _arm_loops(extra: list[str], n: int = 3) -> list[ClosedLoop]:
    base = ["sim.t_final=0.3", "sim.record_dt=0.01", "sim.dt=0.005", *extra]
    return [load_scenario("arm-pid", [*base, f"plant.m1={1.0 + 0.2 * i}", f"sim.noise_seed={i}"]).loop
            for i in range(n)]


@pytest.mark.parametrize("mode", [[], ["sim.mode=sampled", "sim.sample_time=0.01", "sim.noise_std=0.01",
                                       "sim.jitter=0.5"]], ids=["continuous", "sampled-noisy"])
def test_a_run_in_segments_records_what_the_whole_run_does(monkeypatch, mode):
    """The length as data (``run_segment``): 31 records as calls of 7 (the last of 3), in blocks of 2 (the last
    padded); the same records, final state and divergence as the one program of the whole run, the last record
    measured clean (with that record's noise not zeroed it would differ by about the noise)."""
    from neurotrack.sim.simulate import simulate_batch

    simulate_mod = importlib.import_module("neurotrack.sim.simulate")
    loops = _arm_loops(mode)
    whole = simulate_batch(loops, devices=1)
    monkeypatch.setattr(simulate_mod, "SEGMENT_RECORDS", 7)
    parts = simulate_batch(loops, devices=1, block=2, length_as_data=True)
    assert set(parts.records) == set(whole.records)
    for name, v in whole.records.items():
        assert parts.records[name].shape == v.shape == (3, 31)
        np.testing.assert_allclose(parts.records[name], v, rtol=1e-12, atol=1e-12, err_msg=name)
    for got, want in zip(jax.tree_util.tree_leaves(parts.final), jax.tree_util.tree_leaves(whole.final), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(parts.diverged_record, whole.diverged_record)
    assert np.max(np.abs(whole.records["q1"][0] - whole.records["q1"][1])) > 1e-6  # the runs are each their own


def test_runs_of_any_length_are_calls_of_one_segment_program():
    from neurotrack.sim.simulate import simulate_batch

    first = simulate_batch(_arm_loops([]), devices=1, block=3, length_as_data=True)
    longer = simulate_batch(_arm_loops(["sim.t_final=0.5"]), devices=1, block=3, length_as_data=True)
    assert first.compile_time_s > 0.0 and longer.compile_time_s == 0.0  # the in-process cache's: one program
    assert longer.records["q1"].shape == (3, 51)
    np.testing.assert_allclose(longer.records["q1"][:, :31], first.records["q1"], rtol=1e-12, atol=1e-12)
    # a whole-run program is its length: another compile
    assert simulate_batch(_arm_loops(["sim.t_final=0.5"]), devices=1).compile_time_s > 0.0


@pytest.mark.parametrize("mode", [[], ["sim.mode=sampled", "sim.sample_time=0.01", "sim.noise_std=0.01"]],
                         ids=["continuous", "sampled-noisy"])
def test_a_segment_program_traces_its_chunk_and_its_controller_once(monkeypatch, mode):
    """Shaping a segment's record buffers and a sampled loop's first-kept input traces the nested jits the loops
    then call, so each is traced once (before: the chunk twice, a sampled period's control four times; tracing
    was a large part of a league program's compile, docs/benchmarks.md)."""
    from neurotrack.sim.simulate import simulate_batch

    simulate_mod = importlib.import_module("neurotrack.sim.simulate")
    counts = {"chunk": 0, "control": 0}

    def counting(name, fn):
        def counted(*args, **kwargs):
            counts[name] += 1
            return fn(*args, **kwargs)
        return counted

    monkeypatch.setattr(simulate_mod, "_chunk_fn", counting("chunk", simulate_mod._chunk_fn))
    monkeypatch.setattr(simulate_mod, "control", counting("control", simulate_mod.control))
    # new nested jits (no trace of theirs at hand) and no compiled program: this batch traces everything
    monkeypatch.setattr(simulate_mod, "_segment_chunk_shared", jax.jit(lambda *a: simulate_mod._segment_chunk(*a)))
    monkeypatch.setattr(simulate_mod, "_control_shared", jax.jit(lambda *a: simulate_mod._control(*a)))
    monkeypatch.setattr(simulate_mod, "_COMPILED", {})
    monkeypatch.setattr(simulate_mod, "stores_programs", lambda: False)
    jax.clear_caches()  # JAX's own trace of the segment program, from a test before with these types
    got = simulate_batch(_arm_loops(mode), devices=1, block=3, length_as_data=True)
    assert got.compile_time_s > 0.0
    assert counts == {"chunk": 1, "control": 1 if mode else 0}


def test_a_run_in_segments_stops_where_it_diverged(monkeypatch):
    from neurotrack.sim.simulate import simulate_batch

    simulate_mod = importlib.import_module("neurotrack.sim.simulate")
    loops = [ClosedLoop(plant=Exploding(a=a), controller=Zero(), reference=Line(),
                        sim=SimSettings(t_final=3.0, dt=1e-3, record_dt=0.01)) for a in (0.5, 0.25)]
    whole = simulate_batch(loops, devices=1)
    monkeypatch.setattr(simulate_mod, "SEGMENT_RECORDS", 64)
    parts = simulate_batch(loops, devices=1, block=2, length_as_data=True)
    assert whole.diverged.tolist() == parts.diverged.tolist() == [True, False]
    assert 190 <= int(parts.diverged_record[0]) <= 205 and parts.diverged_record.tolist() == \
        whole.diverged_record.tolist()  # blow-up at t = 2 s, in the fourth call
    np.testing.assert_array_equal(parts.records["x"], whole.records["x"])


def test_a_batch_block_is_for_one_device():
    from neurotrack.sim.simulate import _blocks_of, host_devices

    assert _blocks_of(90, 18, 1) == (5, 18) and _blocks_of(10, 4, 1) == (3, 4)
    with pytest.raises(ValueError, match="block"):
        _blocks_of(10, 0, 1)
    if host_devices() > 1:
        with pytest.raises(ValueError, match="one device"):
            _blocks_of(10, 4, None)


def _league_cells(plant: str, law: str) -> list[ClosedLoop]:
    from neurotrack.workflows.league import LeagueSpec
    from neurotrack.workflows.league.plan import plan

    groups = plan(LeagueSpec(quick=True, seeds=2, plants=(plant,), controllers=(law,)))[0]
    return [sc.loop.as_run() for g in groups for sc in g.scenarios()]


@pytest.mark.parametrize("name", ["wmr-mlp-computed-torque", "wmr-torque-rbf", "wmr-dnn-indirect", "mecanum-tlnac",
                                  "arm-slotine-li", "arm-mlp-lewis", "pendulum-rnn-pi", "slotine-li@diffdrive-wheels"])
def test_initial_states_compiled_for_a_fast_compile_are_the_default_programs_states(name):
    """The initial-state program is compiled at XLA's lower optimization level (it runs once; its compile is its
    cost): its states, seeded random weights included, are the default-level program's bit for bit, for a run
    and a batch of robots (a league pair's cells: the model's parameters the estimate starts from perturbed,
    which level 0 rounds otherwise)."""
    sim = importlib.import_module("neurotrack.sim.simulate")
    if "@" in name:
        cells = _league_cells(*reversed(name.split("@")))
        loop, batch = cells[0], sim.stack(cells)
    else:
        loop = load_scenario(name, ["sim.t_final=0.2"]).loop.as_run()
        c = loop.controller  # a second robot with other seeded weights where the law draws them
        other = dataclasses.replace(loop, controller=dataclasses.replace(c, seed=3) if hasattr(c, "seed") else c)
        batch = sim.stack([loop, other])
    for fn, arg in [(sim._initial, loop), (sim._initial_stacked, batch)]:
        fast = sim._initial_float64(fn, arg)
        with jax.enable_x64(True):
            default = jax.jit(fn).lower(arg).compile()(arg)
        for a, b in zip(jax.tree_util.tree_leaves(fast), jax.tree_util.tree_leaves(default), strict=True):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
