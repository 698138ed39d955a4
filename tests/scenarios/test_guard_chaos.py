"""Chaos for the safety guard: command streams that want to hit walls, the simulator's contact check as oracle.

With the guard disabled the planner alone still gets 0 bumps on the benchmark,
so the benchmark says nothing about the guard. Here the planner is replaced
by a stream of commands, random and adversarial (straight at the nearest
wall, sideways into a corridor wall, reversing into the blind zone behind,
turning away from a wall and then reversing into it), in random legal worlds
(``sim.generate``), and everything the controller does after deciding runs
as in the escape tree: the sensor watchdog, the safety guard (with its
unknown-direction stop and blind-zone rule) and the motion limits, on the
real perception of noisy scans. The oracle is the simulator's contact check:
no contact, ever.
"""
from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass, replace

import numpy as np
import py_trees
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from py_trees.common import Status

from pico_bt.common.params import apply_overrides
from pico_bt.config import ControllerConfig
from pico_bt.control.request import MotionOrder, PlanOutput
from pico_bt.controller import TreeController
from pico_bt.robot.io import Command
from pico_bt.robot.loop import run_loop
from pico_bt.worldmodel import WorldModel
from sim.config import SimConfig
from sim.generate import generate_escape_room, generate_hospital
from sim.simulator import Simulator
from trees.behaviours import (
    ORDER_KEY,
    PLAN_KEY,
    WORLD_MODEL_KEY,
    SensorWatchdog,
    WorldModelBehaviour,
    put_on_blackboard,
)

MODES = ("random", "at nearest wall", "sideways into a wall", "reverse blind", "turn away then reverse",
         "forward")
RATE_HZ = 20.0
#: ``PICO_CHAOS_SCALE=N`` multiplies the number of random chaos runs by N: the long pass the README
#: reports (the suite runs N = 1)
SCALE = int(os.environ.get("PICO_CHAOS_SCALE", "1"))
_namespaces = itertools.count()


class ChaosDrive(WorldModelBehaviour):
    """Order a velocity from a chaos policy instead of the planning's request; always RUNNING.

    Every few seconds (random) it picks a mode from :data:`MODES`; the
    adversarial modes aim at what the last scan shows (robot frame), at the
    base's full speed (0.5 m/s per axis).
    """

    def __init__(self, name: str, namespace: str, config: ControllerConfig, rng: np.random.Generator,
                 modes: tuple[str, ...]) -> None:
        super().__init__(name, namespace, config)
        self.rng, self.modes = rng, modes
        self.mode, self.ticks_left, self.fixed, self.turn_ticks = "forward", 0, Command(), 0
        self.counts = {m: 0 for m in MODES}

    def update(self) -> Status:
        if self.ticks_left <= 0:
            self.mode = str(self.rng.choice(self.modes))
            self.ticks_left = int(self.rng.integers(5, 60))              # 0.25 to 3 s
            v = self.rng.uniform(-0.5, 0.5, 3)
            self.fixed = Command(vx=v[0], vy=v[1], va=2.4 * v[2])
            self.turn_ticks = int(self.rng.integers(10, 40))            # turn 1 to 4 rad first
        self.ticks_left -= 1
        self.counts[self.mode] += 1
        self.order.move(self.command())
        self.feedback_message = self.mode
        return Status.RUNNING

    def command(self) -> Command:
        pts = self.wm.points_robot() if self.wm.features is not None else np.zeros((0, 2))
        m = self.mode
        if m == "random":
            return self.fixed
        if m == "forward":
            return Command(vx=0.5)
        if m == "reverse blind":
            return Command(vx=-0.5, vy=float(self.fixed.vy) * 0.4)
        if m == "turn away then reverse":
            if self.turn_ticks > 0:
                self.turn_ticks -= 1
                return Command(va=1.2)
            return Command(vx=-0.5)
        if len(pts) == 0:
            return self.fixed
        if m == "at nearest wall":
            p = pts[int(np.argmin(np.hypot(pts[:, 0], pts[:, 1])))]
            u = p / max(float(np.max(np.abs(p))), 1e-9)                  # the larger axis at 0.5 m/s
            return Command(vx=0.5 * float(u[0]), vy=0.5 * float(u[1]), va=float(self.fixed.va) * 0.2)
        # sideways into a wall: the nearer of the walls beside the robot
        beside = pts[np.abs(pts[:, 0]) < 0.4]
        side = 1.0 if len(beside) == 0 else float(np.sign(beside[np.argmin(np.abs(beside[:, 1])), 1]) or 1.0)
        return Command(vx=0.1 * float(self.fixed.vx), vy=0.5 * side)


def chaos_tree(config: ControllerConfig, wm: WorldModel, plan: PlanOutput, order: MotionOrder,
               rng: np.random.Generator, modes: tuple[str, ...]) -> py_trees.behaviour.Behaviour:
    """The escape tree's sensor watchdog with the chaos policy in the planning's place (control, with the guard,
    runs after the tree as in every controller)."""
    ns = f"/chaos_{next(_namespaces)}"
    keys = {WORLD_MODEL_KEY: wm, PLAN_KEY: plan, ORDER_KEY: order}
    writer = put_on_blackboard("Chaos", ns, **keys)
    root = py_trees.composites.Selector("Chaos", memory=False, children=[
        SensorWatchdog("Sensor Watchdog", ns, config), ChaosDrive("Chaos Drive", ns, config, rng, modes)])
    root.blackboard_writer = writer
    root.blackboard_keys = [f"{ns}/{k}" for k in keys]
    return root


@dataclass
class ChaosRun:
    ticks: int
    contacts: int
    outcome: str | None
    modes: dict


def chaos_run(world, seed: int, seconds: float, modes: tuple[str, ...] = MODES,
              sim_config: SimConfig | None = None) -> ChaosRun:
    """``seconds`` of simulated chaos in ``world`` (its finish removed, no standstill rule)."""
    sim_cfg = sim_config or SimConfig()
    sim_cfg = replace(sim_cfg, rules=replace(sim_cfg.rules, standstill_limit_s=1e6, time_limit_escape_s=seconds,
                                             time_limit_hospital_s=seconds, end_on_bump=True))
    cfg = ControllerConfig()
    rng = np.random.default_rng(seed)
    holder = {}

    def build(config, wm, plan, order):
        root = chaos_tree(config, wm, plan, order, rng, modes)
        holder["drive"] = root.children[1]
        return root

    controller = TreeController(cfg, build)
    sim = Simulator(replace(world, finish=None), sim_cfg, seed=seed, task="escape-room")
    try:
        stats = run_loop(sim, controller, RATE_HZ)
    finally:
        controller.close()
    return ChaosRun(ticks=len(stats.tick_ms), contacts=sim.bumps, outcome=sim.outcome,
                    modes=holder["drive"].counts)


def test_a_wall_the_robot_turned_its_back_on_still_stops_it_reversing():
    """Facing a wall 4 cm away, turning round in place: the wall leaves the scan but not the guard's view."""
    from scenes import laser_from, square_room

    import pico_bt.control.guard as safety
    from pico_bt.perception.pipeline import extract_features

    room = square_room(4.0)                        # the east wall at x = 2
    x = 2.0 - 0.2 - 0.04                           # footprint 0.2 m: 4 cm from it
    wm = WorldModel()
    cfg = ControllerConfig()
    for k, a in enumerate(np.linspace(0.0, math.pi, 16)):       # 1.2 rad/s, a scan every 0.16 s
        wm.begin_tick(0.16 * k)
        wm.update_odometry(x, 0.0, float(a))
        wm.update_scan(extract_features(laser_from(room.segments, (x, 0.0, float(a))), cfg.perception), 900)
    back = Command(vx=-0.3)
    assert not np.any(np.hypot(*(wm.points_robot() - [-0.24, 0.0]).T) < 0.05)   # the scan no longer shows it
    blind, _ = safety.guard(back, wm.points_robot(), cfg.safety, cfg.motion.decel_m_s2)
    assert blind.vx < 0.0                          # from the scan alone: reversing allowed (slowly, blind)
    safe, verdict = safety.guard(back, wm.guard_points_robot(), cfg.safety, cfg.motion.decel_m_s2)
    assert safe.vx == 0.0 and verdict.action in ("stopped", "back off")


def test_nothing_behind_the_robot_was_seen_at_the_start_so_it_does_not_reverse_blind():
    """The blind-zone allowance stands for what was seen out of view; before the robot has looked behind it,
    a reverse is refused (rotation kept); once it has turned round and back, the same reverse is allowed."""
    from scenes import laser_from, square_room

    import pico_bt.control.guard as safety
    from pico_bt.perception.pipeline import extract_features

    room = square_room(4.0)
    wm, cfg = WorldModel(), ControllerConfig()
    sc = cfg.safety
    reach, half = sc.blind_distance_m + sc.footprint_radius_m, sc.footprint_radius_m + sc.side_margin_m

    def seen(ux, uy):
        return wm.looked_towards(ux, uy, reach, half)

    def look(k, a):
        wm.begin_tick(0.16 * k)
        wm.update_odometry(0.0, 0.0, float(a))
        wm.update_scan(extract_features(laser_from(room.segments, (0.0, 0.0, float(a))), cfg.perception), 900)

    look(0, 0.0)
    back = Command(vx=-0.3, va=0.4)
    safe, verdict = safety.guard(back, wm.guard_points_robot(), sc, cfg.motion.decel_m_s2, 0.0, seen)
    assert safe.vx == 0.0 and safe.va == 0.4 and verdict.action == "blind"
    for k, a in enumerate(np.linspace(0.0, 2 * math.pi, 40)):       # a full turn in place, back to heading 0
        look(k + 1, a)
    safe, verdict = safety.guard(back, wm.guard_points_robot(), sc, cfg.motion.decel_m_s2, 0.0, seen)
    assert safe.vx < 0.0 and verdict.action == "blind"              # slowly, as far as blind_distance_m


@pytest.mark.slow
@pytest.mark.parametrize("world_seed", [1, 3, 6])
def test_reversing_blind_from_the_start_never_touches_the_wall_behind(world_seed):
    """Rooms where this stream, before the robot had looked behind, bumped (found by the chaos test)."""
    run = chaos_run(generate_escape_room(world_seed), world_seed, seconds=6.0, modes=("reverse blind",))
    _count(run)
    assert run.contacts == 0, (world_seed, run)


def legal_world(kind: str, seed: int):
    return generate_escape_room(seed) if kind == "escape" else generate_hospital(seed)


TOTALS = {"ticks": 0, "contacts": 0, "runs": 0}


@pytest.fixture(scope="module", autouse=True)
def chaos_figures():
    """After the module: the totals of the guarded chaos runs (``pytest -s`` shows them)."""
    yield
    print(f"\nguard chaos: {TOTALS['runs']} runs, {TOTALS['ticks']} controller steps "
          f"({TOTALS['ticks'] / RATE_HZ:.0f} s simulated), {TOTALS['contacts']} contacts")


def _count(run: ChaosRun) -> None:
    TOTALS["runs"] += 1
    TOTALS["ticks"] += run.ticks
    TOTALS["contacts"] += run.contacts


@pytest.mark.slow
@settings(max_examples=8 * SCALE, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(["escape", "escape", "hospital"]), world_seed=st.integers(0, 10_000),
       seed=st.integers(0, 2**31 - 1))
def test_no_command_stream_makes_the_guarded_robot_touch_a_wall(kind, world_seed, seed):
    run = chaos_run(legal_world(kind, world_seed), seed, seconds=15.0)
    _count(run)
    assert run.contacts == 0, (kind, world_seed, seed, run)
    assert run.ticks >= int(15.0 * RATE_HZ) - 2


@pytest.mark.slow
@settings(max_examples=4 * SCALE, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(world_seed=st.integers(0, 10_000), seed=st.integers(0, 2**31 - 1))
def test_turning_away_from_a_wall_and_reversing_into_it_never_touches_it(world_seed, seed):
    """The wall the robot just turned its back on is out of the scan: what the guard remembers of it must hold."""
    run = chaos_run(generate_escape_room(world_seed), seed, seconds=15.0,
                    modes=("at nearest wall", "turn away then reverse", "reverse blind"))
    _count(run)
    assert run.contacts == 0, (world_seed, seed, run)


@pytest.mark.slow
def test_the_chaos_oracle_sees_contacts_without_the_guard(monkeypatch):
    """A test that cannot fail is not a test: with the guard passing every command through, chaos bumps."""
    import pico_bt.control.guard as safety

    def no_guard(cmd, points, cfg, brake, blind=0.0, seen=None):
        return cmd, safety.Verdict("clear")
    monkeypatch.setattr(safety, "guard", no_guard)
    monkeypatch.setattr(safety, "stop_if_unknown_ahead", lambda cmd, known, cfg: cmd)
    bumped = [chaos_run(generate_escape_room(s), s, seconds=15.0).contacts for s in range(3)]
    assert max(bumped) > 0




@pytest.mark.slow
@settings(max_examples=4 * SCALE, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(["escape", "hospital"]), world_seed=st.integers(0, 10_000),
       seed=st.integers(0, 2**31 - 1))
def test_the_guard_holds_when_the_base_obeys_100_ms_late_and_scans_arrive_100_ms_old(kind, world_seed, seed):
    """The stopping distance the guard measured must hold although the base obeys every command 100 ms after
    it was sent and every scan is 100 ms old when it arrives (the fault campaign's two latencies at once)."""
    sim_cfg = apply_overrides(SimConfig(), {"timing": {"command_latency_s": 0.1, "scan_latency_s": 0.1}}, "sim")
    run = chaos_run(legal_world(kind, world_seed), seed, seconds=15.0, sim_config=sim_cfg)
    _count(run)
    assert run.contacts == 0, (kind, world_seed, seed, run)
