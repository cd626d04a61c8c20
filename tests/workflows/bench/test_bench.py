"""The benchmark's peers integrate the same loop: their results must agree before their times count."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from neurotrack.workflows.bench.run import bench_scenario


@pytest.mark.parametrize("overrides", [["sim.t_final=0.3"],
                                       ["sim.t_final=0.3", "sim.mode=sampled", "sim.sample_time=0.01"]],
                         ids=["continuous", "sampled"])
def test_every_peer_agrees_with_neurotrack(overrides):
    rows = bench_scenario("wmr-mlp-computed-torque", overrides, repeat=1)
    assert rows[0].engine == "neurotrack"
    peers = [r for r in rows[1:] if r.agree is not None]
    assert len(peers) == (3 if "sim.mode=sampled" not in overrides else 2)
    for r in peers:
        assert r.agree, (r.engine, r.final_err, r.rms_err)
        assert r.run_s > 0


def test_a_disagreeing_peer_is_flagged(monkeypatch):
    from neurotrack.workflows.bench import numpy_mlp_loop

    real = numpy_mlp_loop.MLPLoop.plant_rate

    def wrong(self, x, tau, t):       # a peer with a 1 % mass error must not count as agreeing
        out = real(self, x, tau, t)
        out[3] *= 1.01
        return out

    monkeypatch.setattr(numpy_mlp_loop.MLPLoop, "plant_rate", wrong)
    rows = bench_scenario("wmr-mlp-computed-torque", ["sim.t_final=0.3"], which=("python",), repeat=1)
    assert rows[1].agree is False


def test_cli_writes_the_table(tmp_path):
    out = subprocess.run([sys.executable, "-m", "neurotrack.cli", "bench", "--set", "sim.t_final=0.2",
                          "--peers", "python", "--batch", "1,4", "--batch-t", "0.05", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    doc = json.loads((tmp_path / "bench.json").read_text())
    assert {r["engine"].split(" ")[0] for r in doc["single"]} == {"neurotrack", "python"}
    assert [b["N"] for b in doc["batch"]] == [1, 4] and all(b["runs_per_s"] > 0 for b in doc["batch"])
    assert all(b["perturbed"] == "plant.mass ×U(0.8, 1.2)" for b in doc["batch"])
    assert doc["controller_call"][0]["median_us"] > 0
    assert (tmp_path / "bench_single.csv").exists() and (tmp_path / "bench_batch.csv").exists()
    bad = subprocess.run([sys.executable, "-m", "neurotrack.cli", "bench", "--peers", "matlab"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "unknown peer" in bad.stderr
    for args, msg in ((["--batch", "0,4"], "batch sizes must be >= 1"), (["--batch-t", "0"], "--batch-t: must be > 0")):
        bad = subprocess.run([sys.executable, "-m", "neurotrack.cli", "bench", "--peers", "none", *args],
                             capture_output=True, text=True, timeout=120)
        assert bad.returncode == 2 and msg in bad.stderr and "Traceback" not in bad.stderr


def test_batches_really_perturb_every_plant():
    from neurotrack.scenarios import list_scenarios, load_scenario
    from neurotrack.workflows.bench.run import BODY_MASS

    for name, _ in list_scenarios():
        plant = load_scenario(name).loop.plant
        assert any(hasattr(plant, f) for f in BODY_MASS), name
