"""A refused run leaves ``--out`` as it found it (issue 27, part 8): exit 2, one line on stderr, and an absent
directory stays absent (its parents too), an existing empty one stays empty — no ``sweep.json`` or ``tune.db``
for a later ``--resume`` or a reader to take for a started sweep or study."""

from __future__ import annotations

import subprocess
import sys

import pytest

from neurotrack.infra.errors import ConfigError

TOO_LONG = ["--set", "sim.t_final=1e9"]  # more steps than one run can count: refused by sim.budget
COMMANDS = {
    "sweep": ["sweep", "arm-computed-torque", "--samples", "2", "--vary", "plant.m1=uniform(0.9,1.1)", *TOO_LONG],
    "tune": ["tune", "arm-computed-torque", "--trials", "1", *TOO_LONG],
    "ablate": ["ablate", "arm-computed-torque", "--levels", "nominal", *TOO_LONG],
    "compare": ["compare", "arm-computed-torque", *TOO_LONG],
    "identify": ["identify", "arm-computed-torque", "--t-final", "1e9"],
    "replay-log": ["replay-log", *TOO_LONG],
}


def tree(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.mark.parametrize("where", ["absent", "empty"])
@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_refused_run_leaves_out_as_it_found_it(tmp_path, command, where):
    out = tmp_path / "a" / "b" / "out" if where == "absent" else tmp_path / "out"  # absent: its parents too
    if where == "empty":
        out.mkdir()
    before = tree(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "neurotrack.cli", *COMMANDS[command], "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: sim.t_final: ") and "Traceback" not in proc.stderr, \
        proc.stderr  # no progress bar before it either
    assert tree(tmp_path) == before


WRITERS = {  # every command whose --out is a directory, as a user would start it
    "run": ["run", "arm-pid"], "compare": ["compare", "arm-pid"], "ablate": ["ablate", "arm-mlp-lewis"],
    "tune": ["tune", "arm-pid", "--trials", "1"], "identify": ["identify", "wmr-dnn-indirect"],
    "sweep": ["sweep", "arm-pid", "--samples", "2", "--vary", "plant.m1=uniform(0.9,1.1)"],
    "replay-log": ["replay-log"], "bench": ["bench", "--scenario", "arm-pid", "--peers", "none", "--batch", "none"],
    "league": ["league", "--quick", "--plants", "two-link-arm"],
}


@pytest.mark.parametrize("command", list(WRITERS))
def test_an_out_that_is_a_file_is_refused_before_any_work_and_kept(tmp_path, command):
    out = tmp_path / "mine.txt"
    out.write_text("mine")
    proc = subprocess.run([sys.executable, "-m", "neurotrack.cli", *WRITERS[command], "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and proc.stderr.strip() == f"error: --out {out}: is a file, not a directory", \
        proc.stderr
    assert out.read_text() == "mine" and tree(tmp_path) == ["mine.txt"]


SHORT = ["sim.t_final=0.2"]


def test_a_sweep_that_fails_in_its_first_chunk_writes_no_manifest(tmp_path, monkeypatch):
    """Whatever stops a sweep before its first chunk is written, ``sweep.json`` is not left behind."""
    from neurotrack.workflows.sweep import SweepManifest, run_sweep, runner

    def refuse(plan, index):
        raise ConfigError("refused while computing the first chunk")

    monkeypatch.setattr(runner, "chunk_results", refuse)
    manifest = SweepManifest.create("arm-computed-torque", SHORT, ["plant.m1=uniform(0.9,1.1)"], 0, 2, 2)
    out = tmp_path / "new" / "sweep"
    with pytest.raises(ConfigError, match="first chunk"):
        run_sweep(manifest, out, plots=False)
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match="first chunk"):
        run_sweep(manifest, tmp_path / "empty", plots=False)
    assert list((tmp_path / "empty").iterdir()) == []


def test_a_study_that_fails_before_its_first_trial_leaves_no_tune_db(tmp_path, monkeypatch):
    """``tune.db`` is made when the study opens; a failure before a trial is stored removes it again (a study
    with no trial is nothing to resume, and its stored spec would refuse the next, different one)."""
    from neurotrack.workflows.tune import TuneSpec, run, tune

    def refuse(self, trials, batch):
        assert (tmp_path / "study" / "tune.db").exists()  # the study was opened
        raise ConfigError("refused before the first trial")

    monkeypatch.setattr(run.StudyRunner, "run", refuse)
    spec = TuneSpec.create("arm-computed-torque", SHORT, robust_samples=1)
    with pytest.raises(ConfigError, match="first trial"):
        tune(spec, tmp_path / "study", trials=1, plots=False)
    assert list(tmp_path.iterdir()) == []
