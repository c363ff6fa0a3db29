"""The shipped recipe is the default: `stage=teacher` composes the shipped teacher's settings,
every task config section is typed, and `make assets` builds every clip folder the recipe uses."""

import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_module
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, ValidationError

from ceer_rl.config import task_of
from ceer_rl.schedule import config_at, read_schedule

ROOT = Path(__file__).resolve().parents[1]
IGNORED = {"run_name", "seed", "max_iterations", "resume_from", "run_dir", "torch_threads", "learner_threads",
           "env.sim_threads"}
"""What a run's own command sets: its name (and folder), seed, length, start and threads."""


def _compose(overrides=()):
    with initialize_config_module(config_module="ceer_conf", version_base=None):
        return compose(config_name="config", overrides=list(overrides))


def _flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


@pytest.mark.parametrize("stage", ["teacher", "student"])
def test_the_stage_composes_its_shipped_checkpoints_settings(stage):
    composed = _flat(OmegaConf.to_container(_compose([f"stage={stage}"]), resolve=True))
    shipped = _flat(OmegaConf.to_container(OmegaConf.load(ROOT / "checkpoints" / stage / "config.yaml")))
    assert set(composed) == set(shipped)
    differ = {k: (composed[k], shipped[k]) for k in composed if k not in IGNORED and composed[k] != shipped[k]}
    assert differ == {}


def test_cfg_job_prints_the_same_settings():
    proc = subprocess.run([sys.executable, "-m", "ceer_rl.train", "stage=teacher", "--cfg", "job"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    printed = _flat(OmegaConf.to_container(OmegaConf.create(proc.stdout), resolve=True))
    composed = _flat(OmegaConf.to_container(_compose(["stage=teacher"]), resolve=True))
    assert printed == composed


SECTIONS = {
    "motion": ("bin_uniform_ratio", "many"), "forces": ("ramp_s", "slow"), "pushes": ("speed_m_s", "fast"),
    "rewards": ("alive", "plenty"), "terminations": ("tracking_error", "maybe"),
    "randomization": ("mass_scale", "heavy"), "observations": ("joint_pos_history", "three"),
}


@pytest.mark.parametrize("section", sorted(SECTIONS))
def test_each_task_section_rejects_an_unknown_field_and_a_wrong_type_at_compose(section):
    field, bad = SECTIONS[section]
    with pytest.raises(ConfigCompositionException) as info:
        _compose(["stage=teacher", f"task.{section}.not_a_field=1"])
    assert isinstance(info.value.__cause__, (ConfigKeyError, ConfigAttributeError))
    assert f"full_key: task.{section}.not_a_field" in str(info.value.__cause__)
    # Hydra's `+` adds a key even to a typed config: building the task's settings names it
    with pytest.raises(ValueError, match=rf"^task.{section}.not_a_field: not a field of"):
        task_of(_compose(["stage=teacher", f"+task.{section}.not_a_field=1"]))
    with pytest.raises(ConfigCompositionException) as info:
        _compose(["stage=teacher", f"task.{section}.{field}={bad}"])
    assert isinstance(info.value.__cause__, ValidationError) and f"task.{section}.{field}" in str(info.value.__cause__)


def test_stand_task_is_typed_too():
    with pytest.raises(ConfigCompositionException, match="task.rewards"):
        _compose(["task.rewards.alive=lots"])
    with pytest.raises(ConfigCompositionException, match="task.push_speed"):
        _compose(["task.push_speed=0.3"])


def test_an_unknown_field_in_a_config_file_fails_at_compose():
    from hydra.core.config_store import ConfigStore

    ConfigStore.instance().store(group="experiment", name="typo_test", package="_global_",
                                 node={"task": {"forces": {"cap": [1, 2]}}})
    with pytest.raises(ConfigCompositionException) as info:
        _compose(["stage=teacher", "experiment=typo_test"])
    assert "full_key: task.forces.cap" in str(info.value) and "ForceCfg" in str(info.value)


def test_the_teacher_schedule_reproduces_the_lineage_settings():
    cfg = _compose(["stage=teacher"])
    phases = read_schedule(cfg)
    assert [p.start for p in phases] == [0, 4901, 7501, 9251, 11201, 12801, 14151, 16001, 16501]
    first = config_at(cfg, phases[0])
    assert first.algo.algorithm.learning_rate == 1e-3 and first.algo.algorithm.schedule == "adaptive"
    assert list(first.task.forces.mode_probs) == [0.1, 0.2, 0.2, 0.25, 0.25]
    assert first.task.motion.bin_failures is None and list(first.task.motion.extra_motions) == []
    assert first.task.rewards.fall == 0.0 and first.task.rewards.torso_support == 0.0
    assert list(config_at(cfg, phases[4]).task.motion.extra_motions) == ["procedural_stoop"]
    assert phases[7].average_iterations() == list(range(15500, 16001, 50))
    assert config_at(cfg, phases[7]).task.rewards.torso_support == 2.0
    assert config_at(cfg, phases[-1]) == cfg  # the last phase trains on the config's own values
    assert cfg.ship.average_saves == 11 and cfg.ship.every == 50


def test_the_student_schedule_pays_the_hands_more_in_stage_2():
    """Stage 1 (imitation) at the teacher's reward weights, for its critic; stage 2 (PPO) with the
    hands paid more (docs/experiments/2026-12-18-student-stage-2.md)."""
    cfg = _compose(["stage=student"])
    first, second = (config_at(cfg, p) for p in read_schedule(cfg))
    assert first.algo.algorithm.imitation and not second.algo.algorithm.imitation
    assert (first.task.rewards.ee_impedance, first.task.rewards.ee_rot) == (1.0, 0.0)
    assert (second.task.rewards.ee_impedance, second.task.rewards.ee_rot) == (3.0, 1.0)
    teacher = _compose(["stage=teacher"]).task.rewards
    assert (teacher.ee_impedance, teacher.ee_rot) == (1.0, 0.0)
    assert second == cfg


def test_make_assets_builds_every_folder_the_recipe_trains_on():
    from ceer_envs.motion.cli import generated_folders

    cfg = _compose(["stage=teacher"])
    used = set(cfg.task.motion.extra_motions)
    for phase in read_schedule(cfg):
        used |= set(config_at(cfg, phase).task.motion.extra_motions)
    built = generated_folders()
    assert used and used <= set(built)
    assert "generate-all" in (ROOT / "Makefile").read_text().split("assets: install", 1)[1].split("\n\n")[0]
    help_text = subprocess.run([sys.executable, "-m", "ceer_envs.motion.cli", "generate-all", "--help"],
                               capture_output=True, text=True, timeout=60)
    assert help_text.returncode == 0


def test_generated_folders_rejects_a_bad_spec(tmp_path):
    from ceer_envs.motion.cli import generated_folders

    bad = tmp_path / "generated.yaml"
    bad.write_text("procedural_x: {minutes: 3, colour: red}\n")
    with pytest.raises(ValueError, match=r"generated.yaml: procedural_x.colour: expected some of"):
        generated_folders(bad)
    bad.write_text("procedural_x: {minutes: many}\n")
    with pytest.raises(ValueError, match=r"procedural_x.minutes: 'many'; expected float"):
        generated_folders(bad)
