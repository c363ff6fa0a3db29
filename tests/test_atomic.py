"""The one atomic-write helper: readers see the old file or the new one, never a part."""

import json

import pytest

from ceer_envs.atomic import copy_atomic, replacing, write_json_atomic, write_text_atomic


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "out.json"
    write_json_atomic(path, {"a": 1})
    with pytest.raises(RuntimeError), replacing(path) as tmp:
        tmp.write_text('{"a": 2')  # half written
        raise RuntimeError("killed")
    assert json.loads(path.read_text()) == {"a": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]


def test_the_temporary_keeps_the_suffix_and_the_folder_is_made(tmp_path):
    path = tmp_path / "sub" / "clip.npz"
    with replacing(path) as tmp:
        assert tmp.parent == path.parent and tmp.name == ".clip.tmp.npz"
        tmp.write_bytes(b"x")
    assert path.read_bytes() == b"x"
    copy_atomic(path, tmp_path / "copy.npz")
    assert write_text_atomic(tmp_path / "t.txt", "hi").read_text() == "hi"
    assert (tmp_path / "copy.npz").read_bytes() == b"x"
