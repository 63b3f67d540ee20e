"""ROS 1 bags and ROS 2 bags (sqlite3 or MCAP storage) in and out, with ``rosbags`` (pure Python,
no ROS install; ``pip install asvrl[ros]``).

In: :func:`read_bag` turns a field log (``nav_msgs/Odometry`` for the pose and body-frame
twist, the drive command as a message with a left and a right float) into the
:class:`~asvrl.sysid.ManoeuvreLog` that :func:`asvrl.sysid.identify` reads: sampled on a uniform
grid at the control period, the odometry interpolated at each grid time (the heading unwrapped),
the command the last one sent at or before it. ROS's REP 103 frames (world x/y with z up, the body
x forward and y left, yaw counter-clockwise) are this library's, so nothing is rotated.

Out: :func:`write_bag` writes a log (a twin run, a field run re-sampled) back as such a bag, and
:func:`write_mission_bag` a search-and-capture mission as a ROS 2 MCAP bag with standard types
(``nav_msgs/Odometry`` pose, ``geometry_msgs/PoseStamped`` goals, the drive command,
``geometry_msgs/PointStamped`` detections), which Foxglove, PlotJuggler and ``ros2 bag play`` open.

Topic names and the drive message are data (:class:`BagTopics`); the defaults are the authors'
(``/local_odom``, ``/control_agent/cmd_drive`` as ``heron_msgs/Drive``). A bag is hostile input:
a missing topic, an unknown or malformed message, a non-finite value or a command outside
[-1, 1] raise ``ValueError`` naming it.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from asvrl.logs.sample import to_manoeuvre_log
from asvrl.sysid.logs import ManoeuvreLog

__all__ = ["BagTopics", "DRIVE_MSGDEF", "read_bag", "read_scans", "write_bag", "write_mission_bag"]

#: the Heron/Kingfisher drive command (``heron_msgs/Drive``): left and right in [-1, 1]
DRIVE_MSGDEF = "float32 left\nfloat32 right\n"


@dataclass(frozen=True)
class BagTopics:
    """Where a bag keeps the boat's odometry and drive command.

    Attributes:
        odometry: a ``nav_msgs/Odometry`` topic (pose in the world, twist in the body frame).
        drive: the drive command topic; ``drive_type`` its message type (ROS 2 spelling,
            ``pkg/msg/Name``), ``drive_msgdef`` its definition when the type is not a standard one
            (registered before reading or writing), ``left`` / ``right`` its two fields.
    """

    odometry: str = "/local_odom"
    drive: str = "/control_agent/cmd_drive"
    drive_type: str = "heron_msgs/msg/Drive"
    drive_msgdef: str | None = DRIVE_MSGDEF
    left: str = "left"
    right: str = "right"


def _rosbags():
    try:
        import rosbags  # noqa: F401
    except ImportError as e:  # pragma: no cover - the extra is installed by make test
        raise ImportError("reading and writing bags needs rosbags: pip install 'asvrl[ros]'") from e


def _typestore(ros1: bool, topics: BagTopics):
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_JAZZY)
    extra = {}
    if topics.drive_msgdef is not None and topics.drive_type not in ts.types:
        extra.update(get_types_from_msg(topics.drive_msgdef, topics.drive_type))
    if extra:
        ts.register(extra)
    return ts


def _yaw(q) -> float:
    """Yaw of a quaternion (x, y, z, w): rotation about z, counter-clockwise."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _stamp(msg, bag_ns: int) -> int:
    """The header stamp [ns], or the bag's receive time when the header has none."""
    st = getattr(getattr(msg, "header", None), "stamp", None)
    if st is not None:
        sec = getattr(st, "sec", None)
        nsec = getattr(st, "nanosec", getattr(st, "nsec", 0))
        if sec is not None and (sec or nsec):
            return int(sec) * 1_000_000_000 + int(nsec)
    return int(bag_ns)


_ROS1_MAGIC, _MCAP_MAGIC = b"#ROSBAG V2.0\n", b"\x89MCAP0\r\n"


def check_bag_layout(path: Path) -> None:
    """Checks a bag's own offsets and lengths against its size before a reader trusts them (a
    hostile header otherwise makes the reader seek past the end or allocate exabytes): a ROS 1
    bag's header record and ``index_pos``, every top-level MCAP record's length. ``ValueError``
    names the file, the field and its value."""
    files = [path] if path.is_file() else sorted(path.glob("*.mcap"))
    for f in files:
        size = f.stat().st_size
        with f.open("rb") as fh:
            head = fh.read(len(_ROS1_MAGIC))
            if head == _ROS1_MAGIC:
                _check_ros1(f, fh, size)
            elif head[: len(_MCAP_MAGIC)] == _MCAP_MAGIC:
                _check_mcap(f, fh, size)


def _check_ros1(f: Path, fh, size: int) -> None:
    start = len(_ROS1_MAGIC)
    (hlen,) = struct.unpack("<I", fh.read(4).ljust(4, b"\0"))
    if start + 4 + hlen > size:
        raise ValueError(f"{f.name}: the bag header record claims {hlen} bytes; the file has {size}")
    header, i = fh.read(hlen), 0
    while i + 4 <= len(header):
        (n,) = struct.unpack_from("<I", header, i)
        field = header[i + 4 : i + 4 + n]
        i += 4 + n
        if field.startswith(b"index_pos=") and len(field) == 18:
            (pos,) = struct.unpack_from("<Q", field, 10)
            if pos > size:
                raise ValueError(f"{f.name}: index_pos {pos} lies past the end of the {size}-byte file")


def _check_mcap(f: Path, fh, size: int) -> None:
    off = len(_MCAP_MAGIC)
    while off + 9 <= size - len(_MCAP_MAGIC):
        fh.seek(off)
        op, length = struct.unpack("<BQ", fh.read(9))
        if off + 9 + length > size:
            raise ValueError(f"{f.name}: an MCAP record (opcode 0x{op:02x}) at byte {off} claims {length} bytes; "
                             f"the file has {size}")  # fmt: skip
        off += 9 + length
        if op == 0x02:  # the footer: the end magic follows
            return


def _read_topics(path: Path, topics: BagTopics):
    from rosbags.highlevel import AnyReaderError

    check_bag_layout(path)
    try:
        return _read_messages(path, topics)
    except AnyReaderError as e:
        raise ValueError(f"{path.name}: not a readable bag ({e})") from e
    except (OSError, MemoryError, OverflowError, struct.error) as e:  # what a layout check cannot foresee
        raise ValueError(f"{path.name}: not a readable bag ({type(e).__name__}: {e})") from None


def _read_messages(path: Path, topics: BagTopics):
    from rosbags.highlevel import AnyReader

    ros1 = path.suffix == ".bag"
    with AnyReader([path], default_typestore=_typestore(ros1, topics)) as reader:
        have = {c.topic: c.msgtype for c in reader.connections}
        for name, want in ((topics.odometry, "nav_msgs/msg/Odometry"), (topics.drive, topics.drive_type)):
            if name not in have:
                raise ValueError(f"{path.name}: no topic {name!r}; the bag has {sorted(have)}")
            if have[name] != want:
                raise ValueError(f"{path.name}: {name!r} carries {have[name]}, expected {want}")
        odo, cmd, t_odo, t_cmd = [], [], [], []  # times in integer ns, made relative below (float s loses ns at 1e9 s)
        conns = [c for c in reader.connections if c.topic in (topics.odometry, topics.drive)]
        for conn, ns, raw in reader.messages(connections=conns):
            try:
                msg = reader.deserialize(raw, conn.msgtype)
            except Exception as e:  # noqa: BLE001 - whatever the decoder raises, the message is named
                raise ValueError(f"{path.name}: a {conn.msgtype} on {conn.topic} at {ns} ns does not decode ({e})") from e
            if conn.topic == topics.odometry:
                p, tw = msg.pose.pose, msg.twist.twist
                t_odo.append(_stamp(msg, ns))
                odo.append((p.position.x, p.position.y, _yaw(p.orientation), tw.linear.x, tw.linear.y, tw.angular.z))
            else:
                try:
                    cmd.append((float(getattr(msg, topics.left)), float(getattr(msg, topics.right))))
                    t_cmd.append(int(ns))
                except AttributeError as e:
                    raise ValueError(f"{path.name}: {conn.msgtype} has no field {e.name!r}") from None
    ref = min(t_odo + t_cmd) if (t_odo or t_cmd) else 0
    rel = lambda ts: (np.asarray(ts, dtype=np.int64) - ref).astype(float)[:, None] * 1e-9  # noqa: E731
    return (np.hstack([rel(t_odo), np.asarray(odo, dtype=float).reshape(-1, 6)]),
            np.hstack([rel(t_cmd), np.asarray(cmd, dtype=float).reshape(-1, 2)]))  # fmt: skip


def read_bag(path: str | Path, topics: BagTopics = BagTopics(), period: float | None = None) -> ManoeuvreLog:
    """A :class:`~asvrl.sysid.ManoeuvreLog` from a ROS 1 bag (``.bag``) or a ROS 2 bag directory
    (sqlite3 or MCAP storage; a single ``.mcap`` file works too).

    ``period``: the log's control period [s] (default: the median interval of the drive
    commands). The grid runs from the first time both streams have a value to the last odometry
    message."""
    _rosbags()
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"bag not found: {path}")
    odo, cmd = _read_topics(path, topics)
    return to_manoeuvre_log(path.name, odo, cmd, period, streams=(topics.odometry, topics.drive))


def _odometry(ts, t: float, pose, velocity, frame: str = "map", child: str = "base_link"):
    T = ts.types
    half = 0.5 * float(pose[2])
    header = _header(ts, t, frame)
    p = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=float(pose[0]), y=float(pose[1]), z=0.0),
                                     orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(half),
                                                                                   w=math.cos(half)))  # fmt: skip
    v3 = T["geometry_msgs/msg/Vector3"]
    tw = T["geometry_msgs/msg/Twist"](linear=v3(x=float(velocity[0]), y=float(velocity[1]), z=0.0),
                                      angular=v3(x=0.0, y=0.0, z=float(velocity[2])))  # fmt: skip
    return T["nav_msgs/msg/Odometry"](header=header, child_frame_id=child,
                                      pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=p, covariance=np.zeros(36)),
                                      twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=tw, covariance=np.zeros(36)))  # fmt: skip


def _header(ts, t: float, frame: str):
    T = ts.types
    sec = int(math.floor(t))
    nsec = min(int(round((t - sec) * 1e9)), 999_999_999)
    fields = T["std_msgs/msg/Header"].__dataclass_fields__
    if "seq" in fields:  # ROS 1
        return T["std_msgs/msg/Header"](seq=0, stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=frame)
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=frame)


class _BagWriter:
    """One writer for both ROS versions: ``add(topic, type)``, ``write(topic, t, msg)``."""

    def __init__(self, path: Path, ros_version: int, storage: str, topics: BagTopics):
        from rosbags.rosbag1 import Writer as Writer1
        from rosbags.rosbag2 import StoragePlugin
        from rosbags.rosbag2 import Writer as Writer2

        if ros_version not in (1, 2):
            raise ValueError(f"ros_version must be 1 or 2, got {ros_version}")
        if storage not in ("mcap", "sqlite3"):
            raise ValueError(f"storage must be 'mcap' or 'sqlite3', got {storage!r}")
        if path.exists():
            raise FileExistsError(f"{path} exists; a bag is never overwritten")
        self.ros1 = ros_version == 1
        self.ts = _typestore(self.ros1, topics)
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        self.w = Writer1(path) if self.ros1 else Writer2(path, version=9, storage_plugin=plugin)
        self.conns: dict[str, object] = {}

    def __enter__(self):
        self.w.open()
        return self

    def __exit__(self, *exc):
        self.w.close()

    def add(self, topic: str, msgtype: str) -> None:
        self.conns[topic] = self.w.add_connection(topic, msgtype, typestore=self.ts)

    def write(self, topic: str, t: float, msg) -> None:
        conn = self.conns[topic]
        data = self.ts.serialize_ros1(msg, conn.msgtype) if self.ros1 else self.ts.serialize_cdr(msg, conn.msgtype)
        self.w.write(conn, int(round(t * 1e9)), data)


def write_bag(log: ManoeuvreLog, path: str | Path, ros_version: int = 2, storage: str = "mcap",
              topics: BagTopics = BagTopics(), t0: float = 1.0e9) -> Path:  # fmt: skip
    """Writes ``log`` as a bag: one odometry message (stamped ``t0 + t``) and one drive command per
    row (``storage`` for ROS 2: ``"mcap"`` or ``"sqlite3"``; ROS 1 writes a ``.bag`` file)."""
    _rosbags()
    if not math.isfinite(t0):
        raise ValueError(f"write_bag: t0 must be finite, got {t0}")
    path = Path(path)
    with _BagWriter(path, ros_version, storage, topics) as bw:
        bw.add(topics.odometry, "nav_msgs/msg/Odometry")
        bw.add(topics.drive, topics.drive_type)
        drive = bw.ts.types[topics.drive_type]
        for t, c, p, v in zip(log.t, log.command, log.pose, log.velocity):
            bw.write(topics.odometry, t0 + t, _odometry(bw.ts, t0 + t, p, v))
            bw.write(topics.drive, t0 + t, drive(**{topics.left: float(c[0]), topics.right: float(c[1])}))
    return path


def write_mission_bag(result, path: str | Path, topics: BagTopics = BagTopics(), t0: float = 1.0e9,
                      commands=None) -> Path:  # fmt: skip
    """Writes a :class:`~asvrl.integration.MissionResult` as a ROS 2 MCAP bag: the boat's true
    pose on ``topics.odometry`` (``nav_msgs/Odometry``, the velocity from the trajectory), each
    goal on ``/goal`` (``geometry_msgs/PoseStamped``, when it changes), every detection on
    ``/detections`` (``geometry_msgs/PointStamped``, the world position perception gave it) and,
    when ``commands`` [T, 2] is given, the drive command."""
    _rosbags()
    path = Path(path)
    t, pose, goal = np.asarray(result.t), np.asarray(result.pose), np.asarray(result.goal)
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0] if len(t) > 1 else 0.1))
    dx = np.gradient(pose[:, :2], axis=0) / np.maximum(dt, 1e-9)[:, None]
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    vel = np.column_stack([c * dx[:, 0] + s * dx[:, 1], -s * dx[:, 0] + c * dx[:, 1],
                           np.gradient(np.unwrap(pose[:, 2])) / np.maximum(dt, 1e-9)])  # fmt: skip
    with _BagWriter(path, 2, "mcap", topics) as bw:
        T = bw.ts.types
        point = T["geometry_msgs/msg/Point"]
        bw.add(topics.odometry, "nav_msgs/msg/Odometry")
        bw.add("/goal", "geometry_msgs/msg/PoseStamped")
        bw.add("/detections", "geometry_msgs/msg/PointStamped")
        if commands is not None:
            bw.add(topics.drive, topics.drive_type)
        out, last = [], None  # (t, order, topic, message), written in time order
        for k in range(len(t)):
            out.append((t[k], 0, topics.odometry, _odometry(bw.ts, t0 + t[k], pose[k], vel[k])))
            g = goal[k] if k < len(goal) else None
            if g is not None and np.all(np.isfinite(g)) and (last is None or not np.array_equal(g, last)):
                pg = T["geometry_msgs/msg/Pose"](position=point(x=float(g[0]), y=float(g[1]), z=0.0),
                                                 orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))  # fmt: skip
                out.append((t[k], 1, "/goal", T["geometry_msgs/msg/PoseStamped"](header=_header(bw.ts, t0 + t[k], "map"), pose=pg)))
                last = g
            if commands is not None and k < len(commands):
                drive = T[topics.drive_type](**{topics.left: float(commands[k][0]), topics.right: float(commands[k][1])})
                out.append((t[k], 2, topics.drive, drive))
        det = np.asarray(result.detections, dtype=float)
        for row in det[np.isfinite(det[:, 4:6]).all(1)] if det.shape[1] >= 6 else ():
            msg = T["geometry_msgs/msg/PointStamped"](header=_header(bw.ts, t0 + row[0], "map"),
                                                      point=point(x=float(row[4]), y=float(row[5]), z=0.0))  # fmt: skip
            out.append((row[0], 3, "/detections", msg))
        for tk, _, topic, msg in sorted(out, key=lambda m: (m[0], m[1])):
            bw.write(topic, t0 + tk, msg)
    return path


def read_scans(path: str | Path, topic: str = "/scan") -> list:
    """Every ``sensor_msgs/LaserScan`` on ``topic`` of a ROS 1 or ROS 2 bag, in order, as
    :class:`~asvrl.geometry.scans.RangeScan` (REP 103 angles, REP 117 ranges; the header stamp [s]).
    A scan whose stamps go backwards, or a malformed one, is refused naming its index."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    from asvrl.geometry.scans import from_laserscan

    path = Path(path)
    _rosbags()
    check_bag_layout(path)
    scans = []
    try:
        with AnyReader([path], default_typestore=_typestore(path.suffix == ".bag", BagTopics(drive_msgdef=None))) as reader:
            conns = [c for c in reader.connections if c.topic == topic]
            if not conns:
                raise ValueError(f"{path.name}: no topic {topic!r}; the bag has {sorted({c.topic for c in reader.connections})}")
            if conns[0].msgtype != "sensor_msgs/msg/LaserScan":
                raise ValueError(f"{path.name}: {topic!r} carries {conns[0].msgtype}, expected sensor_msgs/msg/LaserScan")
            for i, (conn, ns, raw) in enumerate(reader.messages(connections=conns)):
                try:
                    m = reader.deserialize(raw, conn.msgtype)
                except Exception as e:  # noqa: BLE001 - whatever the decoder raises, the message is named
                    raise ValueError(f"{path.name}: LaserScan {i} on {topic} does not decode ({e})") from e
                try:
                    scan = from_laserscan(float(m.angle_min), float(m.angle_increment), np.asarray(m.ranges),
                                          float(m.range_min), float(m.range_max), _stamp(m, ns) * 1e-9)  # fmt: skip
                except ValueError as e:
                    raise ValueError(f"{path.name}: LaserScan {i} on {topic}: {e}") from None
                if scans and scan.stamp <= scans[-1].stamp:
                    raise ValueError(f"{path.name}: LaserScan {i} on {topic} is stamped {scan.stamp:.6f} s, not after "
                                     f"the previous {scans[-1].stamp:.6f} s")  # fmt: skip
                scans.append(scan)
    except AnyReaderError as e:
        raise ValueError(f"{path.name}: not a readable bag ({e})") from e
    return scans
