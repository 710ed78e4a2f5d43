"""The one stoppable-thread helper every backend, the emulator and the pedal reader use."""

import time

from robot.worker import Worker


def test_stop_wakes_a_sleeping_loop_at_once():
    ticks = []

    def loop():
        while worker.running:
            ticks.append(time.monotonic())
            worker.wait(30.0)  # a long sleep that stop() must cut short

    worker = Worker(loop, "test")
    worker.start()
    while not ticks:
        time.sleep(0.001)
    assert worker.alive and worker.running
    start = time.monotonic()
    worker.stop()
    assert time.monotonic() - start < 2.0 and not worker.alive and not worker.running
    worker.start()  # it can be started again
    assert worker.alive
    worker.stop()


def test_a_loop_that_ends_itself_is_not_joined_from_inside():
    def loop():
        worker.end_here()

    worker = Worker(loop, "test")
    worker.start()
    for _ in range(200):
        if not worker.alive:
            break
        time.sleep(0.01)
    assert not worker.alive and not worker.running
    worker.stop()
