"""The Nexus robot's experiment log (López & Llama; ``data/nexus_tlnac_exp_g1500.mat``) and its replay.

``load_log`` reads and validates the log: variable ``v2``, one row per 0.1 s sample, 10 columns
(time, wheel speeds ω1..ω4 in rad/s, PWM counts 1..4, learning gain G). Anything else is a
``ConfigError`` naming the file. A ROS 2 recording (``.mcap``, ``neurotrack ros2 / ros2-sim --record``) of a
Mecanum robot is read as such a log too (``load_recording``). The helpers compare a simulated run with it:

* ``log_pose``: the robot's pose from the logged wheel speeds through the forward kinematics
  ξ̇ = R(θ)E⁺φ̇ (how the paper's figs. 4–5 were made: the robot never measured ξ);
* ``replay_controller``: the PWM a controller would have output given the *logged* speeds (the
  controller in the loop of the real robot, open loop here): whether the log matches the firmware law;
* ``compare``: per-wheel RMS differences sim − log and steady-state means of both.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack.infra.errors import ConfigError
from neurotrack.references.base import RefView
from neurotrack.registry import kinds, lookup
from neurotrack.tasks.mecanum_ik import forward_kinematics

LOG_NAME = "nexus_tlnac_exp_g1500.mat"
N_COLUMNS = 10
PWM_RANGE = (0.0, 254.0)
WHEELS = (1, 2, 3, 4)
MCAP_SUFFIX = ".mcap"
WHEEL_JOINTS = ("wheel1", "wheel2", "wheel3", "wheel4")  # the Mecanum robot's JointState (ros2/message_layout)
RECORDED_JITTER = 0.25  # a recording's sample periods may differ by this fraction of their median (a robot's timer)


@dataclass(frozen=True)
class ExperimentLog:
    """The validated columns of ``v2``."""

    t: np.ndarray        # (N,) s
    speeds: np.ndarray   # (N, 4) rad/s, the mean over the 0.1 s before each t
    pwm: np.ndarray      # (N, 4) counts
    gain: float          # the G column (constant); a recording: the recorded controller's Γ_W (nan if none)
    source: str
    recorded: bool = False   # from an MCAP recording (``load_recording``)
    scenario: str | None = None  # the recorded scenario's name, when the recording says

    @property
    def sample_time(self) -> float:
        return float(np.median(np.diff(self.t)))


def bundled_log_path() -> Path:
    """The packaged log (``importlib.resources``), or the file next to this module if not installed as data."""
    try:
        entry = resources.files("neurotrack").joinpath("data", LOG_NAME)
        if entry.is_file():
            return Path(str(entry))
    except (ModuleNotFoundError, FileNotFoundError, NotADirectoryError):
        pass
    return Path(__file__).resolve().parent / "data" / LOG_NAME


def load_log(path: str | Path | None = None, volts_per_count: float | None = None) -> ExperimentLog:
    """Read and validate the experiment log; the bundled one when ``path`` is None; a ``.mcap`` recording by
    ``load_recording`` (``volts_per_count``: its inputs' conversion when the recording does not say)."""
    p = Path(path) if path is not None else bundled_log_path()
    if not p.is_file():
        raise ConfigError(f"log file '{p}' does not exist")
    if p.suffix == MCAP_SUFFIX:
        return load_recording(p, volts_per_count)
    import scipy.io

    try:
        mat = scipy.io.loadmat(str(p))
    except Exception as exc:  # scipy raises ValueError, TypeError, MatReadError... for non-MAT input
        raise ConfigError(f"log file '{p}': not a readable MATLAB .mat file ({type(exc).__name__})") from None
    if "v2" not in mat:
        have = ", ".join(k for k in mat if not k.startswith("__")) or "nothing"
        raise ConfigError(f"log file '{p}': no variable 'v2' (has: {have})")
    return validate_log(np.asarray(mat["v2"]), str(p))


def validate_log(v2: np.ndarray, source: str = "log") -> ExperimentLog:
    """Check shape and columns of ``v2`` (time uniform from 0, finite speeds, PWM in 0..254, G constant)."""
    if v2.ndim != 2 or v2.shape[1] != N_COLUMNS or v2.shape[0] < 2:
        got = "x".join(map(str, v2.shape)) or "scalar"
        raise ConfigError(f"log file '{source}': v2 has shape {got}, expected Nx{N_COLUMNS} (N ≥ 2; "
                          f"the published log is 400x{N_COLUMNS})")
    try:
        v2 = v2.astype(np.float64)
    except (TypeError, ValueError):
        raise ConfigError(f"log file '{source}': v2 is not numeric") from None
    if not np.all(np.isfinite(v2)):
        raise ConfigError(f"log file '{source}': v2 has non-finite entries")
    t, speeds, pwm, gain = v2[:, 0], v2[:, 1:5], v2[:, 5:9], v2[:, 9]
    dt = np.diff(t)
    if abs(t[0]) > 1e-6 or np.any(dt <= 0) or np.ptp(dt) > 1e-3 * max(np.median(dt), 1e-9) + 1e-6:
        raise ConfigError(f"log file '{source}': column 0 is not a uniform time axis starting at 0")
    if np.any(pwm < PWM_RANGE[0]) or np.any(pwm > PWM_RANGE[1]):
        raise ConfigError(f"log file '{source}': columns 5-8 are not PWM counts in 0..254")
    if np.any(np.abs(speeds) > 100.0):
        raise ConfigError(f"log file '{source}': columns 1-4 are not wheel speeds (|ω| > 100 rad/s)")
    if np.ptp(gain) > 0:
        raise ConfigError(f"log file '{source}': column 9 (the gain G) is not constant")
    return ExperimentLog(t=t, speeds=speeds, pwm=pwm, gain=float(gain[0]), source=source)


def _recorded_table(metadata: dict[str, str], source: str) -> dict[str, Any]:
    """The recorded scenario (resolved TOML of the metadata), checked to be a Mecanum robot; {} if none."""
    import tomllib

    if "scenario_toml" not in metadata:
        return {}
    try:
        table = tomllib.loads(metadata["scenario_toml"])
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"log file '{source}': its scenario metadata is not TOML ({exc})") from None
    kind = table.get("plant", {}).get("kind")
    if not log_replayable(kind):
        raise ConfigError(f"log file '{source}': records '{metadata.get('scenario', '?')}', plant.kind '{kind}'; "
                          "replay-log compares a Mecanum robot")
    return table


def _topic(rec: Any, schema: str, preferred: str, what: str) -> str:
    """The recording's one topic of type ``schema`` (``preferred`` among several)."""
    found = [t for t in rec.topics_of(schema) if rec.messages[t]]
    if not found:
        raise ConfigError(f"log file '{rec.source}': no {what} (no {schema} messages)")
    if len(found) > 1 and preferred not in found:
        raise ConfigError(f"log file '{rec.source}': {what} on several topics ({', '.join(found)})")
    return preferred if preferred in found else found[0]


def _wheel_speeds(rec: Any, topic: str) -> tuple[np.ndarray, np.ndarray]:
    """(stamps ns (K,), speeds (K, 4)) of the JointState messages, one per stamp (a message sent again is
    one sample), wheels by name."""
    by_stamp: dict[int, Any] = {}
    for _, _, msg in rec.messages[topic]:
        by_stamp[int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)] = msg
    stamps = np.array(sorted(by_stamp), dtype=np.int64)
    rows = []
    for ns in stamps:
        msg = by_stamp[ns]
        index = {n: i for i, n in enumerate(msg.name)}
        if any(n not in index for n in WHEEL_JOINTS) or len(msg.velocity) != len(msg.name):
            raise ConfigError(f"log file '{rec.source}': no wheel speeds ({topic} has no velocities of "
                              f"{', '.join(WHEEL_JOINTS)}; it has: {', '.join(msg.name) or 'none'})")
        rows.append([float(msg.velocity[index[n]]) for n in WHEEL_JOINTS])
    return stamps, np.asarray(rows, np.float64)


def _held_inputs(rec: Any, topic: str, stamps: np.ndarray) -> np.ndarray:
    """(K, 4) the input in effect at each stamp: the first logged in [t_k, t_k+1) (lock-step: at t_k), else the
    one before it, held (zero before the first)."""
    times = np.array([lt for lt, _, _ in rec.messages[topic]], dtype=np.int64)
    u = [list(m.data) for _, _, m in rec.messages[topic]]
    if any(len(x) != len(WHEELS) for x in u):
        raise ConfigError(f"log file '{rec.source}': {topic} holds inputs of {len(u[0])} values, not a Mecanum "
                          f"robot's {len(WHEELS)}")
    if times[-1] < stamps[0] or times[0] > stamps[-1]:
        raise ConfigError(f"log file '{rec.source}': its inputs and wheel speeds are logged on different clocks "
                          "(record a timer-driven controller with use_sim_time:=true, or use --trigger measurement)")
    u_arr = np.asarray(u, np.float64)
    j = np.searchsorted(times, stamps, side="left")
    following = np.append(stamps[1:], np.iinfo(np.int64).max)
    fresh = (j < len(times)) & (times[np.minimum(j, len(times) - 1)] < following)
    idx = np.where(fresh, j, j - 1)
    return np.where((idx >= 0)[:, None], u_arr[np.clip(idx, 0, len(times) - 1)], 0.0)


def load_recording(path: str | Path, volts_per_count: float | None = None) -> ExperimentLog:
    """A ROS 2 recording of a Mecanum robot (``--record``) as the log: wheel speeds ω1..ω4 from the JointState
    velocities of ``wheel1..wheel4`` at their stamps (t from the first), PWM = the Float64MultiArray input in
    volts / (supply/254), supply the recorded plant's (else ``volts_per_count``), as ``sim_pwm`` converts a run.
    A recording of another plant, or without wheel speeds or inputs, is a one-line ConfigError."""
    from neurotrack.workflows.ros2 import topics
    from neurotrack.workflows.ros2.recording import read_recording

    rec = read_recording(path, what="log file")
    src = rec.source
    table = _recorded_table(rec.metadata, src)
    if "supply" in table.get("plant", {}):
        volts_per_count = float(table["plant"]["supply"]) / PWM_RANGE[1]
    if volts_per_count is None:
        raise ConfigError(f"log file '{src}': says no supply voltage to turn its inputs into PWM counts")
    stamps, speeds = _wheel_speeds(rec, _topic(rec, "sensor_msgs/msg/JointState", topics.JOINT_STATES,
                                               "wheel speeds"))
    pwm = _held_inputs(rec, _topic(rec, "std_msgs/msg/Float64MultiArray", topics.INPUT, "inputs"), stamps) \
        / volts_per_count
    t = (stamps - stamps[0]) * 1e-9
    if len(t) < 2:
        raise ConfigError(f"log file '{src}': {len(t)} wheel-speed sample; replay needs at least 2")
    dt = np.diff(t)
    if np.ptp(dt) > RECORDED_JITTER * np.median(dt):
        raise ConfigError(f"log file '{src}': its wheel speeds are not evenly sampled (periods {dt.min():.3g} to "
                          f"{dt.max():.3g} s)")
    if not (np.all(np.isfinite(speeds)) and np.all(np.isfinite(pwm))):
        raise ConfigError(f"log file '{src}': non-finite wheel speeds or inputs")
    gain = table.get("controller", {}).get("gains", {}).get("Gamma_W", float("nan"))
    return ExperimentLog(t=t, speeds=speeds, pwm=pwm, gain=float(gain), source=src, recorded=True,
                         scenario=rec.metadata.get("scenario"))


def log_pose(log: ExperimentLog, plant: Any, substeps: int = 50) -> np.ndarray:
    """ξ(t_k) from the logged wheel speeds: ξ̇ = R(θ)E⁺φ̇, φ̇ held over each period (the row at t_k
    holds the mean speed over (t_{k−1}, t_k]); RK4 with ``substeps`` per period from ``plant.pose0``."""
    geom = (plant.wheel_radius, plant.l1, plant.l2)

    def rate(xi: jax.Array, w: jax.Array) -> jax.Array:
        return forward_kinematics(xi[2], w, *geom)

    def period(xi: jax.Array, w: jax.Array) -> tuple[jax.Array, jax.Array]:
        h = log.sample_time / substeps

        def rk4(_: int, x: jax.Array) -> jax.Array:
            k1 = rate(x, w)
            k2 = rate(x + 0.5 * h * k1, w)
            k3 = rate(x + 0.5 * h * k2, w)
            k4 = rate(x + h * k3, w)
            return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)

        nxt = jax.lax.fori_loop(0, substeps, rk4, xi)
        return nxt, nxt

    xi0 = jnp.asarray(plant.pose0, float)
    _, poses = jax.lax.scan(period, xi0, jnp.asarray(log.speeds[1:]))
    return np.concatenate([np.asarray(xi0)[None], np.asarray(poses)])


def reference_pose(reference: Any, t: np.ndarray) -> np.ndarray:
    """ξ_d at the log's instants (references without their own state)."""
    if np.size(reference.initial_state()):
        raise ConfigError("reference.kind: the log replay needs a reference without its own state")
    z = reference.initial_state()
    return np.asarray(jax.vmap(lambda tt: reference.sample(z, tt)["pose"])(jnp.asarray(t)))


def log_replayable(plant_kind: Any) -> bool:
    """Whether plant kind ``plant_kind`` is one the shipped log can be compared with (its class's
    ``log_replay``); an unknown kind is not."""
    try:
        return bool(getattr(lookup("plant", plant_kind), "log_replay", False))
    except ConfigError:
        return False


def firmware_laws() -> list[str]:
    """The controller kinds replay-log can replay on the log (``firmware_replay`` on their class)."""
    return [k for k in kinds("controller") if getattr(lookup("controller", k), "firmware_replay", False)]


def replay_controller(loop: Any, log: ExperimentLog) -> np.ndarray:
    """PWM counts (N, 4) the loop's controller outputs when it reads the logged wheel speeds.

    Only for controllers that read nothing but the encoders (``firmware_replay``: tlnac-wheels); its state
    advances by its own discrete ``update`` once per log period."""
    ctrl, plant, ref = loop.controller, loop.plant, loop.reference
    if not getattr(ctrl, "firmware_replay", False):
        raise ConfigError(f"controller.kind: replay needs a wheel-speed controller ({', '.join(firmware_laws())}), "
                          f"not '{ctrl.kind}'")
    if np.size(ref.initial_state()):
        raise ConfigError("reference.kind: the log replay needs a reference without its own state")
    y0 = plant.measure(plant.initial_state())
    z = ref.initial_state()
    T = log.sample_time

    def one(c: Any, row: tuple[jax.Array, jax.Array]) -> tuple[Any, jax.Array]:
        t, w = row
        u, cdot, signals = ctrl.step(c, plant.with_measured_actuator_rates(y0, w), RefView(ref, z, t))
        return ctrl.update(c, cdot, T), jnp.stack([signals[f"pwm{i}"] for i in WHEELS])

    _, pwm = jax.lax.scan(one, ctrl.initial_state(y0), (jnp.asarray(log.t), jnp.asarray(log.speeds)))
    return np.asarray(pwm)


def shaft_power_check(log: ExperimentLog, plant: Any, t_steady: float) -> dict[str, float]:
    """Steady mean of the motors' shaft power if the armature saw u = PWM·supply/254 (eq. 2, linear):
    Σ K_a r_e φ̇_i (u_i − K_b r_e φ̇_i)/R_a. The robot gains no energy, so in steady state this must be
    ≥ 0 (it feeds friction); negative means the log cannot come from that motor model. Also the
    supply (volts at 254 counts) that would make it zero."""
    st = log.t >= t_steady
    w, counts = log.speeds[st], log.pwm[st]
    emf = plant.K_b * plant.gear_ratio * w
    u = counts * float(plant.supply) / PWM_RANGE[1]
    per_wheel = plant.K_a * plant.gear_ratio * w * (u - emf) / plant.R_a
    power = per_wheel.sum(axis=1)
    v_zero = float(PWM_RANGE[1] * np.sum(emf * w) / np.sum(counts * w))
    return {"shaft_power_W": float(power.mean()),
            **{f"shaft_power_w{i + 1}_W": float(per_wheel[:, i].mean()) for i in range(4)},
            "supply_for_zero_power_V": v_zero}


def _rms(a: np.ndarray, axis: int = 0) -> np.ndarray:
    return np.sqrt(np.mean(a**2, axis=axis))


def rise_time(t: np.ndarray, w: np.ndarray, target: float, fraction: float = 0.9) -> float:
    """First instant |w| reaches ``fraction`` of |target| (nan if never)."""
    hit = np.nonzero(np.abs(w) >= fraction * abs(target))[0]
    return float(t[hit[0]]) if len(hit) else float("nan")


def sim_pwm(signals: dict[str, np.ndarray], volts_per_count: float) -> np.ndarray:
    """(N, 4) PWM counts of a run: the controller's ``pwm<i>`` signals, else the voltages in counts."""
    if all(f"pwm{i}" in signals for i in WHEELS):
        return np.stack([signals[f"pwm{i}"] for i in WHEELS], axis=1)
    return np.stack([signals[f"u{i}"] for i in WHEELS], axis=1) / volts_per_count


def compare(t_sim: np.ndarray, speeds_sim: np.ndarray, pwm_sim: np.ndarray, log: ExperimentLog,
            t_steady: float) -> list[dict[str, float]]:
    """One row per wheel: RMS sim − log (speed, PWM) over the log, steady means and spreads, rise times."""
    def interp(a: np.ndarray) -> np.ndarray:  # the run at the log's instants
        return np.stack([np.interp(log.t, t_sim, a[:, i]) for i in range(4)], axis=1)

    ws, ps = interp(speeds_sim), interp(pwm_sim)
    st = log.t >= t_steady
    if not np.any(st):
        raise ConfigError(f"sim.steady_fraction: the steady window (t ≥ {t_steady:.3g} s) is past the log's end")
    rows = []
    for i in range(4):
        w_ss_log, w_ss_sim = log.speeds[st, i].mean(), ws[st, i].mean()
        rows.append({
            "wheel": i + 1,
            "speed_rms_diff": float(_rms(ws[:, i] - log.speeds[:, i])),
            "speed_ss_sim": float(w_ss_sim), "speed_ss_log": float(w_ss_log),
            "speed_std_sim": float(ws[st, i].std()), "speed_std_log": float(log.speeds[st, i].std()),
            "rise90_sim": rise_time(log.t, ws[:, i], w_ss_sim), "rise90_log": rise_time(log.t, log.speeds[:, i],
                                                                                     w_ss_log),
            "pwm_rms_diff": float(_rms(ps[:, i] - log.pwm[:, i])),
            "pwm_ss_sim": float(ps[st, i].mean()), "pwm_ss_log": float(log.pwm[st, i].mean()),
            "pwm_std_sim": float(ps[st, i].std()), "pwm_std_log": float(log.pwm[st, i].std()),
        })
    return rows


def pose_rms(errors: np.ndarray, t: np.ndarray, t_steady: float) -> dict[str, dict[str, float]]:
    """RMS of (x, y, θ) errors over the whole log and over t ≥ t_steady (x, y also in cm)."""
    st = t >= t_steady
    out = {}
    for j, n in enumerate(("x", "y", "theta")):
        out[n] = {"rms": float(_rms(errors[:, j])), "rms_steady": float(_rms(errors[st, j]))}
    return out
