"""The server's HTTP API (JSON status and plans, map files), off the event loop."""

import asyncio
import json
import urllib.error
import urllib.parse
import urllib.request
from typing import Optional

from ._connection import auth_headers, ssl_context
from .errors import FlatlandError


def http_base(url: str) -> str:
    """http(s)://HOST:PORT of a ws(s):// or http(s):// URL."""
    parts = urllib.parse.urlsplit(url)
    scheme = {"ws": "http", "wss": "https"}.get(parts.scheme, parts.scheme)
    return f"{scheme}://{parts.netloc}"


class Http:
    def __init__(self, url: str, token: Optional[str], ca_file: Optional[str],
                 timeout_s: float = 30):
        self._base = http_base(url)
        self._headers = auth_headers(token)
        self._ssl = ssl_context(self._base, ca_file)
        self._timeout_s = timeout_s

    async def get(self, path: str) -> bytes:
        return await asyncio.to_thread(self._request, "GET", path, None)

    async def post_json(self, path: str, body: dict) -> dict:
        data = await asyncio.to_thread(self._request, "POST", path,
                                       json.dumps(body).encode())
        return json.loads(data)

    def _request(self, method: str, path: str, body: Optional[bytes]) -> bytes:
        headers = dict(self._headers)
        if body is not None:
            headers["Content-Type"] = "application/json"
        request = urllib.request.Request(self._base + path, data=body, method=method,
                                         headers=headers)
        try:
            with urllib.request.urlopen(request, timeout=self._timeout_s,
                                        context=self._ssl) as answer:
                return answer.read()
        except urllib.error.HTTPError as error:
            text = error.read().decode(errors="replace").strip()
            try:
                text = json.loads(text).get("error", text)
            except (ValueError, AttributeError):
                pass
            raise FlatlandError(f"HTTP {error.code}", f"{method} {path}: {text}") from None
