"""``ceer-train``: PPO training of a CEER stage, configured by Hydra (``conf/``).

The run folder (``run_dir``) gets the resolved config (``config.yaml``), TensorBoard
logs and atomic checkpoints ``model_<it>.pt``. Running the same command again
resumes from the latest checkpoint (``resume=true``), so a killed run loses at most
one save interval. ``max_iterations`` is the total, not the number still to run.
``resume_from=PATH`` starts an empty run folder from a checkpoint file (models,
optimizer and iteration count), e.g. a committed one on a fresh machine;
``resume_from_std_scale=F`` multiplies its action std by F at that start (a fine-tuning
run that explores less), once: resuming the new run folder later keeps its own std.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import hydra
import torch
from omegaconf import DictConfig, OmegaConf

from ceer_rl.config import make_env, runner_cfg
from ceer_rl.rsl_adapter import latest_checkpoint, make_runner, resume, scale_action_std


def _write_resolved_config(cfg: DictConfig, run_dir: Path) -> None:
    path = run_dir / "config.yaml"
    tmp = run_dir / ".config.yaml.tmp"
    tmp.write_text(OmegaConf.to_yaml(cfg, resolve=True))
    os.replace(tmp, path)


def train(cfg: DictConfig) -> Path:
    """Train (or resume) the run described by ``cfg``; return the run folder."""
    torch.set_num_threads(int(cfg.torch_threads))
    torch.manual_seed(int(cfg.seed))
    run_dir = Path(cfg.run_dir).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    _write_resolved_config(cfg, run_dir)

    t0 = time.perf_counter()
    env = make_env(cfg)
    print(f"[ceer-train] {cfg.stage.task}: {env.num_envs} worlds on {env.sim.nthread} sim threads, "
          f"step {env.step_dt * 1000:.0f} ms, episode {env.max_episode_length} steps "
          f"(built in {time.perf_counter() - t0:.1f} s)", flush=True)
    runner = make_runner(env, runner_cfg(cfg), log_dir=run_dir, learner_threads=int(cfg.learner_threads))

    start = 0
    ckpt = latest_checkpoint(run_dir) if cfg.resume else None
    from_other_run = ckpt is None and bool(cfg.get("resume_from"))
    if from_other_run:
        # a fresh run folder continuing a committed checkpoint (e.g. checkpoints/teacher/model.pt)
        ckpt = Path(cfg.resume_from).expanduser()
        if not ckpt.is_file():
            raise FileNotFoundError(f"resume_from={cfg.resume_from}: no such checkpoint")
    if ckpt is not None:
        start = resume(runner, ckpt)
        print(f"[ceer-train] resumed from {ckpt} ({start} iterations done)", flush=True)
    std_scale = float(cfg.get("resume_from_std_scale", 1.0))
    if from_other_run and std_scale != 1.0:
        std = scale_action_std(runner, std_scale)
        print(f"[ceer-train] action std x{std_scale:g}: mean {std.mean():.3f}", flush=True)
    remaining = int(cfg.max_iterations) - start
    if remaining <= 0:
        print(f"[ceer-train] {run_dir} already has {start} of {cfg.max_iterations} iterations; nothing to do")
        return run_dir
    print(f"[ceer-train] training iterations {start}..{cfg.max_iterations} into {run_dir}", flush=True)
    try:
        runner.learn(num_learning_iterations=remaining, init_at_random_ep_len=(start == 0))
    finally:
        runner.close_logs()
    print(f"[ceer-train] done: {run_dir} (env unstable worlds reset: {env.unstable_count})")
    return run_dir


@hydra.main(version_base=None, config_path="pkg://ceer_conf", config_name="config")
def _hydra_main(cfg: DictConfig) -> None:
    train(cfg)


def main() -> None:
    sys.exit(_hydra_main())


if __name__ == "__main__":
    main()
