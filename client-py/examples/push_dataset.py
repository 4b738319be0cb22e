#!/usr/bin/env python3
"""A robot bridge in a few lines: pushes a recorded 7-Scenes sequence over the server's robot
link as a robot would, prints the motion commands' stop reasons it got and a JSON summary.

    flatland-server --source robot --set service.robot_token=T &
    push_dataset.py --url ws://127.0.0.1:8080/robot --token T \\
        --seven-scenes ../shared/data/rgbd/7scenes-redkitchen-dev --rate 30 --max-frames 100
"""

import argparse
import asyncio
import collections
import json
import sys
import time

from flatland_client import FlatlandError, RobotLink, v1
from flatland_client.datasets import seven_scenes


async def main(args) -> int:
    info, frames = seven_scenes(args.seven_scenes, name=args.name)
    link = await RobotLink.connect(args.url, args.token, info, ca_file=args.ca_file)
    reasons = collections.Counter()

    async def watch_commands():
        async for command in link.commands():
            reasons[v1.StopReason.Name(command.stop_reason).removeprefix("STOP_REASON_")
                    if command.stop else "moving"] += 1

    watcher = asyncio.create_task(watch_commands())
    started = time.monotonic()
    pushed, uplink_bytes = 0, 0
    async with link:
        for frame in frames:
            if args.max_frames and pushed >= args.max_frames:
                break
            if args.rate > 0:  # the recording's pace, not faster
                await asyncio.sleep(max(0.0, started + pushed / args.rate - time.monotonic()))
            await link.push(frame)
            pushed += 1
            uplink_bytes += frame.ByteSize()
            feedback = v1.RobotFeedback(state=v1.RobotFeedback.STATE_IDLE)
            await link.send_feedback(feedback)
    watcher.cancel()
    summary = {"frames": pushed, "seconds": round(time.monotonic() - started, 2),
               "uplink_bytes_per_frame": uplink_bytes // max(pushed, 1),
               "commands": link.commands_received, "stop_reasons": dict(reasons),
               "errors": [str(e) for e in link.errors]}
    print(json.dumps(summary))
    return 0 if not link.errors else 1


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", default="ws://127.0.0.1:8080/robot")
    parser.add_argument("--token", required=True, help="the server's robot token")
    parser.add_argument("--ca-file", help="CA certificate for wss://")
    parser.add_argument("--seven-scenes", required=True, help="a 7-Scenes sequence folder")
    parser.add_argument("--rate", type=float, default=30, help="frames/s, 0: as fast as it can")
    parser.add_argument("--max-frames", type=int, default=0)
    parser.add_argument("--name", default="bridge")
    try:
        sys.exit(asyncio.run(main(parser.parse_args())))
    except FlatlandError as error:
        sys.exit(f"push_dataset: {error}")
