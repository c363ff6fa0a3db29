"""``ceer-eval estimators``: how well a student's estimators rebuild the teacher's inputs on clips.

The student plays each clip from its start (the tracking evaluation's variant and push protocol,
``ceer-eval tracking``) on its own actions; at every step each estimator's output is compared with
the true group, in the teacher's normalised units (the normaliser the teacher's policy reads them
through, so 1.0 is the spread of a group over the teacher's training): ``normalised_mse`` per
group (f_q: ``ref_joints``, f_p: ``privileged``), with ``mean_baseline_mse``, the error of always
answering the teacher's training mean, beside it, and the same two per observation term of the
group (``terms``: which parts of a group an estimator cannot rebuild). Worlds the estimators were not trained on: the
held-out clips, or any others.

``driver``: another policy (a student, or the teacher) plays instead, in its run's task, and the
student's estimators are judged on its frames: two students' estimators then meet the same states,
where on their own rollouts each meets its own (a student that stumbles more makes its estimator's
task harder). One env plays: the driver's task when it observes every term the student reads
(each with the same width and scale and at least its history), else the student's when it observes every term
the driver reads; each policy reads its own terms of it (a student given a sensor its driver
lacks is judged on the driver's frames).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict

from ceer_envs.tasks import track_eval as te
from ceer_rl.config import runner_cfg
from ceer_rl.eval import load_tracking_run, make_eval_env
from ceer_rl.export import student_policy
from ceer_rl.layout_columns import layout_columns
from ceer_rl.rsl_adapter import load_policy
from ceer_rl.student import TEACHER_GROUPS, teacher_spans


def estimator_errors(policy: Path, motions: list[Path], pushes: str = "off", episodes: int = 20, seed: int = 0,
                     num_envs: int = 16, driver: Path | None = None) -> dict:
    _, cfg = load_tracking_run(policy)
    student = student_policy(policy)[0].student
    n = max(1, min(num_envs, episodes))
    drive, student_view, driver_view = None, None, None
    if driver is not None:
        driver_ckpt, driver_cfg = load_tracking_run(driver)
        driver_shapes = make_eval_env(driver_cfg, motions, pushes, 1, seed)
        ours = make_eval_env(cfg, motions, pushes, 1, seed).observation_layout()
        theirs = driver_shapes.observation_layout()
        student_view = layout_columns(theirs, ours, (*TEACHER_GROUPS, "command_ee"))
        if student_view is None:
            driver_view = layout_columns(ours, theirs, list(theirs))
            if driver_view is None:
                raise ValueError(_layout_mismatch(ours, theirs, policy, driver))
        env = make_eval_env(driver_cfg if student_view is not None else cfg, motions, pushes, n, seed)
        drive = load_policy(driver_ckpt, driver_shapes, runner_cfg(driver_cfg))
    else:
        env = make_eval_env(cfg, motions, pushes, n, seed)
    names = te.clip_names(env)
    te.play_clips(env, [i % len(names) for i in range(episodes)])
    env.reset(seed=seed)
    spans = teacher_spans(student.teacher_dims)
    estimated_groups = [g for g in TEACHER_GROUPS if g in student.estimators]
    layout = ours if driver is not None else env.observation_layout()  # the student's terms, as it reads them
    terms = {g: {t["term"]: slice(t["start"], t["stop"]) for t in layout[g]} for g in estimated_groups}
    term_sums = {g: dict.fromkeys(terms[g], 0.0) for g in estimated_groups}
    term_base = {g: dict.fromkeys(terms[g], 0.0) for g in estimated_groups}
    frames = 0
    finished_episodes = 0
    while finished_episodes < episodes:
        live = te.episode_ids(env) >= 0
        observed = env.observations()
        obs = TensorDict({k: torch.from_numpy(v.copy()) for k, v in _read(observed, student_view).items()},
                         batch_size=[env.num_envs])
        with torch.inference_mode():
            est = student.estimates(obs)
            x = student.teacher_input(obs, est)
            estimated = student.obs_normalizer(x).numpy()
            true = student.obs_normalizer(student.true_teacher_input(obs)).numpy()
            actions = (drive(_read(observed, driver_view)) if drive is not None
                       else student.student_action_mean(obs, est).numpy())
        for g in estimated_groups:
            err = (estimated[:, spans[g]] - true[:, spans[g]])[live] ** 2
            sq = true[:, spans[g]][live] ** 2
            for t, sl in terms[g].items():
                term_sums[g][t] += float(err[:, sl].mean(axis=1).sum())
                term_base[g][t] += float(sq[:, sl].mean(axis=1).sum())
        frames += int(live.sum())
        env.step_inplace(actions)
        finished_episodes += int((te.episode_ended(env) & live).sum())
        if not (te.episode_ids(env) >= 0).any():
            break
    if frames == 0:
        raise ValueError("estimator_errors: no frames played")
    return {"policy": str(policy), "driver": None if driver is None else str(driver),
            "motions": [str(m) for m in motions], "pushes": pushes, "seed": seed, "episodes": episodes,
            "frames": frames,
            "groups": {g: _group_errors(terms[g], term_sums[g], term_base[g], frames) for g in estimated_groups}}


def _read(observed: dict[str, np.ndarray], view: dict[str, np.ndarray] | None) -> dict[str, np.ndarray]:
    return observed if view is None else {g: observed[g][:, cols] for g, cols in view.items()}


def _layout_mismatch(ours: dict, theirs: dict, policy: Path, driver: Path) -> str:
    g = next(g for g in (*TEACHER_GROUPS, "command_ee", *theirs) if ours.get(g) != theirs.get(g))
    names = [[t["term"] for t in layout.get(g, [])] for layout in (theirs, ours)]
    return (f"--driver {driver}: its task's {g} group ({names[0]}) and {policy}'s ({names[1]}): neither task "
            "observes every term the other's policy reads, so no env serves both")


def _group_errors(terms: dict[str, slice], sums: dict[str, float], base: dict[str, float], frames: int) -> dict:
    """A group's errors per frame, and per term: the group's are its terms' weighted by their widths."""
    width = {t: sl.stop - sl.start for t, sl in terms.items()}
    total = sum(width.values())
    return {"normalised_mse": sum(sums[t] * width[t] for t in terms) / total / frames,
            "mean_baseline_mse": sum(base[t] * width[t] for t in terms) / total / frames,
            "terms": {t: {"normalised_mse": sums[t] / frames, "mean_baseline_mse": base[t] / frames} for t in terms}}


def format_estimators(result: dict) -> str:
    lines = ["| estimator | group | normalised MSE | always the mean |", "|---|---|---:|---:|"]
    who = {"ref_joints": "f_q", "privileged": "f_p"}
    for g, r in result["groups"].items():
        lines.append(f"| {who.get(g, g)} | {g} | {r['normalised_mse']:.4f} | {r['mean_baseline_mse']:.4f} |")
    for g, r in result["groups"].items():
        lines += ["", f"{who.get(g, g)} ({g}) by term:", "", "| term | normalised MSE | always the mean |",
                  "|---|---:|---:|"]
        lines += [f"| {t} | {v['normalised_mse']:.4f} | {v['mean_baseline_mse']:.4f} |" for t, v in r["terms"].items()]
    lines.append("")
    by = f", played by {result['driver']}" if result.get("driver") else ""
    lines.append(f"{result['frames']:,} frames of {result['episodes']} episodes, pushes {result['pushes']}, "
                 f"seed {result['seed']}{by}")
    return "\n".join(lines)

