"""Weight averaging over a run's saves: hand-worked means, what is kept, bad ranges and runs."""

import pytest
import torch

from ceer_rl.average import main, write_average
from ceer_rl.rsl_adapter import load_checkpoint


def _save(run, it, w, count, std):
    actor = {"mlp.0.weight": torch.full((2, 3), w), "obs_normalizer.count": torch.tensor(count),
             "distribution.std_param": torch.full((3,), std)}
    critic = {"mlp.0.weight": torch.full((1, 2), -w)}
    torch.save({"actor_state_dict": actor, "critic_state_dict": critic, "optimizer_state_dict": {"it": it},
                "iter": it, "env_state": {"motion": it}}, run / f"model_{it}.pt")


@pytest.fixture
def run(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.yaml").write_text("stage: {task: CEER/G1Track-v0}\n")
    for it, w, std in ((100, 1.0, 0.3), (150, 2.0, 0.2), (200, 6.0, 0.1), (250, 100.0, 1.0)):
        _save(run, it, w, count=it * 10, std=std)
    return run


def test_average_of_three_saves(run, tmp_path):
    out = tmp_path / "avg"
    dst = write_average(run, 100, 200, 50, out)
    assert dst == out / "model_200.pt" and (out / "config.yaml").read_text() == (run / "config.yaml").read_text()
    ck = load_checkpoint(dst)
    # (1 + 2 + 6) / 3 = 3; the std (0.3 + 0.2 + 0.1) / 3 = 0.2; the integer count is the last save's
    torch.testing.assert_close(ck["actor_state_dict"]["mlp.0.weight"], torch.full((2, 3), 3.0))
    torch.testing.assert_close(ck["actor_state_dict"]["distribution.std_param"], torch.full((3,), 0.2))
    torch.testing.assert_close(ck["critic_state_dict"]["mlp.0.weight"], torch.full((1, 2), -3.0))
    assert ck["actor_state_dict"]["obs_normalizer.count"].item() == 2000
    assert ck["iter"] == 200 and ck["optimizer_state_dict"] == {"it": 200} and ck["env_state"] == {"motion": 200}
    assert ck["averaged_from"] == [100, 150, 200]
    assert not list(out.glob(".*.tmp*"))


def test_bad_ranges_and_runs_are_named_and_write_nothing(run, tmp_path, capsys):
    out = tmp_path / "avg"
    with pytest.raises(FileNotFoundError, match=r"1 of 5 saves are missing \(first: model_300.pt\)"):
        write_average(run, 100, 300, 50, out)
    with pytest.raises(ValueError, match="--last 220 is not --first 100 plus a multiple of --every 50"):
        write_average(run, 100, 220, 50, out)
    with pytest.raises(ValueError, match="expected first <= last and every > 0"):
        write_average(run, 200, 100, 50, out)
    other = load_checkpoint(run / "model_150.pt")
    other["actor_state_dict"]["mlp.0.weight"] = torch.zeros(4, 3)  # another network layout
    torch.save(other, run / "model_150.pt")
    with pytest.raises(ValueError, match=r"model_150.pt: actor_state_dict has other tensors or shapes"):
        write_average(run, 100, 200, 50, out)
    (run / "config.yaml").unlink()
    assert main(["--run", str(run), "--first", "200", "--last", "250", "--out", str(out)]) == 2
    assert "config.yaml: the run's resolved config is needed" in capsys.readouterr().err
    assert not out.exists()


def test_average_over_two_runs_weighs_every_save_the_same(run, tmp_path):
    twin = tmp_path / "twin"
    twin.mkdir()
    for it, w in ((100, 3.0), (150, 12.0), (200, 0.0)):
        _save(twin, it, w, count=7, std=0.5)
    out = tmp_path / "soup"
    assert main(["--run", str(run), str(twin), "--first", "100", "--last", "200", "--out", str(out)]) == 0
    ck = load_checkpoint(out / "model_200.pt")
    # (1 + 2 + 6 + 3 + 12 + 0) / 6 = 4; the std (0.3 + 0.2 + 0.1 + 3 * 0.5) / 6 = 0.35
    torch.testing.assert_close(ck["actor_state_dict"]["mlp.0.weight"], torch.full((2, 3), 4.0))
    torch.testing.assert_close(ck["actor_state_dict"]["distribution.std_param"], torch.full((3,), 0.35))
    # everything else, and the config, from the first run's last save
    assert ck["actor_state_dict"]["obs_normalizer.count"].item() == 2000 and ck["env_state"] == {"motion": 200}
    assert (out / "config.yaml").read_text() == (run / "config.yaml").read_text()
    assert sorted(zip(ck["averaged_runs"], ck["averaged_from"], strict=True)) == sorted(
        [(str(r), it) for r in (run, twin) for it in (100, 150, 200)])
    (twin / "model_150.pt").unlink()
    with pytest.raises(FileNotFoundError, match=r"twin: 1 of 3 saves are missing \(first: model_150.pt\)"):
        write_average([run, twin], 100, 200, 50, tmp_path / "soup2")
