
"""The servo setup assistant on every emulated bus: a simulated user who watches the emulated robot
names the joint each wiggle moves and the way each probe turns; the ids, zeros and directions
written to robot.toml must be the emulated robot's own, with the file's comments and other tables
kept, and the backend must then drive the robot from the written file."""

import re
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from servo_clients import wait_for_cycles

from robot.description import ServoSpec
from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
from robot.formats.servo_toml import update_text
from robot.model import load_robot
from robot.serial.dynamixel_backend import DynamixelBackend
from robot.serial.errors import MalformedReply
from robot.serial.feetech_backend import FeetechBackend
from robot.serial.hiwonder_backend import HiwonderBackend
from robot.serial.setup_bus import open_setup_bus
from robot.servo_setup import ServoSetup

BUSES = {"dynamixel": (1_000_000, 4096, DynamixelBackend), "feetech": (1_000_000, 4096, FeetechBackend),
         "hiwonder": (115_200, 1500, HiwonderBackend)}
VISION4G = Path(__file__).resolve().parent.parent / "resources" / "robots" / "vision4g"


class WatchingUser:
    """Sleeps as told, and meanwhile notes how far each joint of the emulated robot went."""

    def __init__(self, emulated: EmulatedRobot):
        self.emulated = emulated
        self.watch()

    def watch(self) -> None:
        self.start = self.emulated.position.copy()
        self.farthest = np.zeros_like(self.start)

    def sleep(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while True:
            with self.emulated.lock:
                self.emulated.advance(time.monotonic())
                moved = self.emulated.position - self.start
            self.farthest = np.where(np.abs(moved) > np.abs(self.farthest), moved, self.farthest)
            if time.monotonic() >= end:
                return
            time.sleep(min(0.005, max(0.0, end - time.monotonic())))


def truth_robot(ticks_per_turn: int, seed: int):
    """vision4g whose servos sit at random offsets and directions: what the setup must find."""
    robot = load_robot("vision4g")
    robot.sidecar.ticks_per_turn = ticks_per_turn
    rng = np.random.default_rng(seed)
    for joint in robot.joint_names:
        robot.servos[joint] = ServoSpec(joint, robot.servos[joint].id, float(rng.uniform(-0.3, 0.3)),
                                        int(rng.choice([-1, 1])))
    return robot


def without_tables(text: str, names: set[str]) -> list[str]:
    out, skipping = [], False
    for line in text.splitlines():
        if line.strip().startswith("["):
            skipping = line.strip().strip("[]") in names
        if not skipping and line.strip():
            out.append(line)
    return out


@pytest.mark.parametrize("protocol", list(BUSES))
def test_the_assistant_sets_up_every_bus(protocol, tmp_path):
    baud, ticks_per_turn, backend_class = BUSES[protocol]
    truth = truth_robot(ticks_per_turn, seed=len(protocol))
    folder = tmp_path / "robot"
    shutil.copytree(VISION4G, folder)
    toml = folder / "robot.toml"
    original = toml.read_text().replace("[hardware.servos]", "# the setup assistant fills this in\n[hardware.servos]")
    original = "\n".join(line for line in original.splitlines() if "= { id =" not in line) + "\n"
    toml.write_text(original)
    model = load_robot("vision4g")  # what the setup knows: joints, ranges, the reference posture
    emulated = EmulatedRobot(truth)
    rng = np.random.default_rng(1)
    emulated.position = truth.clamp(truth.default_posture + rng.uniform(-0.3, 0.3, truth.n_joints))
    emulated.target = emulated.position.copy()  # switched on in some pose
    user = WatchingUser(emulated)
    with PtyEmulator(emulated, protocol=protocol) as server:
        bus = open_setup_bus(protocol, server.device, baud, ticks_per_turn)
        setup = ServoSetup(model, bus, sleep=user.sleep)
        try:
            found = setup.scan(range(0, 30), timeout_s=0.1)
            assert [f.servo_id for f in found] == sorted(s.id for s in truth.servos.values())
            for servo in found:
                user.watch()
                setup.wiggle(servo.servo_id, move_s=0.06)
                setup.assign(servo.servo_id, model.joint_names[int(np.argmax(np.abs(user.farthest)))])
            assert setup.joint_of == {truth.servos[j].id: j for j in truth.joint_names}
            setup.release()
            deadline = time.monotonic() + 2
            while emulated.powered.any() and time.monotonic() < deadline:  # LX writes get no reply
                time.sleep(0.01)
            for joint, angle in enumerate(model.default_posture):  # the user poses the robot
                emulated.by_hand(joint, angle)
            setup.capture_reference()
            for joint in model.joint_names:
                user.watch()
                turned = setup.probe_direction(joint, move_s=0.06)
                setup.set_direction(joint, bool(user.farthest[model.joint_index[joint]] > 0), turned)
            setup.write_toml(toml, protocol, baud)
            setup.write_limits()
            limits = setup.read_limits()
            for joint in model.joint_names:
                bus.torque(setup.id_of(joint), True)
        finally:
            bus.port.close()
        tick_rad = 2 * np.pi / ticks_per_turn
        written = load_robot(folder)
        for joint in model.joint_names:
            servo, expected = written.servos[joint], truth.servos[joint]
            assert (servo.id, servo.direction) == (expected.id, expected.direction), joint
            assert servo.offset_rad == pytest.approx(expected.offset_rad, abs=1.5 * tick_rad), joint
            k = model.joint_index[joint]
            low, high = limits[joint]
            assert low == pytest.approx(max(model.lower_rad[k], low), abs=1.5 * tick_rad)
            assert high == pytest.approx(min(model.upper_rad[k], high), abs=1.5 * tick_rad)
        new = toml.read_text()
        assert without_tables(new, {"hardware", "hardware.servos"}) == \
            without_tables(original, {"hardware", "hardware.servos"})
        assert "# the setup assistant fills this in" in new and "# DYNAMIXEL resolution" not in new
        assert (written.sidecar.protocol, written.sidecar.baud, written.sidecar.ticks_per_turn) == \
            (protocol, baud, ticks_per_turn)

        backend = backend_class(written, server.device, timeout_s=0.2, cycle_s=0.01)
        backend.connect()
        try:
            wait_for_cycles(backend)
            assert backend.latest_state().posture == pytest.approx(emulated.position, abs=1.5 * tick_rad)
            target = written.default_posture.copy()
            target[5] = -0.5
            backend.command(target, 0.3)
            deadline = time.monotonic() + 3
            while abs(emulated.position[5] + 0.5) > tick_rad and time.monotonic() < deadline:
                time.sleep(0.01)
            assert emulated.position[5] == pytest.approx(-0.5, abs=1.5 * tick_rad)  # the real joint, not the servo
        finally:
            backend.close()


def test_the_toml_edit_keeps_everything_else():
    text = ('# my robot\n[robot]\nname = "x"  # kept\n\n[hardware]\nprotocol = "ascii"  # which bus\n\n'
            '[hardware.servos]\n# left arm\nneck = { id = 1, offset_rad = 0.0, direction = 1 }  # checked\n\n'
            '[other]\nvalue = 3\n')
    new = update_text(text, {"neck": ServoSpec("neck", 4, -0.125, -1), "\"odd\" joint": ServoSpec("x", 9)},
                      {"protocol": "feetech", "baud": 1000000})
    assert new == ('# my robot\n[robot]\nname = "x"  # kept\n\n[hardware]\nprotocol = "feetech"\n'
                   'baud = 1000000\n\n[hardware.servos]\n# left arm\n'
                   'neck = { id = 4, offset_rad = -0.125, direction = -1 }  # checked\n'
                   '"\\"odd\\" joint" = { id = 9, offset_rad = 0.0, direction = 1 }\n\n[other]\nvalue = 3\n')
    assert update_text("", {"a": ServoSpec("a", 2)}) == \
        "\n[hardware]\n\n[hardware.servos]\na = { id = 2, offset_rad = 0.0, direction = 1 }\n"
    with pytest.raises(ValueError, match="inline table"):
        update_text("[hardware.servos.neck]\nid = 1\n", {"neck": ServoSpec("neck", 1)})


def test_a_value_rewritten_drops_the_comment_that_described_the_old_one():
    """``ticks_per_turn = 1500  # DYNAMIXEL resolution`` was left on a Hiwonder robot: a trailing
    comment on a [hardware] line whose value (or bus) changes goes; comments on their own lines and
    on lines the setup leaves as they were are kept."""
    text = ('[hardware]\n# the bus of the robot\nprotocol = "dynamixel"  # ROBOTIS\nbaud = 115200  # slow\n'
            'ticks_per_turn = 4096  # DYNAMIXEL resolution\n')
    new = update_text(text, {}, {"ticks_per_turn": 1500, "protocol": "hiwonder", "baud": 115200})
    assert new == ('[hardware]\n# the bus of the robot\nprotocol = "hiwonder"\nbaud = 115200\n'
                   'ticks_per_turn = 1500\n')
    same_bus = update_text(text, {}, {"ticks_per_turn": 4096, "protocol": "dynamixel", "baud": 1000000})
    assert same_bus == ('[hardware]\n# the bus of the robot\nprotocol = "dynamixel"  # ROBOTIS\n'
                        'baud = 1000000\nticks_per_turn = 4096  # DYNAMIXEL resolution\n')


def test_setup_servos_in_a_terminal(tmp_path):
    """``main.py setup-servos`` answered by a user who watches the emulated robot (3 servos)."""
    from app.cli.main import build_parser
    from app.cli.setup_servos import cmd_setup_servos

    folder = tmp_path / "robot"
    shutil.copytree(VISION4G, folder)
    truth = truth_robot(1500, seed=7)
    emulated = EmulatedRobot(truth)
    advance, farthest = emulated.advance, np.zeros(truth.n_joints)
    start = emulated.position.copy()

    def watched_advance(now):  # the user's eyes: how far each joint went since the last answer
        advance(now)
        moved = emulated.position - start
        farthest[:] = np.where(np.abs(moved) > np.abs(farthest), moved, farthest)

    emulated.advance = watched_advance

    def answer(prompt: str) -> str:
        joint = int(np.argmax(np.abs(farthest)))
        seen = farthest[joint]
        start[:], farthest[:] = emulated.position, 0.0
        if "Which joint" in prompt:
            return truth.joint_names[joint] if abs(seen) > 0.01 else ""
        if "Did it turn" in prompt:
            return "y" if seen > 0 else "n"
        deadline = time.monotonic() + 2
        while emulated.powered[:3].any() and time.monotonic() < deadline:
            time.sleep(0.01)
        for k in range(3):  # pose the limp robot in its default posture
            emulated.by_hand(k, truth.default_posture[k])
        start[:] = emulated.position
        return ""

    said = []
    with PtyEmulator(emulated, protocol="hiwonder") as server:
        args = build_parser().parse_args(["setup-servos", f"hiwonder:{server.device}", "--robot", str(folder),
                                          "--ids", "0-2"])
        assert cmd_setup_servos(args, ask=answer, say=said.append) == 0, said
    written = load_robot(folder)
    for joint in truth.joint_names[:3]:
        assert written.servos[joint].id == truth.servos[joint].id
        assert written.servos[joint].direction == truth.servos[joint].direction
        assert written.servos[joint].offset_rad == pytest.approx(truth.servos[joint].offset_rad, abs=0.01)
    assert written.servos[truth.joint_names[5]].offset_rad == 0.0  # joints not scanned keep their line
    assert said[0].startswith("Found 0 (LX), 1 (LX), 2 (LX)") and said[-1].startswith("Wrote 3 servos")


@pytest.mark.parametrize("protocol", ["feetech", "hiwonder"])
def test_a_pulled_cable_stops_the_bus_and_it_is_found_again(protocol, tmp_path):
    """The bus backends share the port thread's reconnection and identity check: a bus unplugged
    mid-move is reported, and when it comes back under a new path the motion goes on there."""
    _, ticks_per_turn, backend_class = BUSES[protocol]
    robot = load_robot("vision4g")
    robot.sidecar.ticks_per_turn = ticks_per_turn
    first = PtyEmulator(EmulatedRobot(robot), protocol=protocol).start()
    elsewhere: list[str] = []
    backend = backend_class(robot, first.device, timeout_s=0.1, cycle_s=0.01, find_ports=lambda: elsewhere)
    second = None
    backend.connect()
    try:
        wait_for_cycles(backend)
        target = robot.default_posture.copy()
        target[5] = -0.6
        backend.command(target, 2.0)
        time.sleep(0.3)
        problems = backend.problems
        first.stop()  # the cable, mid-move
        deadline = time.monotonic() + 3
        while backend.problems == problems and time.monotonic() < deadline:
            time.sleep(0.01)
        assert backend.problems > problems and backend.alive
        second = PtyEmulator(EmulatedRobot(robot), protocol=protocol).start()  # back, under a new path
        elsewhere.append(second.device)
        deadline = time.monotonic() + 8
        while backend.port_path != second.device and time.monotonic() < deadline:
            time.sleep(0.02)
        assert backend.port_path == second.device, backend.last_problem
        backend.command(target, 0.2)
        deadline = time.monotonic() + 3
        while abs(second.robot.position[5] + 0.6) > 0.01 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert second.robot.position[5] == pytest.approx(-0.6, abs=0.01)
    finally:
        backend.close()
        for server in (first, second):
            if server is not None:
                server.stop()


@pytest.mark.parametrize("protocol", list(BUSES))
def test_the_walk_played_through_the_safety_layer_ends_within_a_degree(protocol):
    """walk.json through the safety layer onto each emulated bus: after the motion and a settling
    time every joint reads within 1 degree of the emulated servo and of the motion's last posture."""
    from robot.formats.motion_io import load_motion
    from robot.safety import SafetyLayer

    backend_class = BUSES[protocol][2]  # the robot.toml is not written for the bus: its own resolution
    robot = load_robot("vision4g")
    motion = load_motion(VISION4G.parent.parent / "motions" / "walk.json", robot.joint_names)
    emulated = EmulatedRobot(robot)
    with PtyEmulator(emulated, protocol=protocol) as server:
        layer = SafetyLayer(backend_class(robot, server.device, timeout_s=0.2, cycle_s=0.01), robot)
        layer.connect()
        try:
            deadline = time.monotonic() + 5
            while layer.backend.cycles < 3 and time.monotonic() < deadline:
                time.sleep(0.01)
            assert layer.backend.cycles >= 3, layer.backend.last_problem
            layer.command(motion.sample(0.0), 0.0)  # the soft start to the first pose
            time.sleep(layer.soft_start_s + 0.2)
            start = time.monotonic()
            while (t := time.monotonic() - start) < motion.duration_s:
                layer.command(motion.sample(t), 0.02)
                time.sleep(0.02)
            last = robot.clamp(motion.sample(motion.duration_s))
            layer.command(last, 0.05)
            time.sleep(0.6)  # settling
            one_degree = np.radians(1.0)
            assert np.max(np.abs(layer.latest_state().posture - emulated.position)) < one_degree
            assert np.max(np.abs(emulated.position - last)) < one_degree
        finally:
            layer.close()


@pytest.mark.parametrize("protocol, late_s", [("dynamixel", 0.04), ("feetech", 0.04), ("dynamixel", 0.07)])
def test_a_late_reply_does_not_end_the_scan(protocol, late_s):
    """A servo that answers after its ping's short wait (a USB adapter's latency timer, a busy
    machine) answers while a later id is asked: the ids asked meanwhile are asked again, and the
    scan finds them all."""
    baud, ticks_per_turn, _ = BUSES[protocol]
    robot = load_robot("vision4g")
    with PtyEmulator(EmulatedRobot(robot), protocol=protocol) as server:
        late = robot.servos[robot.joint_names[3]].id
        server.bus.delay_s = lambda servo_id: late_s if servo_id == late else 0.0
        bus = open_setup_bus(protocol, server.device, baud, ticks_per_turn)
        try:
            found = ServoSetup(robot, bus, sleep=lambda s: None).scan(range(0, 8), timeout_s=0.02)
        finally:
            bus.port.close()
    assert [s.servo_id for s in found] == sorted(s.id for s in robot.servos.values() if s.id < 8)


class BusOfLateReplies:
    """A setup bus on which servos 3 and 4 answer only late: 3's reply comes while 4 is asked, and
    the resynchronisation after 4's timeout drops it with 4's own (which a busy machine makes of
    the emulator's 40 ms return delay); asked patiently, both answer."""

    def __init__(self):
        self.asked = []

    def ping(self, servo_id, timeout_s):
        self.asked.append((servo_id, timeout_s))
        if servo_id in (3, 4) and timeout_s < 0.1:
            if servo_id == 4:
                raise MalformedReply("12 bytes of a late reply dropped with the timeout")
            return None
        return "XM430-W350"


def test_bytes_dropped_with_a_timeout_have_every_id_since_the_last_clean_answer_asked_again():
    bus = BusOfLateReplies()
    found = ServoSetup(load_robot("vision4g"), bus, sleep=lambda s: None).scan(range(0, 8), timeout_s=0.02)
    assert [s.servo_id for s in found] == list(range(8))
    assert [i for i, t in bus.asked if t >= 0.1] == [3, 4]


class PortOfLateBytes:
    """A port on which ``pending`` bytes have come (the start of a late reply, or a whole one)."""

    def __init__(self):
        self.pending = b""

    @property
    def in_waiting(self):
        return len(self.pending)

    def write(self, data):
        return len(data)

    def read(self, size=1):
        data, self.pending = self.pending[:size], self.pending[size:]
        return data

    def reset_input_buffer(self):
        self.pending = b""


def test_a_timeout_that_drops_bytes_says_a_late_reply_was_lost_and_the_next_ping_meets_what_comes_after():
    """The bytes on the line when a ping's short wait ends are part of someone's late reply: counted,
    never flushed unseen; a reply that comes after them is met by the next ping as a stray one."""
    from robot.serial import dynamixel as dx
    from robot.serial.errors import StrayReply
    from robot.serial.setup_bus import DynamixelSetupBus

    port = PortOfLateBytes()
    bus = DynamixelSetupBus(port)
    assert bus.ping(3, 0.01) is None  # nothing at all came: no servo 3
    late = dx.packet(3, dx.STATUS, b"\x00\x06\x04\x26")
    port.pending = late[:7]
    with pytest.raises(MalformedReply, match="7 bytes of a late reply"):
        bus.ping(4, 0.01)
    port.pending = late  # servo 3 answered again, late
    with pytest.raises(StrayReply) as stray:
        bus.ping(5, 0.01)
    assert stray.value.servo_id == 3
    assert bus.ping(6, 0.01) is None  # and the next one starts clean


def test_the_scan_names_each_servo_model():
    """What the list shows of a servo found: its model's name (a number only for a model unknown)."""
    robot = load_robot("vision4g")
    for protocol, name in [("dynamixel", "XM430-W350"), ("feetech", "STS3215"), ("hiwonder", "LX")]:
        baud, ticks_per_turn, _ = BUSES[protocol]
        with PtyEmulator(EmulatedRobot(robot), protocol=protocol) as server:
            bus = open_setup_bus(protocol, server.device, baud, ticks_per_turn)
            try:
                assert [s.model for s in ServoSetup(robot, bus).scan(range(0, 2), timeout_s=0.1)] == [name, name]
            finally:
                bus.port.close()


def test_the_emulator_tells_what_a_user_would_see_of_a_wiggle_and_a_probe():
    """With no robot to look at, the emulator says which joint a servo wiggled and which way a
    probe turned it (``main.py emulate`` on a terminal prints it): enough to answer the assistant."""
    truth = load_robot("vision4g")
    neck_yaw = truth.servos["neckYaw"]
    truth.servos["neckYaw"] = ServoSpec("neckYaw", neck_yaw.id, 0.1, -1)  # mounted the other way round
    said = []
    with PtyEmulator(EmulatedRobot(truth), protocol="feetech", narrate=said.append) as server:
        bus = open_setup_bus("feetech", server.device, 1_000_000, 4096)
        try:
            setup = ServoSetup(load_robot("vision4g"), bus)
            setup.wiggle(neck_yaw.id, move_s=0.1)
            deadline = time.monotonic() + 4
            while not said and time.monotonic() < deadline:
                time.sleep(0.02)
            # the angles the emulated servo was seen to reach (8° asked); a loaded machine may see it short
            wiggled = rf"servo {neck_yaw.id} \(neckYaw\) wiggled: \+[6-8]° and -[6-8]° and back"
            assert len(said) == 1 and re.fullmatch(wiggled, said[0]), said
            setup.assign(neck_yaw.id, "neckYaw")
            setup.capture_reference()
            setup.probe_direction("neckYaw")  # as the dialog does: it holds the turn a while, then back
            deadline = time.monotonic() + 5
            while len(said) < 2 and time.monotonic() < deadline:
                time.sleep(0.02)
            assert len(said) == 2 and re.fullmatch(rf"servo {neck_yaw.id} \(neckYaw\) turned -(9|10)° and back: "
                                                   r"against its slider's \+", said[1]), said
        finally:
            bus.port.close()


def test_the_narrator_is_quiet_for_a_motion_and_tells_how_the_limp_robot_stands():
    from robot.emulators.narrator import Narrator

    robot = load_robot("vision4g")
    emulated = EmulatedRobot(robot)
    emulated._last = 0.0
    said = []
    narrator = Narrator(emulated, said.append)
    emulated.target[:4] += 0.2  # four joints at once: a motion, not a servo being set up
    for k in range(150):
        narrator.watch(0.02 * k)
    assert said == []
    emulated.powered[4:6] = False  # two servos released: the moved ones are not among them
    narrator.watch(3.1)
    emulated.powered[:] = False
    narrator.watch(3.2)
    assert said == ["2 servos are limp: the emulated robot stands in its default posture there (no hand poses "
                    "it here; it stays as it is).",
                    "Every servo is limp: the emulated robot stands 11° from its default posture at neck (no "
                    "hand poses it here: start the emulator again to have it in its default posture)."]


def test_a_servo_set_up_for_a_joint_is_no_longer_another_joints(tmp_path):
    """robot.toml gave servo 4 to RelbowRoll; the setup finds it drives RshoulderRoll.  Written as
    it was, the file gave one servo to two joints and the backend drove it as both; now the other
    joint's line is commented out (the backend then says it has no servo), and a file that gives
    one servo to two joints is refused by the bus backends."""
    from robot.formats.servo_toml import write_servos

    text = ("[hardware.servos]\nRshoulderRoll = { id = 3, offset_rad = 0.0, direction = 1 }\n"
            "RelbowRoll = { id = 4, offset_rad = 0.0, direction = 1 }  # checked in March\n")
    toml = tmp_path / "robot.toml"
    toml.write_text(text)
    unset = write_servos(toml, {"RshoulderRoll": ServoSpec("RshoulderRoll", 4, 0.25, -1)})
    assert unset == {"RelbowRoll": (4, "RshoulderRoll")}
    assert toml.read_text().splitlines()[2] == ("# RelbowRoll = { id = 4, offset_rad = 0.0, direction = 1 }  # "
                                                "checked in March  # servo 4 drives RshoulderRoll: set this "
                                                "joint up again")
    robot = load_robot("vision4g")
    robot.servos["RelbowRoll"] = ServoSpec("RelbowRoll", robot.servos["RshoulderRoll"].id)
    for backend_class in (DynamixelBackend, FeetechBackend, HiwonderBackend):
        with pytest.raises(ValueError, match="gives one servo to two joints: servo 3 to RshoulderRoll and RelbowRoll"):
            backend_class(robot, "/dev/null")


@pytest.mark.parametrize(("argv", "narrates"), [([], True), (["--quiet"], False)])
def test_the_emulator_narrates_unless_told_to_be_quiet(argv, narrates, monkeypatch, capsys):
    """It told what its servos were told only when stderr was a terminal, so a user who piped or
    logged it saw nothing and had no way to ask for it: now it always does, unless --quiet."""
    import robot.emulators.pty_robot as pty_robot
    from app.cli.main import main

    made = {}

    class Emulator:
        device = "/dev/pts/99"

        def __init__(self, robot, baud=None, protocol="ascii", narrate="unset"):
            made["narrate"] = narrate

        def start(self):
            return self

        def stop(self):
            pass

    def interrupted(_seconds):
        raise KeyboardInterrupt

    monkeypatch.setattr(pty_robot, "PtyEmulator", Emulator)
    monkeypatch.setattr("time.sleep", interrupted)
    monkeypatch.setattr("sys.stderr.isatty", lambda: False)  # a pipe, a log
    assert main(["emulate", "--protocol", "feetech", "--robot", "vision4g", *argv]) == 0
    assert callable(made["narrate"]) if narrates else made["narrate"] is None
    told = capsys.readouterr()
    assert told.out == "/dev/pts/99\n"
    assert ("what the servos are told is told here" in told.err) == narrates


def resources_snapshot() -> dict[str, tuple[int, int]]:
    """Every file under resources/ with its size and modification time: what a run must not change."""
    root = VISION4G.parent.parent
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in root.rglob("*") if p.is_file() and "__pycache__" not in p.parts}


def test_the_terminal_setup_names_the_posture_writes_the_users_copy_and_lists_joints_left_unset(
        tmp_path, monkeypatch):
    """It said 'Pose the robot in its reference posture' without saying which; on a bundled robot it
    wrote resources/robots/vision4g/robot.toml inside the program; and a joint whose line it commented
    out (its servo now drives another joint) went unmentioned."""
    from app.cli.main import build_parser
    from app.cli.setup_servos import cmd_setup_servos

    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "share"))
    before = resources_snapshot()
    emulated = EmulatedRobot(load_robot("vision4g"))
    asked, said = [], []

    def answer(prompt: str) -> str:
        asked.append(prompt)
        if "Which joint" in prompt:
            return "neckYaw"  # servo 0 (robot.toml: neck's) turns out to drive neckYaw
        return "y" if "Did it turn" in prompt else ""

    with PtyEmulator(emulated, protocol="hiwonder") as server:
        args = build_parser().parse_args(["setup-servos", f"hiwonder:{server.device}", "--ids", "0-0"])
        assert cmd_setup_servos(args, ask=answer, say=said.append) == 0, said
    assert resources_snapshot() == before
    pose = next(p for p in asked if p.startswith("The servos are limp"))
    assert "Pose the robot in its default posture (RshoulderRoll -8°, RelbowRoll 10°, LshoulderRoll 8°, " \
           "LelbowRoll -10° and 8 more; every other joint at 0° as robot.toml's [default_posture_deg] says), " \
           "then press Enter" in pose
    copy = tmp_path / "share" / "touchmotion" / "touchmotion" / "robots" / "vision4g"
    assert said[-3].startswith(f"Wrote 1 servos to {copy / 'robot.toml'}: neckYaw=0")
    assert said[-2] == ("No servo now for 1 joints, their line in robot.toml commented out (two joints never "
                        "share a servo): neck (servo 0 drives neckYaw). Set them up (run again with their "
                        "servos) before connecting.")
    assert f"this is your copy of it ({copy})" in said[-1] and "uses it for vision4g from now on" in said[-1]
    written = load_robot(copy)
    assert (written.servos["neckYaw"].id, written.sidecar.protocol) == (0, "hiwonder")
    assert "neck" not in written.servos
