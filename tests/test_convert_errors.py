"""`convert` with malformed input and output: exit status 2 and one line naming the file and the place."""

import json
import os
from pathlib import Path

import pytest

from app.cli.main import main
from conftest import MOTIONS

WALK = json.loads((MOTIONS / "walk.json").read_text())
JOINTS = WALK["joints"]
CSV_HEADER = "time_s," + ",".join(f"{j}_rad" for j in JOINTS) + "\n"
CSV_ZEROS = ",".join("0" for _ in JOINTS)


def csv_row(time_cell: str, first_angle: str = "0") -> str:
    return CSV_HEADER + ",".join([time_cell, first_angle, *("0" for _ in JOINTS[1:])]) + "\n"

WEBOTS_HEADER = "#WEBOTS_MOTION,V1.0," + ",".join(JOINTS) + "\n"


def walk_with(**changes) -> str:
    doc = json.loads(json.dumps(WALK))
    for key, value in changes.items():
        if key.startswith("key0_"):
            doc["keyframes"][0][key.removeprefix("key0_")] = value
        else:
            doc[key] = value
    return json.dumps(doc)


MALFORMED = {  # name: (input file name, its text, what the message must name)
    "deep nesting": ("deep.json", "[" * 100_000 + "]" * 100_000, "nested too deeply"),
    "an integer of 5000 digits": ("digits.json", walk_with(speed=1).replace('"speed": 1', '"speed": 1' + "0" * 5000),
                                  "file"),
    "an integer beyond float": ("bigint.json", walk_with(key0_time_s=10**400), "keyframes[0].time_s"),
    "an angle beyond float": ("bigangle.json", walk_with(key0_posture={"neck": 10**400}),
                              "keyframes[0].posture.neck"),
    "time_s 1e306": ("late.json", walk_with(key0_time_s=1e306), "keyframes[0].time_s"),
    "NaN angle": ("nan.json", walk_with(key0_posture={"neck": float("nan")}), "keyframes[0].posture.neck"),
    "infinite duration": ("inf.json", walk_with(duration_s=float("inf")), "duration_s"),
    "speed 1e308": ("fast.json", walk_with(speed=1e308), "speed"),
    "an unpaired surrogate in a name": ("surrogate.json", walk_with(key0_name="\ud800"), "keyframes[0].name"),
    "a list as interpolation": ("interp.json", walk_with(key0_interpolation=["smooth"]),
                                "keyframes[0].interpolation"),
    "a CSV field over the limit": ("field.csv", csv_row("0", "1" * 200_000), "line 2"),
    "a CSV with a stray carriage return": ("cr.csv", csv_row("0", "\r0"), "line 2"),
    "a CSV with a NUL byte": ("nul.csv", csv_row("0\x00"), "line 2"),
    "a CSV time of 1e306": ("late.csv", csv_row("1e306"), "line 2"),
    "a CSV angle of 1e300": ("angle.csv", csv_row("0", "1e300"), "line 2, joint"),
    "a Webots time of many minutes": ("minutes.motion", WEBOTS_HEADER + "9" * 5000 + ":00:000,P," + CSV_ZEROS + "\n",
                                      "line 2"),
}


@pytest.mark.parametrize("case", MALFORMED)
@pytest.mark.parametrize("out_suffix", [".motion", ".csv"])
def test_a_malformed_input_exits_2_with_one_line(case, out_suffix, tmp_path, capsys):
    name, text, where = MALFORMED[case]
    source = tmp_path / name
    source.write_text(text, encoding="utf-8", errors="surrogatepass", newline="")
    assert main(["convert", str(source), str(tmp_path / f"out{out_suffix}")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {source}: ") and where in err, err
    assert not (tmp_path / f"out{out_suffix}").exists()


def test_long_pose_names_and_commas_survive_webots(tmp_path, capsys):
    source = tmp_path / "names.json"
    source.write_text(walk_with(key0_name="lift, then\nhold"))
    assert main(["convert", str(source), str(tmp_path / "out.motion")]) == 0
    assert main(["convert", str(tmp_path / "out.motion"), str(tmp_path / "back.json")]) == 0
    assert json.loads((tmp_path / "back.json").read_text())["keyframes"][0]["name"] == "lift then hold"


@pytest.mark.parametrize("output", ["missing-folder/out.json", "a-folder"])
def test_an_output_that_cannot_be_written(output, tmp_path, capsys):
    (tmp_path / "a-folder").mkdir()
    target = tmp_path / output
    assert main(["convert", str(MOTIONS / "walk.json"), str(target)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {target}: file: ")
    assert [p.name for p in tmp_path.iterdir()] == ["a-folder"] and not any((tmp_path / "a-folder").iterdir())


def test_an_unreadable_input(tmp_path, capsys, monkeypatch):
    source = tmp_path / "walk.json"
    source.write_text(walk_with())
    import robot.formats.file_fields

    real = robot.formats.file_fields.open_regular

    def denied(path, *args, **options):  # root reads any file: the refusal is played
        if Path(path) == source:
            raise PermissionError(13, os.strerror(13), str(path))
        return real(path, *args, **options)

    monkeypatch.setattr(robot.formats.file_fields, "open_regular", denied)
    assert main(["convert", str(source), str(tmp_path / "out.csv")]) == 2
    assert capsys.readouterr().err == f"error: {source}: file: cannot be read (Permission denied)\n"
