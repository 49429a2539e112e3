"""Where a joint goes between two parts: its frame from a picked axis or point.

A designer picks the hinge or slider axis (an edge) or the ball centre (a
vertex) and the two parts. The joint's frame is then fixed so that its B side
faces part B: the hinge's B leaf (local +x), the slider's plate (local +z),
the ball's pin (local +z) point from the axis towards part B's centre.
"""

from __future__ import annotations

from dataclasses import dataclass

import build123d as bd
import numpy as np

Vector3 = tuple[float, float, float]


@dataclass(frozen=True)
class JointPlacement:
    """A right-handed frame: ``origin`` (mm) and unit axes ``x_dir``, ``y_dir``, ``z_dir``."""

    origin: Vector3
    x_dir: Vector3
    y_dir: Vector3
    z_dir: Vector3

    def location(self) -> bd.Location:
        """The build123d location that maps joint coordinates to the world."""
        return bd.Location(bd.Plane(self.origin, x_dir=self.x_dir, z_dir=self.z_dir))

    def matrix(self) -> list[list[float]]:
        """4x4 row-major homogeneous matrix (rotation columns = axes, last column = origin)."""
        columns = np.column_stack([self.x_dir, self.y_dir, self.z_dir, self.origin])
        return np.vstack([columns, [0.0, 0.0, 0.0, 1.0]]).tolist()


def _unit(vector: np.ndarray, what: str) -> np.ndarray:
    length = float(np.linalg.norm(vector))
    if not np.isfinite(length) or length < 1e-9:
        raise ValueError(f"{what}: must be a non-zero, finite vector, got {vector.tolist()}")
    return vector / length


def _any_perpendicular(direction: np.ndarray) -> np.ndarray:
    helper = np.eye(3)[int(np.argmin(np.abs(direction)))]
    return _unit(np.cross(direction, helper), "perpendicular")


def _towards(origin: np.ndarray, axis: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Unit vector perpendicular to ``axis`` from ``origin`` towards ``target``."""
    offset = target - origin
    across = offset - np.dot(offset, axis) * axis
    if np.linalg.norm(across) < 1e-9:
        return _any_perpendicular(axis)
    return _unit(across, "direction towards part B")


def place_joint(joint_name: str, origin: Vector3, axis: Vector3 | None, part_b_centre: Vector3) -> JointPlacement:
    """Frame of a joint at a picked axis or point, its B side towards part B.

    Parameters
    ----------
    joint_name : {"hinge", "slider", "ball_socket"}
    origin : (3,) float, mm
        A point of the hinge or slider axis (an edge's midpoint), or the ball centre.
    axis : (3,) float or None
        Direction of the hinge axis or the slider travel; ignored for the ball.
    part_b_centre : (3,) float, mm
        Centre of mass of part B.

    Raises
    ------
    ValueError
        Unknown joint, or a hinge or slider without an axis, or part B's
        centre at the ball centre.
    """
    point, target = np.asarray(origin, float), np.asarray(part_b_centre, float)
    if joint_name == "ball_socket":
        z_dir = _unit(target - point, "ball centre to part B")
        x_dir = _any_perpendicular(z_dir)
    elif joint_name in ("hinge", "slider"):
        if axis is None:
            raise ValueError(f"{joint_name}: needs an axis (pick an edge)")
        direction = _unit(np.asarray(axis, float), "axis")
        towards_b = _towards(point, direction, target)
        if joint_name == "hinge":  # axis = local z, B's leaf along local +x
            z_dir, x_dir = direction, towards_b
        else:  # travel = local x, B's plate along local +z
            x_dir, z_dir = direction, towards_b
    else:
        raise ValueError(f"joint_name = {joint_name!r}: must be 'hinge', 'slider' or 'ball_socket'")
    y_dir = np.cross(z_dir, x_dir)
    as_tuple = lambda vector: tuple(float(component) for component in vector)  # noqa: E731
    return JointPlacement(as_tuple(point), as_tuple(x_dir), as_tuple(y_dir), as_tuple(z_dir))
