"""Recorded frames as a robot would push them: the reference for writing a bridge."""

import math
import pathlib
import re
from typing import Iterator, List, Sequence, Tuple

from ._proto import flatland_pb2 as v1

SEVEN_SCENES_RATE_HZ = 30  # Kinect v1; the dataset has no timestamps
SEVEN_SCENES_DEPTH_SCALE_M = 0.001  # 16-bit depth in millimetres


def quaternion_of(r: Sequence[Sequence[float]]) -> Tuple[float, float, float, float]:
    """(w, x, y, z) of a 3x3 rotation matrix (Shepperd's method: stable near every angle)."""
    trace = r[0][0] + r[1][1] + r[2][2]
    if trace > 0:
        s = 2 * math.sqrt(1 + trace)
        return (s / 4, (r[2][1] - r[1][2]) / s, (r[0][2] - r[2][0]) / s, (r[1][0] - r[0][1]) / s)
    i = max(range(3), key=lambda k: r[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2 * math.sqrt(1 + r[i][i] - r[j][j] - r[k][k])
    q = [0.0, 0.0, 0.0, 0.0]
    q[0] = (r[k][j] - r[j][k]) / s
    q[1 + i] = s / 4
    q[1 + j] = (r[j][i] + r[i][j]) / s
    q[1 + k] = (r[k][i] + r[i][k]) / s
    return tuple(q)


def pose_of(matrix: List[List[float]]) -> v1.PoseMsg:
    """A PoseMsg of a 4x4 homogeneous transform."""
    pose = v1.PoseMsg()
    pose.translation.x, pose.translation.y, pose.translation.z = (matrix[i][3] for i in range(3))
    w, x, y, z = quaternion_of([row[:3] for row in matrix[:3]])
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z = (
        w / norm, x / norm, y / norm, z / norm)
    return pose


def _matrix(path: pathlib.Path, rows: int) -> List[List[float]]:
    values = [[float(v) for v in line.split()] for line in path.read_text().splitlines()
              if line.strip()]
    if len(values) != rows or any(len(row) != rows for row in values):
        raise ValueError(f"{path}: expected a {rows}x{rows} matrix")
    return values


def seven_scenes(folder, name: str = "7scenes") -> Tuple[v1.SensorInfo, Iterator[v1.SensorFrame]]:
    """A 7-Scenes sequence folder (frame-NNNNNN.color.jpg|png, .depth.png, .pose.txt and
    camera-intrinsics.txt): its SensorInfo (RGB-D, with ground truth) and its frames, the
    images as recorded (the colour JPEG or PNG, the 16-bit depth PNG in millimetres)."""
    folder = pathlib.Path(folder)
    frames = sorted((int(m.group(1)), p) for p in folder.iterdir()
                    if (m := re.fullmatch(r"frame-(\d+)\.color\.(jpg|png)", p.name)))
    if not frames:
        raise FileNotFoundError(f"7scenes: no frame-N.color.png/jpg in {folder}")
    info = v1.SensorInfo(robot_name=name, depth_scale_m=SEVEN_SCENES_DEPTH_SCALE_M,
                         frame_rate_hz=SEVEN_SCENES_RATE_HZ)
    info.camera.width, info.camera.height = 640, 480
    intrinsics = folder / "camera-intrinsics.txt"
    k = _matrix(intrinsics, 3) if intrinsics.exists() else [[585, 0, 320], [0, 585, 240]]
    info.camera.fx, info.camera.fy, info.camera.cx, info.camera.cy = (
        k[0][0], k[1][1], k[0][2], k[1][2])
    info.ground_truth_gravity.z = -1

    def read() -> Iterator[v1.SensorFrame]:
        for number, color in frames:
            stem = color.name[:color.name.index(".color")]
            frame = v1.SensorFrame(timestamp_s=number / SEVEN_SCENES_RATE_HZ,
                                   color=color.read_bytes(),
                                   depth=(folder / f"{stem}.depth.png").read_bytes())
            frame.ground_truth_t_w_c.CopyFrom(pose_of(_matrix(folder / f"{stem}.pose.txt", 4)))
            yield frame

    return info, read()
