"""The rule book: finish line, standstill, time limit, parking touch, object found, rooms visited."""
from __future__ import annotations

import math

import numpy as np
import pytest
from simulated import box, drive

from pico_bt.common.params import apply_overrides
from sim.config import RulesConfig, SimConfig
from sim.geometry import distance_to_polygon, points_in_polygon
from sim.rules import NoProgress, Standstill, finish_line, phrase_matches, rooms_containing
from sim.simulator import Simulator
from sim.world import Pose, Room, World


def corridor_world() -> World:
    """A 1 m wide corridor along x, open at x = 8; the finish line across it at x = 5."""
    segs = np.array([[0, 0, 8, 0], [0, 1, 8, 1], [0, 0, 0, 1]], float)
    return World(name="corridor", segments=segs, n_walls=3, task="escape-room", start=Pose(1.0, 0.5, 0.0),
                 finish=np.array([[5.0, 0.0], [5.0, 1.0]]))


def hospital_world() -> World:
    """A 6 x 4 room; the parking wall is the left wall; the object in the top right corner."""
    return World(name="hosp", segments=box(6, 4), n_walls=4, task="hospital", start=Pose(0.6, 2.0, 0.0),
                 parking_wall=np.array([[0.0, 0.0], [0.0, 4.0]]),
                 object_polygon=np.array([[5.0, 3.0], [5.5, 3.0], [5.5, 3.5], [5.0, 3.5]]),
                 rooms=[Room("left", np.array([[0, 0], [3, 0], [3, 4], [0, 4]], float)),
                        Room("right", np.array([[3, 0], [6, 0], [6, 4], [3, 4]], float))])


def test_finish_line_is_passed_only_with_the_whole_footprint_beyond_it():
    line = finish_line(np.array([[5.0, 0.0], [5.0, 1.0]]), (1.0, 0.5), 0.2)
    assert not line.passed(5.1, 0.5)          # centre past, body still on the line
    assert line.passed(5.21, 0.5)
    assert not line.passed(5.5, 3.0)          # beside the segment, not through it
    assert not line.passed(1.0, 0.5)
    flipped = finish_line(np.array([[5.0, 0.0], [5.0, 1.0]]), (9.0, 0.5), 0.2)
    assert flipped.passed(4.7, 0.5) and not flipped.passed(5.3, 0.5)


def test_escape_room_finishes_when_the_robot_has_crossed_the_finish():
    sim = Simulator(corridor_world(), SimConfig(), 0, "escape-room")
    drive(sim, (0.5, 0.0, 0.0), 20.0)
    assert sim.outcome == "finished" and sim.bumps == 0
    assert 5.2 < sim.true_pose.x < 5.25
    assert sim.report_fields()["path_length_m"] == pytest.approx(sim.true_pose.x - 1.0, abs=1e-3)


def test_standing_still_for_30_s_stalls_and_wiggling_in_place_is_not_motion():
    sim = Simulator(corridor_world(), SimConfig(), 0, "escape-room")
    drive(sim, (0.5, 0.0, 0.0), 2.0)
    for k in range(200):                      # back and forth by ~1 cm: not sensible motion
        drive(sim, (0.05 if k % 2 else -0.05, 0.0, 0.0), 0.2)
        if not sim.ok():
            break
    assert sim.outcome == "stalled"
    assert sim.time_s == pytest.approx(2.0 + 0.5 + 30.0, abs=1.0)   # the 0.5 s is the stop from 0.5 m/s
    assert sim.report_fields()["max_standstill_s"] == pytest.approx(30.0, abs=0.01)


def test_standstill_window_restarts_on_sensible_motion():
    cfg = RulesConfig()
    s = Standstill((0.0, 0.0, 0.0), 0.0)
    assert s.update((0.01, 0.0, 0.05), 10.0, cfg) == pytest.approx(10.0)
    assert s.update((0.06, 0.0, 0.0), 12.0, cfg) == 0.0
    assert s.update((0.06, 0.0, 0.15), 13.0, cfg) == 0.0         # a turn is motion too
    assert s.max_s == pytest.approx(10.0)


def test_timeout_at_the_task_time_limit():
    cfg = SimConfig(rules=RulesConfig(time_limit_escape_s=20.0))
    sim = Simulator(corridor_world(), cfg, 0, "escape-room", start=Pose(1.0, 0.5, 0.0))
    drive(sim, (0.0, 0.0, 0.5), 60.0)         # spinning in place: motion, but going nowhere
    assert sim.outcome == "timeout" and sim.time_s == pytest.approx(20.0, abs=0.01)


@pytest.mark.slow
def test_reversing_slowly_into_the_parking_wall_is_a_touch_not_a_bump_and_parks():
    sim = Simulator(hospital_world(), SimConfig(), 0, "hospital")
    drive(sim, (-0.15, 0.0, 0.0), 5.0)
    assert sim.ok() and sim.bumps == 0 and sim.score.parking_touched
    assert sim.true_pose.x == pytest.approx(0.2, abs=1e-3)
    n_walls = len(sim.segments)
    sim.speak("I am parked!")
    assert sim.report_fields()["parked"] and len(sim.segments) == n_walls + 4   # the object appeared


def test_reversing_fast_into_the_parking_wall_is_a_bump():
    sim = Simulator(hospital_world(), SimConfig(), 0, "hospital")
    drive(sim, (-0.5, 0.0, 0.0), 5.0)
    assert sim.outcome == "bumped" and not sim.report_fields()["parked"]


def test_saying_parked_away_from_the_wall_does_not_park():
    sim = Simulator(hospital_world(), SimConfig(), 0, "hospital")
    sim.speak("I am parked!")
    assert not sim.report_fields()["parked"]


@pytest.mark.slow
def test_object_found_needs_parking_standing_still_and_being_near():
    world = hospital_world()
    sim = Simulator(world, SimConfig(), 0, "hospital")
    drive(sim, (-0.15, 0.0, 0.0), 4.0)
    sim.speak("I am parked!")
    drive(sim, (0.5, 0.15, 0.0), 9.0)          # towards the object
    sim.speak("I found the object!")           # still moving
    assert not sim.score.object_found
    drive(sim, (0.0, 0.0, 0.0), 2.0)
    assert distance_to_polygon(world.object_polygon, sim.true_pose.x, sim.true_pose.y) < 0.8
    sim.speak("I found the object!")
    fields = sim.report_fields()
    assert sim.outcome == "finished" and fields["object_found"] and fields["parked"]
    assert fields["rooms_visited"] == ["left", "right"] and fields["explored"]
    assert fields["spoken"] == ["I am parked!", "I found the object!", "I found the object!"]


def test_geometry_helpers():
    sq = np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float)
    assert list(points_in_polygon(np.array([[1, 1], [3, 1]]), sq)) == [True, False]
    assert distance_to_polygon(sq, 3.0, 1.0) == pytest.approx(1.0) and distance_to_polygon(sq, 1, 1) == 0.0
    assert rooms_containing([Room("a", sq)], 0.5, 0.5) == ["a"]
    assert phrase_matches("  i am  PARKED! ", "I am parked!") and not phrase_matches("parked", "I am parked!")


def test_spinning_in_place_stalls_under_the_net_progress_rule_and_not_under_the_motion_rule():
    fast = {"standstill_limit_s": 5.0}
    strict = Simulator(corridor_world(), apply_overrides(SimConfig(), {"rules": {**fast, "standstill_rule": "progress"}},
                                                          "sim"), 0, "escape-room")
    lenient = Simulator(corridor_world(), apply_overrides(SimConfig(), {"rules": fast}, "sim"), 0, "escape-room")
    for sim in (strict, lenient):
        drive(sim, (0.0, 0.0, 1.0), 8.0)
    assert strict.outcome == "stalled" and strict.time_s == pytest.approx(5.0, abs=0.1)
    assert lenient.outcome is None                                   # turning is sensible motion
    assert lenient.report_fields()["max_no_progress_s"] == pytest.approx(8.0, abs=0.1)   # measured either way
    assert lenient.report_fields()["max_standstill_s"] < 1.0


def test_rocking_back_and_forth_is_no_net_progress_but_driving_on_is():
    cfg = apply_overrides(RulesConfig(), {"progress_m": 0.3}, "rules")
    stuck = NoProgress((0.0, 0.0), 0.0)
    for k in range(100):                                  # +-0.2 m about the start, for 10 s
        stuck.update((0.2 * math.sin(k / 3.0), 0.0, 0.0), 0.1 * k, cfg)
    assert stuck.max_s == pytest.approx(9.9)
    going = NoProgress((0.0, 0.0), 0.0)
    for k in range(100):                                  # 0.1 m/s straight on
        going.update((0.01 * k, 0.0, 0.0), 0.1 * k, cfg)
    assert going.max_s < 3.1
