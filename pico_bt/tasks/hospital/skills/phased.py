"""Skills with phases, as declared machines: the phases are states, the ifs between them named conditions.

A phased skill's module declares its machine as data
(:class:`pico_bt.common.machines.Declaration`: states, transitions, the
initial phase, the final states and what each means) and the skill is its
model: every condition is a method reading the tick's context, each phase's
work for one tick is ``plan_<phase>(ctx)``, and what happens on a change of
phase is an ``on_enter_<phase>`` method or a transition's ``before`` /
``after`` callback. ``pico diagrams`` draws each declaration
(``diagrams/skill-<name>.*``).

One tick (:meth:`PhasedSkill.step`) is a loop over three triggers, so that a
skill moves through several phases in one tick exactly where its old
if-chain fell through from one block to the next:

1. ``check``: the phase's conditions before its work (a door already
   reached, an object seen, no wall mapped to park against). The first
   transition whose conditions hold fires, and the new phase runs at once,
   in this tick, starting again at 1.
2. ``plan_<phase>(ctx)``: the phase's work for this tick (step its
   sub-skill, write the drive request and ``why``).
3. ``done``: the conditions after the work whose new phase runs at once, in
   this tick (a sub-skill that succeeded, so the next phase starts now):
   back to 1 in the new phase.
4. ``next_tick``: the conditions after the work whose new phase starts on the
   next tick (a frontier looked at, so choose the next one then; a route
   that failed, so look round first).

Nothing holding at 3 or 4 ends the tick in the same phase. A final state
ends the loop at once and gives the skill's status (``outcomes``): a caller
never steps a skill that has ended. Within a trigger the declaration order
decides (the first transition whose conditions hold fires, as in ``fsm/``).
A phase's ``done`` transitions are tried before its ``next_tick`` ones;
where a phase has both, they exclude each other (its sub-skill's success and
its failure), so that order never decides between them.
"""
from __future__ import annotations

from typing import ClassVar

from transitions import Machine

from pico_bt.common.machines import Declaration
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus

#: the triggers of a phased skill, in the order a tick tries them (see the module docstring)
CHECK, DONE, NEXT_TICK = "check", "done", "next_tick"
TRIGGERS = (CHECK, DONE, NEXT_TICK)

#: what a final state's outcome means to the caller
OUTCOME_STATUS: dict[str, SkillStatus] = {"success": SkillStatus.SUCCESS, "failure": SkillStatus.FAILURE}


class PhasedSkill:
    """A skill whose phases are the machine ``MACHINE`` declares, on this object (see the module docstring).

    ``phase`` is the current state's name (the final state once it has ended);
    ``why`` says what it is doing, or why it ended; ``trail`` lists every change
    of phase so far as ``(time [s], from, trigger, to)``: what a test (or anyone
    debugging a run) watches to see a skill go through its phases.
    """

    MACHINE: ClassVar[Declaration]
    name: ClassVar[str]
    state: str                       # set by the machine

    def __init__(self) -> None:
        self.why = ""
        self.trail: list[tuple[float, str, str, str]] = []
        self.machine: Machine = self.MACHINE.build(self)

    @property
    def phase(self) -> str:
        """The phase the skill is in (a final state once it has ended)."""
        return self.state

    @property
    def status(self) -> SkillStatus:
        """RUNNING until a final state is reached, then that state's outcome."""
        outcome = self.MACHINE.outcomes.get(self.state)
        return SkillStatus.RUNNING if outcome is None else OUTCOME_STATUS[outcome]

    def begin_tick(self, ctx: SkillContext) -> None:
        """What a skill measures once per tick, before any phase runs (nothing by default)."""

    def step(self, ctx: SkillContext) -> SkillStatus:
        """One tick: check, work, then done or next tick, through as many phases as the tick reaches."""
        self.begin_tick(ctx)
        while self.status is SkillStatus.RUNNING:
            if self._fire(CHECK, ctx):
                continue
            getattr(self, f"plan_{self.state}")(ctx)
            if not self._fire(DONE, ctx):
                self._fire(NEXT_TICK, ctx)
                break
        return self.status

    def _fire(self, trigger: str, ctx: SkillContext) -> bool:
        """Fire ``trigger`` (the first of its transitions from this phase whose conditions hold); keep the trail."""
        source = self.state
        if trigger not in self.MACHINE.triggers_from[source] or not self.trigger(trigger, ctx):
            return False
        self.trail.append((ctx.wm.now_s, source, trigger, self.state))
        return True
