"""Loading worlds: EMC vector maps, EMC heightmaps, JSON worlds, and every refusal as one line."""
from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from paths import REPO

from pico_bt.common.errors import WorldError
from sim.builtin import BUILTIN, builtin_world_path, list_builtin
from sim.generate import check_escape_room, check_hospital, generate_hospital
from sim.world import Pose, default_start, load_world, save_world, world_to_dict

EMC_MAPS = REPO.parent / "shared" / "maps" / "emc"
needs_emc = pytest.mark.skipif(not EMC_MAPS.is_dir(), reason=f"EMC course maps not found at {EMC_MAPS}")


# --------------------------------------------------------------------------- EMC vector maps


@needs_emc
@pytest.mark.parametrize("fname, n_walls, n_cabinets, n_segments", [
    ("emc_examples_map.json", 12, 2, 12 + 8),
    ("emc2019_hospital_example.json", 15, 4, 15 + 16),
])
def test_emc_map_loads_as_it_is(fname, n_walls, n_cabinets, n_segments):
    world = load_world(EMC_MAPS / fname)
    raw = json.loads((EMC_MAPS / fname).read_text())
    assert world.n_walls == n_walls == len(raw["walls"])
    assert len(world.cabinets) == n_cabinets
    assert world.segments.shape == (n_segments, 4)
    assert world.start is None and world.finish is None
    pts = {(p["x"], p["y"]) for p in raw["points"]}
    assert {(s[0], s[1]) for s in world.segments} <= pts      # every segment starts at a map point


@needs_emc
def test_emc_example_cabinet_with_unordered_edges_is_one_closed_polygon():
    # Its second cabinet lists the edges 14-15, 12-13, 13-14, 15-12: out of order.
    world = load_world(EMC_MAPS / "emc_examples_map.json")
    cab = world.cabinets[1]
    assert len(cab) == 4
    assert sorted(map(tuple, cab.tolist())) == [(0.0, 2.4), (0.0, 2.8), (0.2, 2.4), (0.2, 2.8)]


@needs_emc
@pytest.mark.parametrize("fname", ["emc_examples_map.json", "emc2019_hospital_example.json"])
def test_default_start_on_an_emc_map_lands_in_enclosed_free_space(fname):
    world = load_world(EMC_MAPS / fname)
    pose = default_start(world, radius_m=0.2)
    assert pose.a == 0.0
    assert world.clearance((pose.x, pose.y)) >= 0.2
    assert not world.inside_solid((pose.x, pose.y))
    assert world.enclosed((pose.x, pose.y))
    assert default_start(world, radius_m=0.2) == pose          # deterministic


def test_default_start_refuses_a_world_too_tight_for_the_robot(tmp_path):
    f = _write(tmp_path, {"points": [{"x": 0, "y": 0}, {"x": 0.3, "y": 0}, {"x": 0.3, "y": 0.3}, {"x": 0, "y": 0.3}],
                          "walls": [[0, 1], [1, 2], [2, 3], [3, 0]]})
    with pytest.raises(WorldError, match="start"):
        default_start(load_world(f), radius_m=0.2)


# --------------------------------------------------------------------------- heightmaps


def _heightmap(tmp_path: Path, name: str = "map.png") -> Path:
    """80 x 80 px (2 x 2 m): a 10 x 10 px block in the top-left quadrant, a 40 px bar low in the image."""
    img = np.full((80, 80), 255, np.uint8)
    img[10:20, 20:30] = 0            # rows 10-20 (top half), columns 20-30 (left half)
    img[60:64, 20:60] = 100          # 40 px long bar across the centre column, below the centre
    img[30:34, 60:70] = 200          # above the laser's threshold: invisible
    path = tmp_path / name
    assert cv2.imwrite(str(path), img)
    return path


def test_heightmap_top_is_plus_x_left_is_plus_y_and_40_px_is_one_metre(tmp_path):
    world = load_world(_heightmap(tmp_path))
    assert world.start == Pose(0.0, 0.0, 0.0)
    assert world.finish is None
    pts = world.segments.reshape(-1, 2)
    block = pts[pts[:, 0] > 0]                  # only the block lies in the top half (+x)
    np.testing.assert_allclose(block.min(axis=0), [(40 - 20) * 0.025, (40 - 30) * 0.025])
    np.testing.assert_allclose(block.max(axis=0), [(40 - 10) * 0.025, (40 - 20) * 0.025])
    bar = pts[pts[:, 0] < 0]
    assert bar[:, 1].max() - bar[:, 1].min() == pytest.approx(1.0)       # 40 px
    np.testing.assert_allclose([bar[:, 0].min(), bar[:, 0].max()], [-0.6, -0.5])
    assert len(world.segments) == 8                                      # two rectangles, nothing at 200


def test_heightmap_resolution_and_threshold_are_keyword_arguments(tmp_path):
    path = _heightmap(tmp_path)
    world = load_world(path, resolution_m=0.05, threshold=201)
    assert len(world.segments) == 12                                     # the 200 block now counts
    pts = world.segments.reshape(-1, 2)
    bar = pts[pts[:, 0] < 0]
    assert bar[:, 1].max() - bar[:, 1].min() == pytest.approx(2.0)       # 40 px at 0.05 m


def test_heightmap_outlines_follow_pixel_edges_of_holes_and_concave_corners(tmp_path):
    img = np.full((40, 40), 255, np.uint8)
    img[5:35, 5:35] = 0
    img[10:30, 10:30] = 255           # a room (hole) inside the block
    img[10:15, 10:15] = 0             # a concave notch in the room's corner
    path = tmp_path / "room.pgm"
    cv2.imwrite(str(path), img)
    world = load_world(path)
    corners = {tuple(np.round(p / 0.025, 6).tolist()) for p in world.segments[:, :2]}
    # in pixels from the centre: x = 20 - row, y = 20 - col
    assert {(10.0, -10.0), (-10.0, -10.0), (-10.0, 10.0), (5.0, 10.0), (5.0, 5.0), (10.0, 5.0)} <= corners
    assert {(15.0, 15.0), (-15.0, -15.0)} <= corners
    assert len(world.segments) == 4 + 6


def test_json_world_with_a_heightmap_key_keeps_its_other_keys(tmp_path):
    _heightmap(tmp_path / "sub" if (tmp_path / "sub").mkdir() is None else tmp_path, "img.png")
    f = _write(tmp_path, {"heightmap": "sub/img.png", "task": "escape-room", "finish": [[0.9, 0.5], [0.9, -0.5]],
                          "start": {"x": 0.1, "y": -0.2, "a": 1.0}})
    world = load_world(f)
    assert world.task == "escape-room" and world.start == Pose(0.1, -0.2, 1.0)
    assert len(world.segments) == 8 and world.n_walls == 8


# --------------------------------------------------------------------------- JSON worlds


SQUARE = {"points": [{"x": 0, "y": 0}, {"x": 4, "y": 0}, {"x": 4, "y": 4}, {"x": 0, "y": 4},
                     {"x": 1, "y": 1}, {"x": 2, "y": 1}, {"x": 2, "y": 2}, {"x": 1, "y": 2}],
          "walls": [[0, 1], [1, 2], [2, 3], [3, 0]],
          "cabinets": [[[4, 5], [5, 6], [6, 7], [7, 4]]]}


def _write(tmp_path: Path, data, name: str = "world.json") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def test_start_in_emc_polygon_form_is_its_centroid_facing_x(tmp_path):
    data = dict(SQUARE, points=SQUARE["points"] + [{"x": 3, "y": 3}, {"x": 3.4, "y": 3}, {"x": 3.4, "y": 3.2},
                                                    {"x": 3, "y": 3.2}],
                start=[[[8, 9], [9, 10], [10, 11], [11, 8]]])
    world = load_world(_write(tmp_path, data))
    assert world.start.x == pytest.approx(3.2) and world.start.y == pytest.approx(3.1) and world.start.a == 0.0


def _broken(**changes):
    data = json.loads(json.dumps(SQUARE))
    data.update(changes)
    return data


def _pts(n):
    return [{"x": float(i), "y": float(i % 2)} for i in range(n)]


REFUSALS = [
    ("{\n  \"points\": [,]\n}", "line 2"),
    ("[1, 2]", "top level"),
    (_broken(points="many"), "points"),
    (_broken(points=SQUARE["points"][:3] + [{"x": "one", "y": 0}] + SQUARE["points"][4:]), "points[3].x"),
    (_broken(points=SQUARE["points"][:3] + [{"x": 1}] + SQUARE["points"][4:]), "points[3]"),
    ("{\"points\": [{\"x\": NaN, \"y\": 0}], \"walls\": []}", "points[0].x"),
    (_broken(points=_pts(36), walls=[[0, 1]] * 5 + [[0, 40]], cabinets=[]), "walls[5]: index 40 out of range (36 points)"),
    (_broken(walls=[[0, 1], [2]]), "walls[1]"),
    (_broken(walls=[[0, 1], [0.5, 2]]), "walls[1]"),
    (_broken(walls=[[0, 1], [2, 2]]), "walls[1]"),
    (_broken(walls="all"), "walls"),
    (_broken(cabinets=[[[4, 5], [5, 6], [6, 4], [6, 7]]]), "cabinets[0]"),
    (_broken(cabinets=[[[4, 5], [5, 6]]]), "cabinets[0]"),
    (_broken(cabinets=[[[4, 5], [5, 6], [6, 7]]]), "cabinets[0]"),
    (_broken(start={"x": 3}), "start"),
    (_broken(start={"x": 3, "y": "up"}), "start.y"),
    (_broken(start="centre"), "start"),
    (_broken(start={"x": 2, "y": 0, "a": 0}), "start"),          # on a wall
    (_broken(start={"x": 1.5, "y": 1.5, "a": 0}), "start"),      # inside the cabinet
    (_broken(start={"x": 3, "y": 3, "a": float("inf")}), "start.a"),
    (_broken(finish=[[1, 1]]), "finish"),
    (_broken(finish=[[1, 1], [1, "x"]]), "finish[1][1]"),
    (_broken(finish=[[1, 1], [1, 1]]), "finish"),
    (_broken(rooms=[{"name": "a", "polygon": [[0, 0], [1, 0]]}]), "rooms[0].polygon"),
    (_broken(rooms={"a": 1}), "rooms"),
    (_broken(parking_wall=[0, 0, 0, 1]), "parking_wall"),
    (_broken(object={"polygon": [[0, 0], [1, 1]]}), "object.polygon"),
    (_broken(object=[[0, 0], [1, 1], [1, 0]]), "object"),
    (_broken(task="maze"), "task"),
    (_broken(hint="room 3"), "hint"),
    (_broken(heightmap="missing.png"), "heightmap"),
    ({"points": [], "walls": []}, "walls"),
    ({"_comment": "nothing here"}, "walls"),
]


@pytest.mark.parametrize("content, key", REFUSALS, ids=[k for _, k in REFUSALS])
def test_a_broken_world_is_refused_in_one_line_naming_file_and_key(tmp_path, content, key):
    path = _write(tmp_path, content)
    with pytest.raises(WorldError) as err:
        load_world(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: ") and key in msg and "\n" not in msg


def test_a_missing_file_and_an_unreadable_image_are_refused(tmp_path):
    with pytest.raises(WorldError, match="no such file"):
        load_world(tmp_path / "nope.json")
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not an image")
    with pytest.raises(WorldError, match=r"bad\.png: heightmap: cannot read"):
        load_world(bad)
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((10, 10), 255, np.uint8))
    with pytest.raises(WorldError, match="no obstacles"):
        load_world(blank)
    f = _write(tmp_path, _broken(heightmap="bad.png"))
    with pytest.raises(WorldError, match=r"world\.json: heightmap: cannot read"):
        load_world(f)


def test_rooms_without_a_polygon_are_not_ground_truth_and_are_skipped(tmp_path):
    # The robot's saved map describes rooms by nodes and doors; it must load back.
    world = load_world(_write(tmp_path, _broken(rooms=[{"id": 0, "nodes": [], "doors": []},
                                                       {"name": "r", "polygon": [[0, 0], [1, 0], [1, 1]]}])))
    assert [r.name for r in world.rooms] == ["r"]


def test_clearance_is_vectorised_and_matches_the_single_point_form(tmp_path):
    world = load_world(_write(tmp_path, SQUARE))
    pts = np.array([[3.0, 3.0], [0.5, 2.0], [1.5, 0.5], [2.5, 1.5]])
    np.testing.assert_allclose(world.clearance(pts), [1.0, 0.5, 0.5, 0.5])
    assert world.clearance((3.0, 3.0)) == pytest.approx(1.0)
    assert list(world.inside_solid(pts)) == [False, False, False, False]
    assert world.inside_solid((1.5, 1.5))


# --------------------------------------------------------------------------- saving and built-ins


def test_a_generated_world_saves_and_loads_back_identically(tmp_path):
    world = generate_hospital(7)
    back = load_world(save_world(world, tmp_path / "h.json"))
    np.testing.assert_array_equal(back.segments, world.segments)
    assert back.n_walls == world.n_walls and back.start == world.start and back.task == world.task
    assert [r.name for r in back.rooms] == [r.name for r in world.rooms]
    for a, b in zip(back.rooms, world.rooms):
        np.testing.assert_array_equal(a.polygon, b.polygon)
    assert [d.rooms for d in back.doors] == [d.rooms for d in world.doors]
    np.testing.assert_array_equal(back.object_polygon, world.object_polygon)
    np.testing.assert_array_equal(back.parking_wall, world.parking_wall)
    assert back.hint == world.hint
    assert world_to_dict(back) == world_to_dict(world)


def test_cabinets_survive_a_round_trip(tmp_path):
    world = load_world(_write(tmp_path, SQUARE))
    back = load_world(save_world(world, tmp_path / "again.json"))
    np.testing.assert_array_equal(back.segments, world.segments)
    assert back.n_walls == 4 and len(back.cabinets) == 1


def test_builtin_worlds_load_and_keep_the_2018_rules():
    assert set(BUILTIN) == {"escape-room", "hospital"}
    listed = {name: task for name, task, _ in list_builtin()}
    assert listed == {"escape-room-2018": "escape-room", "hospital-2018": "hospital"}
    esc = load_world(builtin_world_path("escape-room"))
    hosp = load_world(builtin_world_path("hospital-2018"))
    assert check_escape_room(esc) == [] and check_hospital(hosp) == []
    assert [r.name for r in hosp.rooms] == ["hallway"] + [f"room {i}" for i in range(1, 6)]
    assert hosp.hint == {"rule": "most-doors-from-hallway"}
    with pytest.raises(WorldError, match="no such built-in"):
        builtin_world_path("maze")
