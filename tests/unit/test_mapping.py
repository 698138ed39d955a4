"""The robot's map: occupancy grid, merged walls, the saved map and its score."""
from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest
from hospital_scenes import Harness, mapped_by_looking, tiny_hospital, two_room_hospital
from scenes import laser_from, square_room

from pico_bt.config import ControllerConfig
from pico_bt.mapping.config import MappingConfig
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.mapping.walls import WallMap
from pico_bt.perception.pipeline import extract_features
from pico_bt.tasks.hospital.mapfile.picture import label_point
from pico_bt.tasks.hospital.mapfile.save import MAP_FILE, MAP_PICTURE, inside_a_wall, load_saved_map, map_dict, save_map
from sim.mapscore import score_map
from sim.world import Pose, load_world

CFG = ControllerConfig()


def scan_into(grid: OccupancyGrid, walls: WallMap | None, segments: np.ndarray, pose: tuple[float, float, float]):
    f = extract_features(laser_from(segments, pose), CFG.perception)
    grid.update(np.asarray(pose, float), f.points, f.segments.as_rows())
    if walls is not None:
        c, s = math.cos(pose[2]), math.sin(pose[2])
        rot = np.array([[c, -s], [s, c]])
        walls.add_scan(f.segments.p0 @ rot.T + pose[:2], f.segments.p1 @ rot.T + pose[:2])


def test_a_room_seen_from_inside_is_free_inside_occupied_on_its_walls_and_unknown_outside():
    grid = OccupancyGrid(MappingConfig())
    room = square_room(4.0)
    for a in np.linspace(0, 2 * np.pi, 12, endpoint=False):
        scan_into(grid, None, room.segments, (0.3, -0.2, float(a)))
    inside = np.array([[x, y] for x in np.linspace(-1.5, 1.5, 7) for y in np.linspace(-1.5, 1.5, 7)])
    assert np.all(grid.state_at(inside) == -1)
    on_wall = np.array([[2.0, y] for y in np.linspace(-1.5, 1.5, 7)] + [[x, -2.0] for x in np.linspace(-1.5, 1.5, 7)])
    # the wall's cell or its neighbour across the line is occupied (the line runs along a cell edge)
    near = np.vstack([on_wall, on_wall + [0.03, 0.0], on_wall - [0.0, 0.03]])
    states = grid.state_at(near).reshape(3, -1)
    assert np.all((states == 1).any(axis=0))
    outside = np.array([[3.0, 0.0], [0.0, -3.0], [-3.5, 3.5]])
    assert np.all(grid.state_at(outside) == 0)


def test_a_wall_seen_at_a_grazing_angle_has_no_free_holes():
    """Far along a corridor wall the readings fall several cells apart; the fitted wall fills the gaps."""
    grid = OccupancyGrid(MappingConfig())
    walls = np.array([[0.0, 0.6, 8.0, 0.6], [0.0, -0.6, 8.0, -0.6], [0.0, -0.6, 0.0, 0.6], [8.0, -0.6, 8.0, 0.6]])
    scan_into(grid, None, walls, (0.5, 0.0, 0.0))
    line = np.column_stack([np.linspace(1.0, 5.0, 200), np.full(200, 0.6)])
    # on the wall line itself (either cell the line borders), never free
    for dy in (-0.01, 0.01):
        assert not np.any(grid.state_at(line + [0.0, dy]) == -1)


@pytest.mark.slow
@pytest.mark.parametrize("angle", [0.0, 0.3, math.pi / 2, 2.0, 3.0])
def test_walls_seen_from_several_poses_merge_into_one_straight_wall_each_at_any_orientation(angle):
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    room = square_room(4.0).segments
    segs = np.hstack([room[:, :2] @ rot.T, room[:, 2:] @ rot.T])
    grid, walls = OccupancyGrid(MappingConfig()), WallMap(MappingConfig())
    for k, (x, y) in enumerate([(0.0, 0.0), (0.8, 0.5), (-0.7, -0.6), (0.5, -0.9)]):
        for a in (0.0, 2.0, 4.0):
            p = rot @ np.array([x, y])
            scan_into(grid, walls, segs, (float(p[0]), float(p[1]), a + angle))
    walls.consolidate()
    w = walls.walls()
    assert len(w) == 4
    length = np.linalg.norm(w[:, 2:] - w[:, :2], axis=1)
    assert np.all(np.abs(length - 4.0) < 0.12)
    # every merged wall lies on a true one
    from sim.geometry import clearance
    ends = w.reshape(-1, 2)
    assert np.all(clearance(ends, segs) < 0.05)


def test_a_doors_jambs_stay_two_walls():
    walls = WallMap(MappingConfig())
    for _ in range(5):
        walls.add_scan(np.array([[0.0, 0.0], [2.8, 0.0]]), np.array([[2.0, 0.0], [5.0, 0.0]]))   # a 0.8 m door
    assert len(walls.walls()) == 2


def test_a_fit_sees_through_noise_and_reports_seen_walls_only():
    walls = WallMap(MappingConfig(wall_min_sightings=3))
    walls.add_scan(np.array([[0.0, 0.0]]), np.array([[3.0, 0.01]]))
    assert len(walls.walls()) == 0                          # seen once: not yet a wall of the map
    for dy in (0.01, -0.01, 0.0):
        walls.add_scan(np.array([[0.5, dy]]), np.array([[3.5, -dy]]))
    w = walls.walls()
    assert len(w) == 1 and abs(w[0, 1]) < 0.02 and abs(w[0, 3]) < 0.02
    assert min(w[0, 0], w[0, 2]) == pytest.approx(0.0, abs=0.02) and max(w[0, 0], w[0, 2]) == pytest.approx(3.5, abs=0.02)


@pytest.fixture(scope="module")
def mapped_tiny():
    """The tiny hospital seen from the hallway and from inside its room."""
    world = tiny_hospital()
    h = Harness(world)
    h.turn((0.5, 0.7))
    for x in np.linspace(0.5, 3.0, 15):
        h.see((x, 0.7, 0.0))
    door = h.hm.doors[0]
    room = h.hm.add_room(door.exit(0.6), door.ident)
    door.room_to, door.door_in = room.ident, True
    h.hm.current_room = room.ident
    h.turn((3.0, -1.2), steps=80)
    h.hm.current_room = 0
    return h


@pytest.mark.slow
def test_the_saved_map_is_a_world_file_that_loads_back_with_the_same_walls(mapped_tiny, tmp_path):
    h = mapped_tiny
    path = save_map(h.hm, h.wm, h.cfg, tmp_path)
    assert path.name == MAP_FILE and (tmp_path / MAP_PICTURE).stat().st_size > 0
    data = json.loads(path.read_text())
    world = load_world(path)                                  # a valid world file
    saved = np.array([[*[data["points"][i][k] for k in "xy"], *[data["points"][j][k] for k in "xy"]]
                      for i, j in data["walls"]])
    assert np.allclose(world.segments[:world.n_walls], saved)
    assert np.allclose(load_saved_map(path).walls, saved)
    names = [r["name"] for r in data["rooms"]]
    assert names == ["hallway", "room 1"]
    room = data["rooms"][1]
    assert room["depth"] == 1 and {n["kind"] for n in room["nodes"]} <= {"open", "inward", "outward"}
    assert sum(n["kind"] == "inward" for n in room["nodes"]) >= 3
    d = data["doors"][0]
    assert d["rooms"] == ["hallway", "room 1"] and set(d) >= {"segment", "entry", "exit", "door_in", "door_out"}


@pytest.mark.slow
def test_the_saved_map_scores_high_against_its_world_and_low_when_moved(mapped_tiny):
    h = mapped_tiny
    data = map_dict(h.hm, h.wm, h.cfg)
    pts = np.array([[p["x"], p["y"]] for p in data["points"]])
    walls = np.array([[*pts[i], *pts[j]] for i, j in data["walls"]])
    world = h.world
    precision, recall = score_map(walls, world, world.start)
    assert precision > 0.95 and recall > 0.9
    moved = Pose(world.start.x + 0.3, world.start.y, world.start.a)
    p2, r2 = score_map(walls, world, moved)
    assert p2 < precision - 0.2 and r2 < recall - 0.2


def test_the_score_of_a_worlds_own_walls_is_perfect():
    world = tiny_hospital()
    start = world.start
    c, s = math.cos(start.a), math.sin(start.a)
    # the world's walls in its start frame
    pts = world.segments.reshape(-1, 2) - [start.x, start.y]
    local = (pts @ np.array([[c, -s], [s, c]])).reshape(-1, 4)
    assert score_map(local, world, start) == (1.0, 1.0)
    assert score_map(np.zeros((0, 4)), world, start) == (None, 0.0)


@pytest.mark.slow
def test_a_wall_worn_to_free_cells_in_the_grid_does_not_join_two_rooms_of_the_saved_map():
    # grazing beams can clear a thin wall's cells; the saved outlines are sealed by the mapped walls
    h = mapped_by_looking(two_room_hospital())
    grid = h.hm.grid
    # the wall between room 1 and room 2 (world x = 3.5; the start frame is the world moved by -(0.5, 0.7))
    ys = np.arange(-2.7, -2.2, grid.cell / 2)
    for x in np.arange(2.9, 3.1, grid.cell / 2):
        rc = grid.index(np.column_stack([np.full_like(ys, x), ys]))
        grid.logodds[rc[:, 0], rc[:, 1]] = -grid.cfg.clamp_logodds
    polys = {r["name"]: np.asarray(r["polygon"]) for r in map_dict(h.hm, h.wm, h.cfg)["rooms"]}
    assert len(polys) == 3
    r1, r2 = polys["room 1"], polys["room 2"]
    assert r1[:, 0].max() < 3.2 and r2[:, 0].min() > 2.8          # each stays on its side of the wall
    assert polys["hallway"][:, 1].min() > -0.9                     # and the hallway above the doors


def test_a_point_is_inside_a_wall_only_where_the_wall_goes_on_past_it_on_both_sides():
    walls = np.array([[0.0, 0.0, 4.0, 0.0], [4.0, 0.0, 4.0, 3.0]])
    pts = np.array([[2.0, 0.05],     # along the first wall, far from its ends
                    [0.05, 0.0],     # at its end
                    [2.0, 0.3],      # beside it, too far across
                    [4.02, 1.5],     # inside the second wall (vertical)
                    [4.0, 2.95],     # the second wall's far end
                    [6.0, 0.0]])     # past the end of the first, on its line
    assert inside_a_wall(pts, walls, 0.1).tolist() == [True, False, False, True, False, False]


@pytest.mark.slow
def test_the_saved_map_keeps_open_nodes_only_where_a_wall_ends():
    # a box in front of the hallway's far wall ends the view of that wall twice, a dozen scans long: two open
    # nodes in the middle of the wall; once the box is gone the wall is mapped whole, and the nodes are not saved
    world = tiny_hospital()
    h = mapped_by_looking(world)
    box = np.array([[2.0, 1.15, 2.3, 1.15]])
    for _ in range(12):
        h.see((1.2, 0.7, math.pi / 2 + 0.3), np.vstack([world.segments, box]))
    for _ in range(12):
        h.see((1.2, 0.7, math.pi / 2 + 0.3))

    def saved_open_nodes(margin_m: float) -> tuple[np.ndarray, np.ndarray]:
        h.cfg.mapping.open_node_inside_wall_m = margin_m
        saved = map_dict(h.hm, h.wm, h.cfg)
        walls = np.array([[saved["points"][i]["x"], saved["points"][i]["y"], saved["points"][j]["x"],
                           saved["points"][j]["y"]] for i, j in saved["walls"]])
        opens = np.array([[n["x"], n["y"]] for r in saved["rooms"] for n in r["nodes"] if n["kind"] == "open"])
        return opens.reshape(-1, 2), walls

    opens, walls = saved_open_nodes(0.0)                  # 0: every open node saved
    assert inside_a_wall(opens, walls, 0.1).sum() >= 2
    opens, walls = saved_open_nodes(ControllerConfig().mapping.open_node_inside_wall_m)
    assert not inside_a_wall(opens, walls, 0.1).any()
    # the door's posts are wall ends: they stay (start frame: the door is x 2.1..2.9 at y -0.7)
    assert len(opens) >= 2 and np.all(np.abs(opens[:, 1] + 0.7) < 0.1)


def test_a_rooms_label_in_map_png_lies_inside_it_even_in_an_l_hallway():
    # an L whose vertex mean lies outside it, in the corner the L wraps round
    ell = np.array([[0, 0], [400, 0], [400, 300], [300, 300], [300, 100], [0, 100]])
    c = label_point(ell, (320, 420))
    assert cv2.pointPolygonTest(ell.astype(np.float32), (float(c[0]), float(c[1])), True) >= 40
    assert cv2.pointPolygonTest(ell.astype(np.float32), tuple(map(float, ell.mean(axis=0))), False) < 0


def test_a_block_of_cell_centres_is_what_centre_gives_each_cell_bit_for_bit():
    grid = OccupancyGrid(MappingConfig())
    rows, cols = np.arange(37, 58), np.arange(101, 119)
    ii, jj = np.meshgrid(rows, cols, indexing="ij")
    block = grid.block_centres(rows, cols)
    assert block.shape == (21, 18, 2) and np.array_equal(block, grid.centre(ii, jj))
