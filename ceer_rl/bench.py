"""``make bench``: throughput of the simulation stack, as ratios measured in one run.

(a) ceiling: a raw ``mj_step`` loop over N separate MjData of the same G1 model,
    with the same random actions and a keyframe reset when the pelvis falls below
    0.45 m (the env's own termination), on 1 thread and on all cores (Python threads,
    the binding releases the GIL during ``mj_step``);
(b) the vector env (``CeerVectorEnv``: observations, rewards, terminations, resets)
    with random actions at N = 64, 256, 1024;
(c) gymnasium ``AsyncVectorEnv`` over single-world envs of the same task;
(d) end-to-end PPO (rsl-rl collection + learning) with the default training config.

Physics steps/s counts every world's substeps. ``--stage`` picks the task and the
training config (``stand``: CEER/G1Stand-v0; ``teacher``: CEER/G1Track-v0). Results go to
stdout and into BENCHMARKS.md between the ``bench:<stage>:begin``/``end`` markers.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import mujoco
import numpy as np

from ceer_envs import make_vec_env
from ceer_envs.atomic import write_text_atomic
from ceer_robots.g1 import compile_g1

STAGE_TASKS = {"stand": "CEER/G1Stand-v0", "teacher": "CEER/G1Track-v0"}
DECIMATION = 4
FALL_HEIGHT_M = 0.45


def _actions(rng: np.random.Generator, n: int, nu: int) -> np.ndarray:
    return rng.normal(0.0, 1.0, (n, nu)).astype(np.float32)


def bench_ceiling(task: str, n: int, nthread: int, seconds: float) -> float:
    """Raw mj_step physics steps/s over n MjData on nthread Python threads."""
    env = make_vec_env(task, num_envs=1, nthread=1)  # for the action scale and the model options
    model = compile_g1(env.cfg.robot)
    key = model.key("stand").id
    datas = [mujoco.MjData(model) for _ in range(n)]
    for d in datas:
        mujoco.mj_resetDataKeyframe(model, d, key)
    chunks = np.array_split(np.arange(n), nthread)
    rng = np.random.default_rng(0)
    default, scale = env.default_joint_pos, env.action_scale

    def work(ids: np.ndarray, ctrl: np.ndarray) -> None:
        for i in ids:
            d = datas[i]
            d.ctrl[:] = ctrl[i]
            mujoco.mj_step(model, d, DECIMATION)
            if d.qpos[2] < FALL_HEIGHT_M:
                mujoco.mj_resetDataKeyframe(model, d, key)

    with ThreadPoolExecutor(nthread) as pool:
        def one_step() -> None:
            ctrl = default + scale * _actions(rng, n, model.nu)
            list(pool.map(work, chunks, [ctrl] * len(chunks)))
        return _rate(one_step, n * DECIMATION, seconds)


def bench_vec_env(task: str, n: int, nthread: int, seconds: float) -> float:
    env = make_vec_env(task, num_envs=n, nthread=nthread, seed=0, return_final_obs=False)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    return _rate(lambda: env.step_inplace(_actions(rng, n, env.num_actions)), n * DECIMATION, seconds)


def bench_async(task: str, n: int, seconds: float) -> float:
    import gymnasium as gym

    env = gym.vector.AsyncVectorEnv([lambda: gym.make(task, nthread=1) for _ in range(n)], shared_memory=True)
    try:
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        return _rate(lambda: env.step(_actions(rng, n, 29)), n * DECIMATION, seconds)
    finally:
        env.close()


def bench_ppo(iterations: int, torch_threads: int, stage: str = "stand",
              learner_threads: int | None = None) -> dict[str, float]:
    """End-to-end rsl-rl PPO with the default config: steps/s, collection and learning s/iteration.

    ``torch_threads`` while collecting; ``learner_threads`` for the update (None: the same)."""
    import torch
    from hydra import compose, initialize_config_module

    from ceer_rl.config import make_env, runner_cfg
    from ceer_rl.rsl_adapter import make_runner

    torch.set_num_threads(torch_threads)
    with initialize_config_module(config_module="ceer_conf", version_base=None):
        cfg = compose(config_name="config", overrides=[f"stage={stage}"])
    env = make_env(cfg)
    runner = make_runner(env, runner_cfg(cfg), log_dir=None, learner_threads=learner_threads)
    collect = [0.0]
    inner_step = runner.env.step

    def timed_step(actions):
        t = time.perf_counter()
        out = inner_step(actions)
        collect[0] += time.perf_counter() - t
        return out

    runner.env.step = timed_step
    runner.learn(1)  # warm-up
    collect[0] = 0.0
    t = time.perf_counter()
    runner.learn(iterations)
    total = time.perf_counter() - t
    steps = iterations * env.num_envs * cfg.algo.num_steps_per_env
    return {"num_envs": env.num_envs, "steps_per_s": steps / total, "collect_s_per_it": collect[0] / iterations,
            "other_s_per_it": (total - collect[0]) / iterations, "physics_steps_per_s": steps * DECIMATION / total}


def _rate(fn, physics_steps_per_call: int, seconds: float) -> float:
    fn()  # warm-up
    calls, t0 = 0, time.perf_counter()
    while True:
        fn()
        calls += 1
        elapsed = time.perf_counter() - t0
        if elapsed >= seconds and calls >= 3:
            return calls * physics_steps_per_call / elapsed


def run(seconds: float, ppo_iterations: int, async_n: int, stage: str = "stand") -> tuple[list[str], dict]:
    cores = os.cpu_count() or 1
    task = STAGE_TASKS[stage]
    r: dict = {}
    print("[bench] ceiling (raw mj_step loop) ... ", flush=True)
    r["ceiling_1"] = bench_ceiling(task, 1024, 1, seconds)
    r["ceiling_all"] = bench_ceiling(task, 1024, cores, seconds)
    print("[bench] vector env ...", flush=True)
    r["batch_only_all"] = _batch_only(task, 1024, 0, seconds)
    for n in (64, 256, 1024):
        r[f"vec_{n}"] = bench_vec_env(task, n, 0, seconds)
    r["vec_1024_1t"] = bench_vec_env(task, 1024, 1, seconds)
    print(f"[bench] AsyncVectorEnv over {async_n} single-world envs ...", flush=True)
    r["async"] = bench_async(task, async_n, seconds)
    print("[bench] end-to-end PPO ...", flush=True)
    r["ppo_1t"] = bench_ppo(ppo_iterations, 1, stage)
    r["ppo_all"] = bench_ppo(ppo_iterations, cores, stage)
    r["ppo_split"] = bench_ppo(ppo_iterations, 1, stage, learner_threads=cores)

    lines = [
        f"Measured {dt.date.today().isoformat()} on {platform.machine()}, {cores} cores, "
        f"MuJoCo {mujoco.__version__}, {task}, random actions, physics steps/s (all worlds' substeps).",
        "",
        "| what | physics steps/s | ratio |",
        "|---|---:|---:|",
        f"| (a) ceiling, raw mj_step loop, N=1024, 1 thread | {r['ceiling_1']:,.0f} | 1.00 |",
        f"| (a) ceiling, raw mj_step loop, N=1024, {cores} threads | {r['ceiling_all']:,.0f} | "
        f"{r['ceiling_all'] / r['ceiling_1']:.2f} x 1-thread |",
        f"| mujoco.batch step alone (no env logic), N=1024, {cores} threads | {r['batch_only_all']:,.0f} | "
        f"{r['batch_only_all'] / r['ceiling_all']:.2f} of ceiling |",
        f"| (b) vector env, N=1024, 1 thread | {r['vec_1024_1t']:,.0f} | "
        f"{r['vec_1024_1t'] / r['ceiling_1']:.2f} of 1-thread ceiling |",
    ]
    for n in (64, 256, 1024):
        lines.append(f"| (b) vector env, N={n}, {cores} threads | {r[f'vec_{n}']:,.0f} | "
                     f"{r[f'vec_{n}'] / r['ceiling_all']:.2f} of ceiling |")
    lines += [
        f"| (c) gymnasium AsyncVectorEnv, {async_n} single-world envs | {r['async']:,.0f} | "
        f"vector env N=1024 is {r['vec_1024'] / r['async']:.1f} x this |",
        "",
        "| (d) end-to-end PPO, default config | policy steps/s | collection s/it | learning s/it |",
        "|---|---:|---:|---:|",
    ]
    for key, label in (("ppo_1t", "torch 1 thread"), ("ppo_all", f"torch {cores} threads"),
                       ("ppo_split", f"torch 1 thread collecting, {cores} learning (the default)")):
        p = r[key]
        lines.append(f"| N={p['num_envs']}, {label} | {p['steps_per_s']:,.0f} | {p['collect_s_per_it']:.2f} | "
                     f"{p['other_s_per_it']:.2f} |")
    p = r["ppo_split"]
    lines.append("")
    lines.append(f"Split threads run {p['steps_per_s'] / r['ppo_1t']['steps_per_s']:.2f} x the policy steps/s of "
                 f"1 thread throughout.")
    lines.append(f"End-to-end PPO (the default threads) runs physics at {p['physics_steps_per_s']:,.0f} steps/s, "
                 f"{p['physics_steps_per_s'] / r['vec_256']:.2f} of the vector env alone at N=256.")
    return lines, r


def _batch_only(task: str, n: int, nthread: int, seconds: float) -> float:
    env = make_vec_env(task, num_envs=n, nthread=nthread, seed=0, return_final_obs=False)
    rng = np.random.default_rng(0)

    def one_step() -> None:
        env.sim.ctrl[:] = env.default_joint_pos + env.action_scale * _actions(rng, n, env.num_actions)
        env.sim.step()
        fallen = np.flatnonzero(env.sim.qpos[:, 2] < FALL_HEIGHT_M)
        env.sim.batch.reset(fallen, keyframe=0)

    return _rate(one_step, n * DECIMATION, seconds)


def write_benchmarks(lines: list[str], path: Path, stage: str = "stand") -> None:
    begin, end = f"<!-- bench:{stage}:begin -->", f"<!-- bench:{stage}:end -->"
    text = path.read_text() if path.exists() else f"# Benchmarks\n\n{begin}\n{end}\n"
    if begin not in text:
        text += f"\n{begin}\n{end}\n"
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    new = f"{head}{begin}\n" + "\n".join(lines) + f"\n{end}{tail}"
    write_text_atomic(path, new)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="ceer-bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=8.0, help="time per measurement")
    parser.add_argument("--ppo-iterations", type=int, default=4)
    parser.add_argument("--async-envs", type=int, default=32)
    parser.add_argument("--out", type=Path, default=Path("BENCHMARKS.md"))
    parser.add_argument("--no-write", action="store_true", help="print only")
    parser.add_argument("--stage", choices=sorted(STAGE_TASKS), default="stand")
    args = parser.parse_args(argv)
    lines, _ = run(args.seconds, args.ppo_iterations, args.async_envs, args.stage)
    print("\n".join(lines))
    if not args.no_write:
        write_benchmarks(lines, args.out, args.stage)
        print(f"[bench] updated {args.out}")


if __name__ == "__main__":
    main()
