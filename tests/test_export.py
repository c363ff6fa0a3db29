"""The student's ONNX file: one graph from proprio and command to actions, with its contract."""

from pathlib import Path

import numpy as np
import pytest

from ceer_rl.deploy.contract import METADATA_KEYS, read_metadata
from ceer_rl.export import export_onnx

ROOT = Path(__file__).resolve().parents[1]


def test_onnx_matches_torch_and_carries_the_deployment_contract(student_dir):
    import onnxruntime as ort

    out = student_dir / "policy.onnx"
    result = export_onnx(student_dir, out)
    assert result["max_abs_diff"] <= 1e-5
    meta = read_metadata(out)
    assert set(meta) == set(METADATA_KEYS)
    assert len(meta["joint_names"]) == 29 and meta["joint_names"][0] == "left_hip_pitch_joint"
    assert meta["policy_hz"] == 50 and meta["physics_hz"] == 200 and meta["command_root_horizon_s"] == 1.0
    assert meta["inputs"] == {"proprio": [1, 151 + 3 * 25], "command_ee": [1, 16]}
    assert [t["term"] for t in meta["observation_layout"]["proprio"]] == [
        "projected_gravity", "root_ang_vel_b", "joint_pos_rel", "last_action", "imu_accel_b"]
    session = ort.InferenceSession(str(out), providers=["CPUExecutionProvider"])
    actions = session.run(["actions"], {"proprio": np.zeros((1, 151 + 3 * 25), np.float32),
                                        "command_ee": np.zeros((1, 16), np.float32)})[0]
    assert actions.shape == (1, 29) and np.isfinite(actions).all()


def test_a_file_without_ceer_metadata_is_refused(tmp_path, student_onnx):
    import onnx

    bare = onnx.load(str(student_onnx))
    del bare.metadata_props[:]
    onnx.save(bare, str(tmp_path / "bare.onnx"))
    with pytest.raises(ValueError, match=r"bare.onnx: no CEER metadata key\(s\) \['ceer_format'"):
        read_metadata(tmp_path / "bare.onnx")


def test_a_teacher_is_not_exported_as_a_student():
    with pytest.raises(ValueError, match="not the EE-root student"):
        export_onnx(ROOT / "checkpoints" / "teacher", Path("/nonexistent/never.onnx"))
