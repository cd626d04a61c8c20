"""Start ``neurotrack ros2`` / ``ros2-sim`` as subprocesses on a private, localhost-only ROS domain."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path


def ros_env(domain: int | None = None) -> dict[str, str]:
    """This machine only, on a domain of the test's own (random in 1..100 unless given)."""
    env = dict(os.environ)
    env.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(domain or random.randint(1, 100)))
    return env


@dataclass
class Node:
    proc: subprocess.Popen
    out: Path
    err: Path

    @property
    def stdout(self) -> str:
        return self.out.read_text()

    @property
    def stderr(self) -> str:
        return self.err.read_text()

    def log(self) -> str:
        return f"rc {self.proc.returncode}\nstdout:\n{self.stdout}\nstderr:\n{self.stderr}"

    def wait_for_output(self, text: str, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end and self.proc.poll() is None:
            if text in self.stdout:
                return True
            time.sleep(0.1)
        return text in self.stdout

    def interrupt(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)

    def kill(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)  # the node's own session: started by start_new_session
            self.proc.wait()


def start(args: list[str], env: dict[str, str], where: Path, label: str) -> Node:
    out, err = where / f"{label}.out", where / f"{label}.err"
    with open(out, "w") as o, open(err, "w") as e:
        proc = subprocess.Popen([sys.executable, "-m", "neurotrack.cli", *args], stdout=o, stderr=e, env=env,
                                start_new_session=True)
    return Node(proc, out, err)


def wait_all(nodes: list[Node], timeout: float, ok: tuple[int, ...] = (0,)) -> list[int | None]:
    """Wait until every node ended; when one ends with a code not in ``ok`` or time is up, kill the others.
    Exit codes in order (−9: killed)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end and any(n.proc.poll() is None for n in nodes):
        if any(n.proc.poll() not in (None, *ok) for n in nodes):
            break
        time.sleep(0.1)
    for n in nodes:
        n.kill()
    return [n.proc.returncode for n in nodes]
