"""The command gate (ceer_rl.gate): the walker's share from the root command, the blend, bad settings."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from ceer_envs.command import COLUMNS
from ceer_rl.gate import GateCfg, GatedPolicy, require_same_proprio, walker_share


def _commands(travel_xy: list[tuple[float, float]], turn: list[float]) -> np.ndarray:
    out = np.zeros((len(turn), len(COLUMNS)))
    out[:, COLUMNS.index("root_z")] = 0.75
    out[:, [COLUMNS.index("root_x"), COLUMNS.index("root_y")]] = travel_xy
    out[:, COLUMNS.index("root_yaw")] = turn
    return out


def test_walker_share_ramps_over_the_bands():
    """Bands 0.05-0.15 m and 0.1-0.25 rad: 0.1 m (0.06, 0.08) is halfway; a 0.2-rad turn is 2/3 of its
    band; the larger of the two wins; below both bands the student has it all, above either the walker."""
    cmd = _commands([(0.0, 0.0), (0.06, 0.08), (0.02, 0.0), (0.0, 0.0), (0.06, 0.08), (-0.3, 0.0), (0.0, 0.0)],
                    [0.0, 0.0, 0.05, -0.2, 0.2, 0.0, 0.5])
    np.testing.assert_allclose(walker_share(cmd), [0.0, 0.5, 0.0, 2.0 / 3.0, 2.0 / 3.0, 1.0, 1.0], atol=1e-12)
    narrow = GateCfg(travel_m=(0.0, 0.2), turn_rad=(0.4, 0.5))
    np.testing.assert_allclose(walker_share(cmd, narrow), [0.0, 0.5, 0.1, 0.0, 0.5, 1.0, 1.0], atol=1e-12)


def test_gated_policy_blends_the_two_policies_by_the_share():
    calls = {"student": 0, "walker": 0}

    def student(obs):
        calls["student"] += 1
        return np.full((len(obs["command_ee"]), 29), -1.0)

    def walker(obs):
        calls["walker"] += 1
        return np.full((len(obs["command_ee"]), 29), 3.0)

    gate = GatedPolicy(student, walker)
    act = gate({"command_ee": _commands([(0.0, 0.0), (0.1, 0.0), (1.0, 0.0)], [0.0, 0.0, 0.0])})
    np.testing.assert_allclose(act[:, 0], [-1.0, 1.0, 3.0])  # shares 0, 0.5, 1
    assert gate.walker_rate == pytest.approx(2 / 3)
    # all still: only the student runs; all travelling: only the walker
    calls.update(student=0, walker=0)
    gate({"command_ee": _commands([(0.0, 0.0)] * 2, [0.0, 0.0])})
    gate({"command_ee": _commands([(0.5, 0.0)] * 2, [0.0, 1.0])})
    assert calls == {"student": 1, "walker": 1}
    assert gate.steps == 7 and gate.walker_steps == 4


@pytest.mark.parametrize("band", [(0.2, 0.1), (-0.1, 0.1), (0.1, 0.1)])
def test_bad_bands_are_named(band):
    with pytest.raises(ValueError, match=r"gate\.travel_m"):
        GateCfg(travel_m=band)
    with pytest.raises(ValueError, match=r"gate\.turn_rad"):
        GateCfg(turn_rad=band)


def test_bad_command_shape_is_named():
    with pytest.raises(ValueError, match=r"walker_share: command_ee of shape \(2, 4\)"):
        walker_share(np.zeros((2, 4)))


def test_a_walker_with_other_proprio_settings_is_refused(tmp_path):
    student = OmegaConf.create({"task": {"observations": {"imu_history": 25, "noise": True, "ref_root": False}}})
    same = OmegaConf.create({"task": {"observations": {"imu_history": 25, "noise": True}}})
    other = OmegaConf.create({"task": {"observations": {"imu_history": 3, "noise": True}}})
    require_same_proprio((tmp_path / "s.pt", student), (tmp_path / "w.pt", same))
    with pytest.raises(ValueError, match=r"w\.pt: its task\.observations differ .* \['imu_history'\]: \[3\] "
                                         r"against \[25\]"):
        require_same_proprio((tmp_path / "s.pt", student), (tmp_path / "w.pt", other))
