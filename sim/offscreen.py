"""MuJoCo's offscreen drawing kept across frame sizes: one GL context, and in it one MjrContext per
kind of frame (multisampled or not), each resized in place (``mjr_resizeOffscreen``).

A GL context's first MjrContext costs about 0.2 s on software GL, and holds the GIL all that time
(its shaders are compiled); a second one in the same GL context costs about 0.01 s.
``mujoco.Renderer`` makes a GL context of its own each time, so a renderer remade for each new
size stalled every thread of the process for 0.2 s at each resize of the view.

Create and use an ``OffscreenFrames`` on one thread (a GL context is current on one thread).
"""

from __future__ import annotations

import weakref

import mujoco
import numpy as np


class OffscreenFrames:
    """Frames of ``model``'s scenes, drawn offscreen at any size."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self._gl: mujoco.GLContext | None = None
        self._contexts: dict[int, mujoco.MjrContext] = {}  # samples -> its context
        self._sizes: dict[int, tuple[int, int]] = {}  # samples -> its offscreen buffer's size
        self._finalizer: weakref.finalize | None = None

    def _context(self, width: int, height: int, multisample: bool) -> mujoco.MjrContext:
        """The context of this kind of frame, its offscreen buffer ``width`` x ``height``; the model's
        own offscreen settings are left as they were."""
        samples = int(self.model.vis.quality.offsamples) if multisample else 0
        if self._gl is None:
            self._gl = mujoco.GLContext(width, height)
            # dropped without close(): its GL objects are freed in its own context, never in
            # whichever other renderer's is current then
            self._finalizer = weakref.finalize(self, _free, self._gl, self._contexts)
            self._finalizer.atexit = False  # at exit the process's GL goes with it
        self._gl.make_current()
        context = self._contexts.get(samples)
        if context is None:
            size, quality = self.model.vis.global_, self.model.vis.quality
            previous = int(size.offwidth), int(size.offheight), int(quality.offsamples)
            size.offwidth, size.offheight, quality.offsamples = width, height, samples
            try:
                context = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_150)
            finally:
                size.offwidth, size.offheight, quality.offsamples = previous
            self._contexts[samples] = context
        elif self._sizes[samples] != (width, height):
            mujoco.mjr_resizeOffscreen(width, height, context)
        self._sizes[samples] = (width, height)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, context)
        return context

    def draw(self, scene: mujoco.MjvScene, width: int, height: int, multisample: bool = True) -> np.ndarray:
        """RGB (height, width, 3) uint8 of ``scene``, top row first."""
        context = self._context(width, height, multisample)
        rect = mujoco.MjrRect(0, 0, width, height)
        mujoco.mjr_render(rect, scene, context)
        rgb = np.empty((height, width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(rgb, None, rect, context)
        return np.ascontiguousarray(rgb[::-1])

    def close(self) -> None:
        """Free the GL context and what was drawn with it (a frame drawn later makes a new one)."""
        if self._finalizer is not None:
            self._finalizer()
        self._finalizer, self._gl = None, None
        self._contexts, self._sizes = {}, {}


def _free(gl: mujoco.GLContext, contexts: dict[int, mujoco.MjrContext]) -> None:
    """Free ``contexts`` in ``gl`` (the context current before is current again), then ``gl``."""
    with gl.as_current():
        for context in contexts.values():
            context.free()
    contexts.clear()
    gl.free()
