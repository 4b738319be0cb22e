#!/usr/bin/env python3
"""Asks the server for a plan to each goal of a list and writes one CSV row per goal.

    plan_goals.py --url ws://127.0.0.1:8080/ws --goals "2,0,0;4,1,0" -o plans.csv
    plan_goals.py --goals-file goals.txt --aggressiveness 0.3    # one "x,y,z" per line
"""

import argparse
import asyncio
import csv
import sys

from flatland_client import Client, FlatlandError, v1

COLUMNS = ["goal_x", "goal_y", "goal_z", "status", "message", "cost", "planning_ms",
           "length_m", "end_x", "end_y", "end_z", "gaits"]


def parse_goals(text: str):
    goals = []
    for item in filter(None, (part.strip() for part in text.replace("\n", ";").split(";"))):
        values = [float(v) for v in item.split(",")]
        if len(values) != 3:
            raise ValueError(f"goal {item!r}: x,y,z")
        goals.append(values)
    return goals


def row_of(goal, plan: v1.Plan) -> dict:
    row = dict(zip(COLUMNS[:3], goal), status=v1.PlanStatus.Name(plan.status).removeprefix(
        "PLAN_STATUS_").lower(), message=plan.message, cost=round(plan.total_cost, 4),
        planning_ms=round(plan.planning_time_ms, 2),
        length_m=round(sum(s.length_m for s in plan.segments), 3),
        gaits=" ".join(v1.Gait.Name(s.gait).removeprefix("GAIT_").lower()
                       for s in plan.segments))
    if plan.segments and plan.segments[-1].waypoints:
        end = plan.segments[-1].waypoints[-1]
        row.update(end_x=round(end.x, 3), end_y=round(end.y, 3), end_z=round(end.z, 3))
    return row


async def main(args) -> int:
    goals = parse_goals(open(args.goals_file).read() if args.goals_file else args.goals)
    out = open(args.output, "w", newline="") if args.output != "-" else sys.stdout
    writer = csv.DictWriter(out, COLUMNS)
    writer.writeheader()
    failures = 0
    async with await Client.connect(args.url, token=args.token, ca_file=args.ca_file,
                                    subscribe=False) as client:
        for goal in goals:
            try:
                plan = await client.request_plan(goal, aggressiveness=args.aggressiveness)
                writer.writerow(row_of(goal, plan))
            except FlatlandError as error:
                failures += 1
                writer.writerow(dict(zip(COLUMNS[:3], goal), status="refused",
                                     message=str(error)))
    if out is not sys.stdout:
        out.close()
    return 1 if failures == len(goals) else 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", default="ws://127.0.0.1:8080/ws")
    parser.add_argument("--token", help="the server's view token, if it has one")
    parser.add_argument("--ca-file", help="CA certificate for wss://")
    goals = parser.add_mutually_exclusive_group(required=True)
    goals.add_argument("--goals", help='"x,y,z;x,y,z;..." in W, metres')
    goals.add_argument("--goals-file", help="one x,y,z per line")
    parser.add_argument("--aggressiveness", type=float, default=0.5)
    parser.add_argument("-o", "--output", default="-", help="CSV file (default: stdout)")
    sys.exit(asyncio.run(main(parser.parse_args())))
