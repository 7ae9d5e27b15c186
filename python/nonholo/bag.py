"""Runs as ROS 2 bags in MCAP storage, for Foxglove, RViz and ``ros2 bag``: standard message
types serialized (CDR) and written by ``rosbags``, stamped with simulation time.

Topics of a navigation run (:class:`nonholo.NavResult`):

- ``/map``, ``/map/inflated`` (nav_msgs/OccupancyGrid): the map, and its inflation by the
  robot's radius and margin, again each time an obstacle appears;
- ``/plan`` (nav_msgs/Path): each plan when it was made, ``/plan/reason`` (std_msgs/String) why;
- ``/obstacles`` (visualization_msgs/MarkerArray): cylinders, each from the time it appears;
- and those of every run below.

Topics of every run (also :class:`nonholo.SimResult`): ``/odom`` (nav_msgs/Odometry, the true
state), ``/odom/estimate`` (what the controller measured), ``/cmd_vel`` (geometry_msgs/Twist,
commanded), ``/cmd_vel/applied`` (the motion input: limited, plus the input noise), ``/tf``
(map → odom, identity; odom → base_link, the true pose), ``/reference``
(geometry_msgs/PoseStamped, while a reference is tracked), ``/mode`` (std_msgs/String, at
each change) and, in the periods where the controller ran an optimization (the MPC's QP),
``/diagnostics`` (diagnostic_msgs/DiagnosticArray: OK where it was solved, WARN where it was not
(stopped by its budget, infeasible); the message is the solver's status, the iterations a value).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from nonholo.errors import InvalidInputError
from nonholo.files import bag_folder
from nonholo.maps import Map
from nonholo.nav import NavResult
from nonholo.sim import SimResult

LATEST = 2**31 - 1
"""The latest time a ROS 2 stamp holds [s] (builtin_interfaces/Time's sec is an int32)."""


def nanoseconds(t: float) -> int:
    """Time ``t`` [s] ≥ 0 in whole nanoseconds, as the bag's log time and every stamp take it."""
    if not 0.0 <= t <= LATEST:
        raise InvalidInputError(f"a message at t={t!r} s cannot be stamped: a ROS 2 bag holds times in [0, {LATEST}] s")
    return round(t * 1e9)


def bag_writer() -> tuple[Any, Any, Any]:
    try:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise ImportError('writing ROS 2 bags needs rosbags: pip install "nonholo[ros]"') from None
    return Writer, StoragePlugin, get_typestore(Stores.ROS2_HUMBLE)


class _Messages:
    """Builds messages of the ROS 2 (Humble) types, stamped with simulation time."""

    def __init__(self, typestore: Any) -> None:
        self.store = typestore

    def make(self, kind: str, /, **fields: Any) -> Any:
        """A message of type ``kind`` (e.g. 'nav_msgs/msg/Path'): ``fields``, and the type's
        zero value for the others."""
        cls = self.store.types[kind]
        values = {}
        for field in dataclasses.fields(cls):
            if field.name in fields:
                values[field.name] = fields[field.name]
            elif not str(field.type).startswith("ClassVar"):
                values[field.name] = self._zero(str(field.type))
        return cls(**values)

    def _zero(self, kind: str) -> Any:
        if kind.startswith("list["):
            return []
        if "ndarray" in kind:
            dtype = kind.rsplit("np.", 1)[-1].rstrip("]")
            return np.zeros(0, dtype=getattr(np, dtype, np.uint8))
        simple = {"str": "", "int": 0, "float": 0.0, "bool": False}
        if kind in simple:
            return simple[kind]
        return self.make(kind.replace("__", "/"))

    def stamp(self, t: float) -> Any:
        sec, nanosec = divmod(nanoseconds(t), 1_000_000_000)
        return self.make("builtin_interfaces/msg/Time", sec=sec, nanosec=nanosec)

    def header(self, t: float, frame: str) -> Any:
        return self.make("std_msgs/msg/Header", stamp=self.stamp(t), frame_id=frame)

    def pose(self, x: float, y: float, theta: float) -> Any:
        return self.make("geometry_msgs/msg/Pose", position=self.make("geometry_msgs/msg/Point", x=x, y=y, z=0.0),
                         orientation=self.make("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=math.sin(theta / 2),
                                               w=math.cos(theta / 2)))

    def twist(self, v: float, omega: float) -> Any:
        vector = "geometry_msgs/msg/Vector3"
        return self.make("geometry_msgs/msg/Twist", linear=self.make(vector, x=v, y=0.0, z=0.0),
                         angular=self.make(vector, x=0.0, y=0.0, z=omega))

    def odometry(self, t: float, state: np.ndarray, omega: float) -> Any:
        x, y, theta, v = (float(s) for s in state)
        return self.make(
            "nav_msgs/msg/Odometry", header=self.header(t, "odom"), child_frame_id="base_link",
            pose=self.make("geometry_msgs/msg/PoseWithCovariance", pose=self.pose(x, y, theta),
                           covariance=np.zeros(36)),
            twist=self.make("geometry_msgs/msg/TwistWithCovariance", twist=self.twist(v, omega), covariance=np.zeros(36)),
        )

    def transform(self, t: float, parent: str, child: str, x: float, y: float, theta: float) -> Any:
        return self.make(
            "geometry_msgs/msg/TransformStamped", header=self.header(t, parent), child_frame_id=child,
            transform=self.make("geometry_msgs/msg/Transform",
                                translation=self.make("geometry_msgs/msg/Vector3", x=x, y=y, z=0.0),
                                rotation=self.pose(0.0, 0.0, theta).orientation),
        )

    def grid(self, t: float, grid: Map) -> Any:
        height, width = grid.cells().shape
        x, y, yaw = grid.origin
        info = self.make("nav_msgs/msg/MapMetaData", map_load_time=self.stamp(t), resolution=grid.resolution,
                         width=width, height=height, origin=self.pose(x, y, yaw))
        return self.make("nav_msgs/msg/OccupancyGrid", header=self.header(t, "map"), info=info,
                         data=grid.occupancy().reshape(-1).astype(np.int8))

    def string(self, text: str) -> Any:
        return self.make("std_msgs/msg/String", data=text)


Message = tuple[str, str, float, Any]
"""(topic, type, time [s], message)."""


def _run_messages(m: _Messages, run: NavResult | SimResult, measured: np.ndarray,
                  reference: np.ndarray | None) -> Iterator[Message]:
    """The topics every run has, period by period; ``measured`` is what the controller acted on,
    ``reference`` the pose tracked (NaN or None where none is)."""
    states, commands, applied, modes = run.states, run.commands, run.applied, run.modes
    previous = None
    for k, tk in enumerate(run.t.tolist()):
        yield "/odom", "nav_msgs/msg/Odometry", tk, m.odometry(tk, states[k], float(applied[k, 1]))
        yield "/odom/estimate", "nav_msgs/msg/Odometry", tk, m.odometry(tk, measured[k], float(commands[k, 1]))
        yield "/cmd_vel", "geometry_msgs/msg/Twist", tk, m.twist(float(commands[k, 0]), float(commands[k, 1]))
        yield "/cmd_vel/applied", "geometry_msgs/msg/Twist", tk, m.twist(float(applied[k, 0]), float(applied[k, 1]))
        x, y, theta = (float(s) for s in states[k, :3])
        yield "/tf", "tf2_msgs/msg/TFMessage", tk, m.make("tf2_msgs/msg/TFMessage", transforms=[
            m.transform(tk, "map", "odom", 0.0, 0.0, 0.0), m.transform(tk, "odom", "base_link", x, y, theta)])
        if reference is not None and np.all(np.isfinite(reference[k])):
            rx, ry, rtheta = (float(r) for r in reference[k])
            yield "/reference", "geometry_msgs/msg/PoseStamped", tk, m.make(
                "geometry_msgs/msg/PoseStamped", header=m.header(tk, "map"), pose=m.pose(rx, ry, rtheta))
        if modes[k] != previous:
            previous = modes[k]
            yield "/mode", "std_msgs/msg/String", tk, m.string(modes[k])
        if run.solver_status[k]:
            status = m.make("diagnostic_msgs/msg/DiagnosticStatus", level=1 if run.solver_failed[k] else 0,
                            name="nonholo: tracker optimization", message=run.solver_status[k],
                            values=[m.make("diagnostic_msgs/msg/KeyValue", key="iterations",
                                           value=str(int(run.solver_iterations[k])))])
            yield "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", tk, m.make(
                "diagnostic_msgs/msg/DiagnosticArray", header=m.header(tk, "base_link"), status=[status])


def _navigation_messages(m: _Messages, result: NavResult) -> Iterator[Message]:
    s = result.scenario
    appear = sorted({0.0, *(o.t for o in s.obstacles if o.t <= result.t[-1])})
    inflation = s.robot.radius + s.margin
    for t in appear:
        shown = s.map.with_obstacles([o for o in s.obstacles if o.t <= t])
        grid = shown.grid
        yield "/map", "nav_msgs/msg/OccupancyGrid", t, m.grid(t, shown)
        yield "/map/inflated", "nav_msgs/msg/OccupancyGrid", t, m.grid(t, Map(grid=grid.inflated(inflation), source=""))
        if t > 0.0 or any(o.t <= 0.0 for o in s.obstacles):
            markers = [m.make("visualization_msgs/msg/Marker", header=m.header(t, "map"), ns="obstacles", id=i, type=3,
                              action=0, pose=m.pose(o.x, o.y, 0.0),
                              scale=m.make("geometry_msgs/msg/Vector3", x=2 * o.radius, y=2 * o.radius, z=0.5),
                              color=m.make("std_msgs/msg/ColorRGBA", r=0.9, g=0.3, b=0.1, a=0.8))
                       for i, o in enumerate(s.obstacles) if o.t <= t]
            yield "/obstacles", "visualization_msgs/msg/MarkerArray", t, m.make("visualization_msgs/msg/MarkerArray",
                                                                                markers=markers)
    for plan in result.plans:
        samples = plan.samples()
        poses = [m.make("geometry_msgs/msg/PoseStamped", header=m.header(plan.t, "map"), pose=m.pose(x, y, theta))
                 for x, y, theta in zip(samples.x.tolist(), samples.y.tolist(), samples.theta.tolist(), strict=True)]
        yield "/plan", "nav_msgs/msg/Path", plan.t, m.make("nav_msgs/msg/Path", header=m.header(plan.t, "map"),
                                                            poses=poses)
        yield "/plan/reason", "std_msgs/msg/String", plan.t, m.string(plan.reason)
    yield from _run_messages(m, result, result.estimates, result.reference)


def write_bag(result: NavResult | SimResult, path: str | Path, *, overwrite: bool = False) -> Path:
    """Writes ``result`` as a ROS 2 bag: the folder ``path`` with ``metadata.yaml`` and one
    MCAP file (open the .mcap in Foxglove; ``ros2 bag info path``); returns the MCAP file."""
    Writer, StoragePlugin, typestore = bag_writer()
    m = _Messages(typestore)
    if isinstance(result, NavResult):
        messages = _navigation_messages(m, result)
    else:
        reference = None if result.reference is None else result.reference.pose
        messages = _run_messages(m, result, result.measured, reference)
    ordered = sorted(messages, key=lambda message: message[2])  # stable: the order within a time is kept
    path = bag_folder(path, overwrite=overwrite)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections: dict[str, Any] = {}
        for topic, kind, t, message in ordered:
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, kind, typestore=typestore)
            writer.write(connections[topic], nanoseconds(t), typestore.serialize_cdr(message, kind))
    return next(path.glob("*.mcap"))


__all__ = ["bag_writer", "write_bag"]
