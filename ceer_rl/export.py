"""``ceer-export onnx``: the shipped student as one ONNX graph, with what a deployment needs.

``ceer-export onnx --policy RUN_OR_CHECKPOINT_DIR [--out FILE.onnx]`` writes the student's whole
inference (input normaliser, the f_q and f_p estimators, the teacher-layout normaliser, the policy
MLP) as ONNX: inputs ``proprio`` (1, 151) and ``command_ee`` (1, 16), output ``actions`` (1, 29),
the mean action. The file's metadata (``metadata_props``, JSON values) carries the deployment's
contract: joint names in action order, the default pose, the action scale (target = default +
scale * clip(action), rad), the PD gains and effort limits, the observation layout of ``proprio`` (terms, scales,
histories, newest first), the command's columns and root horizon, and the control and physics rates
(``ceer_rl.deploy.contract``; ``ceer-deploy sim2sim`` runs a file from them alone). It is
checked on export: onnxruntime's output equals torch's to 1e-5 on random inputs drawn from the
student's input statistics (its normaliser's mean and std: the inputs it was trained on).

``--walker RUN``: the command gate of the student and a walker (``ceer_rl.gate``) as one graph, with
the same inputs and outputs (default file ``gated.onnx``); its metadata adds ``gate`` (the walker's
checkpoint and the gate's bands). A walker that reads a gait clock (``ceer_envs.mdp.gait``) adds
the input ``gait_clock`` (1, 2), (sin, cos) of 2 pi t / period at the time t (s) since the
controller started, and the metadata key ``gait_clock_period_s``.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig
from torch import nn

from ceer_envs.atomic import replacing
from ceer_envs.command import COLUMNS, ROOT_HORIZON_S
from ceer_envs.mdp.gait import GAIT_CLOCK, gait_clock_features
from ceer_rl.config import make_env, runner_cfg
from ceer_rl.deploy.contract import FORMAT, METADATA_KEYS, OPTIONAL_KEYS
from ceer_rl.eval import load_tracking_run, load_walker_run
from ceer_rl.gate import CLOCK_FIELD, GateCfg, GatedActions
from ceer_rl.rsl_adapter import make_runner
from ceer_rl.student import EERootStudent, StudentPolicy
from ceer_robots.g1 import JOINT_DRIVES, JOINT_NAMES

TOLERANCE = 1e-5
CHECK_SAMPLES = 64


def deployment_metadata(env) -> dict:
    """The deployment contract (``METADATA_KEYS``) of a student acting in ``env`` (a
    ``CEER/G1EERoot-v0`` env): what ``ceer-export onnx`` writes into the file's metadata."""
    layout = env.observation_layout()
    return {
        "ceer_format": FORMAT, "joint_names": list(JOINT_NAMES),
        "default_joint_pos_rad": env.default_joint_pos.tolist(), "action_scale_rad": env.action_scale.tolist(),
        "action_clip": float(env.cfg.action.clip),
        "kp_nm_rad": [JOINT_DRIVES[j].kp for j in JOINT_NAMES], "kd_nms_rad": [JOINT_DRIVES[j].kd for j in JOINT_NAMES],
        "effort_limit_nm": [JOINT_DRIVES[j].effort_limit_nm for j in JOINT_NAMES],
        "observation_layout": {"proprio": layout["proprio"]}, "command_columns": list(COLUMNS),
        "command_root_horizon_s": ROOT_HORIZON_S, "policy_hz": round(1.0 / env.step_dt),
        "physics_hz": round(env.decimation / env.step_dt),
        "inputs": {"proprio": [1, layout["proprio"][-1]["stop"]], "command_ee": [1, len(COLUMNS)]},
        "outputs": {"actions": [1, len(JOINT_NAMES)]},
    }


def student_policy(policy: Path) -> tuple[StudentPolicy, dict]:
    """The trained student of a run or checkpoint folder, and the metadata of its deployment."""
    ckpt, cfg = load_tracking_run(policy)
    env = make_env(cfg, num_envs=1, seed=0)
    runner = make_runner(env, runner_cfg(cfg), log_dir=None, quiet=True)
    runner.load(str(ckpt), load_cfg={"actor": True})
    actor = runner.alg.get_policy()
    if not isinstance(actor, EERootStudent):
        raise ValueError(f"{ckpt}: its actor is a {type(actor).__name__}, not the EE-root student "
                         "(ceer-export onnx exports students)")
    return StudentPolicy(actor), deployment_metadata(env)


class ConcatenatedInputs(nn.Module):
    """A module of one input (its inputs side by side: ``proprio``, ``command_ee``[, ``gait_clock``])
    taking them apart."""

    def __init__(self, module: nn.Module) -> None:
        super().__init__()
        self.module = module

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        return self.module(torch.cat(inputs, dim=-1))


WALKER_INPUTS = (["proprio", "command_ee"], ["proprio", "command_ee", GAIT_CLOCK])
"""The inputs a walker's actor may read, in its order (the clock last)."""


def walker_module(walker: Path, student: tuple[Path, DictConfig]) -> tuple[nn.Module, Path, float]:
    """The walker run's actor as a module ``(proprio, command_ee[, gait_clock]) -> mean actions``,
    its checkpoint and its gait clock's period (s; 0: none); refused if it is not a walker on the
    student's ``proprio`` settings."""
    ckpt, cfg = load_walker_run(walker, student)
    env = make_env(cfg, num_envs=1, seed=0)
    runner = make_runner(env, runner_cfg(cfg), log_dir=None, quiet=True)
    runner.load(str(ckpt), load_cfg={"actor": True})
    actor = runner.alg.get_policy()
    if list(actor.obs_groups) not in WALKER_INPUTS:
        raise ValueError(f"--walker {ckpt}: its actor reads {list(actor.obs_groups)}; expected one of "
                         f"{WALKER_INPUTS}")
    period = float(cfg.task.observations.get(CLOCK_FIELD, 0.0)) if GAIT_CLOCK in actor.obs_groups else 0.0
    return ConcatenatedInputs(actor.as_onnx().eval()), ckpt, period


def gated_policy(policy: Path, walker: Path) -> tuple[GatedActions, dict]:
    """The student of ``policy`` gated with the walker of ``walker`` (``ceer_rl.gate``), and the
    deployment metadata (the student's, and ``gate``: the walker's checkpoint and the bands; with a
    clocked walker the input ``gait_clock`` and ``gait_clock_period_s``)."""
    student, meta = student_policy(policy)
    module, ckpt, period = walker_module(walker, load_tracking_run(policy))
    gate = GateCfg()
    meta = {**meta, "gate": {"walker": str(ckpt), "travel_m": list(gate.travel_m), "turn_rad": list(gate.turn_rad)}}
    if period:
        meta["inputs"] = {**meta["inputs"], GAIT_CLOCK: [1, 2]}
        meta[CLOCK_FIELD] = period
    return GatedActions(student, module, gate).eval(), meta


def input_statistics(model, meta: dict) -> tuple[np.ndarray, np.ndarray]:
    """The mean and std of the student's inputs (``proprio`` then ``command_ee``) as its input
    normaliser has them; without one, 0 and 1."""
    dim = meta["inputs"]["proprio"][-1] + meta["inputs"]["command_ee"][-1]
    if isinstance(model, GatedActions):
        model = model.student
    norm = model.student.input_normalizer
    if not hasattr(norm, "_mean"):
        return np.zeros(dim), np.ones(dim)
    return norm._mean.reshape(-1).double().numpy(), norm._std.reshape(-1).double().numpy()


def onnx_difference(model, meta: dict, onnx_file: Path, samples: int = CHECK_SAMPLES, seed: int = 0) -> float:
    """The largest difference between onnxruntime's actions from ``onnx_file`` and torch's from
    ``model`` over ``samples`` random inputs drawn from the student's input statistics."""
    import onnxruntime as ort

    session = ort.InferenceSession(str(onnx_file), providers=["CPUExecutionProvider"])
    rng = np.random.default_rng(seed)
    mean, std = input_statistics(model, meta)
    n_p = meta["inputs"]["proprio"][-1]
    worst = 0.0
    for _ in range(samples):
        x = (mean + std * rng.normal(size=mean.shape)).astype(np.float32)[None]
        feeds = {"proprio": x[:, :n_p], "command_ee": x[:, n_p:]}
        if GAIT_CLOCK in meta["inputs"]:
            feeds[GAIT_CLOCK] = gait_clock_features(rng.uniform(0.0, 10.0, 1), meta[CLOCK_FIELD]).astype(np.float32)
        with torch.no_grad():
            expected = model(*(torch.from_numpy(v) for v in feeds.values())).numpy()
        got = session.run(["actions"], feeds)[0]
        worst = max(worst, float(np.max(np.abs(got - expected))))
    return worst


def export_onnx(policy: Path, out: Path, walker: Path | None = None) -> dict:
    """Write the student of ``policy`` (with ``walker``: gated with it, ``ceer_rl.gate``) to ``out``
    (atomically) and check it against torch; returns the metadata and the largest difference found."""
    import onnx

    model, meta = student_policy(policy) if walker is None else gated_policy(policy, walker)
    inputs = tuple(torch.zeros(shape) for shape in meta["inputs"].values())
    with replacing(out) as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the TorchScript exporter: one self-contained file
        torch.onnx.export(model, inputs, str(tmp), input_names=list(meta["inputs"]),
                          output_names=["actions"], dynamo=False)
        graph = onnx.load(str(tmp))
        for k in METADATA_KEYS + tuple(k for k in OPTIONAL_KEYS if k in meta):
            graph.metadata_props.add(key=k, value=json.dumps(meta[k]))
        onnx.save(graph, str(tmp))
    worst = onnx_difference(model, meta, out)
    if worst > TOLERANCE:
        out.unlink()
        raise ValueError(f"{out}: onnxruntime differs from torch by {worst:.2e} (> {TOLERANCE:g}); not written")
    return {"metadata": meta, "max_abs_diff": worst}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="ceer-export", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("onnx", help="the student as ONNX with its deployment metadata")
    p.add_argument("--policy", type=Path, required=True, help="a student run or checkpoint folder")
    p.add_argument("--walker", type=Path, default=None, metavar="RUN",
                   help="a walker run (stage=walker): export the command gate of the student and it")
    p.add_argument("--out", type=Path, default=None, help="default: POLICY/policy.onnx (with --walker: gated.onnx)")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    folder = args.policy if args.policy.is_dir() else args.policy.parent
    out = args.out or folder / ("policy.onnx" if args.walker is None else "gated.onnx")
    try:
        result = export_onnx(args.policy, out, args.walker)
    except (FileNotFoundError, ValueError) as exc:
        print(f"ceer-export: error: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {out}: onnxruntime matches torch to {result['max_abs_diff']:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
