"""Starts flatland-server for the tests (FLATLAND_SERVER, else build/release's), on a free
port, and stops it; the log is in FLATLAND_TEST_LOGS (else the system's temp folder)."""

import os
import pathlib
import re
import subprocess
import tempfile
import time
import urllib.request
import json

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("FLATLAND_SOURCE_DIR",
                                         pathlib.Path(__file__).resolve().parents[2]))
SERVER = pathlib.Path(os.environ.get("FLATLAND_SERVER",
                                     SOURCE_DIR / "build" / "release" / "bin" / "flatland-server"))
DATA_DIR = pathlib.Path(os.environ.get("FLATLAND_DATA", SOURCE_DIR.parent / "shared" / "data"))
SEVEN_SCENES = DATA_DIR / "rgbd" / "7scenes-redkitchen-dev"
LOG_DIR = pathlib.Path(os.environ.get("FLATLAND_TEST_LOGS", tempfile.gettempdir()))
CONTROL_TOKEN, ROBOT_TOKEN = "driver", "robot-secret"


class Server:
    def __init__(self, name: str, args):
        self.log = LOG_DIR / f"server_py_{name}.log"
        with open(self.log, "wb") as log:
            self.process = subprocess.Popen(
                [str(SERVER), "--set", "service.port=0",
                 "--set", f"planning.robot_profile={SOURCE_DIR / 'config/robots/rhex.yaml'}",
                 "--set", f"service.control_token={CONTROL_TOKEN}", *args],
                stdout=subprocess.DEVNULL, stderr=log)
        self.port = 0
        deadline = time.monotonic() + 30
        while not self.port and time.monotonic() < deadline and self.process.poll() is None:
            match = re.search(r"serving on http://127\.0\.0\.1:(\d+)/", self.log.read_text())
            if match:
                self.port = int(match.group(1))
            else:
                time.sleep(0.05)
        if not self.port:
            self.stop()
            raise RuntimeError(f"{SERVER} did not start: see {self.log}")
        self.ws_url = f"ws://127.0.0.1:{self.port}/ws"
        self.robot_url = f"ws://127.0.0.1:{self.port}/robot"

    def status(self) -> dict:
        with urllib.request.urlopen(f"http://127.0.0.1:{self.port}/api/v1/status") as answer:
            return json.loads(answer.read())

    def wait_for(self, condition, timeout_s: float = 120) -> dict:
        """Polls the status until ``condition(status)``; the last status."""
        deadline = time.monotonic() + timeout_s
        status = self.status()
        while not condition(status) and time.monotonic() < deadline:
            time.sleep(0.1)
            status = self.status()
        return status

    def stop(self) -> int:
        self.process.terminate()
        return self.process.wait(30)


@pytest.fixture(scope="module")
def flat_server():
    """A server that mapped 90 frames of the synthetic world `flat` (a recording: plans are
    shown, not executed), losing none on a busy machine."""
    server = Server("flat", ["--set", "source.uri=synthetic:flat", "--max-frames", "90",
                             "--set", "source.realtime=false"])
    server.wait_for(lambda s: s["frames_processed"] >= 90)
    yield server
    assert server.stop() == 0, f"the server did not stop cleanly: see {server.log}"


@pytest.fixture
def robot_server(request):
    """A server waiting for a robot on /robot (a fresh one per test), lossless: a robot that
    pushes faster than it maps is held back instead of losing frames."""
    server = Server(request.node.name, ["--source", "robot",
                                        "--set", f"service.robot_token={ROBOT_TOKEN}",
                                        "--set", "source.realtime=false"])
    yield server
    assert server.stop() == 0, f"the server did not stop cleanly: see {server.log}"


def needs_seven_scenes():
    if not (SEVEN_SCENES / "frame-000000.color.jpg").exists():
        pytest.skip(f"real data: no 7-Scenes frames in {SEVEN_SCENES} (set FLATLAND_DATA)")
