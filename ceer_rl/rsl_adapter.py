"""Everything that touches rsl-rl (pinned to 5.5.2) lives in this module, and in ``ceer_rl.student``
for the student's model and algorithm (rsl-rl subclasses).

* :class:`RslVecEnv` adapts a :class:`~ceer_envs.vector_env.CeerVectorEnv` to
  ``rsl_rl.env.VecEnv``: observation groups become a TensorDict of torch tensors that
  share memory with numpy arrays (``torch.from_numpy``), actions are read as numpy
  views of the policy's tensor.
* :class:`CeerRunner` is rsl-rl's ``OnPolicyRunner`` with atomic checkpoints.
* :func:`make_runner` builds the runner from a plain config dict; ``learner_threads``
  gives PPO's update its own torch thread count (the rollout's small per-step batches
  run fastest on one thread, the update's minibatches on all cores).
* The checkpoint layout (``actor_state_dict``, ``iter``, ...), its loading (always
  ``weights_only=True``: a checkpoint is data, never code), weight averaging of saves and the
  log tags of the training curve are known here alone.
"""

from __future__ import annotations

import contextlib
import copy
import io
import os
import pickle
import re
import weakref
from pathlib import Path
from typing import Any

import numpy as np
import torch
from rsl_rl.algorithms import Distillation
from rsl_rl.env import VecEnv
from rsl_rl.runners import OnPolicyRunner
from tensordict import TensorDict

from ceer_envs.atomic import replacing
from ceer_envs.mirror import action_mirror
from ceer_envs.vector_env import CeerVectorEnv

CHECKPOINT_PATTERN = re.compile(r"^model_(\d+)\.pt$")
NETWORKS = ("actor_state_dict", "critic_state_dict")
"""The networks of a checkpoint (weights, observation normaliser, action std)."""
DISTILLATION_NETWORKS = ("student_state_dict", "teacher_state_dict")
"""The networks of a checkpoint of rsl-rl's Distillation (stage 1 of ``ablation=no_fq``)."""
POLICY_SETS = ("actor", "student")
"""The observation sets of rsl-rl's deployable networks (PPO's actor, Distillation's student)."""
CURVE_TAGS = {"mean_episode_length": "Train/mean_episode_length", "mean_reward": "Train/mean_reward",
              "collection_s": "Perf/collection_time", "learning_s": "Perf/learning_time"}
"""The training curve's series and rsl-rl's TensorBoard tag of each."""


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
    with replacing(Path(path)) as tmp:
        torch.save(obj, tmp)


def load_checkpoint(path: Path | str) -> dict:
    """A checkpoint's contents, loaded as data (``weights_only=True``): tensors, numbers, strings,
    lists and dicts. A file that holds pickled objects is refused with a one-line error naming it."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such checkpoint")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(f"{path}: refused, the checkpoint holds pickled objects, not only tensors and plain "
                         f"data ({first[:160]})") from None
    except (RuntimeError, EOFError, OSError) as exc:
        raise ValueError(f"{path}: not a readable checkpoint ({str(exc).splitlines()[0][:160]})") from None
    if not isinstance(state, dict) or "iter" not in state or not any(
            all(k in state for k in networks) for networks in (NETWORKS, DISTILLATION_NETWORKS)):
        raise ValueError(f"{path}: not a ceer-train checkpoint (expected {', '.join(NETWORKS)} and iter, or "
                         f"Distillation's {', '.join(DISTILLATION_NETWORKS)} and iter)")
    return state


def checkpoint_iteration(state: dict) -> int:
    """The last iteration a checkpoint's state completed (0-based)."""
    return int(state["iter"])


def checkpoint_env_state(state: dict) -> dict | None:
    """The env's state kept in a checkpoint (``CeerVectorEnv.state_dict()``), None in older files."""
    return state.get("env_state")


def average_checkpoints(paths: list[Path], base: int = -1) -> dict:
    """The checkpoint ``paths[base]`` (default: the last) with its networks' float tensors
    averaged over all of ``paths`` (integer counters, optimizer, env state and ``iter`` stay
    the base's); ``averaged_from`` lists the iterations and ``averaged_runs`` the run of each."""
    checkpoints = [load_checkpoint(p) for p in paths]
    out = dict(checkpoints[base])
    for net in NETWORKS:
        ref = out[net]
        for p, ck in zip(paths, checkpoints, strict=True):
            sd = ck[net]
            if sd.keys() != ref.keys() or any(sd[k].shape != ref[k].shape for k in ref):
                raise ValueError(f"{p}: {net} has other tensors or shapes than {paths[base].name}; "
                                 "only saves of one network layout can be averaged")
        out[net] = {k: torch.stack([ck[net][k] for ck in checkpoints]).mean(0) if v.is_floating_point() else v
                    for k, v in ref.items()}
    out["averaged_from"] = [checkpoint_iteration(ck) for ck in checkpoints]
    out["averaged_runs"] = [str(p.parent) for p in paths]
    return out


def averaged_from(state: dict) -> list[int] | None:
    """The iterations a checkpoint is the mean of (None: a plain save)."""
    its = state.get("averaged_from")
    return None if its is None else [int(i) for i in its]


POLICY_NETWORKS = ("actor_state_dict", "student_state_dict")
"""Where a checkpoint keeps its deployable policy: PPO's actor, or Distillation's student."""


def policy_state_dict(state: dict, where: str = "checkpoint") -> dict:
    """The deployable policy's weights of a checkpoint: a Distillation checkpoint's student (its
    ``actor_state_dict``-less layout), else PPO's actor. Refuses a checkpoint with neither."""
    if "student_state_dict" in state:
        return state["student_state_dict"]
    if "actor_state_dict" in state:
        return state["actor_state_dict"]
    raise ValueError(f"{where}: no policy weights (expected one of {', '.join(POLICY_NETWORKS)}; "
                     f"found {sorted(k for k in state if k.endswith('_state_dict'))})")


def algorithm_name(train_cfg: dict) -> str:
    """The rsl-rl algorithm class of a runner config (``PPO``, ``Distillation``, ``module:Class``)."""
    return str(train_cfg["algorithm"]["class_name"])


def switch_algorithm(runner: CeerRunner, train_cfg: dict, log_dir: Path, learner_threads: int | None,
                     critic_state: dict | None) -> CeerRunner:
    """A new runner of ``train_cfg``'s algorithm on ``runner``'s env, at its iteration, whose policy
    starts as ``runner``'s (Distillation's student becomes PPO's actor) and whose critic starts from
    ``critic_state`` (a checkpoint with ``critic_state_dict``, e.g. the distilled teacher's). The
    action noise starts as ``critic_state``'s actor's, as the CEER student's starts at its teacher's
    (behaviour cloning leaves a distilled student's at its initial value). The optimizer starts fresh."""
    policy = dict(policy_state_dict(runner.alg.save(), where=f"the {type(runner.alg).__name__} runner"))
    source_actor = (critic_state or {}).get("actor_state_dict", {})
    for key in [k for k in policy if k.startswith("distribution.") and k in source_actor]:
        if policy[key].shape == source_actor[key].shape:
            policy[key] = source_actor[key].clone()
    runner.close_logs()
    new = make_runner(runner.env.env, train_cfg, log_dir=log_dir, learner_threads=learner_threads)
    load = {"actor_state_dict": policy}
    if hasattr(new.alg, "critic"):
        if critic_state is None or "critic_state_dict" not in critic_state:
            raise ValueError(f"switching to {algorithm_name(train_cfg)}: no critic to start from (init_from's "
                             "checkpoint has none)")
        load["critic_state_dict"] = critic_state["critic_state_dict"]
    new.alg.load(load, {"actor": True, "critic": "critic_state_dict" in load}, True)
    new.current_learning_iteration = runner.current_learning_iteration
    return new


def load_networks(runner: CeerRunner, state: dict) -> None:
    """Replace the runner's actor and critic (weights, normalisers, std) by those of ``state``."""
    runner.alg.load({k: state[k] for k in NETWORKS}, {"actor": True, "critic": True}, strict=True)


def read_curve(run: Path) -> dict[str, dict[int, float]]:
    """The training curve of a run folder's TensorBoard logs: series (CURVE_TAGS) -> {iteration: value}."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run), size_guidance={"scalars": 0})
    acc.Reload()
    tags = set(acc.Tags().get("scalars", []))
    return {name: {e.step: e.value for e in acc.Scalars(tag)} for name, tag in CURVE_TAGS.items() if tag in tags}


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

    def load(self, path: str, load_cfg: dict | None = None, strict: bool = True,
             map_location: str | None = None) -> dict:
        """rsl-rl's ``load``, reading the file as data only (:func:`load_checkpoint`)."""
        loaded = load_checkpoint(path)
        if self.alg.load(loaded, load_cfg, strict):
            self.current_learning_iteration = checkpoint_iteration(loaded)
        return loaded.get("infos")

    def swap_env(self, env: CeerVectorEnv) -> None:
        """Go on training on ``env`` (same observation layout and number of worlds), e.g. the
        env of the next phase of a schedule; it takes over the current env's state."""
        old = self.env.env
        if env.num_envs != old.num_envs or {g: b.shape for g, b in env.observations().items()} != {
                g: b.shape for g, b in old.observations().items()}:
            raise ValueError("swap_env: the new env's worlds or observation groups differ from the current one's")
        env.load_state_dict(old.state_dict())
        self.env = RslVecEnv(env)

    def apply_algorithm_settings(self, algorithm: dict, set_learning_rate: bool) -> None:
        """Set PPO's ``schedule`` and ``entropy_coef`` from ``algorithm`` (rsl-rl's algorithm config)
        and, when ``set_learning_rate`` or under a fixed schedule, its ``learning_rate``; under the
        adaptive schedule a resumed run otherwise keeps the rate it had adapted to."""
        alg = self.alg
        if algorithm.get("class_name", type(alg).__name__).split(":")[-1] != type(alg).__name__:
            raise ValueError(f"algo.algorithm.class_name: {algorithm['class_name']}, but the runner runs "
                             f"{type(alg).__name__} (a phase that changes it goes through switch_algorithm)")
        if "imitation" in algorithm:  # the student's stage (ceer_rl.student.StudentPPO)
            if not hasattr(alg, "imitation"):
                raise ValueError(f"algo.algorithm.imitation: {type(alg).__name__} has no imitation stage")
            alg.imitation = bool(algorithm["imitation"])
        if "ppo_imitation_coef" in algorithm:
            if not hasattr(alg, "ppo_imitation_coef"):
                raise ValueError(f"algo.algorithm.ppo_imitation_coef: {type(alg).__name__} has no imitation loss")
            if float(algorithm["ppo_imitation_coef"]) < 0:
                raise ValueError(f"algo.algorithm.ppo_imitation_coef: {algorithm['ppo_imitation_coef']}; expected >= 0")
            alg.ppo_imitation_coef = float(algorithm["ppo_imitation_coef"])
        if hasattr(alg, "entropy_coef"):  # PPO's; Distillation has a fixed rate and no entropy
            alg.schedule = algorithm.get("schedule", alg.schedule)
            alg.entropy_coef = float(algorithm.get("entropy_coef", alg.entropy_coef))
        if set_learning_rate or getattr(alg, "schedule", "fixed") == "fixed":
            alg.learning_rate = float(algorithm.get("learning_rate", alg.learning_rate))
            for group in alg.optimizer.param_groups:
                group["lr"] = alg.learning_rate


def save_path(run_dir: Path, iteration: int) -> Path:
    """Where rsl-rl's runner saves the checkpoint of ``iteration`` in ``run_dir``."""
    return Path(run_dir) / f"model_{iteration}.pt"


def latest_checkpoint(run_dir: Path) -> Path | None:
    """The ``model_<it>.pt`` with the highest iteration in ``run_dir``, or None."""
    best: tuple[int, Path] | None = None
    for p in Path(run_dir).glob("model_*.pt"):
        m = CHECKPOINT_PATTERN.match(p.name)
        if m and (best is None or int(m.group(1)) > best[0]):
            best = (int(m.group(1)), p)
    return best[1] if best else None


def make_runner(env: CeerVectorEnv, train_cfg: dict, log_dir: Path | None,
                learner_threads: int | None = None, quiet: bool = False) -> CeerRunner:
    """rsl-rl runner for ``env``; ``train_cfg`` is rsl-rl 5.5's dict (copied, never mutated).

    ``learner_threads``: torch threads for PPO's update (0: every core; None: leave the
    current setting), restored to the rollout's count when the update returns. ``quiet``: without
    rsl-rl's printout of the networks (training shows it; loading a policy to use it need not).
    """
    allowed = env.cfg.actor_groups
    for policy_set in POLICY_SETS:
        groups = train_cfg.get("obs_groups", {}).get(policy_set, [])
        leaked = [g for g in groups if allowed is not None and g not in allowed]
        if leaked:
            raise ValueError(f"algo.obs_groups.{policy_set}: {list(groups)} reads {leaked}, which this task keeps "
                             f"from its policy; expected some of {list(allowed)}")
    with contextlib.redirect_stdout(io.StringIO()) if quiet else contextlib.nullcontext():
        runner = CeerRunner(RslVecEnv(env), resolve_unsensed_terms(train_cfg, env),
                            log_dir=str(log_dir) if log_dir else None, device="cpu")
    if learner_threads is not None:
        runner.alg.update = _with_torch_threads(runner.alg.update, learner_threads or (os.cpu_count() or 1))
    return runner


def resolve_unsensed_terms(train_cfg: dict, env: CeerVectorEnv) -> dict:
    """A copy of ``train_cfg`` whose student actor gets, for the terms of its estimated groups that
    its ``unsensed_terms`` names, their positions in the teacher's input (``unsensed_index``)."""
    from ceer_rl.student import ESTIMATOR_INPUTS, TEACHER_GROUPS, teacher_spans

    cfg = copy.deepcopy(train_cfg)
    actor = cfg.get("actor", {})
    names = actor.pop("unsensed_terms", None)
    if not names:
        return cfg
    if not str(actor.get("class_name", "")).endswith("EERootStudent"):
        raise ValueError(f"algo.actor.unsensed_terms: {list(names)} is for the student's estimators "
                         f"(ceer_rl.student:EERootStudent); this actor is {actor.get('class_name')}")
    layout = env.observation_layout()
    spans = teacher_spans({g: layout[g][-1]["stop"] for g in TEACHER_GROUPS})
    positions = {t["term"]: range(spans[g].start + t["start"], spans[g].start + t["stop"])
                 for g in ESTIMATOR_INPUTS for t in layout[g]}
    unknown = [n for n in names if n not in positions]
    if unknown:
        raise ValueError(f"algo.actor.unsensed_terms: {unknown} are not terms of the groups the estimators "
                         f"rebuild ({', '.join(ESTIMATOR_INPUTS)}); expected some of {list(positions)}")
    actor["unsensed_index"] = [i for n in names for i in positions[n]]
    return cfg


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


def resume(runner: CeerRunner, checkpoint: Path | dict) -> int:
    """Load every state (models, optimizer, iteration, env) of ``checkpoint`` (a file, or its
    :func:`load_checkpoint` contents; without an optimizer state, the optimizer starts fresh).
    Returns the number of iterations completed: a checkpoint is saved at the end of iteration
    ``iter`` (0-based), so training goes on with iteration ``iter + 1``. (The learning rate is the
    optimizer's, as saved; :meth:`CeerRunner.apply_algorithm_settings` sets the config's.)
    """
    state = checkpoint if isinstance(checkpoint, dict) else load_checkpoint(checkpoint)
    # a shipped student keeps no optimizer state (its size limit): training goes on with a fresh one
    has_optimizer = "optimizer_state_dict" in state
    runner.alg.load(state, None if has_optimizer else {"actor": True, "critic": True, "iteration": True}, True)
    env_state = checkpoint_env_state(state)
    if env_state is not None:  # older files kept no env state
        runner.env.env.load_state_dict(env_state)
    runner.current_learning_iteration = checkpoint_iteration(state) + 1
    return runner.current_learning_iteration


def widen_inputs(state: dict, obs_groups: dict[str, list[str]], old_layout: dict, new_layout: dict) -> dict:
    """A copy of ``state`` whose networks take ``new_layout``'s observations: the layout
    (``CeerVectorEnv.observation_layout()``) of the env they were trained on, ``old_layout``, with
    terms added. Each added input gets zero weights in the first layer and a unit normaliser
    (mean 0, std 1), so the networks compute what they did; the other inputs keep theirs.
    ``obs_groups``: the groups each network (``actor``, ``critic``) concatenates, in order."""
    out = dict(state)
    for net, key in (("actor", "actor_state_dict"), ("critic", "critic_state_dict")):
        old_idx, new_idx, old_dim, new_dim = _input_map(obs_groups[net], old_layout, new_layout)
        sd = dict(state[key])
        if sd["obs_normalizer._mean"].shape[-1] != old_dim:
            raise ValueError(f"widen_inputs: the checkpoint's {net} takes {sd['obs_normalizer._mean'].shape[-1]} "
                             f"inputs, its layout {old_dim}")
        for name, fill in (("obs_normalizer._mean", 0.0), ("obs_normalizer._var", 1.0), ("obs_normalizer._std", 1.0)):
            wide = torch.full((1, new_dim), fill, dtype=sd[name].dtype)
            wide[:, new_idx] = sd[name][:, old_idx]
            sd[name] = wide
        weight = sd["mlp.0.weight"]
        wide = torch.zeros((weight.shape[0], new_dim), dtype=weight.dtype)
        wide[:, new_idx] = weight[:, old_idx]
        sd["mlp.0.weight"] = wide
        out[key] = sd
    return out


def _input_map(groups: list[str], old_layout: dict, new_layout: dict) -> tuple:
    """Indices of the old inputs in the old and the new concatenated vector, and both sizes."""
    old_idx, new_idx = [], []
    old_off = new_off = 0
    for g in groups:
        old_terms = {t["term"]: t for t in old_layout[g]}
        new_terms = {t["term"]: t for t in new_layout[g]}
        dropped = [t for t in old_terms if t not in new_terms]
        if dropped:
            raise ValueError(f"widen_inputs: group {g} loses the term(s) {dropped}; only added terms widen")
        for name, t in new_terms.items():
            o = old_terms.get(name)
            if o is None:
                continue
            if o["stop"] - o["start"] != t["stop"] - t["start"]:
                raise ValueError(f"widen_inputs: {g}.{name} has {o['stop'] - o['start']} values before and "
                                 f"{t['stop'] - t['start']} now")
            old_idx += range(old_off + o["start"], old_off + o["stop"])
            new_idx += range(new_off + t["start"], new_off + t["stop"])
        old_off += old_layout[g][-1]["stop"]
        new_off += new_layout[g][-1]["stop"]
    return torch.tensor(old_idx), torch.tensor(new_idx), old_off, new_off


def initialize(runner: CeerRunner, state: dict) -> None:
    """Start a fresh run (iteration 0, a new optimizer) from another run's networks and env state:
    the same layout's actor and critic, or a teacher's for a student (``StudentPPO.load``), or for
    Distillation the teacher to distil (its student starts fresh)."""
    if isinstance(runner.alg, Distillation):
        runner.alg.load(state, {"teacher": True}, True)
    else:
        runner.alg.load(state, {"actor": True, "critic": True}, True)
    env_state = checkpoint_env_state(state)
    if env_state is not None:
        runner.env.env.load_state_dict(env_state)


def learn(runner: CeerRunner, iterations: int, first: bool) -> int:
    """Train ``iterations`` iterations from the runner's current one (``first``: the run's very
    first, which spreads the initial episode lengths); the last one is saved. Returns the next
    iteration."""
    runner.learn(num_learning_iterations=iterations, init_at_random_ep_len=first)
    runner.current_learning_iteration += 1
    return runner.current_learning_iteration


def load_policy(checkpoint: Path, env: CeerVectorEnv, train_cfg: dict, true_groups: tuple[str, ...] = ()):
    """Inference policy (observations as numpy groups -> numpy actions) from a checkpoint: PPO's
    actor, or a Distillation checkpoint's student, loaded strictly into ``train_cfg``'s actor (a
    PPO config, as a run's final one is): every weight must be there and fit. ``true_groups``: a
    student's estimated groups its policy reads true instead (``EERootStudent.read_true_groups``)."""
    if algorithm_name(train_cfg) == "Distillation":
        raise ValueError("load_policy: train_cfg is a Distillation config; pass the run's PPO config (its actor "
                         "is the distilled student's network)")
    state = load_checkpoint(checkpoint)
    runner = make_runner(env, train_cfg, log_dir=None, quiet=True)
    runner.alg.load({"actor_state_dict": policy_state_dict(state, where=str(checkpoint))}, {"actor": True}, True)
    if true_groups:
        actor = runner.alg.get_policy()
        if not hasattr(actor, "read_true_groups"):
            raise ValueError(f"--true-groups: {checkpoint} is not a student ({type(actor).__name__} reads "
                             "its observation groups as they are)")
        actor.read_true_groups(tuple(true_groups))
    policy = runner.get_inference_policy()

    def act(observations: dict[str, np.ndarray]) -> np.ndarray:
        obs = TensorDict({g: torch.from_numpy(b.copy()) for g, b in observations.items()},
                         batch_size=[len(next(iter(observations.values())))])  # any number of worlds
        with torch.inference_mode():
            return policy(obs).numpy()

    return act
