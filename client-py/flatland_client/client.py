"""A viewer's and operator's side of the server: status, plans, teleoperation, map files and
the streams of robot state, plans, stats and camera images (docs/protocol.md)."""

import asyncio
import json
import math
from typing import AsyncIterator, Dict, List, Optional, Sequence

from ._connection import Connection, Endpoint
from ._http import Http
from ._proto import flatland_pb2 as v1
from ._streams import Broadcast
from .errors import FlatlandError

MAP_FORMATS = ("flmap", "ply", "glb")
MAX_WAITING_ANSWERS = 64  # teleop answers kept for wait_for_plan, the newest


class Client(Endpoint):
    """Connect with ``await Client.connect(url)`` (or ``async with``). The WebSocket carries
    plans, teleop and the streams; status, the map files and REST plans go over HTTP."""

    def __init__(self, url: str, token: Optional[str], ca_file: Optional[str]):
        self.url = url
        self._http = Http(url, token, ca_file)
        self._connection: Optional[Connection] = None
        self._hello: asyncio.Future = asyncio.get_running_loop().create_future()
        self._answers: Dict[int, asyncio.Future] = {}
        self._robot_states = Broadcast()
        self._plans = Broadcast()
        self._stats = Broadcast()
        self._camera_images = Broadcast()
        self.hello: Optional[v1.Hello] = None
        self.robot_state: Optional[v1.RobotState] = None  # the newest of each
        self.plan: Optional[v1.Plan] = None
        self.stats: Optional[v1.Stats] = None
        self.camera_image: Optional[v1.CameraImage] = None
        self.map_version = 0  # the newest map version the map stream completed
        self.errors: List[FlatlandError] = []  # errors that answered no request

    @classmethod
    async def connect(cls, url: str = "ws://127.0.0.1:8080/ws", token: Optional[str] = None,
                      ca_file: Optional[str] = None, subscribe: bool = True,
                      budget_bytes_per_s: int = 0,
                      view_mode: int = v1.VIEW_MODE_HYBRID,
                      camera_rate_hz: float = 0) -> "Client":
        """Connects to ``url`` (``/ws``; ``token``: the view token, if the server has one) and
        waits for the server's Hello. With ``subscribe`` it starts the streams (robot state,
        stats, plans, map deltas within ``budget_bytes_per_s``, 0 = unlimited, and camera
        images at ``camera_rate_hz``)."""
        client = cls(url, token, ca_file)
        client._connection = await Connection.open(url, "flatland.v1", token, ca_file,
                                                   v1.ServerMessage, client._dispatch)
        client._connection.closed.add_done_callback(
            lambda closed: client._fail_waiting(f"the server connection {closed.result()}"))
        try:
            client.hello = await asyncio.wait_for(asyncio.shield(client._hello), 10)
            if subscribe:
                await client.subscribe(budget_bytes_per_s, view_mode, camera_rate_hz)
        except BaseException:
            await client.close()
            raise
        return client

    async def close(self) -> None:
        await super().close()
        self._fail_waiting("the client closed")

    # ------------------------------------------------------------------ HTTP

    async def status(self) -> dict:
        """``GET /api/v1/status``: the server's state as JSON."""
        return json.loads(await self._http.get("/api/v1/status"))

    async def export_map(self, fmt: str = "flmap") -> bytes:
        """The current map as a file: ``flmap`` (Flatland's own, loadable with
        ``flatland-server --load-map``), ``ply`` or ``glb``."""
        if fmt not in MAP_FORMATS:
            raise ValueError(f"map format {fmt!r}: one of {', '.join(MAP_FORMATS)}")
        return await self._http.get(f"/api/v1/map?format={fmt}")

    async def plan_json(self, goal: Optional[Sequence[float]] = None,
                        direction: Optional[Sequence[float]] = None,
                        aggressiveness: Optional[float] = None,
                        **fields) -> dict:
        """``POST /api/v1/plan``: a point ``goal`` [x, y, z] or a joystick ``direction``
        [dx, dy] in W, and any other field of the REST schema (``goal_tolerance_m``,
        ``start``, ...); the plan as JSON (docs/protocol.md)."""
        body = dict(fields)
        if goal is not None:
            body["goal"] = list(goal)
        if direction is not None:
            body["direction"] = list(direction)
        if aggressiveness is not None:
            body["aggressiveness"] = aggressiveness
        return await self._http.post_json("/api/v1/plan", body)

    # ------------------------------------------------------------------ WebSocket

    async def subscribe(self, budget_bytes_per_s: int = 0,
                        view_mode: int = v1.VIEW_MODE_HYBRID,
                        camera_rate_hz: float = 0) -> None:
        message = v1.ClientMessage()
        message.subscribe.budget_bytes_per_s = budget_bytes_per_s
        message.subscribe.view_mode = view_mode
        message.subscribe.have_version = 0  # the map itself: export_map
        message.subscribe.camera_rate_hz = camera_rate_hz
        await self._send(message)

    async def request_plan(self, goal: Sequence[float], aggressiveness: float = 0.5,
                           goal_theta: Optional[float] = None,
                           timeout_s: float = 60) -> v1.Plan:
        """A plan from the robot's pose to ``goal`` (x, y, z in W); raises FlatlandError with
        the server's answer when it refuses (e.g. ``FAILED_PRECONDITION``: no map yet)."""
        if len(goal) != 3 or not all(math.isfinite(v) for v in goal):
            raise ValueError(f"goal {list(goal)}: three finite numbers (x, y, z)")
        message = v1.ClientMessage()
        request = message.plan_request
        request.goal.x, request.goal.y, request.goal.z = (float(v) for v in goal)
        request.aggressiveness = aggressiveness
        if goal_theta is not None:
            request.goal_theta = goal_theta
        return await self._ask(message, timeout_s)

    async def teleop(self, control_token: str, *, direction_rad: Optional[float] = None,
                     point_target: Optional[Sequence[float]] = None, stop: bool = False,
                     aggressiveness: float = 0.5, speed: float = 1.0) -> int:
        """Sends one TeleopCommand (exactly one of a joystick ``direction_rad`` in the
        robot's frame, a ``point_target`` in W, or ``stop``); its sequence number. A held
        joystick is this sent again within the deadman timeout (``hello.limits``); a refused
        command comes back as an entry of ``errors`` or through ``wait_for_plan``."""
        intents = (direction_rad is not None) + (point_target is not None) + bool(stop)
        if intents != 1:
            raise ValueError("teleop: give exactly one of direction_rad, point_target, stop")
        message = v1.ClientMessage()
        command = message.teleop
        command.control_token = control_token
        command.aggressiveness = aggressiveness
        command.speed = speed
        if direction_rad is not None:
            command.direction_rad = direction_rad
        elif point_target is not None:
            command.point_target.x, command.point_target.y, command.point_target.z = (
                float(v) for v in point_target)
        else:
            command.stop = True
        seq = await self._send(message)
        self._answers[seq] = asyncio.get_running_loop().create_future()
        while len(self._answers) > MAX_WAITING_ANSWERS:  # a held joystick nobody waits on
            self._answers.pop(next(iter(self._answers)))
        return seq

    async def wait_for_plan(self, seq: int, timeout_s: float = 60) -> v1.Plan:
        """The plan answering the teleop command ``seq``; FlatlandError if it was refused."""
        future = self._answers.get(seq)
        if future is None:
            raise ValueError(f"no command {seq} waits for an answer")
        try:
            return await asyncio.wait_for(future, timeout_s)
        finally:
            self._answers.pop(seq, None)

    def robot_states(self) -> AsyncIterator[v1.RobotState]:
        """Every robot state from now on (the newest kept when the reader is slow)."""
        return self._robot_states.listen()

    def plans(self) -> AsyncIterator[v1.Plan]:
        """Every plan from now on: this client's and the ones other clients asked for."""
        return self._plans.listen()

    def stats_stream(self) -> AsyncIterator[v1.Stats]:
        return self._stats.listen()

    def camera_images(self) -> AsyncIterator[v1.CameraImage]:
        """The robot's camera (subscribe with ``camera_rate_hz`` > 0)."""
        return self._camera_images.listen()

    # ------------------------------------------------------------------ internals

    async def _send(self, message: v1.ClientMessage) -> int:
        if self._connection is None or self._connection.closed.done():
            raise FlatlandError("UNAVAILABLE", f"not connected to {self.url}")
        return await self._connection.send(message)

    async def _ask(self, message: v1.ClientMessage, timeout_s: float):
        seq = await self._send(message)
        future = asyncio.get_running_loop().create_future()
        self._answers[seq] = future
        try:
            return await asyncio.wait_for(future, timeout_s)
        finally:
            self._answers.pop(seq, None)

    def _answer(self, seq: int, result=None, error: Optional[FlatlandError] = None) -> bool:
        future = self._answers.get(seq)
        if future is None or future.done():
            return False
        if error is not None:
            future.set_exception(error)
        else:
            future.set_result(result)
        return True

    def _dispatch(self, message: v1.ServerMessage) -> None:
        body = message.WhichOneof("body")
        if body == "hello":
            if not self._hello.done():
                self._hello.set_result(message.hello)
        elif body == "robot_state":
            self.robot_state = message.robot_state
            self._robot_states.publish(message.robot_state)
        elif body == "plan":
            plan = message.plan
            if plan.segments or plan.request_seq == 0:
                self.plan = plan
            self._plans.publish(plan)
            self._answer(plan.request_seq, plan)
        elif body == "stats":
            self.stats = message.stats
            self._stats.publish(message.stats)
        elif body == "camera_image":
            self.camera_image = message.camera_image
            self._camera_images.publish(message.camera_image)
        elif body == "map_delta":
            if not message.map_delta.more_follows:
                self.map_version = message.map_delta.to_version
        elif body == "error":
            error = FlatlandError.of(message.error)
            if not self._answer(message.error.request_seq, error=error):
                self.errors.append(error)

    def _fail_waiting(self, why: str) -> None:
        for future in self._answers.values():
            if not future.done():
                future.set_exception(FlatlandError("UNAVAILABLE", why))
        for stream in (self._robot_states, self._plans, self._stats, self._camera_images):
            stream.end()
