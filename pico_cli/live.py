"""``pico run --live``: the run served to the Foxglove app as it happens, through the SDK's WebSocket server.

The server (``foxglove.start_server``) speaks Foxglove's WebSocket protocol
(subprotocol ``foxglove.sdk.v1``, and the older ``foxglove.websocket.v1``); a
client connects to ``ws://HOST:PORT``, is told the channels (the same as
``run.mcap``'s, :mod:`pico_cli.runlog`, protobuf with their schemas) and
subscribes to those it wants. The run is paced to the wall clock, and every
message is stamped on it: the epoch of the run's start plus the run's own
time, so a client can tell how old a message is when it arrives.
"""
from __future__ import annotations

import foxglove

from pico_bt.common.errors import UserError
from pico_cli.runlog import FoxgloveLog


class LiveView(FoxgloveLog):
    """A :class:`pico_cli.runlog.FoxgloveLog` whose sink is a WebSocket server on ``host:port`` (0: any free
    port; :attr:`port` says which); it stops serving when the run ends."""

    def __init__(self, host: str, port: int, scene_hz: float, **kwargs) -> None:
        context = foxglove.Context()
        try:
            self.server = foxglove.start_server(name="pico-bt", host=host, port=port, context=context)
        except Exception as exc:  # the SDK raises its own errors for a port taken or an address not ours
            raise UserError(f"--live: cannot serve on {host}:{port} ({' '.join(str(exc).split())})") from None
        self._port = self.server.port
        super().__init__(context, scene_hz, **kwargs)

    @property
    def port(self) -> int:
        return self._port

    def close(self) -> None:
        """Stop serving (idempotent)."""
        super().close()
        if self.server is not None:
            self.server.stop()
            self.server = None
