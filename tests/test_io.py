"""Atomic result files: complete or absent, ordinary permissions, JSON without NaN."""

from __future__ import annotations

import json
import os
import stat

import numpy as np
import pytest

from ecd_opt._io import dumps, write_json, write_npz, write_text
from ecd_opt.status import SolveStatus


def test_written_files_are_complete_and_readable(tmp_path):
    p = write_json(tmp_path / "sub" / "r.json", {"a": np.arange(3), "s": SolveStatus.SOLVED,
                                                 "x": np.float64(np.nan)})
    assert json.loads(p.read_text()) == {"a": [0, 1, 2], "s": "solved", "x": None}
    mode = stat.S_IMODE(os.stat(p).st_mode)
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask
    q = write_npz(tmp_path / "t.npz", x=np.ones(4))
    assert np.load(q)["x"].sum() == 4
    assert sorted(f.name for f in tmp_path.iterdir()) == ["sub", "t.npz"]


def test_failed_write_leaves_nothing(tmp_path):
    def boom(fh):
        fh.write(b"partial")
        raise RuntimeError("disk on fire")

    from ecd_opt._io import atomic_write

    with pytest.raises(RuntimeError):
        atomic_write(tmp_path / "r.json", boom)
    assert list(tmp_path.iterdir()) == []
    write_text(tmp_path / "r.json", "old")
    with pytest.raises(RuntimeError):
        atomic_write(tmp_path / "r.json", boom)
    assert (tmp_path / "r.json").read_text() == "old"
    assert len(list(tmp_path.iterdir())) == 1


def test_dumps_rejects_nothing_json_cannot_hold():
    assert json.loads(dumps({"v": float("inf"), "t": (1, 2)})) == {"v": None, "t": [1, 2]}


def test_atomic_path_for_name_based_writers(tmp_path):
    from ecd_opt._io import atomic_path

    target = tmp_path / "anim.gif"
    with atomic_path(target, suffix=".gif") as tmp:
        assert tmp.parent == tmp_path and tmp != target
        tmp.write_bytes(b"GIF89a")
    assert target.read_bytes() == b"GIF89a"
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o666 & ~umask
    with pytest.raises(ValueError), atomic_path(target) as tmp:
        tmp.write_bytes(b"half")
        raise ValueError("writer failed")
    assert target.read_bytes() == b"GIF89a"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["anim.gif"]
