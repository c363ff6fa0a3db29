"""The shipped checkpoints still evaluate to the numbers on their cards (slow: a full evaluation)."""

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
VOLATILE = ("wall_s", "policy", "motions")
"""Fields of results.json that name the machine's paths or time, not the policy's behaviour."""


@pytest.mark.slow
def test_the_shipped_teacher_reproduces_its_cards_seed_3_evaluation():
    from ceer_rl.eval import evaluate_tracking, split_clips

    card = json.loads((ROOT / "checkpoints" / "teacher" / "card.json").read_text())
    expected = next(r for r in card["eval"] if r["seed"] == 3)
    result = json.loads(json.dumps(evaluate_tracking(ROOT / "checkpoints" / "teacher", split_clips("held_out"),
                                                     "default", episodes=45, seed=3, num_envs=45)))
    # every field the card has (metrics reported since, e.g. root tracking, come on top)
    assert {k: _without_new(result[k]) for k in expected if k not in VOLATILE} == \
        {k: v for k, v in expected.items() if k not in VOLATILE}
    # the shipped teacher tracks in place: its pelvis lags the root target (docs/experiments/2026-12-17-root-target.md)
    assert result["root_frames"] > 0 and result["root_disp_err_m"] == pytest.approx(0.7096, abs=1e-3)


NEW_FIELDS = ("root_frames", "root_disp_err_m", "root_yaw_err_rad")


def _without_new(value):
    """A result's field without the metrics reported since the card was written (per clip too)."""
    if isinstance(value, dict):
        return {k: _without_new(v) for k, v in value.items() if k not in NEW_FIELDS}
    return value


@pytest.mark.slow
def test_the_shipped_student_reproduces_its_cards_evaluation():
    card = json.loads((ROOT / "checkpoints" / "student" / "card.json").read_text())
    expected = card["eval"][0]  # the scorecard's unseen-off: held-out floor clips and eval_tasks, no pushes
    from ceer_rl.eval import evaluate_tracking

    result = json.loads(json.dumps(evaluate_tracking(ROOT / "checkpoints" / "student", [Path(m) for m in
                                                     expected["motions"]], "off", episodes=expected["episodes"],
                                                     seed=expected["seed"], num_envs=16)))
    assert {k: result[k] for k in expected if k not in VOLATILE} == \
        {k: v for k, v in expected.items() if k not in VOLATILE}


def test_the_shipped_students_onnx_file_is_its_checkpoint():
    """policy.onnx and model.pt of checkpoints/student compute the same actions (to 1e-5) on inputs
    from the student's own statistics, and the file carries the deployment contract."""
    from ceer_rl.deploy.contract import StudentContract
    from ceer_rl.export import TOLERANCE, onnx_difference, student_policy

    folder = ROOT / "checkpoints" / "student"
    model, meta = student_policy(folder)
    contract = StudentContract.read(folder / "policy.onnx")
    assert list(contract.joint_names) == meta["joint_names"] and contract.policy_hz == 50
    assert onnx_difference(model, meta, folder / "policy.onnx", samples=16, seed=1) <= TOLERANCE
