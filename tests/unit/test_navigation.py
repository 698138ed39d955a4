"""Path planning on the robot's own map: clear of walls and of the unknown, never through a barrier."""
from __future__ import annotations

import numpy as np

from pico_bt.mapping.config import MappingConfig
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.navigation.config import NavigationConfig
from pico_bt.navigation.planner import PathPlanner

NAV = NavigationConfig()


def painted(free: list[np.ndarray], walls: np.ndarray) -> OccupancyGrid:
    g = OccupancyGrid(MappingConfig())
    g.paint(free, walls)
    return g


def box(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def outline(poly: np.ndarray) -> np.ndarray:
    return np.hstack([poly, np.roll(poly, -1, axis=0)])


def plan(grid: OccupancyGrid, start, goal, barriers=None):
    """Plan over everything the grid knows (as GoTo does when the window round start and goal has no path)."""
    p = PathPlanner(grid, NAV)
    w = grid.known_window()
    pg = p.window(grid.centre(np.array([w.i0, w.i1 - 1]), np.array([w.j0, w.j1 - 1])), barriers)
    field = p.distances(pg, np.asarray(start, float))
    return pg, None if field is None else p.path(field, np.asarray(goal, float))


def min_clearance(pg, path: np.ndarray) -> float:
    pts = np.vstack([np.linspace(a, b, 50) for a, b in zip(path[:-1], path[1:])])
    return float(pg.clearance_at(pts).min())


def test_in_open_free_space_the_path_is_the_straight_line():
    room = box(-3, -2, 3, 2)
    pg, path = plan(painted([room], outline(room)), (-2.0, -1.0), (2.0, 1.0))
    assert path is not None and len(path) == 2
    assert np.allclose(path[0], [-2.0, -1.0]) and np.allclose(path[-1], [2.0, 1.0])


def test_the_path_goes_round_a_wall_keeping_its_clearance():
    room = box(-3, -2, 3, 2)
    wall = np.array([[0.0, -2.0, 0.0, 1.0]])                  # a wall across, a gap of 1 m at the top
    pg, path = plan(painted([room], np.vstack([outline(room), wall])), (-2.0, -1.0), (2.0, -1.0))
    assert path is not None and len(path) >= 3
    assert max(p[1] for p in path) > 1.0                      # over the top of the wall
    assert min_clearance(pg, path) >= NAV.min_clearance_m - 0.03


def test_an_l_shaped_corridor_is_planned_round_its_bend():
    leg1, leg2 = box(0, 0, 6, 1.3), box(4.7, -5, 6, 1.3)
    walls = np.array([[0, 0, 4.7, 0], [4.7, 0, 4.7, -5], [0, 1.3, 6, 1.3], [6, 1.3, 6, -5], [0, 0, 0, 1.3],
                      [4.7, -5, 6, -5]])
    pg, path = plan(painted([leg1, leg2], walls), (0.6, 0.65), (5.35, -4.4))
    assert path is not None and len(path) >= 3
    assert min_clearance(pg, path) >= NAV.min_clearance_m - 0.03


def test_nothing_is_planned_through_unknown_space_or_across_a_barrier():
    a, b = box(0, 0, 3, 2), box(4, 0, 7, 2)                    # two free areas, unknown between them
    grid = painted([a, b], np.vstack([outline(a), outline(b)]))
    _pg, path = plan(grid, (1.5, 1.0), (5.5, 1.0))
    assert path is None
    c = box(0, 0, 7, 2)
    grid = painted([c], outline(c))
    _pg, path = plan(grid, (1.5, 1.0), (5.5, 1.0), barriers=np.array([[3.5, -0.5, 3.5, 2.5]]))
    assert path is None
    _pg, path = plan(grid, (1.5, 1.0), (5.5, 1.0))
    assert path is not None


def test_many_lines_at_once_are_judged_as_each_line_alone():
    room = box(-3, -2, 3, 2)
    wall = np.array([[0.0, -2.0, 0.0, 1.0]])
    pg, _ = plan(painted([room], np.vstack([outline(room), wall])), (-2.0, -1.0), (2.0, -1.0))
    rng = np.random.default_rng(3)
    a = np.array([-2.0, -1.0])
    ends = rng.uniform([-3.5, -2.5], [3.5, 2.5], (60, 2))
    together = pg.lines_clear(a, ends, NAV.min_clearance_m)
    alone = np.array([pg.line_clear(a, b, NAV.min_clearance_m) for b in ends])
    assert together.any() and not together.all()             # some lines pass the wall's gap, some do not
    assert np.array_equal(together, alone)


def test_a_frontiers_viewpoint_sees_it_past_a_cabinet_not_at_the_cabinets_side():
    """A 4 x 4 m room, a 0.4 x 1.0 m cabinet 0.5 m before a frontier at its east wall, the robot at the west
    wall. The nearest place 1.2 m from the frontier lies behind the cabinet: the look there would see the
    cabinet's side. With the lines of sight the viewpoint is the best one whose line to the frontier is clear."""
    from pico_bt.tasks.hospital.config import HospitalConfig
    from pico_bt.tasks.hospital.skills.explore import Sight, viewpoint
    hc = HospitalConfig()
    cabinet = box(1.0, -0.5, 1.4, 0.5)
    grid = painted([box(-2.0, -2.0, 2.0, 2.0)], np.vstack([outline(box(-2.0, -2.0, 2.0, 2.0)), outline(cabinet)]))
    p = PathPlanner(grid, NAV)
    w = grid.known_window()
    pg = p.window(grid.centre(np.array([w.i0, w.i1 - 1]), np.array([w.j0, w.j1 - 1])))
    field = p.distances(pg, np.array([-1.5, 0.0]))
    frontier = np.array([1.85, 0.0])
    sight = Sight(grid, hc.frontier_sight_margin_m, hc.frontier_sight_checks)
    blind, _ = viewpoint(field, frontier, hc.frontier_view_m, hc.frontier_clearance_m)
    seeing, _ = viewpoint(field, frontier, hc.frontier_view_m, hc.frontier_clearance_m, sight=sight)
    assert not sight.clear(blind[None], frontier)[0]          # without them: behind the cabinet
    assert sight.clear(seeing[None], frontier)[0]
    assert abs(seeing[1]) > 0.5                                # past the cabinet's end, not through it
