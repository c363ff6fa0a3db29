"""``ceer-eval fit-estimator``: the columns each fit reads, the offline fit itself, and a whole run."""

from pathlib import Path

import numpy as np
import pytest

from ceer_rl.estimator_fit import fit_estimator, fit_mlp, proprio_columns

ROOT = Path(__file__).resolve().parents[1]


def _term(name, start, width, history=1, scale=1.0):
    return {"term": name, "start": start, "stop": start + width * history, "width": width, "history": history,
            "scale": scale}


LAYOUT = {"proprio": [_term("gravity", 0, 3), _term("imu_accel_b", 3, 3, history=3), _term("joints", 12, 2, 2)]}


def test_a_fit_reads_the_proprio_terms_and_the_newest_accelerometer_readings():
    np.testing.assert_array_equal(proprio_columns(LAYOUT, 0), [0, 1, 2, 12, 13, 14, 15])
    np.testing.assert_array_equal(proprio_columns(LAYOUT, 2), [0, 1, 2, 12, 13, 14, 15, 3, 4, 5, 6, 7, 8])
    with pytest.raises(ValueError, match="4 accelerometer readings asked, 3 recorded"):
        proprio_columns(LAYOUT, 4)
    np.testing.assert_array_equal(proprio_columns(LAYOUT, 1, [_term("joints", 0, 2)]), [12, 13, 3, 4, 5])
    with pytest.raises(ValueError, match=r"the student's proprio terms \['gravity'\] are not all in its task's "
                                         r"\['gravity', 'imu_accel_b', 'joints'\] with their width, scale and history"):
        proprio_columns(LAYOUT, 0, [_term("gravity", 0, 4)])


def test_the_offline_fit_learns_a_smooth_map():
    """y = tanh(x A), 4,000 samples: after 20 passes the test error is under a fifth of y's variance
    (0.12) and a quarter of one pass's (0.85 of it)."""
    rng = np.random.default_rng(0)
    a = rng.normal(size=(6, 3))
    x = rng.normal(size=(5000, 6))
    y = np.tanh(x @ a)

    def test_error(epochs):
        predict = fit_mlp(x[:4000], y[:4000], [64, 64], epochs=epochs)
        return np.mean((predict(x[4000:]) - y[4000:]) ** 2)

    twenty = test_error(20)
    assert twenty < 0.2 * np.var(y) and twenty < 0.25 * test_error(1)


def test_a_whole_fit_on_a_few_frames_reports_every_term_beside_the_students_f_p():
    result = fit_estimator(ROOT / "checkpoints" / "student", [0, 1], train_steps=60, test_steps=55, num_envs=2,
                           epochs=1)
    assert result["frames"] == {"train": 20, "test": 10}
    assert set(result["fits"]) == {"0", "1"} and result["estimator_hidden_dims"] == [512, 256]
    for errors in (result["student_f_p"], result["mean_baseline"], *result["fits"].values()):
        assert "root_lin_vel_b" in errors and np.isfinite(errors["all"]) and errors["all"] >= 0
    with pytest.raises(ValueError, match=r"--imu-readings \[-1\]"):
        fit_estimator(ROOT / "checkpoints" / "student", [-1])
    with pytest.raises(ValueError, match="expected more than 50"):
        fit_estimator(ROOT / "checkpoints" / "student", [0], train_steps=40)
