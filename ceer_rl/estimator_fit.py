"""``ceer-eval fit-estimator``: what f_p could reach from a student's inputs, fitted offline.

The student plays in its own training env (its run's task: clips, randomisation, springs, kicks,
and the training's observation noise unless ``noise=False``), with the pelvis accelerometer's
newest ``max(imu_readings)`` readings in ``proprio`` whether or not its run observes them. Frames
of env seed ``seed`` train an MLP of f_p's size (``privileged`` from ``proprio``), frames of seed
``seed + 1`` test it. For each ``h`` of ``imu_readings`` the fit reads the student's proprio terms
with the ``h`` newest accelerometer readings (0: none). Errors are per privileged term, in the
teacher's normalised units (as the student's policy reads them, and as its estimator loss counts
them): each fit's, the student's own f_p's on the same test frames, and always answering the mean's.
A fit is an upper bound of nothing: it is one recipe (Adam, ``epochs`` passes) on a fixed set of
frames, where f_p learns on its own moving rollouts; the gaps between fits are the finding.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import torch
import torch.nn as nn
from tensordict import TensorDict

from ceer_rl.config import make_env, runner_cfg, task_of
from ceer_rl.eval import load_tracking_run
from ceer_rl.export import student_policy
from ceer_rl.layout_columns import layout_columns
from ceer_rl.student import TEACHER_GROUPS, teacher_spans

IMU_TERM = "imu_accel_b"


def proprio_columns(layout: dict, imu_readings: int, other_terms: list[dict] | None = None) -> np.ndarray:
    """Columns of ``layout``'s ``proprio``: ``other_terms`` (the non-accelerometer terms a policy
    reads; default every term of ``layout`` but the accelerometer), then the accelerometer's
    ``imu_readings`` newest readings."""
    terms = layout["proprio"]
    wanted = [t for t in terms if t["term"] != IMU_TERM] if other_terms is None else list(other_terms)
    if imu_readings:
        imu = next((t for t in terms if t["term"] == IMU_TERM), {"history": 0})
        if imu_readings > imu["history"]:
            raise ValueError(f"fit-estimator: {imu_readings} accelerometer readings asked, {imu['history']} recorded")
        wanted.append({**imu, "history": imu_readings})
    view = layout_columns(layout, {"proprio": wanted}, ["proprio"])
    if view is None:
        raise ValueError(f"fit-estimator: the student's proprio terms {[t['term'] for t in wanted]} are not all "
                         f"in its task's {[t['term'] for t in terms]} with their width, scale and history")
    return view["proprio"]


def _imu_readings(layout: dict) -> int:
    return next((t["history"] for t in layout["proprio"] if t["term"] == IMU_TERM), 0)


def record_frames(cfg, student, steps: int, seed: int, num_envs: int, noise: bool, imu_history: int) -> dict:
    """``student`` (an ``EERootStudent``) playing ``steps`` steps in its run's (``cfg``) training env
    (the first 50 of each world dropped: its start); its observation groups per frame, and the
    recording env's layout."""
    own = make_env(cfg, num_envs=1, seed=seed).observation_layout()
    task = task_of(cfg)
    readings = max(imu_history, _imu_readings(own))
    task = dataclasses.replace(task, observations=dataclasses.replace(task.observations, imu_history=readings,
                                                                      noise=noise))
    env = make_env(cfg, num_envs=num_envs, seed=seed, task=task)
    layout = env.observation_layout()
    student_cols = proprio_columns(layout, _imu_readings(own), [t for t in own["proprio"] if t["term"] != IMU_TERM])
    frames: dict[str, list[np.ndarray]] = {g: [] for g in (*TEACHER_GROUPS, "command_ee")}
    for k in range(steps):
        observed = env.observations()
        obs = TensorDict({"proprio": torch.from_numpy(observed["proprio"][:, student_cols].copy()),
                          "command_ee": torch.from_numpy(observed["command_ee"].copy())}, batch_size=[num_envs])
        with torch.inference_mode():
            action = student.student_action_mean(obs).numpy()
        if k >= 50:
            for g in frames:
                frames[g].append(observed[g].copy())
        env.step_inplace(action)
    return {"layout": layout, "student_columns": student_cols,
            **{g: np.concatenate(v) for g, v in frames.items()}}


def _normalised_privileged(student, frames: dict, privileged: np.ndarray) -> np.ndarray:
    """``privileged`` through the teacher's normaliser (the student's proprio view of ``frames``)."""
    x = torch.from_numpy(np.concatenate([frames["ref_joints"], frames["proprio"][:, frames["student_columns"]],
                                         privileged], axis=1).astype(np.float32))
    with torch.inference_mode():
        return student.obs_normalizer(x).numpy()[:, teacher_spans(student.teacher_dims)["privileged"]]


def fit_mlp(x: np.ndarray, y: np.ndarray, hidden: list[int], epochs: int, seed: int = 0, batch: int = 512):
    """An ELU MLP from ``x`` to ``y`` (inputs standardised), Adam 1e-3 then 3e-4 for the last third;
    returns the predictor."""
    gen = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    mean, std = x.mean(0), x.std(0) + 1e-3
    dims = [x.shape[1], *hidden]
    layers: list[nn.Module] = []
    for a, b in zip(dims[:-1], dims[1:], strict=True):
        layers += [nn.Linear(a, b), nn.ELU()]
    net = nn.Sequential(*layers, nn.Linear(dims[-1], y.shape[1]))
    opt = torch.optim.Adam(net.parameters(), 1e-3)
    X, Y = torch.from_numpy(((x - mean) / std).astype(np.float32)), torch.from_numpy(y.astype(np.float32))
    for epoch in range(epochs):
        if epoch == (2 * epochs) // 3:
            for group in opt.param_groups:
                group["lr"] = 3e-4
        order = torch.randperm(len(X), generator=gen)
        for i in range(0, len(X), batch):
            b = order[i:i + batch]
            loss = torch.mean((net(X[b]) - Y[b]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()

    def predict(x_new: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            return net(torch.from_numpy(((x_new - mean) / std).astype(np.float32))).numpy()

    return predict


def _per_term(err: np.ndarray, layout: dict) -> dict[str, float]:
    out = {t["term"]: float(err[:, t["start"]:t["stop"]].mean()) for t in layout["privileged"]}
    out["all"] = float(err.mean())
    return out


def fit_estimator(policy: Path, imu_readings: list[int], noise: bool = True, train_steps: int = 1300,
                  test_steps: int = 350, num_envs: int = 64, epochs: int = 30, seed: int = 11) -> dict:
    if not imu_readings or min(imu_readings) < 0:
        raise ValueError(f"--imu-readings {imu_readings}: expected one or more counts >= 0")
    if min(train_steps, test_steps) <= 50:
        raise ValueError(f"--train-steps {train_steps}, --test-steps {test_steps}: expected more than 50 "
                         "(each world's first 50 are dropped)")
    _, cfg = load_tracking_run(policy)
    student = student_policy(policy)[0].student
    hidden = list(runner_cfg(cfg)["actor"]["estimator_hidden_dims"])
    train = record_frames(cfg, student, train_steps, seed, num_envs, noise, max(imu_readings))
    test = record_frames(cfg, student, test_steps, seed + 1, num_envs, noise, max(imu_readings))
    y_train = _normalised_privileged(student, train, train["privileged"])
    y_test = _normalised_privileged(student, test, test["privileged"])
    obs = TensorDict({"proprio": torch.from_numpy(test["proprio"][:, test["student_columns"]]),
                      "command_ee": torch.from_numpy(test["command_ee"])}, batch_size=[len(y_test)])
    with torch.inference_mode():
        own = student.estimates(obs)["privileged"].numpy()
    layout = test["layout"]
    fits = {}
    for h in imu_readings:
        cols = proprio_columns(layout, h)
        predict = fit_mlp(train["proprio"][:, cols], y_train, hidden, epochs, seed)
        fits[str(h)] = _per_term((predict(test["proprio"][:, cols]) - y_test) ** 2, layout)
    return {"policy": str(policy), "noise": noise, "seed": seed, "epochs": epochs, "estimator_hidden_dims": hidden,
            "frames": {"train": len(y_train), "test": len(y_test)},
            "student_f_p": _per_term((_normalised_privileged(student, test, own) - y_test) ** 2, layout),
            "mean_baseline": _per_term(y_test ** 2, layout), "fits": fits}


def format_fit(result: dict) -> str:
    fits = result["fits"]
    terms = list(result["mean_baseline"])
    head = ["term", "student's f_p", *[f"fit, {h} accelerometer readings" for h in fits], "always the mean"]
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    for t in terms:
        row = [result["student_f_p"][t], *[f[t] for f in fits.values()], result["mean_baseline"][t]]
        lines.append(f"| {'**all**' if t == 'all' else t} | " + " | ".join(f"{v:.4f}" for v in row) + " |")
    lines.append("")
    frames = result["frames"]
    lines.append(f"normalised MSE of privileged, {frames['train']:,} training and {frames['test']:,} test frames, "
                 f"observation noise {'on' if result['noise'] else 'off'}, "
                 f"seeds {result['seed']} / {result['seed'] + 1}")
    return "\n".join(lines)
