"""Packs (interpret/store_packs.py): a user's examples loaded in one read, never stale or damaged."""

import sqlite3
from contextlib import nullcontext

import numpy as np
import pytest

import interpret.store
from interpret.store import Example, MeaningStore

SIZES = (5, 2, 2)


def example(k: int) -> Example:
    touch = np.zeros(5)
    touch[k % 5], touch[(k * 3 + 1) % 5] = 0.2 + 0.1 * (k % 7), 0.9
    return Example(touch, np.array([0.01 * k, -0.02 * k]), np.array([k * 1e-3, 1.0 / (k + 1)]), "vision4g")


@pytest.fixture
def store(tmp_path, monkeypatch):
    monkeypatch.setattr(interpret.store, "PACK_MIN_ROWS", 10)
    with MeaningStore(tmp_path / "m.sqlite") as store:
        for k in range(30):
            store.add_example("ana", example(k))
        yield store


def packs(store) -> list[tuple]:
    return store._db.execute("SELECT user_id, robot, last_id, rows FROM example_packs").fetchall()


def rows_only(store) -> interpret.store.StoredArrays:
    """What the loader gives without a pack (read from a copy, so the store's pack stays)."""
    copy = MeaningStore.in_memory("copy", store._db)
    copy._db.execute("DELETE FROM example_packs")
    return copy.arrays("ana", "vision4g", SIZES)


def same(a, b) -> None:
    assert list(a.ids) == list(b.ids)
    for name in ("touch", "context", "delta"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
        assert getattr(a, name).flags["C_CONTIGUOUS"]
    assert [(s.id, s.reason) for s in a.skipped] == [(s.id, s.reason) for s in b.skipped]


def test_the_first_load_packs_and_the_next_reads_the_pack_exactly(store):
    assert packs(store) == []
    first = store.arrays("ana", "vision4g", SIZES)
    assert packs(store) == [(1, "vision4g", 30, 30)]
    store._db.execute("DROP TRIGGER example_packs_stale_on_update")  # so the rows can change below the pack
    store._db.execute("UPDATE examples SET delta = ? WHERE id = 4", (np.array([9.0, 9.0]).tobytes(),))
    second = store.arrays("ana", "vision4g", SIZES)  # from the pack: the changed row is not read
    same(first, second)
    assert second.delta[3].tolist() != [9.0, 9.0]


def test_examples_taught_after_the_pack_are_read_as_rows(store):
    store.arrays("ana", "vision4g", SIZES)
    for k in range(30, 34):
        store.add_example("ana", example(k))
    loaded = store.arrays("ana", "vision4g", SIZES)
    assert len(loaded.ids) == 34 and packs(store)[0][2] == 30  # 4 rows are too few to pack again
    same(loaded, rows_only(store))


@pytest.mark.parametrize("change", ["delete", "update", "delete user"])
def test_a_change_below_the_pack_drops_it(store, change):
    store.arrays("ana", "vision4g", SIZES)
    if change == "delete":
        store.delete_example(7)
    elif change == "update":
        store._db.execute("UPDATE examples SET context = ? WHERE id = 2", (np.array([5.0, 5.0]).tobytes(),))
    else:
        store.delete_user("ana")
    assert packs(store) == []
    if change != "delete user":
        same(store.arrays("ana", "vision4g", SIZES), rows_only(store))


def test_a_stale_pack_that_missed_a_deletion_is_not_used(store):
    store.arrays("ana", "vision4g", SIZES)
    store._db.execute("DROP TRIGGER example_packs_stale_on_delete")  # another program, another schema
    store._db.execute("DELETE FROM examples WHERE id = 5")
    loaded = store.arrays("ana", "vision4g", SIZES)
    assert 5 not in loaded.ids and len(loaded.ids) == 29
    assert packs(store) == [(1, "vision4g", 30, 29)]  # packed again


@pytest.mark.parametrize("damage", [
    "UPDATE example_packs SET touch_values = substr(touch_values, 1, 8)",  # cut short
    "UPDATE example_packs SET rows = rows + 1",
    "UPDATE example_packs SET sensors = zeroblob(length(sensors))",  # sensors no longer rise
    "UPDATE example_packs SET ids = zeroblob(length(ids))",
    "UPDATE example_packs SET skipped = 'not json'",
    "UPDATE example_packs SET vectors = NULL",
])
def test_a_damaged_pack_is_not_used_and_is_rewritten(store, damage):
    first = store.arrays("ana", "vision4g", SIZES)
    with pytest.raises(sqlite3.IntegrityError) if "NULL" in damage else nullcontext():
        store._db.execute(damage)
    same(store.arrays("ana", "vision4g", SIZES), first)
    same(store.arrays("ana", "vision4g", SIZES), first)


def test_a_nan_or_out_of_range_value_in_a_pack_is_caught(store):
    first = store.arrays("ana", "vision4g", SIZES)
    for column, value in (("touch_values", 1.5), ("vectors", np.nan)):
        blob = bytearray(store._db.execute(f"SELECT {column} FROM example_packs").fetchone()[0])
        blob[8:16] = np.float64(value).tobytes()
        store._db.execute(f"UPDATE example_packs SET {column} = ?", (bytes(blob),))
        same(store.arrays("ana", "vision4g", SIZES), first)


def test_skipped_rows_are_still_reported_from_the_pack(store):
    store._db.execute("UPDATE examples SET delta = ? WHERE id = 3", (np.array([np.nan, 0]).tobytes(),))
    store._db.execute("UPDATE examples SET touch = ? WHERE id = 9", (np.zeros(5).tobytes(),))
    first = store.arrays("ana", "vision4g", SIZES)
    assert [s.id for s in first.skipped] == [3, 9] and packs(store)[0][3] == 28
    again = store.arrays("ana", "vision4g", SIZES)
    same(again, first)
    assert store.last_skipped == again.skipped


def test_a_pack_of_other_sizes_or_a_session_store_is_not_used(store, tmp_path):
    store.arrays("ana", "vision4g", SIZES)
    other = store.arrays("ana", "vision4g", (5, 3, 1))  # the same bytes read as other sizes
    assert len(other.ids) == 0 and len(other.skipped) == 30
    memory = MeaningStore.in_memory("session")
    for k in range(20):
        memory.add_example("ana", example(k))
    memory.arrays("ana", "vision4g", SIZES)
    assert packs(memory) == []



def test_teaching_during_a_load_does_not_wait_for_it_and_leaves_no_pack_without_it(store):
    """The loader reads through a connection of its own: a meaning taught from another thread while
    it reads is committed at once (not after the load), and the pack is not written, since it could
    not hold that meaning; the next load packs all of them."""
    import threading

    taught = []

    def teach_meanwhile(done, total):
        if not taught:
            teacher = threading.Thread(target=lambda: taught.append(store.add_example("ana", example(99))))
            teacher.start()
            teacher.join(timeout=10)
            assert not teacher.is_alive(), "teaching waited for the load"

    loaded = store.arrays("ana", "vision4g", SIZES, progress=teach_meanwhile)
    assert len(taught) == 1 and len(loaded.ids) == 30  # read in one snapshot, before the new row
    assert packs(store) == []
    assert len(store.arrays("ana", "vision4g", SIZES).ids) == 31 and packs(store) == [(1, "vision4g", 31, 31)]
