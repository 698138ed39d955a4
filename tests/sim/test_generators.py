"""Seeded world generators: the 2018 rules hold over many seeds, and the checks catch broken worlds."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sim.generate import (CheckConfig, EscapeRoomRules, check_escape_room, check_hospital, generate_escape_room,
                          generate_hospital)
from sim.world import Pose

SEEDS = range(200)
# A coarser grid keeps 200 seeds fast; it still cannot step through a wall (0.08 > 0.1 / sqrt 2).
FAST = CheckConfig(cell_m=0.1, leak_clearance_m=0.08)


@pytest.mark.slow
def test_escape_rooms_keep_the_2018_rules_over_200_seeds():
    problems = {s: p for s in SEEDS if (p := check_escape_room(generate_escape_room(s), config=FAST))}
    assert problems == {}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_fine_grid_check_agrees(seed):
    assert check_escape_room(generate_escape_room(seed)) == []
    assert check_hospital(generate_hospital(seed)) == []


@pytest.mark.parametrize("generate", [generate_escape_room, generate_hospital])
def test_a_seed_fixes_the_world_and_different_seeds_differ(generate):
    a, b, c = generate(11), generate(11), generate(12)
    np.testing.assert_array_equal(a.segments, b.segments)
    assert a.start == b.start
    assert a.segments.shape != c.segments.shape or not np.array_equal(a.segments, c.segments)


def test_escape_rooms_vary_over_the_whole_rule_ranges():
    rules = EscapeRoomRules()
    worlds = [generate_escape_room(s) for s in range(100)]
    widths = [np.linalg.norm(w.finish[1] - w.finish[0]) for w in worlds]
    assert min(widths) < 0.7 and max(widths) > 1.3
    assert all(rules.corridor_width_m[0] - 0.01 <= x <= rules.corridor_width_m[1] + 0.01 for x in widths)
    headings = [w.start.a for w in worlds]
    assert min(headings) < -2.5 and max(headings) > 2.5
    # corners are not exactly 90 degrees
    room = worlds[0].rooms[0].polygon
    e = np.roll(room, -1, axis=0) - room
    assert not np.allclose((e * np.roll(e, -1, axis=0)).sum(axis=1), 0.0)


def test_escape_generator_follows_its_rules_object():
    rules = EscapeRoomRules(corridor_width_m=(0.9, 0.9), corridor_skew_max_deg=0.0, finish_depth_m=(3.5, 3.5))
    w = generate_escape_room(3, rules)
    assert np.linalg.norm(w.finish[1] - w.finish[0]) == pytest.approx(0.9)
    assert check_escape_room(w, rules) == []


# --------------------------------------------------------------------------- the checks can fail


def test_check_escape_room_reports_a_leak_a_shallow_finish_and_a_start_in_the_corner():
    w = generate_escape_room(5)
    leaky = dataclasses.replace(w, segments=w.segments[1:], n_walls=w.n_walls - 1)   # a room wall gone
    assert any("leaks" in p for p in check_escape_room(leaky))
    rooms = {r.name: r.polygon for r in w.rooms}
    a, a2, b2, b = rooms["corridor"]
    in_m = 2.5 / np.linalg.norm(a2 - a)                                              # 2.5 m in: too shallow
    shallow = dataclasses.replace(w, finish=np.vstack([a + in_m * (a2 - a), b + in_m * (b2 - b)]))
    assert any("into the corridor" in p for p in check_escape_room(shallow))
    corner = rooms["room"][0] + 0.1
    cramped = dataclasses.replace(w, start=Pose(float(corner[0]), float(corner[1]), 0.0))
    assert any("clearance" in p for p in check_escape_room(cramped))


def test_check_escape_room_reports_a_corridor_closed_at_its_end():
    w = generate_escape_room(5)
    a, a2, b2, b = {r.name: r.polygon for r in w.rooms}["corridor"]
    closed = dataclasses.replace(w, segments=np.vstack([w.segments, [*a2, *b2]]))
    assert any("not open" in p for p in check_escape_room(closed))
