"""Everything that touches rsl-rl (pinned >=5.5,<6) lives in this module.

* :class:`RslVecEnv` adapts a :class:`~ceer_envs.vector_env.CeerVectorEnv` to
  ``rsl_rl.env.VecEnv``: observation groups become a TensorDict of torch tensors that
  share memory with numpy arrays (``torch.from_numpy``), actions are read as numpy
  views of the policy's tensor.
* :class:`CeerRunner` is rsl-rl's ``OnPolicyRunner`` with atomic checkpoints.
* :func:`make_runner` builds the runner from a plain config dict; ``learner_threads``
  gives PPO's update its own torch thread count (the rollout's small per-step batches
  run fastest on one thread, the update's minibatches on all cores).
"""

from __future__ import annotations

import copy
import math
import os
import re
import weakref
from pathlib import Path
from typing import Any

import numpy as np
import torch
from rsl_rl.env import VecEnv
from rsl_rl.runners import OnPolicyRunner
from tensordict import TensorDict

from ceer_envs.mirror import action_mirror
from ceer_envs.vector_env import CeerVectorEnv

CHECKPOINT_PATTERN = re.compile(r"^model_(\d+)\.pt$")


class RslVecEnv(VecEnv):
    """rsl-rl view of a CEER vector env (CPU tensors).

    rsl-rl keeps a reference to the observation TensorDict of the step *before* the
    env is stepped again (``PPO.act`` stores it, ``process_env_step`` copies it into
    the rollout storage afterwards), so each step hands out a new set of arrays: one
    memcpy of the env's float32 buffers, wrapped without further copies.
    """

    def __init__(self, env: CeerVectorEnv, device: str = "cpu") -> None:
        if device != "cpu":
            raise ValueError(f"RslVecEnv runs on the CPU; got device={device!r}")
        self.env = env
        self.num_envs = env.num_envs
        self.num_actions = env.num_actions
        self.max_episode_length = env.max_episode_length
        self.device = device
        self.cfg = {"task": type(env.cfg).__name__, "num_envs": env.num_envs, "step_dt": env.step_dt}
        self._episode_length = torch.from_numpy(env.episode_length)

    @property
    def episode_length_buf(self) -> torch.Tensor:
        """Episode lengths, sharing memory with the env's counters. Shape: (num_envs,)"""
        return self._episode_length

    @episode_length_buf.setter
    def episode_length_buf(self, value: torch.Tensor) -> None:
        # rsl-rl assigns a new tensor for random initial episode lengths
        self.env.episode_length[:] = value.cpu().numpy()

    def _obs(self) -> TensorDict:
        groups = {g: torch.from_numpy(buf.copy()) for g, buf in self.env.observations().items()}
        return TensorDict(groups, batch_size=[self.num_envs])

    def get_observations(self) -> TensorDict:
        return self._obs()

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        info = self.env.step_inplace(actions.detach().cpu().numpy())
        env = self.env
        rewards = torch.from_numpy(env.rewards.reward.copy())
        dones = torch.from_numpy((env.terminated | env.truncated).astype(np.float32))
        extras = {"time_outs": torch.from_numpy(env.truncated.astype(np.float32)), "log": info["log"]}
        return self._obs(), rewards, dones, extras


def mirror_augmentation(env: RslVecEnv, obs: TensorDict | None = None,
                        actions: torch.Tensor | None = None) -> tuple[TensorDict | None, torch.Tensor | None]:
    """rsl-rl's symmetry ``data_augmentation_func``: the batch followed by its left-right
    mirror image (``ceer_envs.mirror``), observations group by group and actions."""
    groups, act = _torch_mirrors(env.env)
    obs_aug = None
    if obs is not None:
        obs_aug = TensorDict({k: torch.cat((v, v[..., groups[k][0]] * groups[k][1])) for k, v in obs.items()},
                             batch_size=[2 * obs.batch_size[0]], device=obs.device)
    act_aug = None if actions is None else torch.cat((actions, actions[..., act[0]] * act[1]))
    return obs_aug, act_aug


_MIRRORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""env -> ({group: (perm, sign)}, (perm, sign) of the actions) as tensors."""


def _torch_mirrors(env: CeerVectorEnv):
    if env not in _MIRRORS:
        as_torch = lambda m: (torch.from_numpy(m[0]), torch.from_numpy(m[1]))  # noqa: E731
        _MIRRORS[env] = ({k: as_torch(g.mirror()) for k, g in env.obs_groups.items()}, as_torch(action_mirror()))
    return _MIRRORS[env]


def atomic_torch_save(obj: Any, path: Path) -> None:
    """``torch.save`` to a temporary beside ``path``, synced, then renamed over it."""
    tmp = path.with_name(f".{path.name}.tmp")
    torch.save(obj, tmp)
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)


class CeerRunner(OnPolicyRunner):
    """OnPolicyRunner whose checkpoints are written atomically (temp file + rename) and keep
    the env's state (``env_state``: e.g. the motion library's adaptive bins) beside the models."""

    def save(self, path: str, infos: dict | None = None) -> None:
        saved = self.alg.save()
        saved["iter"] = self.current_learning_iteration
        saved["infos"] = infos
        saved["env_state"] = self.env.env.state_dict()
        atomic_torch_save(saved, Path(path))
        self.logger.save_model(path, self.current_learning_iteration)

    def close_logs(self) -> None:
        """Flush and close the TensorBoard writer. rsl-rl never closes it, and its events wait
        up to 10 s in a queue, so a process that exits right after ``learn`` could lose the
        last iterations' scalars (the card's curve and wall time read them)."""
        writer = getattr(self.logger, "writer", None)
        if writer is not None and hasattr(writer, "close"):
            writer.close()

    def load_env_state(self, path: str) -> bool:
        """Restore the env state of checkpoint ``path``; False when it has none (older files)."""
        state = torch.load(path, weights_only=False, map_location="cpu").get("env_state")
        if state is not None:
            self.env.env.load_state_dict(state)
        return state is not None


def latest_checkpoint(run_dir: Path) -> Path | None:
    """The ``model_<it>.pt`` with the highest iteration in ``run_dir``, or None."""
    best: tuple[int, Path] | None = None
    for p in Path(run_dir).glob("model_*.pt"):
        m = CHECKPOINT_PATTERN.match(p.name)
        if m and (best is None or int(m.group(1)) > best[0]):
            best = (int(m.group(1)), p)
    return best[1] if best else None


def make_runner(env: CeerVectorEnv, train_cfg: dict, log_dir: Path | None,
                learner_threads: int | None = None) -> CeerRunner:
    """rsl-rl runner for ``env``; ``train_cfg`` is rsl-rl 5.5's dict (copied, never mutated).

    ``learner_threads``: torch threads for PPO's update (0: every core; None: leave the
    current setting), restored to the rollout's count when the update returns.
    """
    runner = CeerRunner(RslVecEnv(env), copy.deepcopy(train_cfg), log_dir=str(log_dir) if log_dir else None,
                        device="cpu")
    if learner_threads is not None:
        runner.alg.update = _with_torch_threads(runner.alg.update, learner_threads or (os.cpu_count() or 1))
    return runner


def _with_torch_threads(fn, threads: int):
    """``fn`` run with ``threads`` torch threads (``run.__wrapped__`` is the function called)."""
    def run(*args, **kwargs):
        previous = torch.get_num_threads()
        torch.set_num_threads(threads)
        try:
            return run.__wrapped__(*args, **kwargs)
        finally:
            torch.set_num_threads(previous)

    run.__wrapped__ = fn
    return run


def resume(runner: CeerRunner, checkpoint: Path) -> int:
    """Load every state (models, optimizer, iteration, env) of ``checkpoint``.

    The optimizer's learning rate is the checkpoint's under the ``adaptive`` schedule (it is
    part of the run's state) and the config's under a ``fixed`` one (rsl-rl would keep the
    checkpoint's, so a fine-tuning run could not set its own). Returns the number of
    iterations completed: a checkpoint is saved at the end of iteration ``iter`` (0-based),
    so training goes on with iteration ``iter + 1``.
    """
    algo = runner.cfg["algorithm"]
    runner.load(str(checkpoint))
    runner.load_env_state(str(checkpoint))
    if algo.get("schedule", "adaptive") == "fixed" and "learning_rate" in algo:
        runner.alg.learning_rate = float(algo["learning_rate"])
        for group in runner.alg.optimizer.param_groups:
            group["lr"] = runner.alg.learning_rate
    runner.current_learning_iteration += 1
    return runner.current_learning_iteration


def scale_action_std(runner: CeerRunner, factor: float) -> torch.Tensor:
    """Multiply the actor's action std by ``factor`` (> 0), in place; return the new std.

    For a fine-tuning run that should explore less than the run it starts from. Works on
    rsl-rl's Gaussian distribution with either std parameterisation ("scalar" or "log").
    """
    if not factor > 0:
        raise ValueError(f"resume_from_std_scale={factor}: expected a number > 0")
    dist = runner.alg.actor.distribution
    with torch.no_grad():
        if getattr(dist, "std_type", None) == "scalar":
            dist.std_param.mul_(factor)
            return dist.std_param.detach().clone()
        if getattr(dist, "std_type", None) == "log":
            dist.log_std_param.add_(math.log(factor))
            return dist.log_std_param.detach().exp()
    raise ValueError(f"resume_from_std_scale: the actor's distribution {type(dist).__name__} has no "
                     "scalar or log std parameter to scale")


def load_policy(checkpoint: Path, env: CeerVectorEnv, train_cfg: dict):
    """Inference policy (obs TensorDict -> actions) from a checkpoint."""
    runner = make_runner(env, train_cfg, log_dir=None)
    runner.load(str(checkpoint), load_cfg={"actor": True})
    return runner.get_inference_policy()
