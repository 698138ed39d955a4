"""The hospital's world model: rooms, their corner nodes and doors, and the map they are drawn on.

As the 2018 design had it: room 0 is the hallway; each room holds its
corner nodes (position, kind, weight = times seen) and its doors; a door is
two posts with an entry point and an exit point on either side, ``door_in``
/ ``door_out`` flags and the room it leads to. Unlike the seed, everything
is kept in one frame, the start frame (where odometry starts), placed with
the EKF's pose: a room seen once is still right when the robot comes back,
so nothing needs "inverting" when a door is passed the other way.

Records only: the monitoring (:mod:`pico_bt.tasks.hospital.monitoring`) fills them in and
the planning machine (:mod:`fsm.hospital`) reads them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pico_bt.common.frames import norm
from pico_bt.common.geometry import segment_distances
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.mapping.walls import WallMap
from pico_bt.tasks.hospital.search.objects import ObjectTracker, ReferenceMap

HALLWAY = 0


def inside_polygon(poly: np.ndarray, xy: np.ndarray) -> bool:
    """Is point ``xy`` inside polygon (K, 2)? (even-odd crossings of a ray towards +x)."""
    p = np.asarray(poly, float)
    q = np.roll(p, -1, axis=0)
    x, y = float(xy[0]), float(xy[1])
    crosses = (p[:, 1] > y) != (q[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = p[:, 0] + (y - p[:, 1]) * (q[:, 0] - p[:, 0]) / (q[:, 1] - p[:, 1])
    return bool(np.count_nonzero(crosses & (x < xc)) % 2)


def polygon_centroid(poly: np.ndarray) -> np.ndarray:
    """The area centroid (2,) of a simple polygon (K, 2) [m] (the shoelace formula); its vertex mean if degenerate::

        A = 1/2 sum (x_i y_i+1 - x_i+1 y_i),   c = 1/(6A) sum (p_i + p_i+1)(x_i y_i+1 - x_i+1 y_i)
    """
    p = np.asarray(poly, float)
    q = np.roll(p, -1, axis=0)
    cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
    a = 0.5 * cross.sum()
    if abs(a) < 1e-12:
        return p.mean(axis=0)
    return ((p + q) * cross[:, None]).sum(axis=0) / (6.0 * a)


@dataclass
class Door:
    """A door: posts ``a``, ``b`` and the unit ``normal`` from ``room_from`` towards ``room_to`` (start frame).

    ``room_to`` is None until the robot has been through. ``door_in``: passed
    from ``room_from`` into ``room_to``; ``door_out``: passed back.
    ``sightings``: scans that saw the opening; ``opening``: ident of the
    tracked opening (:class:`pico_bt.worldmodel.openings.ExitCandidate`) it
    came from, while that is tracked. ``entry_here``: the monitoring found its
    entry point in the region of the room the robot is in (doors of that room only).
    ``two_posts``: its opening was seen often enough with a post at both sides.
    ``corner``: the map found it a door at a corner of the hallway (``HospitalModel.corner_doors``), whatever
    opening it is tracked by since.
    """

    ident: int
    a: np.ndarray
    b: np.ndarray
    normal: np.ndarray
    room_from: int
    room_to: int | None = None
    door_in: bool = False
    door_out: bool = False
    sightings: int = 1
    opening: int | None = None
    entry_here: bool = True          # its entry point lies in the region of the room the robot is in
    two_posts: bool = False          # its opening was confirmed by sightings with a post on both sides
    corner: bool = False             # a door at a corner of the hallway, as the map decided

    @property
    def midpoint(self) -> np.ndarray:
        return 0.5 * (self.a + self.b)

    @property
    def width(self) -> float:
        return float(norm(self.b - self.a))

    def entry(self, offset_m: float) -> np.ndarray:
        """The entry point, ``m - offset n``: before the door on ``room_from``'s side [m]."""
        return self.midpoint - offset_m * self.normal

    def exit(self, offset_m: float) -> np.ndarray:
        """The exit point, ``m + offset n``: past the door on ``room_to``'s side [m]."""
        return self.midpoint + offset_m * self.normal

    def side(self, xy: np.ndarray) -> float:
        """Signed distance of ``xy`` past the door line along its normal, ``(p - m) . n`` [m]."""
        return float(np.dot(np.asarray(xy, float) - self.midpoint, self.normal))

    def other_room(self, room: int) -> int | None:
        """The room on the other side of the door from ``room``."""
        return self.room_to if room == self.room_from else self.room_from

    def barrier(self, extend_m: float) -> np.ndarray:
        """The door line stretched ``extend_m`` past each post, row ``x0, y0, x1, y1`` [m]."""
        u = (self.b - self.a) / max(self.width, 1e-9)
        return np.concatenate([self.a - extend_m * u, self.b + extend_m * u])


@dataclass
class RoomNodes:
    """A room's corner nodes (start frame): positions (K, 2), kinds (NodeKind values), weights (times seen)."""

    xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    kind: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    weight: np.ndarray = field(default_factory=lambda: np.zeros(0, int))

    def __len__(self) -> int:
        return len(self.xy)


@dataclass
class Room:
    """A room: room 0 the hallway. ``seed``: a point known to lie inside it (the start, or the exit point of
    the door the robot came in by); ``depth``: doors from the hallway; ``parent_door``: the door it was
    entered by first (None for the hallway)."""

    ident: int
    name: str
    seed: np.ndarray
    depth: int = 0
    parent_door: int | None = None
    doors: list[int] = field(default_factory=list)
    nodes: RoomNodes = field(default_factory=RoomNodes)
    looked: bool = False             # a full look-around was done in it
    explored: bool = False           # its walls are seen all round (no frontier left)
    looks: int = 0                   # frontier looks so far
    given_up: list[np.ndarray] = field(default_factory=list)   # frontiers looked at that did not go away
    frontiers: list[np.ndarray] = field(default_factory=list)  # this tick's frontier centroids [m]
    frontier_sizes: list[int] = field(default_factory=list)
    region_cells: int = 0            # free cells of its region, last time it was computed
    outline: np.ndarray | None = None  # (K, 2) its outline, once the map is saved
    merged_into: int | None = None   # the door it was entered by was no door: it is that room (see merge_through)

    @property
    def centre(self) -> np.ndarray:
        """The middle of the room: its outline's centroid once known, else its seed [m]."""
        if self.outline is not None and len(self.outline) >= 3:
            return polygon_centroid(self.outline)
        return self.seed


@dataclass
class Parking:
    """Where to park: the start pose (start frame), and the parking wall behind it once mapped."""

    pose: np.ndarray = field(default_factory=lambda: np.zeros(3))
    wall_distance_m: float | None = None       # from the start position back to the wall, if mapped
    parked: bool = False
    parked_pose: np.ndarray | None = None


@dataclass
class HospitalModel:
    """Rooms, doors, the map and the task's flags; one per hospital controller."""

    grid: OccupancyGrid
    walls: WallMap
    rooms: list[Room] = field(default_factory=list)
    doors: list[Door] = field(default_factory=list)
    current_room: int = HALLWAY
    hallway_end: np.ndarray | None = None   # the hallway's free point farthest from the start, as mapped so far
    parking: Parking = field(default_factory=Parking)
    task: str = "explore"            # explore, park, search, done (the seed's task flag)
    skill: str = ""                  # the skill running now (the seed's drive-skill flag)
    next_door_id: int = 0
    map_file: str | None = None      # where the map was saved, once it was
    furniture: list[np.ndarray] = field(default_factory=list)   # closed boxes (4, 2) [m] the monitoring found
    no_doors: list[tuple[np.ndarray, str]] = field(default_factory=list)   # (midpoint, why) of openings found no door
    corner_doors: dict[int, np.ndarray] = field(default_factory=dict)   # opening ident -> its normal (hallway side
                                                                         # to the room): one-post openings of the
                                                                         # hallway the map shows to be doors
    cut_openings: dict[int, str] = field(default_factory=dict)   # openings (idents) beyond which lies a door
                                                                  # passed from the room: no doors, and why
    solid_openings: set[int] = field(default_factory=set)   # openings (idents) whose post the map shows to be a
                                                            # solid's corner: no doors, and no barriers either
    corner_looks: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)   # opening ident ->
                                                  # (viewpoint, point to face) [m]: a one-post opening of the
                                                  # hallway still undecided, to be looked through
    corner_looked: list[np.ndarray] = field(default_factory=list)   # ... midpoints looked through already (one
                                                                     # entry a look, however often it is tracked)
    reference: ReferenceMap | None = None    # the saved map as the object search's reference
    objects: ObjectTracker | None = None     # the object tracks of the search
    object_found: bool = False
    log: list[tuple[float, str]] = field(default_factory=list)   # (time [s], what was decided and why)

    def note(self, now_s: float, text: str) -> None:
        """The planning log's one entry: (time [s] rounded to 10 ms, text). The planning machine, its skills
        (``SkillContext.note``) and the monitoring all write through it."""
        self.log.append((round(float(now_s), 2), text))

    def room(self, ident: int) -> Room:
        return self.rooms[ident]

    def pass_door(self, door_id: int, forward: bool) -> int:
        """The planning books a door it passed: forwards (into ``room_to``) or back (into ``room_from``).

        ``current_room`` is the planning's record of where the doors it passed led, not a perception:
        the door's flag (``door_in`` / ``door_out``) and the current room change together, here only.
        Returns the room the robot is now in.
        """
        d = self.door(door_id)
        if forward:
            d.door_in = True
            self.current_room = d.room_to
        else:
            d.door_out = True
            self.current_room = d.room_from
        return self.current_room

    def has_door(self, ident: int) -> bool:
        return any(d.ident == ident for d in self.doors)

    def drop_door(self, ident: int, why: str) -> Door:
        """An opening taken for a door, not passed yet, turned out no door: forget it (and keep where it was)."""
        d = self.door(ident)
        self.doors.remove(d)
        self.rooms[d.room_from].doors.remove(ident)
        self.no_doors.append((d.midpoint.copy(), why))
        return d

    def merge_through(self, door_id: int, why: str) -> Room:
        """A door passed turned out no door: the room beyond it is the room before it.

        The room beyond keeps its ident (it is named in the planning's log and its bookkeeping) but is
        ``merged_into`` the room before: its doors become that room's, the rooms beyond them one door nearer
        the hallway, the robot in it is in the room before, and the room before is explored only when both
        were. The door is forgotten (and where it was kept). Returns the room before.
        """
        d = self.door(door_id)
        into, gone = self.rooms[d.room_from], self.rooms[d.room_to]
        for i in gone.doors:
            if i == door_id:                # its own door, by which it was entered: forgotten below
                continue
            e = self.door(i)
            if e.room_from == gone.ident:
                e.room_from = into.ident
            else:                           # a door into it from elsewhere (none, without loops): now into ``into``
                e.room_to = into.ident
            into.doors.append(i)
        gone.doors = []
        gone.merged_into = into.ident
        into.explored = into.explored and gone.explored
        gone.explored = gone.looked = True
        if self.current_room == gone.ident:
            self.current_room = into.ident
        self.doors.remove(d)
        into.doors.remove(door_id)
        self.no_doors.append((d.midpoint.copy(), why))
        for r in self.rooms:                    # depths: doors from the hallway, along the (new) tree
            r.depth = self._depth(r)
        return into

    def ancestors(self, room: int) -> list[int]:
        """``room`` and the rooms on its way to the hallway, along the door tree (parent doors)."""
        chain = [room]
        while (pd := self.rooms[chain[-1]].parent_door) is not None and self.has_door(pd):
            chain.append(self.door(pd).room_from)
        return chain

    def rebook_door(self, d: Door, room: int) -> None:
        """Door ``d`` leads from ``room`` (its near side turned out to be there); depths follow the new tree."""
        self.rooms[d.room_from].doors.remove(d.ident)
        self.rooms[room].doors.append(d.ident)
        d.room_from = room
        for r in self.rooms:
            r.depth = self._depth(r)

    def _depth(self, r: Room) -> int:
        depth = 0
        while r.parent_door is not None and self.has_door(r.parent_door):
            r = self.rooms[self.door(r.parent_door).room_from]
            depth += 1
        return depth

    def live_rooms(self) -> list[Room]:
        """The rooms that are rooms (not merged into another)."""
        return [r for r in self.rooms if r.merged_into is None]

    def near_no_door(self, xy: np.ndarray, within_m: float) -> bool:
        """Does ``xy`` [m] lie within ``within_m`` of an opening found no door?"""
        return any(float(np.hypot(*(np.asarray(xy, float) - m))) <= within_m for m, _ in self.no_doors)

    def corner_looks_at(self, xy: np.ndarray, within_m: float) -> int:
        """How often an opening whose midpoint lies within ``within_m`` of ``xy`` [m] was looked through."""
        return sum(float(np.hypot(*(np.asarray(xy, float) - m))) <= within_m for m in self.corner_looked)

    def door(self, ident: int) -> Door:
        return next(d for d in self.doors if d.ident == ident)

    def add_room(self, seed: np.ndarray, parent_door: int | None) -> Room:
        """A new room entered by ``parent_door`` (None: the hallway), one door deeper than the door's other side."""
        ident = len(self.rooms)
        depth = 0
        if parent_door is not None:
            depth = self.rooms[self.door(parent_door).room_from].depth + 1
        room = Room(ident, "hallway" if ident == HALLWAY else f"room {ident}", np.asarray(seed, float).copy(),
                    depth, parent_door)
        if parent_door is not None:
            room.doors.append(parent_door)
        self.rooms.append(room)
        return room

    def add_door(self, a: np.ndarray, b: np.ndarray, normal: np.ndarray, room: int, opening: int | None) -> Door:
        d = Door(self.next_door_id, np.asarray(a, float).copy(), np.asarray(b, float).copy(),
                 np.asarray(normal, float).copy(), room, opening=opening)
        self.next_door_id += 1
        self.doors.append(d)
        self.rooms[room].doors.append(d.ident)
        return d

    def room_at(self, xy: np.ndarray) -> int | None:
        """The room whose outline holds ``xy`` (outlines are known once the map is saved); None if none does."""
        for r in self.rooms:
            if r.outline is not None and inside_polygon(r.outline, xy):
                return r.ident
        return None

    def nearest_room(self, xy: np.ndarray) -> int:
        """:meth:`room_at`, or else the room whose outline passes nearest ``xy`` (the hallway if none has one).

        A saved outline is the room's region at the grid's resolution: a pose in the last few centimetres
        before a wall (parked against it) can lie just outside every outline, and is in the nearest room.
        """
        inside = self.room_at(xy)
        if inside is not None:
            return inside
        outlined = [r for r in self.rooms if r.outline is not None and len(r.outline) >= 2]

        def gap(r: Room) -> float:
            ring = np.asarray(r.outline, float)
            return float(segment_distances(ring, np.roll(ring, -1, axis=0), xy).min())
        return min(outlined, key=gap).ident if outlined else HALLWAY

    def doors_of(self, room: int) -> list[Door]:
        return [self.door(i) for i in self.rooms[room].doors]

    def unexplored_doors(self, room: int) -> list[Door]:
        """Doors of ``room`` leading away from it that the robot has not been through (``door_in`` unset)."""
        return [d for d in self.doors_of(room) if d.room_from == room and not d.door_in]

    @property
    def map_final(self) -> bool:
        """The map is saved (parked, or parking given up) or was given (a second program): it changes no more."""
        return self.reference is not None

    def barriers(self, extend_m: float, skip: int | None = None, passed_only: bool = False) -> np.ndarray:
        """Every door (but ``skip``; with ``passed_only`` only the doors the robot has been through) as a barrier
        line (D, 4) [m]."""
        rows = [d.barrier(extend_m) for d in self.doors
                if d.ident != skip and (not passed_only or d.room_to is not None)]
        return np.array(rows).reshape(-1, 4)

    def route(self, src: int, dst: int) -> list[tuple[int, int]]:
        """The doors from room ``src`` to room ``dst`` in the door tree: [(door, room it leads to), ...]."""
        def up(r: int) -> list[int]:
            chain = [r]
            while self.rooms[chain[-1]].parent_door is not None:
                chain.append(self.door(self.rooms[chain[-1]].parent_door).room_from)
            return chain
        a, b = up(src), up(dst)
        common = next(r for r in a if r in b)
        hops: list[tuple[int, int]] = []
        for r in a[:a.index(common)]:
            d = self.door(self.rooms[r].parent_door)
            hops.append((d.ident, d.room_from))
        for r in reversed(b[:b.index(common)]):
            hops.append((self.rooms[r].parent_door, r))
        return hops
