"""Flatland's Python client: ``Client`` for viewers, operators and scripts, ``RobotLink``
for a robot or a bridge to one, and the protocol's messages as ``v1``
(docs/protocol.md)."""

from ._proto import flatland_pb2 as v1
from .client import Client
from .errors import FlatlandError
from .robot_link import RobotLink

__all__ = ["Client", "FlatlandError", "RobotLink", "v1"]
__version__ = "0.1.0"
