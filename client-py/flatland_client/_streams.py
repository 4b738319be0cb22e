"""Fan-out of a stream of messages to any number of async iterators."""

import asyncio
from typing import AsyncIterator, List

_END = object()


class Broadcast:
    """Each listener gets every message published after it started listening; one that
    falls ``depth`` behind loses the oldest (the newest state is what matters)."""

    def __init__(self, depth: int = 64):
        self._depth = depth
        self._queues: List[asyncio.Queue] = []
        self._ended = False

    def publish(self, message) -> None:
        for queue in self._queues:
            if queue.full():
                queue.get_nowait()
            queue.put_nowait(message)

    def end(self) -> None:
        self._ended = True
        for queue in self._queues:
            if queue.full():
                queue.get_nowait()
            queue.put_nowait(_END)

    async def listen(self) -> AsyncIterator:
        queue: asyncio.Queue = asyncio.Queue(self._depth)
        self._queues.append(queue)
        try:
            while not self._ended or not queue.empty():
                message = await queue.get()
                if message is _END:
                    return
                yield message
        finally:
            self._queues.remove(queue)
