"""The Python front's writers: all or nothing, and the modes any tool would give."""

from __future__ import annotations

import os

import lamina
import numpy as np
import pytest
from lamina import _lamina
from lamina.workspace import staged, write_text_atomic


def modes(tmp_path):
    (tmp_path / "t").touch()
    (tmp_path / "m").mkdir()
    return (tmp_path / "t").stat().st_mode & 0o777, (tmp_path / "m").stat().st_mode & 0o777


def test_writers_give_the_touch_and_mkdir_modes(tmp_path):
    fmode, dmode = modes(tmp_path)
    write_text_atomic(tmp_path / "a.json", "{}")
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == fmode
    with staged(tmp_path / "out") as st:
        (st / "sub").mkdir()
        write_text_atomic(st / "b.txt", "b")
        (st / "c.txt").write_text("c")
    for name, want in (("out", dmode), ("out/sub", dmode), ("out/b.txt", fmode), ("out/c.txt", fmode)):
        assert (tmp_path / name).stat().st_mode & 0o777 == want, name
    assert sorted(os.listdir(tmp_path / "out")) == ["b.txt", "c.txt", "sub"]   # no stage left


def test_staged_is_all_or_nothing(tmp_path):
    with pytest.raises(RuntimeError):
        with staged(tmp_path / "out", beside=True) as st:
            (st / "half.txt").write_text("x")
            raise RuntimeError("fails midway")
    assert not (tmp_path / "out").exists() and os.listdir(tmp_path) == []
    with pytest.raises(RuntimeError):
        with staged(tmp_path / "o2") as st:
            (st / "half.txt").write_text("x")
            raise RuntimeError("fails midway")
    assert os.listdir(tmp_path / "o2") == []


def test_invalid_input_is_a_value_error_too():
    assert issubclass(lamina.InvalidInputError, lamina.LaminaError)
    assert issubclass(lamina.InvalidInputError, ValueError)
    with pytest.raises(ValueError, match="at least 2 samples"):
        _lamina.fit_clock(np.array([1.0]), np.array([1.0]))
