"""The contract an exported student carries in its ONNX metadata, and reading it back.

``ceer-export onnx`` writes each key of ``METADATA_KEYS`` as a JSON value in the file's
``metadata_props``; a deployment takes everything it needs from them and reads no project config.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ceer_envs.mdp.gait import GAIT_CLOCK

METADATA_KEYS = ("ceer_format", "joint_names", "default_joint_pos_rad", "action_scale_rad", "action_clip",
                 "kp_nm_rad", "kd_nms_rad", "effort_limit_nm", "observation_layout", "command_columns",
                 "command_root_horizon_s", "policy_hz", "physics_hz", "inputs", "outputs")
"""Every key an exported file carries (a deployment refuses a file that lacks one)."""
OPTIONAL_KEYS = ("gate", "gait_clock_period_s")
"""Keys a gated file adds (``ceer-export onnx --walker``): the gate's settings, and the period (s) of
the gait clock a clocked walker reads as the input ``gait_clock``."""

FORMAT = "ceer-student-onnx/1"
PER_JOINT_KEYS = ("default_joint_pos_rad", "action_scale_rad", "kp_nm_rad", "kd_nms_rad", "effort_limit_nm")


def read_metadata(path: Path) -> dict:
    """The deployment metadata of an exported file; a missing key is an error naming it."""
    import onnx

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such ONNX file (`ceer-export onnx --policy RUN` writes one)")
    try:
        model = onnx.load(str(path), load_external_data=False)
    except Exception as exc:  # onnx raises DecodeError and others on files that are not ONNX
        raise ValueError(f"{path}: not an ONNX file ({type(exc).__name__}: {exc})") from None
    props = {p.key: p.value for p in model.metadata_props}
    missing = [k for k in METADATA_KEYS if k not in props]
    if missing:
        raise ValueError(f"{path}: no CEER metadata key(s) {missing} (a file written by `ceer-export onnx` is needed)")
    out = {}
    for k in METADATA_KEYS + tuple(k for k in OPTIONAL_KEYS if k in props):
        try:
            out[k] = json.loads(props[k])
        except json.JSONDecodeError:
            raise ValueError(f"{path}: metadata key {k!r}: expected a JSON value, got {props[k][:60]!r}") from None
    return out


@dataclass(frozen=True)
class StudentContract:
    """The checked contents of a student's metadata (units in the names)."""

    path: Path
    joint_names: tuple[str, ...]
    default_joint_pos_rad: np.ndarray
    action_scale_rad: np.ndarray
    action_clip: float
    kp_nm_rad: np.ndarray
    kd_nms_rad: np.ndarray
    effort_limit_nm: np.ndarray
    proprio_layout: tuple[dict, ...]
    """The ``proprio`` input's terms in order: term, start, stop, width, history (newest first), scale."""
    proprio_dim: int
    command_columns: tuple[str, ...]
    command_root_horizon_s: float
    policy_hz: int
    physics_hz: int
    gait_clock_period_s: float = 0.0
    """The period (s) of the graph's input ``gait_clock``, (sin, cos) of 2 pi t / period at the time
    t since the controller started; 0: the graph has no such input."""

    @classmethod
    def read(cls, path: Path) -> StudentContract:
        """Read and check a file's contract; an inconsistency is an error naming the key."""
        return cls.from_metadata(read_metadata(Path(path)), Path(path))

    @classmethod
    def from_metadata(cls, meta: dict, path: Path) -> StudentContract:
        """Check the metadata ``meta`` (of the file ``path``, named in errors)."""
        if meta["ceer_format"] != FORMAT:
            raise ValueError(f"{path}: metadata key 'ceer_format' is {meta['ceer_format']!r}, expected {FORMAT!r}")
        joints = tuple(meta["joint_names"])
        arrays = {}
        for k in PER_JOINT_KEYS:
            v = np.asarray(meta[k], dtype=float)
            if v.shape != (len(joints),) or not np.isfinite(v).all():
                raise ValueError(f"{path}: metadata key {k!r}: expected {len(joints)} finite numbers (one per joint "
                                 f"of 'joint_names'), got shape {v.shape}")
            arrays[k] = v
        try:
            layout = tuple(dict(t) for t in meta["observation_layout"]["proprio"])
            dim = int(meta["inputs"]["proprio"][-1])
        except (KeyError, TypeError, IndexError):
            raise ValueError(f"{path}: metadata keys 'observation_layout' and 'inputs': expected the 'proprio' "
                             "input's layout and shape") from None
        stop = 0
        for t in layout:
            missing = [f for f in ("term", "start", "stop", "width", "history", "scale") if f not in t]
            if missing or t["start"] != stop or t["stop"] - t["start"] != t["width"] * t["history"]:
                raise ValueError(f"{path}: metadata key 'observation_layout': term {t.get('term')!r} "
                                 f"{'lacks ' + str(missing) if missing else 'does not follow the previous one'}")
            stop = t["stop"]
        if stop != dim:
            raise ValueError(f"{path}: metadata 'observation_layout' covers {stop} values, 'inputs' says {dim}")
        period = float(meta.get("gait_clock_period_s", 0.0))
        if (GAIT_CLOCK in meta["inputs"]) != (period > 0):
            raise ValueError(f"{path}: metadata 'inputs' {'has' if GAIT_CLOCK in meta['inputs'] else 'lacks'} "
                             f"{GAIT_CLOCK!r} but 'gait_clock_period_s' is {meta.get('gait_clock_period_s')}; "
                             "expected both (a clocked walker's gate) or neither")
        return cls(path=path, joint_names=joints, default_joint_pos_rad=arrays["default_joint_pos_rad"],
                   action_scale_rad=arrays["action_scale_rad"], action_clip=float(meta["action_clip"]),
                   kp_nm_rad=arrays["kp_nm_rad"], kd_nms_rad=arrays["kd_nms_rad"],
                   effort_limit_nm=arrays["effort_limit_nm"], proprio_layout=layout, proprio_dim=dim,
                   command_columns=tuple(meta["command_columns"]),
                   command_root_horizon_s=float(meta["command_root_horizon_s"]),
                   policy_hz=int(meta["policy_hz"]), physics_hz=int(meta["physics_hz"]),
                   gait_clock_period_s=period)
