"""A robot's side of the server's ``/robot`` link (docs/protocol.md, "Robot link"): declare
the sensors, push frames, follow the motion commands, report feedback."""

import asyncio
from typing import AsyncIterator, List, Optional

from ._connection import Connection, Endpoint
from ._proto import flatland_pb2 as v1
from ._streams import Broadcast
from .errors import FlatlandError


class RobotLink(Endpoint):
    """Connect with ``await RobotLink.connect(url, token, sensors)``: it declares
    ``sensors`` (a ``SensorInfo``) and returns once the server accepted them (its first
    ``MotionCommand``); a refused declaration raises FlatlandError naming the field."""

    def __init__(self, url: str):
        self.url = url
        self._connection: Optional[Connection] = None
        self._accepted: asyncio.Future = asyncio.get_running_loop().create_future()
        self._commands = Broadcast()
        self.command: Optional[v1.MotionCommand] = None  # the newest
        self.commands_received = 0
        self.errors: List[FlatlandError] = []  # frames the server rejected, with the field

    @classmethod
    async def connect(cls, url: str, token: str, sensors: v1.SensorInfo,
                      ca_file: Optional[str] = None, timeout_s: float = 10) -> "RobotLink":
        link = cls(url)
        link._connection = await Connection.open(url, "flatland.robot.v1", token, ca_file,
                                                 v1.RobotServerMessage, link._dispatch)
        link._connection.closed.add_done_callback(link._closed)
        try:
            message = v1.RobotMessage()
            message.sensor_info.CopyFrom(sensors)
            await link._connection.send(message)
            await asyncio.wait_for(asyncio.shield(link._accepted), timeout_s)
        except BaseException:
            await link.close()
            raise
        return link

    @property
    def online(self) -> bool:
        return self._connection is not None and not self._connection.closed.done()

    async def push(self, frame: v1.SensorFrame) -> None:
        """Sends one frame; a rejected one comes back in ``errors`` (the link goes on)."""
        message = v1.RobotMessage()
        message.sensor_frame.CopyFrom(frame)
        await self._send(message)

    async def send_feedback(self, feedback: v1.RobotFeedback) -> None:
        message = v1.RobotMessage()
        message.feedback.CopyFrom(feedback)
        await self._send(message)

    def commands(self) -> AsyncIterator[v1.MotionCommand]:
        """Every motion command from now on (10 Hz or more); it ends when the link does."""
        return self._commands.listen()

    async def _send(self, message: v1.RobotMessage) -> None:
        if not self.online:
            raise FlatlandError("UNAVAILABLE", f"the robot link to {self.url} is down")
        await self._connection.send(message)

    def _dispatch(self, message: v1.RobotServerMessage) -> None:
        body = message.WhichOneof("body")
        if body == "command":
            self.command = message.command
            self.commands_received += 1
            if not self._accepted.done():
                self._accepted.set_result(True)
            self._commands.publish(message.command)
        elif body == "error":
            error = FlatlandError.of(message.error)
            if not self._accepted.done():
                self._accepted.set_exception(error)
            else:
                self.errors.append(error)

    def _closed(self, closed: asyncio.Future) -> None:
        if not self._accepted.done():
            self._accepted.set_exception(
                FlatlandError("UNAVAILABLE", f"the robot link {closed.result()}"))
        self._commands.end()
