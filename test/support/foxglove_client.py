# Copyright 2026 gear_hil maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.


"""A Foxglove WebSocket client for the live-view tests (gear_hil.nodes.live, gear-hil run --live).

On ``sys.path`` (pytest.ini pythonpath): ``from foxglove_client import FoxgloveClient``. It
speaks the protocol of foxglove-sdk's server with the ``websockets`` package (test-only).
"""

import asyncio
import json
import socket
import struct
import threading

from gear_hil.contract.node_params import live_url

#: The subprotocol foxglove-sdk's server speaks (0.30 refuses foxglove.websocket.v1).
SUBPROTOCOL = 'foxglove.sdk.v1'
#: Wall seconds a client waits for a frame before it gives up (the test then fails).
FRAME_TIMEOUT_S = 120.0
MESSAGE_DATA = 0x01  # server binary opcode: subscription id, log time, payload


def free_port() -> int:
    """Return a TCP port free on 127.0.0.1 now."""
    with socket.socket() as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


class FoxgloveClient(threading.Thread):
    """A Foxglove WebSocket client, and a second one that subscribes and never reads.

    The first subscribes to every channel it is advertised and keeps each message it
    receives until the server closes the connection (live_node stopped).
    """

    def __init__(self, port: int):
        super().__init__(daemon=True)
        self.port = port
        self.url = live_url('127.0.0.1', port)
        self.channels: dict[str, dict] = {}
        self.messages: list[tuple[str, int, bytes]] = []  # (topic, log time, payload)
        self.error: BaseException | None = None

    def run(self) -> None:
        try:
            asyncio.run(self._main())
        except BaseException as exc:  # reported by the test
            self.error = exc

    async def _connect(self):
        from websockets.asyncio.client import connect

        end = asyncio.get_running_loop().time() + FRAME_TIMEOUT_S
        while True:  # until live_node listens
            try:
                return await connect(self.url, subprotocols=[SUBPROTOCOL], max_queue=4)
            except OSError:
                if asyncio.get_running_loop().time() > end:
                    raise
                await asyncio.sleep(0.02)

    async def _subscribe(self, ws) -> dict[int, str]:
        """Read frames up to the advertisement; subscribe to every channel."""
        by_id = {}
        while not by_id:
            frame = json.loads(await asyncio.wait_for(ws.recv(), FRAME_TIMEOUT_S))
            if frame['op'] == 'advertise':
                by_id = {c['id']: c['topic'] for c in frame['channels']}
                self.channels.update({c['topic']: c for c in frame['channels']})
        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': cid, 'channelId': cid} for cid in by_id]}))
        return by_id

    async def _main(self) -> None:
        from websockets.exceptions import ConnectionClosed

        ws = await self._connect()
        stalled = await self._connect()
        async with ws, stalled:
            by_id = await self._subscribe(ws)
            await self._subscribe(stalled)  # and never read again: its queue fills
            assert ws.subprotocol == SUBPROTOCOL
            try:
                while True:
                    frame = await asyncio.wait_for(ws.recv(), FRAME_TIMEOUT_S)
                    if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                        sub_id, log_time = struct.unpack_from('<IQ', frame, 1)
                        self.messages.append((by_id[sub_id], log_time, frame[13:]))
            except ConnectionClosed:
                pass  # live_node stopped at the end of the run
