"""pico run --live, seen as the Foxglove app would see it: a WebSocket client (subprotocol foxglove.sdk.v1)
connects during a short run, is told the channels of run.mcap, subscribes to the laser and decodes its
LaserScans with the schema the server advertised."""
from __future__ import annotations

import asyncio
import os
import re
import select
import socket
import subprocess
import sys
import time

import pytest
from paths import REPO

pytest.importorskip("websockets")

from pico_cli.liveprobe import probe
from pico_cli.main import main
from pico_cli.runlog import TOPICS


def _wait_for_line(proc: subprocess.Popen, prefix: str, timeout_s: float) -> str:
    """The first stderr line of ``proc`` starting with ``prefix``."""
    end = time.monotonic() + timeout_s
    buf = b""
    while time.monotonic() < end:
        ready, _w, _x = select.select([proc.stderr], [], [], 0.2)
        if ready:
            chunk = os.read(proc.stderr.fileno(), 4096)
            if not chunk:
                break
            buf += chunk
            for line in buf.decode(errors="replace").splitlines():
                if line.startswith(prefix):
                    return line
    raise AssertionError(f"no line starting {prefix!r} within {timeout_s} s: {buf.decode(errors='replace')}")


@pytest.fixture
def live_run(tmp_path):
    """A 5 s escape run served live on a free port of its own (--port 0), paced to the wall clock."""
    config = tmp_path / "short.toml"
    config.write_text("[sim.rules]\ntime_limit_escape_s = 5.0\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "pico_cli.main", "run", "escape-room", "--live", "--port", "0",
                             "--config", str(config), "--out", str(tmp_path / "out")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=tmp_path)
    try:
        line = _wait_for_line(proc, "live:", 60.0)
        yield re.search(r"ws://\S+", line).group(0), proc
    finally:
        proc.wait(timeout=60)
        proc.stdout.close()
        proc.stderr.close()


@pytest.mark.slow
def test_a_client_sees_the_laser_of_a_live_run_and_decodes_it_with_the_advertised_schema(live_run):
    url, proc = live_run
    assert url.startswith("ws://127.0.0.1:")
    seen = asyncio.run(probe(url, "/scan", seconds=2.0))
    assert seen.channel["schemaName"] == "foxglove.LaserScan" and seen.channel["encoding"] == "protobuf"
    assert len(seen.messages) >= 10, len(seen.messages)
    scan = seen.messages[-1]
    assert len(scan.ranges) == 1000 and scan.frame_id == "base_link"
    assert scan.start_angle == pytest.approx(-2.0) and scan.end_angle == pytest.approx(1.996)
    assert 0.3 < sorted(scan.ranges)[500] < 6.0                          # the walls of the room, in metres
    assert all(b > a for a, b in zip(seen.stamp_ns, seen.stamp_ns[1:]))
    assert seen.log_ns == seen.stamp_ns                                   # a scan is logged at its own stamp
    # stamped on the wall clock: a stamp in the run's own time (from 0) would be decades old on arrival
    lat = seen.latency_ms()
    assert -5.0 < lat["p50"] < 2000.0, lat
    print(f"\nlive /scan: {len(seen.messages)} messages, {seen.rate_hz():.1f} Hz, latency p50 {lat['p50']:.1f} ms, "
          f"p90 {lat['p90']:.1f} ms, max {lat['max']:.1f} ms")
    assert proc.wait(timeout=60) == 1                                      # cut short at 5 s: a timeout


@pytest.mark.slow
def test_the_live_server_advertises_the_channels_of_run_mcap(live_run):
    url, _proc = live_run
    seen = asyncio.run(probe(url, "/log", seconds=0.5))
    assert seen.channel["schemaName"] == "foxglove.Log"
    import json

    import websockets

    async def channels():
        async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"]) as ws:
            while True:
                msg = json.loads(await ws.recv())
                if msg["op"] == "advertise":
                    return {c["topic"]: c["schemaName"] for c in msg["channels"]}

    assert asyncio.run(channels()) == TOPICS


# about 0.2 s, kept in the quick subset: the only quick test of pico_cli/live.py and attach.py
def test_a_port_taken_is_one_line_and_status_2(tmp_path, capsys):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        code = main(["run", "escape-room", "--live", "--port", str(port), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and f"127.0.0.1:{port}" in err, err
    assert not (tmp_path / "out").exists()
    assert main(["run", "escape-room", "--port", "9000"]) == 2 and "--port needs --live" in capsys.readouterr().err


def test_the_probe_counts_rate_and_latency_from_arrival_and_stamp_times():
    from pico_cli.liveprobe import Probe

    ms = 1_000_000
    seen = Probe(channel={"topic": "/scan"}, arrived_ns=[0, 50 * ms, 100 * ms, 150 * ms],
                 stamp_ns=[-10 * ms, 40 * ms, None, 120 * ms])
    assert seen.rate_hz() == pytest.approx(20.0)                        # 3 gaps of 50 ms
    assert seen.latency_ms() == {"p50": pytest.approx(10.0), "p90": pytest.approx(26.0), "max": pytest.approx(30.0)}
    assert Probe(channel={}, arrived_ns=[5]).rate_hz() is None and Probe(channel={}).latency_ms() is None


@pytest.mark.slow
def test_the_probe_waits_for_a_server_that_is_not_up_and_then_gives_up():
    with socket.socket() as s:                    # a port that was free a moment ago, and is closed now
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(OSError):
        asyncio.run(probe(f"ws://127.0.0.1:{port}", "/scan", seconds=0.5, connect_timeout_s=0.3))
