"""Skills: what the robot can do for a task, one drive request per tick until done.

A skill is a small object with ``step(ctx) -> SkillStatus``: it reads the world
models in ``ctx``, writes this tick's drive request (``ctx.out.drive``, which
control's drive law turns into a command) and says whether it is
still running, has succeeded or has failed (``why`` says why). Skills decide
nothing about the task: the planning machine chooses which to run.

* :mod:`pico_bt.tasks.hospital.skills.basic`: look around, turn to a heading;
* :mod:`pico_bt.tasks.hospital.skills.goto`: drive to a point along a planned path;
* :mod:`pico_bt.tasks.hospital.skills.door`: pass a door, through its entry and exit points;
* :mod:`pico_bt.tasks.hospital.skills.explore`: see every wall of the room (look, visit frontiers);
* :mod:`pico_bt.tasks.hospital.skills.park`: reverse into the parking wall until the touch;
* :mod:`pico_bt.tasks.hospital.skills.route`: from room to room, door by door;
* :mod:`pico_bt.tasks.hospital.search.skill`: the object search.

A skill with phases declares them as a machine, drawn by ``pico diagrams``
(:mod:`pico_bt.tasks.hospital.skills.phased`: how a tick runs through it);
the others (look around, turn to, wait, go to) do one thing until done.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from pico_bt.config import ControllerConfig
from pico_bt.control.request import PlanOutput
from pico_bt.navigation.planner import PathPlanner
from pico_bt.tasks.hospital.model import HospitalModel
from pico_bt.worldmodel.core import WorldModel

#: the skills' phase machines, drawn by ``pico diagrams``: name -> "module:declaration"
SKILL_MACHINES: dict[str, str] = {
    "explore": "pico_bt.tasks.hospital.skills.explore:EXPLORE",
    "park": "pico_bt.tasks.hospital.skills.park:PARK",
    "pass_door": "pico_bt.tasks.hospital.skills.door:PASS_DOOR",
    "route": "pico_bt.tasks.hospital.skills.route:ROUTE",
    "search": "pico_bt.tasks.hospital.search.skill:SEARCH",
}


class SkillStatus(str, Enum):
    """How a skill's step went: still running, done, or failed (``why`` says why)."""

    RUNNING = "running"
    SUCCESS = "success"
    FAILURE = "failure"


@dataclass
class SkillContext:
    """What a skill works with: the core world model, the hospital model, the planner and the configuration."""

    wm: WorldModel
    hm: HospitalModel
    planner: PathPlanner
    cfg: ControllerConfig
    out: PlanOutput = field(default_factory=PlanOutput)    # where a skill writes its drive request and speech

    def note(self, text: str) -> None:
        """A line of the planning log, at the world model's time (:meth:`HospitalModel.note`)."""
        self.hm.note(self.wm.now_s, text)
