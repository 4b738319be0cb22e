"""flatland_client.RobotLink against a real server with --source robot: the 7-Scenes dev
frames pushed as a robot would are mapped, bad frames are refused naming the field while the
link goes on, and the server's motion commands arrive."""

import asyncio
import json
import math
import os
import subprocess
import sys

import pytest

from conftest import ROBOT_TOKEN, SEVEN_SCENES, SOURCE_DIR, needs_seven_scenes
from flatland_client import FlatlandError, RobotLink, v1
from flatland_client.datasets import quaternion_of, seven_scenes


def run(coroutine):
    return asyncio.run(asyncio.wait_for(coroutine, 180))


async def wait_on_the_link(link, server, condition, timeout_s=60):
    """Polls the server's status until ``condition(status)`` while the robot reports its
    feedback every 100 ms, as a live robot does (one silent for a second is cut off)."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    status = await asyncio.to_thread(server.status)
    while not condition(status) and loop.time() < deadline:
        await link.send_feedback(v1.RobotFeedback(state=v1.RobotFeedback.STATE_IDLE))
        await asyncio.sleep(0.1)
        status = await asyncio.to_thread(server.status)
    return status


def test_quaternions_of_rotations_about_each_axis():
    for axis in range(3):
        for angle in (0.3, 2.0, math.pi - 1e-3, -2.5):
            c, s = math.cos(angle), math.sin(angle)
            r = [[1.0 if i == j else 0.0 for j in range(3)] for i in range(3)]
            a, b = (axis + 1) % 3, (axis + 2) % 3
            r[a][a], r[a][b], r[b][a], r[b][b] = c, -s, s, c
            q = quaternion_of(r)
            expected = [math.cos(angle / 2), 0, 0, 0]
            expected[1 + axis] = math.sin(angle / 2)
            sign = 1 if q[0] * expected[0] + q[1 + axis] * expected[1 + axis] > 0 else -1
            assert [sign * v for v in q] == pytest.approx(expected, abs=1e-9), (axis, angle)


def test_pushed_frames_are_mapped_and_bad_ones_refused(robot_server):
    needs_seven_scenes()

    async def check():
        info, frames = seven_scenes(SEVEN_SCENES, name="py-bridge")
        frames = [next(frames) for _ in range(40)]
        async with await RobotLink.connect(robot_server.robot_url, ROBOT_TOKEN, info) as link:
            commands = link.commands()
            for frame in frames[:30]:
                await link.push(frame)
            # Bad frames: each refused naming its field, and the link goes on.
            stale = v1.SensorFrame()
            stale.CopyFrom(frames[30])
            stale.timestamp_s = frames[0].timestamp_s
            await link.push(stale)
            broken = v1.SensorFrame()
            broken.CopyFrom(frames[30])
            broken.timestamp_s = (frames[29].timestamp_s + frames[30].timestamp_s) / 2
            broken.color = b"\xff\xd8 not a jpeg"
            await link.push(broken)
            for frame in frames[30:]:
                await link.push(frame)
            # Commands at 10 Hz: no lease holder, so every one is a stop.
            received = [await asyncio.wait_for(commands.__anext__(), 5) for _ in range(5)]
            assert all(c.stop for c in received)
            status = await wait_on_the_link(
                link, robot_server,
                lambda s: s["robot_link"]["frames_rejected"] >= 2 and s["frames_processed"] >= 40)
            link_status = status["robot_link"]
            assert link_status["state"] == "online" and link_status["robot"] == "py-bridge"
            # The stale frame is refused as it arrives, the broken one when it is decoded.
            assert link_status["frames_received"] == 41, link_status
            assert link_status["frames_rejected"] == 2, link_status
            assert link_status["frames_dropped"] == 0, link_status
            assert status["frames_processed"] == 40, status
            assert status["map"]["polygons"] > 0
            messages = [e.message for e in link.errors]
            assert any("timestamp" in m for m in messages), messages
            assert any("sensor_frame.color" in m for m in messages), messages
    run(check())


def test_one_robot_at_a_time_with_the_right_token(robot_server):
    needs_seven_scenes()

    async def check():
        info, _ = seven_scenes(SEVEN_SCENES)
        with pytest.raises(FlatlandError) as wrong:
            await RobotLink.connect(robot_server.robot_url, "guess", info)
        assert wrong.value.code == "HTTP 401"
        bad = v1.SensorInfo()
        bad.CopyFrom(info)
        bad.stereo_baseline_m = 0.12  # RGB-D and stereo at once
        with pytest.raises(FlatlandError) as refused:
            await RobotLink.connect(robot_server.robot_url, ROBOT_TOKEN, bad)
        assert "depth_scale_m" in refused.value.message, refused.value
        async with await RobotLink.connect(robot_server.robot_url, ROBOT_TOKEN, info):
            with pytest.raises(FlatlandError) as second:
                await RobotLink.connect(robot_server.robot_url, ROBOT_TOKEN, info)
            assert second.value.code == "HTTP 409"
    run(check())


def test_the_bridge_example_pushes_a_dataset(robot_server):
    needs_seven_scenes()
    done = subprocess.run(
        [sys.executable, str(SOURCE_DIR / "client-py/examples/push_dataset.py"),
         "--url", robot_server.robot_url, "--token", ROBOT_TOKEN,
         "--seven-scenes", str(SEVEN_SCENES), "--rate", "30", "--max-frames", "30"],
        check=True, capture_output=True, text=True, env=os.environ)
    summary = json.loads(done.stdout)
    assert summary["frames"] == 30 and summary["errors"] == []
    assert summary["commands"] > 0
    status = robot_server.wait_for(lambda s: s["robot_link"]["frames_received"] >= 30)
    assert status["robot_link"]["frames_received"] == 30
