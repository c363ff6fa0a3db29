"""Hydra multirun sweeps on the shipped launchers: one run folder per job, and the same command
run again resumes the unfinished jobs and leaves the finished ones alone."""

import subprocess
import sys

import pytest

TINY = ["stage=stand", "seed=0,1", "env.num_envs=4", "env.sim_threads=1", "algo.num_steps_per_env=4",
        "algo.save_interval=1", "max_iterations=2"]


def _sweep(tmp_path, launcher):
    cmd = [sys.executable, "-m", "ceer_rl.train", "-m", f"hydra/launcher={launcher}",
           f"run_dir={tmp_path}/stand-s${{seed}}", *TINY]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]
    return proc


@pytest.mark.parametrize("launcher", ["submitit_local", pytest.param("ceer_joblib", marks=pytest.mark.slow)])
def test_a_sweep_runs_each_job_in_its_folder_and_resumes_the_unfinished(tmp_path, launcher):
    _sweep(tmp_path, launcher)
    runs = {s: tmp_path / f"stand-s{s}" for s in (0, 1)}
    for run in runs.values():
        assert (run / "model_1.pt").is_file() and (run / "config.yaml").is_file()
    assert "seed: 1" in (runs[1] / "config.yaml").read_text()
    done = (runs[0] / "model_1.pt").stat().st_mtime_ns
    kept = (runs[1] / "model_0.pt").stat().st_mtime_ns
    (runs[1] / "model_1.pt").unlink()  # job 1 was killed after its first save
    _sweep(tmp_path, launcher)
    assert (runs[0] / "model_1.pt").stat().st_mtime_ns == done  # finished: left alone
    assert (runs[1] / "model_1.pt").is_file()  # unfinished: resumed from its save, which stays
    assert (runs[1] / "model_0.pt").stat().st_mtime_ns == kept


def test_the_slurm_launcher_config_composes():
    from hydra import compose, initialize_config_module

    with initialize_config_module(config_module="ceer_conf", version_base=None):
        cfg = compose(config_name="config", overrides=["hydra/launcher=ceer_slurm", "stage=student"],
                      return_hydra_config=True)
    launcher = cfg.hydra.launcher
    assert launcher._target_.endswith("SlurmLauncher")
    assert launcher.timeout_min == 720 and launcher.max_num_timeout > 0  # requeued jobs resume
