"""Offscreen rendering: picking maps screen points to faces; pressed faces are drawn red."""

import numpy as np
import pytest

from sim.render import Overlays, RobotRenderer

FRONT = ["bodyFront", "headFront", "RhandFront", "LhandFront", "RupperLegFront", "LlowerLegFront", "RfootFront"]
# From the side the arms hide the torso's side faces, so these are the visible ones.
RIGHT = ["headRight", "RarmRight", "RhandRight", "RlowerLegRight", "RkneeRight", "RfootRight"]
LEFT = ["headLeft", "LarmLeft", "LhandLeft", "LlowerLegLeft", "LfootLeft"]


@pytest.fixture(scope="module")
def renderer(vision4g):
    r = RobotRenderer(vision4g, 480, 640)
    yield r
    r.close()


def world_centre(robot, name):
    """Where the editor draws the centre of sensor ``name`` at the default posture."""
    return robot.sensor_frames(robot.default_posture, grounded=True)[0][robot.sensor_index[name]]


@pytest.mark.parametrize(("camera", "names"), [("front", FRONT), ("right", RIGHT), ("left", LEFT)])
def test_picking_finds_the_face_under_a_known_point(renderer, vision4g, camera, names):
    renderer.set_preset(camera)
    qpos = vision4g.grounded_qpos(vision4g.default_posture)
    for name in names:
        x, y = renderer.project(world_centre(vision4g, name))
        assert 0 <= x < renderer.width and 0 <= y < renderer.height, name
        hit = renderer.pick(x, y, qpos)
        assert hit is not None, name
        part = vision4g.parts[hit.part]
        assert f"{part.name}{hit.face}" == name


def test_picking_the_background_finds_nothing(renderer, vision4g):
    renderer.set_preset("front")
    assert renderer.pick(5, 5, vision4g.grounded_qpos(vision4g.default_posture)) is None


def test_a_pressed_face_turns_yellower(renderer, vision4g):
    """The touch colour is one no part has: yellow (blue is the right side, red the left)."""
    renderer.set_preset("front")
    qpos = vision4g.grounded_qpos(vision4g.default_posture)
    x, y = (round(v) for v in renderer.project(world_centre(vision4g, "bodyFront")))
    intensities = np.zeros(vision4g.n_sensors)
    plain = renderer.render(qpos, Overlays(intensities=intensities))[y, x].astype(int)
    intensities[vision4g.sensor_index["bodyFront"]] = 0.3
    light = renderer.render(qpos, Overlays(intensities=intensities))[y, x].astype(int)
    intensities[vision4g.sensor_index["bodyFront"]] = 1.0
    full = renderer.render(qpos, Overlays(intensities=intensities))[y, x].astype(int)

    def yellowness(rgb):
        return (rgb[0] + rgb[1]) / 2 - rgb[2]

    assert yellowness(plain) < yellowness(light) < yellowness(full)
    assert full[0] > 150 and full[1] > 120 and full[2] < 80


def test_skin_patches_are_drawn_on_neony(neony):
    renderer = RobotRenderer(neony, 320, 320)
    renderer.set_preset("front")
    qpos = neony.grounded_qpos(neony.default_posture)
    with_patches = renderer.render(qpos, Overlays(show_patches=True))
    without = renderer.render(qpos, Overlays(show_patches=False))
    renderer.close()
    assert np.mean(np.any(with_patches != without, axis=2)) > 0.005


def test_frame_size_follows_resize(renderer, vision4g):
    renderer.resize(200, 100)
    frame = renderer.render(vision4g.grounded_qpos(vision4g.default_posture))
    assert frame.shape == (100, 200, 3)
    renderer.resize(480, 640)


def test_the_offscreen_buffer_follows_the_frame_and_leaves_the_model_alone(vision4g):
    size = vision4g.mj_model.vis.global_
    before = (size.offwidth, size.offheight)
    renderer = RobotRenderer(vision4g, 64, 48)
    renderer.resize(2800, 90)  # wider than the model's own offscreen buffer
    frame = renderer.render(vision4g.grounded_qpos(vision4g.default_posture))
    renderer.close()
    assert frame.shape == (90, 2800, 3) and frame.any()
    assert (size.offwidth, size.offheight) == before


def test_a_fast_frame_is_the_same_picture_without_multisampling(vision4g):
    """Fast frames (while something moves) skip multisampling: the same picture, with hard edges,
    so fewer distinct colours; the model's own setting is left as it was."""
    samples = vision4g.mj_model.vis.quality.offsamples
    assert samples > 0
    renderer = RobotRenderer(vision4g, 320, 240)
    qpos = vision4g.grounded_qpos(vision4g.default_posture)
    fine, fast = renderer.render(qpos), renderer.render(qpos, fast=True)
    renderer.resize(160, 120)
    small = renderer.render(qpos, fast=True)
    renderer.close()
    assert fine.shape == fast.shape and small.shape == (120, 160, 3)
    same = np.all(np.abs(fine.astype(int) - fast.astype(int)) <= 8, axis=2).mean()
    assert same > 0.9  # edges differ, the rest is the same picture

    def colours(frame):
        return len(np.unique(frame.reshape(-1, 3), axis=0))

    assert colours(fast) < colours(fine)
    assert vision4g.mj_model.vis.quality.offsamples == samples


def test_one_gl_context_draws_every_size_and_kind_of_frame_and_picking_needs_none(vision4g, monkeypatch):
    """A GL context's first drawing context compiles its shaders (0.2 s on software GL, holding
    the GIL): a view resized, or drawing its first fast frame, keeps the context it has, and a
    click on the robot needs no GL at all.  A frame resized is the frame a new renderer draws."""
    import mujoco

    made = []
    real_init = mujoco.GLContext.__init__  # the class mujoco.Renderer makes its contexts of, too

    def counted_init(context, width, height):
        made.append((width, height))
        real_init(context, width, height)

    monkeypatch.setattr(mujoco.GLContext, "__init__", counted_init)
    qpos = vision4g.grounded_qpos(vision4g.default_posture)
    renderer = RobotRenderer(vision4g, 320, 240)
    try:
        assert renderer.pick(160, 120, qpos) is not None and made == []
        frames = {}
        for size in [(320, 240), (500, 300), (160, 120), (500, 300)]:
            renderer.resize(*size)
            for fast in (False, True):
                frames[size, fast] = renderer.render(qpos, fast=fast)
        assert len(made) == 1
    finally:
        renderer.close()
    fresh = RobotRenderer(vision4g, 500, 300)
    try:
        assert np.array_equal(fresh.render(qpos), frames[(500, 300), False])
        assert np.array_equal(fresh.render(qpos, fast=True), frames[(500, 300), True])
    finally:
        fresh.close()


def test_a_renderer_dropped_without_closing_frees_its_gl_objects_in_its_own_context(vision4g):
    """Another renderer's context is current when a renderer nobody closed is collected: what it
    frees is its own, and the other one draws the same frame as before."""
    import gc

    qpos = vision4g.grounded_qpos(vision4g.default_posture)
    dropped, kept = RobotRenderer(vision4g, 160, 120), RobotRenderer(vision4g, 160, 120)
    try:
        dropped.render(qpos)
        before = kept.render(qpos)  # kept's context is the current one now
        del dropped
        gc.collect()
        assert np.array_equal(kept.render(qpos), before)
    finally:
        kept.close()


def test_the_floor_is_drawn_under_a_robot_that_walked_far_away(vision4g):
    renderer = RobotRenderer(vision4g, 120, 90)
    try:
        renderer.set_preset("top")
        renderer.camera.lookat[:2] = [37.3, -21.1]  # minutes of walking from the 5 m floor's centre
        renderer.camera.distance = 1.0
        qpos = vision4g.grounded_qpos(vision4g.default_posture)
        qpos[:2] = [37.3, -21.1]
        floor = renderer.render(qpos).astype(int)
        renderer._floors = {}  # as it was drawn before: the plane at the world's origin only
        bare = renderer.render(qpos).astype(int)
    finally:
        renderer.close()
    corner = (slice(0, 10), slice(0, 10))  # beside the robot: floor or, without one, the sky behind
    assert np.abs(floor[corner] - bare[corner]).mean() > 20
