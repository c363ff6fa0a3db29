"""ceer-eval scorecard: the student's acceptance checks, judged, resumed and written."""

import ctypes.util
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from ceer_rl.scorecard import AGREEMENT, TARGETS, judge

ROOT = Path(__file__).resolve().parents[1]


def _result(eps_p, eps_r, falls, root_disp=0.1, root_yaw=0.1):
    return {"ee_pos_rmse_m": eps_p, "ee_rot_err_rad": eps_r, "fall_rate": falls, "root_disp_err_m": root_disp,
            "root_yaw_err_rad": root_yaw}


def test_judge_applies_each_bound_and_the_agreement_ratios():
    results = {"unseen-off": _result(0.040, 0.31, 0.0), "unseen-default": _result(0.049, 0.3, 0.09),
               "walking-off": _result(0.05, 0.3, 0.05, root_disp=0.151, root_yaw=0.2),
               "sim2sim-off": _result(0.048, 0.25, 0.1),      # eps_p x 1.2, eps_r x 0.806, falls +0.1
               "sim2sim-default": _result(0.0589, 0.3, 0.2),  # eps_p x 1.202: out; falls +0.11: out
               "sim2sim-walking-off": _result(0.05, 0.3, 0.0)}
    checks = {c["check"]: c for c in judge(results)}
    assert len(checks) == len(TARGETS) + 3 * len(AGREEMENT)
    ok = {line: c["ok"] for line, c in checks.items()}
    assert ok["unseen clips, no pushes: eps_p <= 0.040 m"]  # at the bound
    assert not ok["unseen clips, no pushes: eps_r <= 0.30 rad"]
    assert not ok["unseen clips, default pushes: falls <= 8%"]
    assert not ok["root commands alone: root_disp_err <= 0.15 m"] and ok["root commands alone: root_yaw_err <= 0.2 rad"]
    assert ok["root commands alone: falls <= 5%"]
    assert checks["sim2sim-off vs unseen-off: eps_p ratio within 1 +- 0.2"]["value"] == pytest.approx(1.2)
    assert ok["sim2sim-off vs unseen-off: eps_p ratio within 1 +- 0.2"]
    assert ok["sim2sim-off vs unseen-off: eps_r ratio within 1 +- 0.2"]  # 0.806
    assert ok["sim2sim-off vs unseen-off: fall rate at most 0.1 higher"]
    assert not ok["sim2sim-default vs unseen-default: eps_p ratio within 1 +- 0.2"]
    assert not ok["sim2sim-default vs unseen-default: fall rate at most 0.1 higher"]
    del results["sim2sim-off"]  # a check whose evaluation did not run is not judged
    assert not any(c["check"].startswith("sim2sim-off ") for c in judge(results))


@pytest.fixture(scope="module")
def short_clips(tmp_path_factory):
    """Two standing clips of 1.5 s: the 'unseen' one and the one whose commands are the 'walking' file."""
    from ceer_envs.motion.clip import save_motion
    from ceer_rl.eval import standing_clip, standing_height_m

    d = tmp_path_factory.mktemp("clips")
    h = np.full(75, standing_height_m())
    return tuple(save_motion(standing_clip(h, name), d / f"{name}.npz") for name in ("reach", "walk"))


def test_scorecard_runs_every_evaluation_resumes_and_writes_benchmarks(student_dir, short_clips, tmp_path, monkeypatch):
    from ceer_rl.scorecard import format_scorecard, scorecard, write_scorecard_benchmarks

    reach, walk = short_clips
    out = tmp_path / "card"
    render = ctypes.util.find_library("OSMesa") is not None  # make test installs it
    card = scorecard(student_dir, out, episodes_per_clip=1, num_envs=2, unseen=[reach], walking=[walk],
                     media_dir=tmp_path / "media" if render else None)
    names = ["unseen-off", "unseen-default", "sim2sim-off", "sim2sim-default", "walking-off", "sim2sim-walking-off"]
    assert list(card["results"]) == names
    assert all(card["results"][n]["episodes"] == 1 for n in names)
    assert card["results"]["walking-off"]["commands"] == [str(out / "commands" / "walk.csv")]
    assert card["results"]["sim2sim-off"]["deploy"]["physics_hz"] == 1000
    onnx = Path(card["results"]["sim2sim-off"]["policy"])  # the run folder's, or exported into out
    assert onnx.name == "policy.onnx" and onnx.parent in (student_dir, out)
    assert len(card["checks"]) == len(TARGETS) + 3 * len(AGREEMENT)
    assert card["passed"] == all(c["ok"] for c in card["checks"])
    assert json.loads((out / "scorecard.json").read_text())["checks"] == card["checks"]
    if render:
        assert card["media"]["bytes"] <= 5 * 2**20
        assert sorted(Path(f).suffix for f in card["media"]["files"]) == [".mp4", ".png"]

    stamps = {n: (out / f"{n}.json").stat().st_mtime_ns for n in names}
    log = []
    from ceer_rl.scorecard import plan, run_all

    evals = plan([reach], [walk], out, 1, 0)
    again = run_all(evals, student_dir, out, 2, log=log.append)
    saved = json.loads((out / "scorecard.json").read_text())["results"]
    assert json.loads(json.dumps(again)) == saved and all("done before" in line for line in log)
    assert {n: (out / f"{n}.json").stat().st_mtime_ns for n in names} == stamps
    log.clear()
    run_all(plan([reach], [walk], out, 1, 1)[:1], student_dir, out, 2, log=log.append)  # another seed: runs again
    assert "done before" not in log[0]
    log.clear()
    reshipped = tmp_path / "reshipped"  # another checkpoint at the same path: its results are not reused
    shutil.copytree(student_dir, reshipped)
    ckpt = max(reshipped.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))
    state = torch.load(ckpt, weights_only=False)
    state["actor_state_dict"] = {k: v + 1e-3 if v.is_floating_point() else v
                                 for k, v in state["actor_state_dict"].items()}
    torch.save(state, ckpt)
    moved_out = tmp_path / "card_moved"
    shutil.copytree(out, moved_out)
    for n in names:  # the saved specs as if the first run had been of `reshipped`
        f = moved_out / f"{n}.json"
        saved_eval = json.loads(f.read_text())
        saved_eval["evaluation"]["policy"] = str(reshipped)
        f.write_text(json.dumps(saved_eval))
    run_all(plan([reach], [walk], moved_out, 1, 0)[:1], reshipped, moved_out, 2, log=log.append)
    assert "done before" not in log[0]

    # the shipped card gives the checks and links the media, relative to its folder
    from ceer_rl.ship import ship

    shipped = tmp_path / "shipped"
    carded = ship(student_dir, shipped, [out / "unseen-off.json"], scorecard=out / "scorecard.json")
    assert carded["pooled_eval"]["episodes"] == card["results"]["unseen-off"]["episodes"]  # a scorecard evaluation
    text = (shipped / "CARD.md").read_text()
    assert "## Acceptance" in text and carded["scorecard"]["passed"] == card["passed"]
    assert all(f"| {c['check']} |" in text for c in card["checks"])
    for link in carded["scorecard"]["media"]:
        assert f"]({link})" in text and (shipped / link).resolve().is_file()
    # a ship that fails (here: over the size limit) leaves the shipped folder as it was
    import ceer_rl.ship as ship_module

    before = {f.name: f.stat().st_mtime_ns for f in shipped.iterdir()}
    monkeypatch.setattr(ship_module, "STUDENT_MAX_BYTES", 1000)
    with pytest.raises(ValueError, match="more than a shipped student's"):
        ship(student_dir, shipped, [])
    monkeypatch.undo()
    assert {f.name: f.stat().st_mtime_ns for f in shipped.iterdir()} == before
    assert not list(tmp_path.glob(".shipped.staging*"))
    bad = tmp_path / "bad_scorecard.json"
    bad.write_text(json.dumps({"checks": [{"check": "x"}], "passed": True}))
    with pytest.raises(ValueError, match=r"bad_scorecard.json: checks\[0\]: expected the fields"):
        ship(student_dir, tmp_path / "not_shipped", [], scorecard=bad)
    assert not (tmp_path / "not_shipped" / "model.pt").exists()
    bad.write_text(json.dumps({"checks": [], "passed": True, "media": {"files": [str(tmp_path / "gone.mp4")]}}))
    with pytest.raises(ValueError, match="gone.mp4 does not exist"):
        ship(student_dir, tmp_path / "not_shipped", [], scorecard=bad)

    bench = tmp_path / "BENCHMARKS.md"
    bench.write_text("# Benchmarks\n\nkept\n")
    write_scorecard_benchmarks(card, bench)
    write_scorecard_benchmarks(card, bench)  # replaced between its markers, not appended twice
    text = bench.read_text()
    assert text.count("<!-- bench:scorecard:student:begin -->") == 1 and "kept" in text
    assert format_scorecard(card).splitlines()[0] in text
    assert "| unseen-off | eval | off |" in text


def test_scorecard_refuses_a_teacher_and_missing_clips(student_dir, tmp_path, capsys):
    from ceer_rl.eval import main as eval_main
    from ceer_rl.scorecard import plan

    assert eval_main(["scorecard", "--policy", str(ROOT / "checkpoints/teacher"), "--out", str(tmp_path)]) == 1
    assert "scorecard" in capsys.readouterr().err
    with pytest.raises(FileNotFoundError, match="nowhere.npz"):
        plan([tmp_path / "nowhere.npz"], [tmp_path / "nowhere.npz"], tmp_path, 1, 0)
    with pytest.raises(ValueError, match="--episodes-per-clip 0"):
        plan([], [], tmp_path, 0, 0)
