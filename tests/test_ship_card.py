"""The card's commands carry the run's own overrides (``ceer_rl.ship.run_overrides``)."""

import pytest

from ceer_rl.ship import override_key, run_overrides, train_command


def _run_with(tmp_path, text):
    (tmp_path / ".hydra").mkdir()
    (tmp_path / ".hydra" / "overrides.yaml").write_text(text)
    return tmp_path


def test_the_overrides_that_change_the_training_are_kept(tmp_path):
    run = _run_with(tmp_path, "- stage=student\n- seed=1\n- resume_from=checkpoints/x/model_900.pt\n"
                              "- hydra/launcher=joblib\n- schedule=[]\n- +task.rewards.fall=2.0\n")
    assert run_overrides(run) == ["seed=1", "schedule=[]", "+task.rewards.fall=2.0"]
    assert override_key("+task.rewards.fall=2.0") == "task.rewards.fall" and override_key("~seed") == "seed"


def test_the_training_command_is_quoted_and_leaves_out_what_it_is_told():
    overrides = ["seed=1", "schedule=[]", "max_iterations=5"]
    assert train_command("student", overrides) == "ceer-train stage=student seed=1 'schedule=[]' max_iterations=5"
    assert train_command("student", overrides, ("max_iterations",)) == "ceer-train stage=student seed=1 'schedule=[]'"


def test_a_run_without_hydras_folder_has_none(tmp_path):
    assert run_overrides(tmp_path) == []


def test_a_damaged_overrides_file_names_itself(tmp_path):
    run = _run_with(tmp_path, "seed: 1\n")
    with pytest.raises(ValueError, match=r"overrides.yaml: expected a list of override strings"):
        run_overrides(run)
