"""``ceer-train``: PPO training of a CEER stage, configured by Hydra (``conf/``).

The run folder (``run_dir``) gets the resolved config (``config.yaml``), TensorBoard
logs and atomic checkpoints ``model_<it>.pt``. Running the same command again
resumes from the latest checkpoint (``resume=true``), so a killed run loses at most
one save interval. ``max_iterations`` is the total, not the number still to run.
``resume_from=PATH`` starts an empty run folder from a checkpoint file (models,
optimizer, iteration count and env state), e.g. a committed one on a fresh machine;
``init_from=PATH`` starts it at iteration 0 from another run's networks and env state (the
student from the teacher: ``stage=student``).
The config's ``schedule`` (:mod:`ceer_rl.schedule`) is applied phase by phase, and each
phase is printed when it starts, so a resumed run goes on in the phase it was in.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import hydra
import torch
from omegaconf import DictConfig, OmegaConf

from ceer_envs.atomic import write_text_atomic
from ceer_envs.registry import task_spec
from ceer_rl import schedule as sched
from ceer_rl import walk_expert
from ceer_rl.average import save_paths
from ceer_rl.config import load_run_config, make_env, runner_cfg, task_of, to_dict
from ceer_rl.rsl_adapter import (
    algorithm_name,
    average_checkpoints,
    checkpoint_iteration,
    initialize,
    latest_checkpoint,
    learn,
    load_checkpoint,
    load_networks,
    make_runner,
    resume,
    switch_algorithm,
    widen_inputs,
)


def train(cfg: DictConfig) -> Path:
    """Train (or resume) the run described by ``cfg``; return the run folder."""
    torch.set_num_threads(int(cfg.torch_threads))
    torch.manual_seed(int(cfg.seed))
    phases = sched.read_schedule(cfg)
    run_dir = Path(cfg.run_dir).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    write_text_atomic(run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))

    ckpt = latest_checkpoint(run_dir) if cfg.resume else None
    if ckpt is None and cfg.get("resume_from"):
        # a fresh run folder continuing a committed checkpoint (e.g. checkpoints/teacher/model.pt)
        ckpt = Path(cfg.resume_from).expanduser()
        if not ckpt.is_file():
            raise FileNotFoundError(f"resume_from={cfg.resume_from}: no such checkpoint")
    state = load_checkpoint(ckpt) if ckpt is not None else None
    start = checkpoint_iteration(state) + 1 if state is not None else 0
    total = int(cfg.max_iterations)

    # the runner of the phase that wrote the checkpoint loads it (a Distillation save at the end of
    # its phase is resumed by Distillation, and the loop below switches to the next phase's PPO)
    phase = sched.phase_at(phases, start - 1 if state is not None else start)
    phase_cfg = sched.config_at(cfg, phase)
    t0 = time.perf_counter()
    env = make_env(cfg, task=task_of(phase_cfg), seed=_env_seed(cfg, phase))
    print(f"[ceer-train] {cfg.stage.task}: {env.num_envs} worlds on {env.sim_threads} sim threads, "
          f"step {env.step_dt * 1000:.0f} ms, episode {env.max_episode_length} steps "
          f"(built in {time.perf_counter() - t0:.1f} s)", flush=True)
    runner = make_runner(env, runner_cfg(phase_cfg), log_dir=run_dir, learner_threads=int(cfg.learner_threads))
    if state is not None:
        start = resume(runner, state)
        print(f"[ceer-train] resumed from {ckpt} ({start} iterations done)", flush=True)
        if walk_expert.names_expert(cfg.get("init_from")):  # experts are not kept in checkpoints
            runner.alg.load(_init_state(cfg, env), None, True)
    elif (init := _init_state(cfg, env)) is not None:
        initialize(runner, init)
        print(f"[ceer-train] initialised from {cfg.init_from}", flush=True)
    if start >= total:
        print(f"[ceer-train] {run_dir} already has {start} of {total} iterations; nothing to do")
        return run_dir
    print(f"[ceer-train] training iterations {start}..{total} into {run_dir}", flush=True)
    it, task = start, task_of(phase_cfg)
    try:
        while it < total:
            phase = sched.phase_at(phases, it)
            phase_cfg = sched.config_at(cfg, phase)
            entering = phase is not None and it == phase.start
            phase_train_cfg = runner_cfg(phase_cfg)
            if algorithm_name(phase_train_cfg) != algorithm_name(runner.cfg):
                # e.g. Distillation, then PPO: the policy goes on, the critic starts from init_from's
                critic = _init_state(cfg, runner.env.env)
                runner = switch_algorithm(runner, phase_train_cfg, run_dir, int(cfg.learner_threads), critic)
                print(f"[ceer-train] iteration {it}: {algorithm_name(phase_train_cfg)} from here on", flush=True)
            phase_task = task_of(phase_cfg)
            if phase_task != task:
                task = phase_task
                runner.swap_env(make_env(cfg, task=task, seed=_env_seed(cfg, phase)))
            its = phase.average_iterations() if entering else []
            if its:
                load_networks(runner, average_checkpoints(save_paths(run_dir, its[0], its[-1], phase.average_every)))
            runner.apply_algorithm_settings(to_dict(phase_cfg.algo)["algorithm"], set_learning_rate=entering)
            end = sched.phase_end(phases, it, total)
            print(f"[ceer-train] iterations {it}..{end}: {sched.describe(phase)} "
                  f"(learning rate {runner.alg.learning_rate:g})", flush=True)
            it = learn(runner, end - it, first=(it == 0))
    finally:
        runner.close_logs()
    print(f"[ceer-train] done: {run_dir} (env unstable worlds reset: {runner.env.env.unstable_count})")
    return run_dir


def _init_state(cfg: DictConfig, env) -> dict | None:
    """``init_from``'s checkpoint widened to ``env``'s observations, or None when the run has no
    ``init_from``: what a fresh run starts from and, at a Distillation-to-PPO switch, the critic."""
    if not cfg.get("init_from"):
        return None
    if walk_expert.names_expert(cfg.init_from):  # a pretrained expert to imitate
        return walk_expert.resolve_expert_init(str(cfg.init_from), env.action_scale)
    path = _init_path(cfg.init_from)
    return widened_to_env(cfg, load_checkpoint(path), path, env)


def _init_path(init_from: str) -> Path:
    """``init_from``'s checkpoint: the file, or a run folder's shipped ``model.pt`` or latest save."""
    path = Path(init_from).expanduser()
    if path.is_dir():
        found = path / "model.pt" if (path / "model.pt").is_file() else latest_checkpoint(path)
        if found is None:
            raise FileNotFoundError(f"init_from={init_from}: the run folder has no model.pt or model_<it>.pt yet "
                                    "(train it first, e.g. its ablation's teacher)")
        return found
    if not path.is_file():
        raise FileNotFoundError(f"init_from={init_from}: no such checkpoint or run folder")
    return path


def widened_to_env(cfg: DictConfig, state: dict, path: Path, env) -> dict:
    """``state`` (from ``path``) widened to ``env``'s observations when its run observed fewer terms
    of the same task (``rsl_adapter.widen_inputs``; the config.yaml beside it gives its layout)."""
    config = path.parent / "config.yaml"
    if not config.is_file():
        return state
    source = load_run_config(config)
    if task_spec(source.stage.task).settings is not task_spec(cfg.stage.task).settings:
        return state
    old, new = make_env(source, num_envs=1, seed=0).observation_layout(), env.observation_layout()
    if old == new:
        return state
    added = [f"{g}.{t['term']}" for g, terms in new.items() for t in terms
             if t["term"] not in {o["term"] for o in old.get(g, [])}]
    print(f"[ceer-train] {path}: widened to the added inputs {added} (zero weights)", flush=True)
    return widen_inputs(state, runner_cfg(source)["obs_groups"], old, new)


def _env_seed(cfg: DictConfig, phase: sched.Phase | None) -> int:
    """Each phase's env draws from its own stream, the same on a resume."""
    return int(cfg.seed) + (0 if phase is None else 1000 * phase.index)


@hydra.main(version_base=None, config_path="pkg://ceer_conf", config_name="config")
def _hydra_main(cfg: DictConfig) -> None:
    train(cfg)


def main() -> None:
    sys.exit(_hydra_main())


if __name__ == "__main__":
    main()
