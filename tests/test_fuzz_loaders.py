"""Every file loader, fed random and mutated input: one clean error type, never another exception.

Loaders: motion JSON, Webots .motion and CSV (MotionFileError), the robot.toml sidecar checked
against the robot (RobotDescriptionError), meanings import JSON and CSV (MeaningStoreError, and
nothing added), skin calibration files (InputError).
"""

import json
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import MOTIONS, ROOT
from interpret.meaning_files import write_meanings
from interpret.store import Example, MeaningStore, MeaningStoreError
from robot.description import read_sidecar, validate
from robot.errors import InputError, MotionFileError, RobotDescriptionError
from robot.formats.motion_io import load_motion, save_motion
from robot.skin import Calibration

FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# pieces a hostile file would hold: huge and odd numbers, deep nesting, bad escapes, stray bytes
NASTY = ["1e306", "-1e306", "NaN", "Infinity", "-0", "1" + "0" * 400, "9" * 5000, "[" * 3000, "{" * 3000,
         '"\\ud800"', "\x00", "\r", "\n", '"', ",", "*", ":", "true", "null", "[]", "{}", "\xff", "é", "1e-400"]
JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8)
    | st.sampled_from([10**400, 1e306, math.nan, math.inf]),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=12)


@pytest.fixture(scope="module")
def folder():
    path = Path(tempfile.mkdtemp(prefix="touchmotion-fuzz-"))
    yield path
    shutil.rmtree(path)


def mutated(text: str, data) -> bytes:
    """``text`` with a few random edits: bytes flipped, cut short, nasty pieces put in."""
    raw = bytearray(text.encode("utf-8"))
    for _ in range(data.draw(st.integers(1, 4))):
        kind = data.draw(st.sampled_from(["flip", "cut", "insert", "replace"]))
        at = data.draw(st.integers(0, max(0, len(raw) - 1)))
        if kind == "flip" and raw:
            raw[at] ^= data.draw(st.integers(1, 255))
        elif kind == "cut":
            del raw[at:]
        else:
            piece = data.draw(st.sampled_from(NASTY)).encode("utf-8", "surrogatepass")
            raw[at:at + (data.draw(st.integers(0, 8)) if kind == "replace" else 0)] = piece
    return bytes(raw)


def replaced_somewhere(doc, data):
    """A deep copy of the JSON ``doc`` with one value, anywhere in it, replaced by a random one."""
    doc = json.loads(json.dumps(doc))
    if not isinstance(doc, (dict, list)) or not doc:
        return data.draw(JSON_VALUES)
    node = doc
    while True:
        keys = list(node.keys()) if isinstance(node, dict) else list(range(len(node)))
        key = data.draw(st.sampled_from(keys))
        child = node[key]
        if isinstance(child, (dict, list)) and child and data.draw(st.booleans()):
            node = child
            continue
        if data.draw(st.booleans()) or not isinstance(node, dict):
            node[key] = data.draw(JSON_VALUES)
        else:
            del node[key]
        return doc


def json_text(doc) -> str:
    return json.dumps(doc, allow_nan=True)


# -- motions -------------------------------------------------------------------------------

def motion_texts():
    walk = load_motion(MOTIONS / "walk.json")
    out = {".json": (MOTIONS / "walk.json").read_text()}
    for suffix in (".motion", ".csv"):
        path = Path(tempfile.mkdtemp()) / f"walk{suffix}"
        save_motion(walk, path)
        out[suffix] = path.read_text()
        shutil.rmtree(path.parent)
    return out


MOTION_TEXTS = motion_texts()


def check_motion(path: Path, joints) -> None:
    try:
        motion = load_motion(path, joints)
    except MotionFileError as exc:
        assert str(exc).startswith(str(path))
        return
    save_motion(motion, path.with_name("again.motion"))  # whatever loads can be written again (Webots: the
    # format with integer minutes and one line per pose)


@pytest.mark.parametrize("suffix", [".json", ".motion", ".csv"])
@FUZZ
@given(data=st.data())
def test_mutated_motion_files(suffix, folder, vision4g, data):
    path = folder / f"m{suffix}"
    path.write_bytes(mutated(MOTION_TEXTS[suffix], data))
    check_motion(path, data.draw(st.sampled_from([None, vision4g.joint_names])))


@FUZZ
@given(data=st.data())
def test_motion_json_with_random_values(folder, vision4g, data):
    path = folder / "v.json"
    path.write_text(json_text(replaced_somewhere(json.loads(MOTION_TEXTS[".json"]), data)), errors="surrogatepass")
    check_motion(path, vision4g.joint_names)


@pytest.mark.parametrize("suffix", [".json", ".motion", ".csv"])
@FUZZ
@given(raw=st.binary(max_size=300))
def test_random_bytes_as_motion_files(suffix, folder, raw):
    path = folder / f"r{suffix}"
    path.write_bytes(raw)
    check_motion(path, None)


# -- robot sidecar -------------------------------------------------------------------------

def check_sidecar(path: Path, robot) -> None:
    limits = {j.name: (j.min_rad, j.max_rad) for j in robot.joints}
    try:
        validate(read_sidecar(path), robot.joint_names, limits, [p.name for p in robot.parts])
    except RobotDescriptionError as exc:
        assert str(exc).startswith(str(path))


@pytest.mark.parametrize("name", ["vision4g", "neony"])
@FUZZ
@given(data=st.data())
def test_mutated_robot_sidecars(name, folder, vision4g, neony, data):
    path = folder / "robot.toml"
    path.write_bytes(mutated((ROOT / "resources" / "robots" / name / "robot.toml").read_text(), data))
    check_sidecar(path, vision4g if name == "vision4g" else neony)


# -- meanings import -----------------------------------------------------------------------

def sample_meanings(folder: Path) -> dict[str, str]:
    rng = np.random.default_rng(0)
    examples = [Example(rng.uniform(0, 1, 3), rng.normal(size=2), rng.normal(size=2), "vision4g", "walk",
                        None if k % 2 else 1.5) for k in range(3)]
    out = {}
    for suffix in (".json", ".csv"):
        write_meanings(folder / f"sample{suffix}", "ana", examples, {"vision4g": (["a", "b"], ["s0", "s1", "s2"])})
        out[suffix] = (folder / f"sample{suffix}").read_text()
    return out


@pytest.fixture(scope="module")
def meanings(folder):
    return sample_meanings(folder)


@pytest.fixture(scope="module")
def store(folder):
    with MeaningStore(folder / "fuzz.sqlite") as store:
        yield store


def check_import(store: MeaningStore, path: Path) -> None:
    before = store._db.execute("SELECT count(*) FROM examples").fetchone()[0]
    try:
        user, count = store.import_user(path)
    except MeaningStoreError as exc:
        assert str(exc).startswith(str(path))
        assert store._db.execute("SELECT count(*) FROM examples").fetchone()[0] == before  # all or nothing
        return
    assert store.count(user) >= count


@pytest.mark.parametrize("suffix", [".json", ".csv"])
@FUZZ
@given(data=st.data())
def test_mutated_meanings_imports(suffix, folder, meanings, store, data):
    path = folder / f"import{suffix}"
    path.write_bytes(mutated(meanings[suffix], data))
    check_import(store, path)


@FUZZ
@given(data=st.data())
def test_meanings_json_with_random_values(folder, meanings, store, data):
    path = folder / "values.json"
    path.write_text(json_text(replaced_somewhere(json.loads(meanings[".json"]), data)), errors="surrogatepass")
    check_import(store, path)


@pytest.mark.parametrize("suffix", [".json", ".csv"])
@FUZZ
@given(raw=st.binary(max_size=300))
def test_random_bytes_as_meanings_imports(suffix, folder, store, raw):
    path = folder / f"bytes{suffix}"
    path.write_bytes(raw)
    check_import(store, path)


# -- skin calibration ----------------------------------------------------------------------

CALIBRATION = json.dumps({"format": "touchmotion.skin-calibration", "version": 1, "threshold": 0.2,
                          "offset": [1.0, 2.0, 3.0], "range": [10.0, 20.0, 30.0]})


def check_calibration(path: Path) -> None:
    try:
        calibration = Calibration.load(path, 3)
    except InputError as exc:
        assert str(exc).startswith(str(path))
        return
    assert np.all(np.isfinite(calibration.normalise(np.array([5.0, 5.0, 5.0]))))


@FUZZ
@given(data=st.data())
def test_mutated_calibration_files(folder, data):
    path = folder / "skin.json"
    path.write_bytes(mutated(CALIBRATION, data))
    check_calibration(path)


@FUZZ
@given(data=st.data())
def test_calibration_with_random_values(folder, data):
    path = folder / "skin-values.json"
    path.write_text(json_text(replaced_somewhere(json.loads(CALIBRATION), data)), errors="surrogatepass")
    check_calibration(path)


# -- the cases the fuzzing above found first, kept as plain tests -------------------------------

SIDECAR_CASES = {  # name: (TOML text appended to vision4g's robot.toml or replacing it, what the message names)
    "an integer beyond float": ("[sensors]\nraw_max = 1" + "0" * 400 + "\n", "[sensors].raw_max"),
    "deep nesting": ("x = " + "[" * 5000 + "]" * 5000 + "\n", "TOML"),
    "an integer of 5000 digits": ("[sensors]\nraw_max = " + "9" * 5000 + "\n", "TOML"),
    "a list as a face": ('[sensors]\nkind = "skin"\nskin = [{id = 1, name = "a", part = "torso", face = ["Front"]}]\n',
                         "[sensors].skin[0].face"),
}


@pytest.mark.parametrize("case", SIDECAR_CASES)
def test_bad_sidecars(case, folder, vision4g):
    text, where = SIDECAR_CASES[case]
    path = folder / "case.toml"
    path.write_text(text)
    with pytest.raises(RobotDescriptionError) as info:
        check_sidecar_strict(path, vision4g)
    assert str(info.value).startswith(f"{path}: ") and where in str(info.value)


def check_sidecar_strict(path: Path, robot) -> None:
    limits = {j.name: (j.min_rad, j.max_rad) for j in robot.joints}
    validate(read_sidecar(path), robot.joint_names, limits, [p.name for p in robot.parts])


def test_a_folder_as_the_sidecar(folder):
    (folder / "dir.toml").mkdir(exist_ok=True)
    with pytest.raises(RobotDescriptionError, match=r"dir\.toml: file: cannot be read"):
        read_sidecar(folder / "dir.toml")


CALIBRATION_CASES = {
    "an integer beyond float": (CALIBRATION.replace("10.0", "1" + "0" * 400), "range"),
    "deep nesting": ('{"offset": ' + "[" * 100_000, "nested too deeply"),
    "a NaN threshold": (CALIBRATION.replace("0.2", "NaN"), "threshold"),
    "another format": (CALIBRATION.replace("skin-calibration", "keyframes"), "format"),
}


@pytest.mark.parametrize("case", CALIBRATION_CASES)
def test_bad_calibration_files(case, folder):
    text, where = CALIBRATION_CASES[case]
    path = folder / "case-skin.json"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        Calibration.load(path, 3)
    assert str(info.value).startswith(f"{path}: ") and where in str(info.value)
