"""The 2018 seed's escape-room planning: a right-wall follower, declared as data.

The seed group's world model is three booleans, ``left``, ``front`` and
``right``: TRUE when the nearest obstacle in that laser sector lies between
the ROBOT_SIZE and the MIN_DISTANCE_WALL circles. Monitoring gives them one of
four meanings, and planning acts on the meaning:

=========  ==========================  ============================
meaning    flags                       condition (model method)
=========  ==========================  ============================
Nothing    all FALSE                   ``is_nothing``
Obstacle   at least one TRUE           ``is_obstacle``
Wall       right TRUE, front FALSE     ``is_wall``
Corner     right and front TRUE        ``is_corner``
=========  ==========================  ============================

plus ``is_only_wall`` (only the right sensor TRUE), the condition the seed's
text gives for ending the first alignment ("until its monitoring says that
this obstacle is a wall, so that only the right sensor gives the value TRUE").

Planning, as the seed's text describes it (states named from the text):

* ``Find_Wall`` (initial): "PICO sees nothing ... will drive forward until he
  has validated its hypothesis by seeing an obstacle."
* ``Align_To_Wall``: "As soon as an obstacle is detected, PICO will assume that
  this obstacle is a wall and will rotate counter-clockwise until ... only the
  right sensor gives the value TRUE."
* ``Follow_Wall``: "As soon as only a wall is detected, PICO will drive forward
  to keep the founded wall on the right."
* ``Turn_At_Corner``: on a Corner "PICO will rotate counter-clockwise until he
  only sees a wall".
* ``Find_Lost_Wall``: "PICO lost the wall ... PICO rotates clockwise so that it
  initially sees a wall or a corner and than starts again following them".

The text leaves one case open: in ``Follow_Wall``, an Obstacle that is neither
a Wall nor a Corner (something left or ahead, nothing on the right). We apply
the text's general obstacle rule to it (rotate counter-clockwise until only a
wall is seen), so it goes back to ``Align_To_Wall``. Every tick fires the one
trigger ``step``; the first transition of the current state whose conditions
hold is taken, in declaration order (Corner and Wall before the general
Obstacle), and when none holds the state, and so the drive, stays.

Driving: each state maps to one of the seed's three drive states
(:data:`DRIVE`), ``drive_forward``, ``rotate_clockwise`` or
``rotate_counterclockwise``.

Readings of what the text leaves open
-------------------------------------
The group reported (2018): the follower worked smoothly in their simulator
and their test hallway, slowly; in the competition it went round the room
(one "nice pirouette" on a badly aligned wall), was one of three robots to
reach the hallway, and just before the finish "detected the other wall of
the corner while aligning to the wall and monitored it as a corner so
started to follow the other wall back into the room"; their test hallway
was "a little bit bigger". The text fixes ROBOT_SIZE 0.2 m,
MIN_DISTANCE_WALL 0.25 m ("PICO must be able to go between two walls in a
distance of 0.5 m"), FREQ 20 Hz and the planning above. Read as equal
thirds of the 4 rad view, at 0.3 m/s, the follower bumps into the first
wall it aligns to: the alignment ends while the robot still heads 35 deg
into the wall and nothing turns it away before the footprint touches. The
readings below are the ones that reproduce the report, each tied to the
text (the values are :class:`pico_bt.config.SeedConfig`'s defaults):

* **Sector widths.** The front range is +-1.0 rad: "the front sensor sees
  the wall that PICO is following" when it is badly aligned, which at 0.2 to
  0.25 m from the wall takes a front range reaching some 60 deg to the side.
  The right and left ranges run from there to 0.1 rad past the
  perpendicular (+-(pi/2 + 0.1)): a robot heading away from its wall then
  loses it by angle before it drifts out of MIN_DISTANCE_WALL, and
  "rotates clockwise so that it initially sees a wall" again, as the text
  expects; with side ranges out to +-2 rad the wall is lost by distance
  instead, and turning in place never brings it back (an endless
  pirouette). The 0.43 rad at each rear end belong to no range.
* **Where alignment stops.** As written: ``Align_To_Wall`` stops when only
  the right sensor is TRUE (``is_only_wall``), ``Turn_At_Corner`` when a Wall
  is seen (``is_wall``), ``Find_Lost_Wall`` at a Wall or a Corner. In a
  hallway of about 0.5 m the far wall lies within MIN_DISTANCE_WALL: when
  the robot loses its own wall there, the far wall makes an Obstacle, the
  alignment turns it counter-clockwise until that far wall is the only one
  on its right, and it follows it back into the room: the reported failure.
  In a wider hallway (like the group's test hallway) it follows its wall to
  the finish.
* **Speeds** ("determined experimentally"): FORWARD_SPEED 0.1 m/s and
  ROTATE_SPEED 0.6 rad/s: "PICO moved slowly"; at FREQ 20 Hz the robot
  crosses the 5 cm band between the two circles in ten steps, not three.
* **Touching** (the 2018 rules tolerated slight touching; this simulator ends
  the run on any contact): not needed: read this way the follower keeps off
  the walls, so the runs are scored under the same rules as the default
  strategy.
"""
from __future__ import annotations

from dataclasses import dataclass

from transitions import Machine

from pico_bt.common.machines import make_machine

#: the one trigger, fired once per control tick
TRIGGER = "step"

STATES: list[str] = ["Find_Wall", "Align_To_Wall", "Follow_Wall", "Turn_At_Corner", "Find_Lost_Wall"]

INITIAL = "Find_Wall"

TRANSITIONS: list[dict] = [
    # initially: drive forward until an obstacle is seen; if that obstacle is
    # already only on the right, the alignment has nothing to do
    {"trigger": TRIGGER, "source": "Find_Wall", "dest": "Follow_Wall", "conditions": ["is_only_wall"]},
    {"trigger": TRIGGER, "source": "Find_Wall", "dest": "Align_To_Wall", "conditions": ["is_obstacle"]},
    # on an obstacle: rotate counter-clockwise until only the right sensor is TRUE
    {"trigger": TRIGGER, "source": "Align_To_Wall", "dest": "Follow_Wall", "conditions": ["is_only_wall"]},
    # following the wall: a corner, a lost wall, or any other obstacle
    {"trigger": TRIGGER, "source": "Follow_Wall", "dest": "Turn_At_Corner", "conditions": ["is_corner"]},
    {"trigger": TRIGGER, "source": "Follow_Wall", "dest": "Find_Lost_Wall", "conditions": ["is_nothing"]},
    {"trigger": TRIGGER, "source": "Follow_Wall", "dest": "Align_To_Wall",
     "conditions": ["is_obstacle"], "unless": ["is_wall"]},
    # at a corner: rotate counter-clockwise until a wall is seen
    {"trigger": TRIGGER, "source": "Turn_At_Corner", "dest": "Follow_Wall", "conditions": ["is_wall"]},
    # wall lost: rotate clockwise until a wall or a corner is seen
    {"trigger": TRIGGER, "source": "Find_Lost_Wall", "dest": "Follow_Wall", "conditions": ["is_wall"]},
    {"trigger": TRIGGER, "source": "Find_Lost_Wall", "dest": "Turn_At_Corner", "conditions": ["is_corner"]},
]

DRIVE_FORWARD = "drive_forward"
ROTATE_CLOCKWISE = "rotate_clockwise"
ROTATE_COUNTERCLOCKWISE = "rotate_counterclockwise"

#: planning state -> the seed's driving state
DRIVE: dict[str, str] = {
    "Find_Wall": DRIVE_FORWARD,
    "Align_To_Wall": ROTATE_COUNTERCLOCKWISE,
    "Follow_Wall": DRIVE_FORWARD,
    "Turn_At_Corner": ROTATE_COUNTERCLOCKWISE,
    "Find_Lost_Wall": ROTATE_CLOCKWISE,
}


@dataclass
class WallFlags:
    """The seed's world model: is an obstacle near the left, front, right? Refreshed each tick.

    The methods are the monitoring meanings, used by name as the machine's
    conditions. ``state`` is written by the machine.
    """

    left: bool = False
    front: bool = False
    right: bool = False
    state: str = INITIAL

    def is_nothing(self) -> bool:
        """Nothing: all sensors FALSE."""
        return not (self.left or self.front or self.right)

    def is_obstacle(self) -> bool:
        """Obstacle: at least one sensor TRUE."""
        return self.left or self.front or self.right

    def is_wall(self) -> bool:
        """Wall: right TRUE while front FALSE."""
        return self.right and not self.front

    def is_corner(self) -> bool:
        """Corner: right and front TRUE."""
        return self.right and self.front

    def is_only_wall(self) -> bool:
        """Only a wall: the right sensor is the only one TRUE."""
        return self.right and not self.front and not self.left

    def drive(self) -> str:
        """The driving state planning asks for in the current state."""
        return DRIVE[self.state]


def build_machine(model: WallFlags, graph: bool = False) -> Machine:
    """The seed's planning machine on ``model`` (a :class:`WallFlags`).

    With ``graph=True`` it is a ``transitions.extensions.GraphMachine`` (pygraphviz
    engine, conditions on the edges) built from the same declaration.
    """
    return make_machine(model, STATES, TRANSITIONS, INITIAL, "seed wall follower (2018)", graph)
