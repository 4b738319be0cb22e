"""The errors the server answers with, and a link that failed."""

from ._proto import flatland_pb2 as v1


class FlatlandError(Exception):
    """A request the server refused (its ``Error``), or an HTTP request that failed.

    ``code`` is the ``Error.Code`` name without its prefix (``"INVALID_ARGUMENT"``, ...) or,
    for HTTP, the status (``"HTTP 422"``); ``message`` names what was wrong.
    """

    def __init__(self, code: str, message: str):
        super().__init__(f"{code}: {message}")
        self.code = code
        self.message = message

    @classmethod
    def of(cls, error: "v1.Error") -> "FlatlandError":
        name = v1.Error.Code.Name(error.code).removeprefix("CODE_")
        return cls(name, error.message)
