"""The default --out names the sweep: run again it resumes, run with other arguments it starts afresh."""

from __future__ import annotations

from neurotrack.workflows.sweep import SweepManifest


def _m(**kw) -> SweepManifest:
    args = {"scenario": "wmr-mlp-computed-torque", "overrides": [], "varies": ["plant.mass=uniform(8,12)"],
            "seed": 1, "samples": 4, "chunk": 64}
    return SweepManifest.create(**{**args, **kw})


def test_the_default_directory_follows_the_spec():
    base = _m().spec_id()
    assert _m().spec_id() == base and len(base) == 8
    assert _m(varies=["plant.mass=uniform(8, 12)"]).spec_id() == base    # the same spec, written otherwise
    assert _m(chunk=16).spec_id() == base                                  # how it is batched is not what
    others = {_m(seed=2).spec_id(), _m(samples=5).spec_id(), _m(overrides=["sim.t_final=2"]).spec_id(),
              _m(varies=["plant.mass=uniform(8,13)"]).spec_id()}
    assert base not in others and len(others) == 4
