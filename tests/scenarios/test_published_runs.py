"""Every bundled scenario ends where it ended before the architecture changed (the controller's model apart
from the truth, the one-way layers, the engine's nested jits): the final plant states recorded on main at
d8475db, to 1e-12 (a scenario whose defaults changed since is pinned where it changed, and the settings it had
then kept as a named variant, pinned to d8475db's state). A rewrite that only rounds differently (e.g. r/√s
becoming r·rsqrt(s)) moves the chaotic and the long runs by far more than that, and fails here.

The host's vector instructions round differently too: XLA compiles for the CPU it runs on, and on an AVX-512 host
mecanum-tlnac ends 7.7e-9 from where it does with AVX2 code (seen on an AMD EPYC, 2026-12-24). The states were
recorded with AVX2 code, so each run is made in a process whose XLA is held to AVX2 (``--xla_cpu_max_isa``): the
test checks the code, not the machine it runs on."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys

import numpy as np
import pytest

FINAL_PLANT_STATE = {
    "mecanum-tlnac": [
        -3.919245422710728e-06, 1.0000014315490373, -12.566368076370113,
        0.4188776911211549, 7.870280869819648e-06, -0.41885090155829036,
    ],
    "mecanum-tlnac-wheels": [
        0.16657708702963672, -0.9767259716670716, -15.668185394659487,
        -0.30478546588594213, -0.014866364987259356, -1.008638256067595,
    ],
    "pendulum-rnn-pi": [
        -0.0904040511976474, -0.103105198218916, -0.18341205974705366,
        -0.1864340265352368,
    ],
    "pendulum-rnn-pi-scalar-gains": [
        -1.404015271772392, -2.1817908695507, 0.5553178548701401,
        0.5528702724779232,
    ],
    "wmr-dnn-indirect": [
        0.5003248571027678, -1.2299836567007621e-05, 32.98998214763207,
        0.31449876300176755, 3.1356438240055096,
    ],
    "wmr-dnn-indirect-paper-gains": [
        0.5180719594911632, 0.005846663069423549, 32.98352614334879,
        0.36109904227848305, 3.165008401169846,
    ],
    "wmr-mlp-computed-torque": [
        14.007352986366849, 11.00813015263653, 0.7810226758883239,
        0.2782924296756397, -0.0016849983573724273,
    ],
    "wmr-mlp-computed-torque-paper-gains": [
        12.07594159497783, 9.185121624190181, 0.815048457080416,
        0.30923487116757165, -0.00385784686766085,
    ],
    # the paper's δ = 10 (what wmr-torque-rbf shipped at d8475db): the same run, ends where it did
    "wmr-torque-rbf-paper-gains": [
        4.712190979775962, 3.00758814900307, 3.1414992157134436,
        0.0002761223225137268, -0.0004951959295390885,
    ],
    # δ = 0.5 since issue 13 (the robust term bounds the RBF's approximation error, not the whole disturbance):
    # recorded when the default changed
    "wmr-torque-rbf": [
        4.712193500936001, 3.0078941795850533, 3.1418199038725447,
        8.744533695003809e-05, -0.00095710398933192,
    ],
}


_FINAL_STATE = ("import json, sys, numpy as np; from neurotrack.results.runner import run_scenario; "
                "print(json.dumps(np.asarray(run_scenario(sys.argv[1]).final_state['plant']).tolist()))")


def final_state_with_avx2_code(name: str) -> list[float]:
    """Scenario ``name``'s final plant state, run in a process whose XLA emits no instruction beyond AVX2."""
    flags = f"{os.environ.get('XLA_FLAGS', '')} --xla_cpu_max_isa=AVX2".strip()
    done = subprocess.run([sys.executable, "-c", _FINAL_STATE, name], env={**os.environ, "XLA_FLAGS": flags},
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.splitlines()[-1])


@pytest.mark.slow
@pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"), reason="the states were recorded with "
                    "x86-64 (AVX2) code")
@pytest.mark.parametrize("name", sorted(FINAL_PLANT_STATE))
def test_the_published_run_ends_where_it_did(name):
    final = np.asarray(final_state_with_avx2_code(name))
    np.testing.assert_allclose(final, FINAL_PLANT_STATE[name], rtol=1e-12, atol=1e-15)
