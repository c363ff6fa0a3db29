"""``python -m ceer_rl.bench_student``: the student's training throughput in both stages and its
ONNX inference time per control step on one core.

(a) ``ceer-train stage=student`` (the shipped settings: its worlds, threads and networks) from the
    shipped teacher for ``--iterations`` iterations of stage 1 (imitation) and as many of stage 2
    (PPO), into a temporary run folder; per stage, the mean wall time of an iteration (collection
    and learning, from the run's logs, the first iteration of each stage left out) and the env
    steps per second.
(b) That run's student exported by ``ceer-export onnx`` (the shipped architecture: estimators,
    normalisers, policy) and run by onnxruntime on one thread, one observation at a time as a
    robot's control loop does: the median and 99th percentile of ``--calls`` calls.
(c) The deployment loop (``ceer-deploy sim2sim``: 1 kHz physics with the motor drivers' PD law,
    the sensors, the policy) on a standing command, episodes played back to back for
    ``--ticks`` control steps: wall time per control step and the real-time factor.

Results go to stdout and into BENCHMARKS.md between the ``bench:student:begin``/``end`` markers.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_module

from ceer_rl.bench import write_benchmarks
from ceer_rl.export import export_onnx
from ceer_rl.rsl_adapter import read_curve
from ceer_rl.train import train

STAGES = ("stage 1 (imitation)", "stage 2 (PPO)")


def training_throughput(run_dir: Path, iterations: int) -> list[dict]:
    """Train ``iterations`` of each stage into ``run_dir``; per stage: s per iteration, env steps/s."""
    schedule = ("[{start:0,set:{algo:{algorithm:{imitation:true,learning_rate:0.0003}}}},"
                f"{{start:{iterations},set:{{}}}}]")
    with initialize_config_module(config_module="ceer_conf", version_base=None):
        cfg = compose(config_name="config", overrides=["stage=student", f"run_dir={run_dir}",
                                                        f"max_iterations={2 * iterations}", f"schedule={schedule}"])
    train(cfg)
    curve = read_curve(run_dir)
    steps = int(cfg.env.num_envs) * int(cfg.algo.num_steps_per_env)
    out = []
    for k, name in enumerate(STAGES):
        its = range(k * iterations + 1, (k + 1) * iterations)  # the stage's first iteration warms up
        wall = [curve["collection_s"][i] + curve["learning_s"][i] for i in its]
        learn = [curve["learning_s"][i] for i in its]
        out.append({"stage": name, "s_per_iteration": float(np.mean(wall)), "learning_s": float(np.mean(learn)),
                    "env_steps_per_s": steps / float(np.mean(wall)), "num_envs": int(cfg.env.num_envs)})
    return out


def onnx_latency(onnx_path: Path, calls: int) -> dict:
    """onnxruntime on one thread, batch 1: median and p99 of ``calls`` calls (ms)."""
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads, opts.inter_op_num_threads = 1, 1
    session = ort.InferenceSession(str(onnx_path), opts, providers=["CPUExecutionProvider"])
    shapes = {i.name: [int(d) for d in i.shape] for i in session.get_inputs()}
    rng = np.random.default_rng(0)
    feeds = [{name: rng.normal(size=shape).astype(np.float32) for name, shape in shapes.items()}
             for _ in range(16)]
    for k in range(50):
        session.run(None, feeds[k % 16])
    times = np.empty(calls)
    for k in range(calls):
        t0 = time.perf_counter()
        session.run(None, feeds[k % 16])
        times[k] = time.perf_counter() - t0
    return {"median_ms": float(np.median(times) * 1e3), "p99_ms": float(np.percentile(times, 99) * 1e3),
            "calls": calls, "size_bytes": onnx_path.stat().st_size}


def deploy_loop_time(onnx_path: Path, ticks: int) -> dict:
    """Wall time per control step of the deployment loop on a standing command file (ms)."""
    from ceer_envs.command import commands_from_clip, write_command_csv
    from ceer_rl.deploy.commands import FileCommands
    from ceer_rl.deploy.sim2sim import Disturbances, Sim2Sim
    from ceer_rl.eval import standing_clip, standing_height_m

    loop = Sim2Sim(onnx_path)
    stand = commands_from_clip(standing_clip(np.full(101, standing_height_m()), "stand"))
    csv = write_command_csv(onnx_path.parent / "stand.csv", np.arange(len(stand)) * 0.02, stand)
    source, rng = FileCommands(csv, loop.contract.policy_hz, loop.plant.stand_qpos), np.random.default_rng(0)
    done, t0 = 0, time.perf_counter()
    while done < ticks:
        done += len(loop.episode(source, Disturbances.of("off"), rng).ee_pos_err_m) + 1
    ms = (time.perf_counter() - t0) / done * 1e3
    return {"ms_per_step": ms, "steps": done, "realtime_factor": 1e3 / loop.contract.policy_hz / ms,
            "physics_hz": round(loop.plant.substeps * loop.contract.policy_hz)}


def run(iterations: int, calls: int, ticks: int) -> list[str]:
    with tempfile.TemporaryDirectory(prefix="ceer-bench-student-") as tmp:
        run_dir = Path(tmp) / "student"
        stages = training_throughput(run_dir, iterations)
        onnx_path = Path(tmp) / "student.onnx"
        export_onnx(run_dir, onnx_path)
        latency = onnx_latency(onnx_path, calls)
        deploy = deploy_loop_time(onnx_path, ticks)
    lines = [f"## Student (`python -m ceer_rl.bench_student --iterations {iterations} --calls {calls}`)", "",
             f"Measured {dt.date.today().isoformat()} on {platform.machine()}, {os.cpu_count()} cores; "
             f"`ceer-train stage=student` from the shipped teacher, {stages[0]['num_envs']} worlds.", "",
             "| stage | s / iteration | of which learning (s) | env steps / s |", "|---|---:|---:|---:|"]
    lines += [f"| {s['stage']} | {s['s_per_iteration']:.2f} | {s['learning_s']:.2f} | {s['env_steps_per_s']:,.0f} |"
              for s in stages]
    lines += ["", f"ONNX inference per control step (onnxruntime, 1 thread, batch 1, the whole student: "
              f"estimators, normalisers, policy; {latency['size_bytes'] / 1e6:.2f} MB): median "
              f"{latency['median_ms']:.3f} ms, p99 {latency['p99_ms']:.3f} ms over {calls:,} calls (target < 0.5 ms).",
              "", f"Deployment loop (`ceer-deploy sim2sim`: physics at {deploy['physics_hz']} Hz with the drivers' "
              f"PD law, sensors, onnxruntime; one process): {deploy['ms_per_step']:.2f} ms per 20 ms control step "
              f"over {deploy['steps']:,} steps, {deploy['realtime_factor']:.1f}x real time."]
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="bench_student", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--iterations", type=int, default=6, help="per stage")
    parser.add_argument("--calls", type=int, default=5000)
    parser.add_argument("--ticks", type=int, default=2000, help="control steps of the deployment loop")
    parser.add_argument("--out", type=Path, default=Path("BENCHMARKS.md"))
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args(argv)
    if args.iterations < 2:
        parser.error("--iterations: at least 2 per stage (the first of each is left out)")
    lines = run(args.iterations, args.calls, args.ticks)
    print("\n".join(lines))
    if not args.no_write:
        write_benchmarks(lines, args.out, "student")
        print(f"[bench] updated {args.out}")


if __name__ == "__main__":
    main()
