"""The observers a simulated run's options ask for, attached to its loop: run.mcap, run.bag, the live view.

``pico run --log`` writes ``run.mcap`` (:mod:`pico_cli.runlog`) and
``run.bag/`` (:mod:`pico_cli.bags`: every scan and odometry message the
simulated robot published, through :class:`pico_cli.bags.PublishedMessages`);
``--live`` serves the run (:mod:`pico_cli.live`), paced to the wall clock.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

from pico_bt.robot.io import RobotIO
from pico_bt.robot.loop import RunEnd, TickObserver

BAG_DIR = "run.bag"


@dataclass
class Attached:
    """What the run's loop reads through (the simulator, or every message it publishes seen on the way), the
    observers of each tick, and where they write."""

    io: RobotIO
    observers: list[TickObserver] = field(default_factory=list)
    files: dict[str, str] = field(default_factory=dict)

    def end(self, end: RunEnd) -> None:
        """Tell every observer the run ended (they finish their files, the server stops)."""
        for observer in self.observers:
            observer.on_end(end)

    def abandon(self) -> None:
        """Close what is open without the end (the run was interrupted, or could not write its report): the
        files are finished as far as they go, the server stops."""
        for observer in self.observers:
            close = getattr(observer, "close", None)
            if callable(close):
                close()


def attach(req, sim, controller, origin, out: Path | None, stream=None) -> Attached:
    """The observers ``req`` asks for (see the module), around the simulator ``sim`` and ``controller``."""
    from pico_cli.runlog import GroundTruth, open_run_log, tree_status
    from sim.laser import beam_angles

    cfg = req.configs.sim
    truth = GroundTruth(sim.world, origin, cfg.footprint, lambda: sim.true_pose, lambda: sim.segments)
    beams = beam_angles(cfg.laser)
    status = (lambda: tree_status(controller))
    attached = Attached(io=sim)
    if req.log and out is not None:
        from pico_cli.bags import BagWriter, PublishedMessages, custom_data
        attached.observers.append(open_run_log(out / "run.mcap", cfg.render.log_scene_hz, beam_angles=beams,
                                               truth=truth, tree_status=status))
        # the hint the controller was handed: the option, else the world's (pico_cli.run.run_task)
        hint = (req.hint if req.hint is not None else sim.world.hint) if req.task == "hospital" else None
        bag = BagWriter(out / BAG_DIR, record_reads=False, truth=truth, scan_time_s=1.0 / cfg.laser.rate_hz,
                        custom=custom_data(req.task, req.strategy, req.configs.controller, hint))
        attached.io = PublishedMessages(sim, cfg.base.physics_step_s, [bag])
        attached.observers.append(bag)
        attached.files.update(log=str(out / "run.mcap"), bag=str(out / BAG_DIR))
    if getattr(req, "live", None) is not None:
        from pico_cli.live import LiveView
        host, port = req.live
        live = LiveView(host, port, cfg.render.log_scene_hz, beam_angles=beams, truth=truth, tree_status=status)
        live.epoch_ns = sim.sync_wall_clock()
        attached.observers.append(live)
        attached.files["live"] = f"ws://{host}:{live.port}"
        print(f"live: serving the run on ws://{host}:{live.port} (Foxglove: Open connection, Foxglove WebSocket)",
              file=stream if stream is not None else sys.stderr, flush=True)
    return attached
