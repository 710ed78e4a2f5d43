"""Self-collision prevention as thesis 5.4 does it: joint by joint in ID order, 3 degree steps,
a joint not in the way gets its whole move; the direct-mapped cache of 27,077 entries."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot.collision import SelfCollision
from robot.collision_prevention import CACHE_SIZE, CollisionCache, CollisionPrevention, PreventedPolicy, primes
from robot.model import load_robot


@pytest.fixture(scope="module")
def vision4g():
    return load_robot("vision4g")


def test_the_cache_is_direct_mapped_by_the_prime_weighted_sum_of_whole_degrees():
    assert primes(5).tolist() == [2, 3, 5, 7, 11]
    cache = CollisionCache(3)
    assert cache.size == CACHE_SIZE == 27077
    address = np.array([10, -20, 30])
    assert cache.index(address) == (10 * 2 - 20 * 3 + 30 * 5) % 27077
    assert cache.lookup(address) is None
    cache.store(address, True)
    assert cache.lookup(address) is True and cache.hits == 1 and cache.misses == 1
    clash = address + np.array([3, -2, 0])  # the same index (3*2 - 2*3 = 0), another posture
    assert cache.index(clash) == cache.index(address) and cache.lookup(clash) is None


def test_a_joint_in_the_way_stops_at_the_last_free_step_and_the_others_get_their_whole_move(vision4g):
    checker = SelfCollision(vision4g)
    prevention = CollisionPrevention(checker)
    names = vision4g.joint_names
    start = vision4g.default_posture.copy()
    roll = names.index("RshoulderRoll")
    # find a roll that drives the right arm into the body
    direction = None
    for sign in (1, -1):
        probe = start.copy()
        probe[roll] = np.clip(start[roll] + sign * math.radians(120), vision4g.lower_rad[roll],
                              vision4g.upper_rad[roll])
        if checker.colliding(probe):
            direction, target_roll = sign, probe[roll]
            break
    assert direction is not None
    target = start.copy()
    target[roll] = target_roll
    neck = names.index("neck")
    target[neck] = start[neck] + math.radians(10)  # not in the way
    sent = prevention.prevent(start, target)
    assert sent[neck] == pytest.approx(target[neck])  # its whole move
    assert abs(sent[roll] - start[roll]) < abs(target_roll - start[roll])  # stopped short
    moved = abs(sent[roll] - start[roll])
    assert moved == pytest.approx(round(moved / math.radians(3)) * math.radians(3))  # in 3 degree steps
    assert not prevention.colliding(sent)
    further = sent.copy()
    further[roll] += direction * math.radians(3)
    assert prevention.colliding(further)  # the next step would collide
    assert prevention.limited == 1
    before = prevention.cache.hits
    prevention.prevent(start, target)
    assert prevention.cache.hits > before  # the same move again is answered from the cache


def test_a_prevented_policy_plays_a_motion_as_reactive_policy(vision4g):
    from conftest import MOTIONS
    from robot.formats.motion_io import load_motion

    motion = load_motion(MOTIONS / "crawl.cpg.json", vision4g.joint_names)
    policy = PreventedPolicy(motion, vision4g)
    policy.reset()
    first = policy.act(0.0, None)
    assert first == pytest.approx(vision4g.clamp(motion.sample(0.0)))
    later = [policy.act(0.01 * k, None) for k in range(1, 50)]
    assert not any(policy.prevention.colliding(p) for p in later)  # the crawl played without a collision
    assert policy.prevention.cache.hits > 0
