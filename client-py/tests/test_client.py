"""flatland_client.Client against a real server that mapped the synthetic world `flat`: the
ground truth is flat ground at z = 0 everywhere the camera looked."""

import asyncio
import csv
import math
import os
import subprocess
import sys

import pytest

from conftest import CONTROL_TOKEN, SOURCE_DIR
from flatland_client import Client, FlatlandError, v1


def run(coroutine):
    return asyncio.run(asyncio.wait_for(coroutine, 120))


async def first(stream):
    async for item in stream:
        return item
    raise AssertionError("the stream ended")


def test_hello_status_and_streams(flat_server):
    async def check():
        async with await Client.connect(flat_server.ws_url) as client:
            assert client.hello.protocol == "flatland.v1"
            assert "plan" in client.hello.capabilities
            status = await client.status()
            assert status["frames_processed"] >= 90
            state = await asyncio.wait_for(first(client.robot_states()), 10)
            assert state.robot_link == v1.ROBOT_LINK_NONE  # a recording
            stats = await asyncio.wait_for(first(client.stats_stream()), 10)
            assert stats.polygons == status["map"]["polygons"] > 0
    run(check())


def test_a_plan_over_flat_ground_reaches_the_goal(flat_server):
    async def check():
        async with await Client.connect(flat_server.ws_url, subscribe=False) as client:
            plan = await client.request_plan([2.0, 0.5, 0.0], aggressiveness=0.5)
            assert plan.status == v1.PLAN_STATUS_SOLVED, plan.message
            end = plan.segments[-1].waypoints[-1]
            assert math.hypot(end.x - 2.0, end.y - 0.5) < 0.25
            for segment in plan.segments:  # flat ground: every waypoint on it
                assert all(abs(w.z) < 0.05 for w in segment.waypoints)
            assert plan.plan_id > 0
            # The REST endpoint plans the same request with the same answer.
            rest = await client.plan_json(goal=[2.0, 0.5, 0.0], aggressiveness=0.5)
            assert rest["status"] == "solved"
            assert rest["cost"] == pytest.approx(plan.total_cost, rel=1e-6)
            line = await client.plan_json(direction=[1, 0], aggressiveness=0.5)
            assert line["segments"], line
    run(check())


def test_bad_requests_name_what_was_wrong(flat_server):
    async def check():
        async with await Client.connect(flat_server.ws_url, subscribe=False) as client:
            with pytest.raises(ValueError, match="three finite numbers"):
                await client.request_plan([1.0, float("nan"), 0.0])
            with pytest.raises(FlatlandError) as far:
                await client.plan_json(goal=[100.0, 0.0, 0.0])
            assert far.value.code == "HTTP 422" and "goal" in far.value.message
            with pytest.raises(FlatlandError) as unknown:
                await client.plan_json(goal=[1.0, 0.0, 0.0], wheels=4)
            assert unknown.value.code == "HTTP 400" and "wheels" in unknown.value.message
            with pytest.raises(ValueError, match="map format"):
                await client.export_map("obj")
            # A wrong control token is refused, naming why; the connection goes on.
            seq = await client.teleop("not-the-token", direction_rad=0.0)
            with pytest.raises(FlatlandError) as refused:
                await client.wait_for_plan(seq)
            assert refused.value.code == "PERMISSION_DENIED", refused.value
            assert (await client.request_plan([1.0, 0.0, 0.0])).segments
    run(check())


def test_teleop_with_the_control_token_is_answered_by_a_plan(flat_server):
    async def check():
        async with await Client.connect(flat_server.ws_url, subscribe=False) as client:
            seq = await client.teleop(CONTROL_TOKEN, point_target=[1.5, 0.0, 0.0],
                                      aggressiveness=0.5)
            plan = await client.wait_for_plan(seq)
            assert plan.segments and plan.request_seq == seq
            await client.teleop(CONTROL_TOKEN, stop=True)
    run(check())


def test_map_files(flat_server):
    async def check():
        async with await Client.connect(flat_server.ws_url, subscribe=False) as client:
            polygons = (await client.status())["map"]["polygons"]
            ply = await client.export_map("ply")
            header = ply[:ply.index(b"end_header")].decode()
            assert header.startswith("ply") and "element vertex" in header
            assert int(header.split("element vertex ")[1].split()[0]) >= 3 * polygons
            assert (await client.export_map("glb"))[:4] == b"glTF"
            assert len(await client.export_map("flmap")) > 0
    run(check())


def test_the_plan_goals_example_writes_a_row_per_goal(flat_server, tmp_path):
    out = tmp_path / "plans.csv"
    subprocess.run([sys.executable, str(SOURCE_DIR / "client-py/examples/plan_goals.py"),
                    "--url", flat_server.ws_url, "--goals", "2,0,0;1.5,0.5,0;40,0,0",
                    "-o", str(out)], check=True, env=os.environ)
    rows = list(csv.DictReader(out.open()))
    assert [r["goal_x"] for r in rows] == ["2.0", "1.5", "40.0"]
    assert rows[0]["status"] == "solved" and float(rows[0]["length_m"]) > 0
    assert rows[2]["status"] != "solved", "a goal 40 m out on 90 frames of map"
