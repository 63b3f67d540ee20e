"""LaserScan topics of bags written by rosbags' own writers (ROS 2 MCAP and ROS 1), read back as scans."""

import math

import numpy as np
import pytest

from asvrl.logs import read_scans


def _write(path, ros1: bool, stamps, ranges):
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_JAZZY)
    Scan, Header, Time = ts.types["sensor_msgs/msg/LaserScan"], ts.types["std_msgs/msg/Header"], ts.types["builtin_interfaces/msg/Time"]
    w = Writer1(path) if ros1 else Writer2(path, version=9, storage_plugin=StoragePlugin.MCAP)
    with w:
        conn = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=ts)
        for i, (t, r) in enumerate(zip(stamps, ranges)):
            sec, nsec = int(t), int(round((t - int(t)) * 1e9))
            head = Header(seq=0, stamp=Time(sec=sec, nanosec=nsec), frame_id="laser") if ros1 else \
                Header(stamp=Time(sec=sec, nanosec=nsec), frame_id="laser")  # fmt: skip
            msg = Scan(header=head, angle_min=-math.pi, angle_max=math.pi, angle_increment=2 * math.pi / 8,
                       time_increment=0.0, scan_time=0.1, range_min=0.1, range_max=30.0,
                       ranges=np.asarray(r, dtype=np.float32), intensities=np.zeros(0, dtype=np.float32))  # fmt: skip
            data = ts.serialize_ros1(msg, conn.msgtype) if ros1 else ts.serialize_cdr(msg, conn.msgtype)
            w.write(conn, int((200 + i) * 1e9), data)  # received in order; the header stamps are the scan's own


@pytest.mark.parametrize("ros1", [False, True])
def test_laserscans_of_a_bag_read_back(tmp_path, ros1):
    path = tmp_path / ("scans.bag" if ros1 else "scans")
    ranges = [[1.0, 2.0, np.nan, 50.0, 0.05, 3.0, np.inf, 4.0], [1.5] * 8]
    _write(path, ros1, [100.0, 100.1], ranges)
    scans = read_scans(path)
    assert len(scans) == 2 and scans[1].stamp == pytest.approx(100.1)
    s = scans[0]
    assert s.angles.tolist() == pytest.approx([-math.pi + i * math.pi / 4 for i in range(8)])
    assert s.ranges[:2].tolist() == [1.0, 2.0] and math.isnan(s.ranges[2])
    assert s.ranges[3] == math.inf and s.ranges[4] == -math.inf  # beyond range_max / below range_min
    assert s.counts == {"nan": 1, "+inf": 2, "-inf": 1}
    with pytest.raises(ValueError, match="no topic '/lidar'"):
        read_scans(path, topic="/lidar")


def test_scans_whose_stamps_go_back_are_refused(tmp_path):
    _write(tmp_path / "back", False, [100.0, 99.0], [[1.0] * 8, [1.0] * 8])
    with pytest.raises(ValueError, match="LaserScan 1 on /scan is stamped 99.000000 s, not after"):
        read_scans(tmp_path / "back")
