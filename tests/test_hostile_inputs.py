"""Defects found by benchmarks/hostile.py (the product tried as a hostile user would), one test
each: the input class, the input that showed it, and what a clear refusal or a right result is."""

from __future__ import annotations

import errno
import os

import numpy as np
import pytest

from interpret.store import Example, MeaningStore
from robot.formats.atomic import write_atomic


def _no_space(fd):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


# -- a full disk ------------------------------------------------------------------------------

def test_a_full_disk_names_the_file_being_written(tmp_path, monkeypatch):
    """hostile full_disk, "export with 0 bytes free": the export's OSError said only "[Errno 28] No
    space left on device", naming no file (write_atomic's write and fsync carry no file name)."""
    target = tmp_path / "ana.json"
    target.write_text("kept\n")
    monkeypatch.setattr(os, "fsync", _no_space)
    with pytest.raises(OSError, match="No space left on device") as caught:
        write_atomic(target, "new\n")
    assert caught.value.errno == errno.ENOSPC and caught.value.filename == str(target)
    assert str(target) in str(caught.value)
    assert target.read_text() == "kept\n" and [p.name for p in tmp_path.iterdir()] == ["ana.json"]


def test_a_meanings_export_onto_a_full_disk_names_its_file(tmp_path, monkeypatch):
    with MeaningStore(tmp_path / "meanings.sqlite") as store:
        store.add_example("ana", Example(np.eye(3)[0], np.zeros(2), np.full(4, 0.1), "vision4g"))
        monkeypatch.setattr(os, "fsync", _no_space)
        with pytest.raises(OSError) as caught:
            store.export_user("ana", tmp_path / "ana.json")
    assert str(tmp_path / "ana.json") in str(caught.value)
