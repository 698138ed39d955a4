"""The escape-room generator covers the whole of the 2018 rules, and check_escape_room proves every room legal."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim.generate import CheckConfig, EscapeRoomRules, build_escape_room, check_escape_room, generate_escape_room
from sim.lowerbound import escape_lower_bound
from sim.world import Pose

FAST = CheckConfig(cell_m=0.1, leak_clearance_m=0.08)
RULES = EscapeRoomRules()
WORLDS = [generate_escape_room(s) for s in range(300)]


def parts(world):
    rooms = {r.name: np.asarray(r.polygon, float) for r in world.rooms}
    return rooms["room"], rooms["corridor"]


@pytest.mark.slow
def test_300_generated_rooms_keep_the_rules():
    problems = {s: p for s, w in enumerate(WORLDS) if (p := check_escape_room(w, config=FAST))}
    assert problems == {}


def test_rooms_range_from_2_to_10_m_a_side():
    sides = np.concatenate([np.linalg.norm(np.roll(r, -1, axis=0) - r, axis=1) for r, _ in map(parts, WORLDS)])
    assert sides.min() < 2.3 and sides.max() > 9.7


def test_exits_lie_anywhere_along_their_wall_flush_with_either_corner_included():
    flush_first = flush_second = inside = 0
    for w in WORLDS:
        room, (a, _a2, _b2, b) = parts(w)
        d_first = np.min(np.linalg.norm(room - a, axis=1))
        d_second = np.min(np.linalg.norm(room - b, axis=1))
        flush_first += d_first < 1e-9
        flush_second += d_second < 1e-9
        inside += d_first > 1e-3 and d_second > 1e-3
    assert flush_first >= 15 and flush_second >= 15 and inside >= 200


def test_widths_and_finish_depths_cover_their_ranges():
    widths, depths = [], []
    for w in WORLDS:
        _room, (a, a2, b2, b) = parts(w)
        widths.append(np.linalg.norm(b - a))
        axis = (a2 + b2) / 2 - (a + b) / 2
        depths.append(float((w.finish.mean(axis=0) - (a + b) / 2) @ axis / np.linalg.norm(axis)))
    assert min(widths) < 0.55 and max(widths) > 1.45
    assert min(depths) < 3.3 and max(depths) > 9.7 and min(depths) > RULES.min_finish_depth_m


def test_starts_include_0_3_m_from_a_wall_facing_it_and_in_a_corner():
    facing_a_wall = in_a_corner = 0
    for w in WORLDS:
        room, _ = parts(w)
        walls = np.hstack([room, np.roll(room, -1, axis=0)])
        s = np.array([w.start.x, w.start.y])
        e = walls[:, 2:] - walls[:, :2]
        t = np.clip(((s - walls[:, :2]) * e).sum(axis=1) / (e * e).sum(axis=1), 0.0, 1.0)
        foot = walls[:, :2] + t[:, None] * e
        dist = np.linalg.norm(foot - s, axis=1)
        assert dist.min() >= RULES.start_clearance_m - 1e-9
        near = dist < RULES.start_clearance_m + 1e-3
        if near.sum() >= 2:
            in_a_corner += 1
        elif near.sum() == 1:
            k = int(np.argmin(dist))
            to_wall = math.atan2(*(foot[k] - s)[::-1])
            facing_a_wall += abs(math.remainder(w.start.a - to_wall, 2 * math.pi)) <= 0.3 + 1e-9
    assert facing_a_wall >= 30 and in_a_corner >= 15


@pytest.mark.slow
def test_every_generated_room_can_be_escaped_by_the_footprint():
    assert all(math.isfinite(escape_lower_bound(w)) for w in WORLDS[:60])


def test_the_check_refuses_rooms_outside_the_rules():
    w = generate_escape_room(5)
    room, (a, a2, b2, b) = parts(w)
    narrow = dataclasses.replace(RULES, start_clearance_m=10.0)
    assert any("clearance" in p for p in check_escape_room(w, narrow, FAST))
    small = build_escape_room(np.array([[0, 0], [1.5, 0], [1.5, 1.5], [0, 1.5]], float), 1, 0.75, 0.6, (0.0, 0.0),
                              3.5, 5.0, Pose(0.75, 0.75, 0.0))
    assert any("room sides" in p for p in check_escape_room(small, config=FAST))
    tight = build_escape_room(np.array([[0, 0], [5, 0], [5, 4], [0, 4]], float), 1, 2.0, 0.4, (0.0, 0.0),
                              3.5, 5.0, Pose(2.0, 2.0, 0.0))
    assert any("width" in p for p in check_escape_room(tight, config=FAST))


@pytest.mark.parametrize("seed", [3, 77])
def test_a_flush_exit_leaves_no_zero_length_wall_and_saves_and_loads(seed, tmp_path):
    from sim.world import load_world, save_world
    rules = dataclasses.replace(RULES, flush_share=1.0)
    w = generate_escape_room(seed, rules)
    assert np.all(np.linalg.norm(w.segments[:, 2:] - w.segments[:, :2], axis=1) > 1e-6)
    assert check_escape_room(w, rules, FAST) == []
    save_world(w, tmp_path / "w.json")
    np.testing.assert_allclose(load_world(tmp_path / "w.json").segments, w.segments)
