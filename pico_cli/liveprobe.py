"""A Foxglove WebSocket client that watches one channel of a live run and measures it.

    python -m pico_cli.liveprobe ws://localhost:8765 --topic /scan --seconds 10

It connects with the subprotocol ``foxglove.sdk.v1``, waits for the server to
advertise ``--topic``, subscribes, and decodes every message with the schema
the server advertised (protobuf: the base64 FileDescriptorSet, through
``mcap_protobuf``; JSON as it is). For each message it keeps the time it
arrived (the wall clock) and the message's own stamp (the run's time on the
wall clock's epoch, :mod:`pico_cli.live`): the rate is messages per second
of arrival time, the latency arrival minus stamp. The protocol's binary
message: opcode 0x01, subscription id (uint32), log time (uint64 ns), payload.
"""
from __future__ import annotations

import argparse
import asyncio
import base64
import json
import struct
import sys
import time
from dataclasses import dataclass, field

import numpy as np

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01


@dataclass
class Probe:
    """What one channel delivered: the advertised channel, the decoded messages, their arrival times [ns of the
    wall clock], their log times [ns] and their own stamps [ns] (None when a message has no ``timestamp``)."""

    channel: dict
    messages: list = field(default_factory=list)
    arrived_ns: list[int] = field(default_factory=list)
    log_ns: list[int] = field(default_factory=list)
    stamp_ns: list[int | None] = field(default_factory=list)

    def rate_hz(self) -> float | None:
        """Messages per second of arrival time, first to last."""
        if len(self.arrived_ns) < 2:
            return None
        return (len(self.arrived_ns) - 1) / ((self.arrived_ns[-1] - self.arrived_ns[0]) * 1e-9)

    def latency_ms(self) -> dict[str, float] | None:
        """p50, p90, max of arrival minus stamp [ms]."""
        lat = [(a - s) * 1e-6 for a, s in zip(self.arrived_ns, self.stamp_ns) if s is not None]
        if not lat:
            return None
        return {"p50": float(np.percentile(lat, 50)), "p90": float(np.percentile(lat, 90)), "max": float(max(lat))}


def decoder_for(channel: dict):
    """A function of a message's bytes, from the channel's advertised schema (protobuf or JSON)."""
    if channel["encoding"] == "json":
        return lambda data: json.loads(data)
    if channel["encoding"] != "protobuf":
        raise ValueError(f"{channel['topic']}: encoding {channel['encoding']!r} is not one this probe decodes")
    from mcap.records import Schema
    from mcap_protobuf.decoder import DecoderFactory
    schema = Schema(id=channel["id"], data=base64.b64decode(channel["schema"]), encoding="protobuf",
                    name=channel["schemaName"])
    return DecoderFactory().decoder_for("protobuf", schema)


def _stamp(msg) -> int | None:
    ts = getattr(msg, "timestamp", None)
    if ts is None or not hasattr(ts, "ToNanoseconds"):
        return None
    return ts.ToNanoseconds()


async def probe(url: str, topic: str, seconds: float, connect_timeout_s: float = 10.0) -> Probe:
    """Watch ``topic`` at ``url`` for ``seconds`` after subscribing (or until the server closes)."""
    import websockets

    deadline = time.monotonic() + connect_timeout_s
    while True:                                   # the server may not be up yet
        try:
            ws = await websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None)
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.1)
    async with ws:
        channel = None
        while channel is None:
            frame = await asyncio.wait_for(ws.recv(), timeout=connect_timeout_s)
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg.get("op") == "advertise":
                    channel = next((c for c in msg["channels"] if c["topic"] == topic), None)
        decode = decoder_for(channel)
        sub_id = 1
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": sub_id, "channelId": channel["id"]}]}))
        out = Probe(channel)
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=left)
            except (asyncio.TimeoutError, websockets.ConnectionClosed):
                break
            arrived = time.time_ns()
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                sid, log_ns = struct.unpack_from("<IQ", frame, 1)
                if sid != sub_id:
                    continue
                msg = decode(frame[13:])
                out.messages.append(msg)
                out.arrived_ns.append(arrived)
                out.log_ns.append(log_ns)
                out.stamp_ns.append(_stamp(msg))
        return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m pico_cli.liveprobe", description=__doc__.splitlines()[0])
    p.add_argument("url", nargs="?", default="ws://localhost:8765")
    p.add_argument("--topic", default="/scan")
    p.add_argument("--seconds", type=float, default=10.0)
    args = p.parse_args(argv)
    try:
        result = asyncio.run(probe(args.url, args.topic, args.seconds))
    except (OSError, asyncio.TimeoutError) as exc:
        print(f"liveprobe: {args.url}: {exc}", file=sys.stderr)
        return 2
    rate, lat = result.rate_hz(), result.latency_ms()
    print(f"{args.topic} ({result.channel['schemaName']}, {result.channel['encoding']}): {len(result.messages)} "
          f"messages" + (f", {rate:.1f} Hz" if rate else "")
          + (f"; latency from the stamp p50 {lat['p50']:.1f} ms, p90 {lat['p90']:.1f} ms, max {lat['max']:.1f} ms"
             if lat else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
