"""ROS bags in and out: logs written with rosbags' own writers (ROS 2 MCAP and sqlite3, ROS 1)
read back into the identification log, identified as the CSV path is, and a mission as MCAP."""

from dataclasses import replace

import numpy as np
import pytest

from asvrl.logs import BagTopics, read_bag, write_bag, write_mission_bag
from asvrl.sysid import identify, read_log_csv, simulate_twin_log, vessel_values, write_log_csv
from tests.sysid.test_sysid import EXCITED, TRUE, stage1_log


@pytest.mark.parametrize("ros_version,storage", [(2, "mcap"), (2, "sqlite3"), (1, "mcap")])
def test_a_log_survives_a_bag(tmp_path, ros_version, storage):
    log = simulate_twin_log(duration_s=8.0, seed=1)
    path = write_bag(log, tmp_path / ("log.bag" if ros_version == 1 else "log"), ros_version, storage)
    back = read_bag(path)
    assert len(back) == len(log) and back.dt == pytest.approx(log.dt, abs=1e-12)
    np.testing.assert_allclose(back.t, log.t - log.t[0], atol=1e-9)
    np.testing.assert_allclose(back.pose, log.pose, atol=1e-6)  # the heading through a quaternion and back
    np.testing.assert_allclose(back.velocity, log.velocity, atol=1e-6)  # stamps are whole nanoseconds
    np.testing.assert_allclose(back.command, log.command, atol=1e-7)  # heron_msgs/Drive holds float32


def test_identification_from_ros2_mcap_and_ros1_bags_matches_the_csv_path(tmp_path):
    logs = [stage1_log(TRUE, 20.0, s) for s in range(2)]
    ros2 = [read_bag(write_bag(log, tmp_path / f"r2_{i}", 2, "mcap")) for i, log in enumerate(logs)]
    ros1 = [read_bag(write_bag(log, tmp_path / f"r1_{i}.bag", 1)) for i, log in enumerate(logs)]
    for a, b, log in zip(ros2, ros1, logs):  # both bag formats give the same log, and the CSV's to float32
        for key in ("t", "command", "pose", "velocity"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
        write_log_csv(log, tmp_path / "x.csv")
        csv = read_log_csv(tmp_path / "x.csv")
        np.testing.assert_allclose(a.pose, csv.pose, atol=2e-6)
        np.testing.assert_allclose(a.command, csv.command, atol=1e-6)
    res = identify(ros2, fit=EXCITED)
    truth = vessel_values(TRUE)
    for n in EXCITED:  # the tolerances of the CSV path's exact-recovery test (tests/sysid)
        assert res.values[n] == pytest.approx(truth[n], rel=2e-3, abs=2e-4), n
    assert max(res.rms_after[:2]) < 1e-4


def test_topics_and_fields_are_data(tmp_path):
    log = simulate_twin_log(duration_s=3.0, seed=2)
    mine = BagTopics(odometry="/boat/odom", drive="/boat/thrust", drive_type="my_msgs/msg/Thrust",
                     drive_msgdef="float32 port\nfloat32 starboard\n", left="port", right="starboard")  # fmt: skip
    path = write_bag(log, tmp_path / "b", topics=mine)
    np.testing.assert_allclose(read_bag(path, mine).command, log.command, atol=1e-7)
    with pytest.raises(ValueError, match=r"no topic '/local_odom'; the bag has \['/boat/odom', '/boat/thrust'\]"):
        read_bag(path)
    wrong = replace(mine, left="left")
    with pytest.raises(ValueError, match="has no field 'left'"):
        read_bag(path, wrong)
    with pytest.raises(ValueError, match="carries my_msgs/msg/Thrust, expected heron_msgs/msg/Drive"):
        read_bag(path, replace(mine, drive_type="heron_msgs/msg/Drive", drive_msgdef=BagTopics().drive_msgdef))


def _raw_bag(path, rows):
    """A ROS 2 MCAP bag written message by message with rosbags (what a faulty logger could write):
    ``rows`` of (t, x, y, psi, u, v, r, left, right)."""
    from asvrl.logs import ros

    topics = BagTopics()
    with ros._BagWriter(path, 2, "mcap", topics) as bw:
        bw.add(topics.odometry, "nav_msgs/msg/Odometry")
        bw.add(topics.drive, topics.drive_type)
        drive = bw.ts.types[topics.drive_type]
        for t, x, y, psi, u, v, r, left, right in rows:
            bw.write(topics.odometry, 100.0 + t, ros._odometry(bw.ts, 100.0 + t, (x, y, psi), (u, v, r)))
            bw.write(topics.drive, 100.0 + t, drive(left=left, right=right))
    return path


def test_a_hostile_bag_is_named_not_trusted(tmp_path):
    good = [(0.1 * k, 0.1 * k, 0.0, 0.0, 0.5, 0.0, 0.0, 0.5, 0.5) for k in range(20)]
    assert len(read_bag(_raw_bag(tmp_path / "ok", good))) == 20
    nan = [row if k != 7 else (row[0], float("nan"), *row[2:]) for k, row in enumerate(good)]
    with pytest.raises(ValueError, match="1 /local_odom message"):
        read_bag(_raw_bag(tmp_path / "nan", nan))
    loud = [row if k != 4 else (*row[:7], 1.5, 0.0) for k, row in enumerate(good)]
    with pytest.raises(ValueError, match=r"commands must be in \[-1, 1\]; row\(s\) \[4\]"):
        read_bag(_raw_bag(tmp_path / "loud", loud))
    with pytest.raises(ValueError, match="at least 2"):
        read_bag(_raw_bag(tmp_path / "one", good[:1]))
    (tmp_path / "junk.bag").write_bytes(b"#ROSBAG V2.0\n" + bytes(100))
    with pytest.raises(ValueError, match="junk.bag"):
        read_bag(tmp_path / "junk.bag")
    with pytest.raises(FileNotFoundError, match="bag not found"):
        read_bag(tmp_path / "nope")
    with pytest.raises(FileExistsError, match="never overwritten"):
        write_bag(simulate_twin_log(duration_s=1.0, seed=0), tmp_path / "ok")
    with pytest.raises(ValueError, match="t0 must be finite"):
        write_bag(simulate_twin_log(duration_s=1.0, seed=0), tmp_path / "t0", t0=float("nan"))


def test_a_mission_opens_as_a_ros2_mcap_bag(tmp_path):
    import torch
    from rosbags.highlevel import AnyReader

    from asvrl.envs.twin import torchscript_controller
    from asvrl.integration import TrackingArbiter, run_mission
    from asvrl.integration.experiments import e2_mission
    from asvrl.testing.controllers import HeadingController

    r = run_mission(torchscript_controller(torch.jit.script(HeadingController())),
                    replace(e2_mission("small"), time_limit_s=40.0), TrackingArbiter())  # fmt: skip
    path = write_mission_bag(r, tmp_path / "mission")
    assert (path / "metadata.yaml").is_file() and list(path.glob("*.mcap"))
    with AnyReader([path]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        types = {c.topic: c.msgtype for c in reader.connections}
        first = {}
        for conn, ns, raw in reader.messages():
            first.setdefault(conn.topic, (ns, reader.deserialize(raw, conn.msgtype)))
    assert types == {"/local_odom": "nav_msgs/msg/Odometry", "/goal": "geometry_msgs/msg/PoseStamped",
                     "/detections": "geometry_msgs/msg/PointStamped"}  # fmt: skip
    assert counts["/local_odom"] == len(r.t)
    goals = r.goal[np.isfinite(r.goal).all(1)]
    changes = 1 + int((np.abs(np.diff(goals, axis=0)) > 0).any(1).sum())
    assert counts["/goal"] == changes and counts["/detections"] == len(r.detections) > 0
    odo = first["/local_odom"][1].pose.pose
    assert (odo.position.x, odo.position.y) == pytest.approx(tuple(r.pose[0, :2]))
    det = first["/detections"][1].point
    assert (det.x, det.y) == pytest.approx(tuple(r.detections[0, 4:6]))


def test_the_identify_recipe_reads_a_bag(tmp_path):
    from tests.conftest import run_recipe

    log = simulate_twin_log(duration_s=20.0, seed=4)
    write_bag(log, tmp_path / "run", topics=BagTopics(odometry="/odom", drive="/cmd"))
    out = run_recipe("identify.py", "run", "--odom-topic", "/odom", "--drive-topic", "/cmd", "--fit", "d_quad_u",
                     "gain_left", "gain_right", "--out", "vessel.yaml", cwd=tmp_path)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    assert (tmp_path / "vessel.yaml").is_file() and "d_quad_u" in out.stdout
    # the Kingfisher's MCU slews what the bag logs: the default models it, says so, and the twin's
    # nominal thrust gains (1.0) come back; without the slew they come back far too low
    assert "actuator model: the Kingfisher MCU, slewing 1 /s at 20 Hz" in out.stdout
    from asvrl.spec import VesselParams

    gains = VesselParams.from_yaml(tmp_path / "vessel.yaml").thrust_gain
    assert gains == pytest.approx((1.0, 1.0), abs=0.1), gains
    raw = run_recipe("identify.py", "run", "--odom-topic", "/odom", "--drive-topic", "/cmd", "--fit", "d_quad_u",
                     "gain_left", "gain_right", "--no-slew", "--out", "raw.yaml", cwd=tmp_path)  # fmt: skip
    assert raw.returncode == 0 and "actuator model: none (--no-slew)" in raw.stdout
    assert max(VesselParams.from_yaml(tmp_path / "raw.yaml").thrust_gain) < 0.9
    bad = run_recipe("identify.py", "run", "--out", "v.yaml", cwd=tmp_path)
    assert bad.returncode == 2 and "no topic '/local_odom'" in bad.stderr


@pytest.mark.slow
def test_a_twin_run_identified_from_its_bags_as_from_its_csv(tmp_path):
    """Twin runs (the stage-2 twin, sensors on) written as a ROS 2 MCAP bag and a ROS 1 bag give
    the CSV path's identification: the same parameters to 1e-3."""
    from asvrl.envs.twin import TwinConfig

    cfg = TwinConfig.planar_reference(vessel=TRUE)
    log = simulate_twin_log(cfg, 15.0, seed=7)
    write_log_csv(log, tmp_path / "run.csv")
    fit = ("d_quad_u", "gain_left", "gain_right")
    ref = identify([read_log_csv(tmp_path / "run.csv")], fit=fit)
    for ver, name in ((2, "ros2"), (1, "ros1.bag")):
        res = identify([read_bag(write_bag(log, tmp_path / name, ver))], fit=fit)
        for n in fit:
            assert res.values[n] == pytest.approx(ref.values[n], rel=1e-3), (name, n)


def _bag_with_odometry_stamps(log, path, stamp_of):
    """A ROS 2 MCAP bag by rosbags' own writer, the odometry header stamps given by ``stamp_of(i, t)``."""
    from asvrl.logs.ros import _BagWriter, _odometry

    topics = BagTopics()
    with _BagWriter(path, 2, "mcap", topics) as bw:
        bw.add(topics.odometry, "nav_msgs/msg/Odometry")
        bw.add(topics.drive, topics.drive_type)
        drive = bw.ts.types[topics.drive_type]
        for i, (t, c, p, v) in enumerate(zip(log.t, log.command, log.pose, log.velocity)):
            ts = 1.0e9 + stamp_of(i, t)
            bw.write(topics.odometry, 1.0e9 + t, _odometry(bw.ts, ts, p, v))
            bw.write(topics.drive, 1.0e9 + t, drive(left=float(c[0]), right=float(c[1])))
    return path


@pytest.mark.parametrize("fault,match", [
    ("far", r"odom stamp 151 \(.*\) is before stamp 150"),  # one stamp +1e5 s: 1,000,300 rows before
    ("far_last", r"odom stamps 298 and 299 are 100000\.\d+ s apart"),
    ("hole", r"odom stamps 99 and 100 are 40\.1\d+ s apart"),  # 40 s missing: the fit changed silently before
    ("duplicate", r"odom stamp 120 \(.*\) is the same as stamp 119"),
    ("swapped", r"odom stamp 61 \(.*\) is before stamp 60"),
])  # fmt: skip
def test_log_time_is_checked_before_resampling(tmp_path, fault, match):
    log = simulate_twin_log(duration_s=30.0, seed=1)
    assert len(log) == 300
    stamp_of = {"far": lambda i, t: t + 1e5 if i == 150 else t,
                "far_last": lambda i, t: t + 1e5 if i == 299 else t,
                "hole": lambda i, t: t + 40.0 if i >= 100 else t,
                "duplicate": lambda i, t: log.t[119] if i == 120 else t,
                "swapped": lambda i, t: log.t[61] if i == 60 else log.t[60] if i == 61 else t}[fault]  # fmt: skip
    path = _bag_with_odometry_stamps(log, tmp_path / "bag", stamp_of)
    with pytest.raises(ValueError, match="bag: " + match.replace("odom", "/local_odom")):
        read_bag(path)
    good = read_bag(_bag_with_odometry_stamps(log, tmp_path / "good", lambda i, t: t))
    assert len(good) == 300


def test_only_the_named_topics_are_read(tmp_path):
    """A bag that also holds another drive topic (a second boat, a teleop node) of the same type:
    only the named one is taken for the boat's commands."""
    from asvrl.logs.ros import _BagWriter, _odometry

    log = simulate_twin_log(duration_s=5.0, seed=3)
    topics = BagTopics()
    with _BagWriter(tmp_path / "bag", 2, "mcap", topics) as bw:
        bw.add(topics.odometry, "nav_msgs/msg/Odometry")
        bw.add(topics.drive, topics.drive_type)
        bw.add("/teleop/cmd_drive", topics.drive_type)
        drive = bw.ts.types[topics.drive_type]
        for t, c, p, v in zip(log.t, log.command, log.pose, log.velocity):
            bw.write(topics.odometry, 1e9 + t, _odometry(bw.ts, 1e9 + t, p, v))
            bw.write(topics.drive, 1e9 + t, drive(left=float(c[0]), right=float(c[1])))
            bw.write("/teleop/cmd_drive", 1e9 + t + 0.01, drive(left=-1.0, right=1.0))
    got = read_bag(tmp_path / "bag")
    np.testing.assert_allclose(got.command, log.command, atol=1e-6)


def test_hostile_offsets_and_lengths_in_a_bag_are_named_before_the_reader_trusts_them(tmp_path):
    """A ROS 1 bag whose index_pos is 2^62 (Errno 22 before) and an MCAP file whose first record
    claims 2^60 bytes (a MemoryError before), both made from files rosbags wrote."""
    import struct

    log = simulate_twin_log(duration_s=2.0, seed=0)
    raw = bytearray(write_bag(log, tmp_path / "a.bag", 1).read_bytes())
    i = raw.find(b"index_pos=")
    raw[i + 10 : i + 18] = struct.pack("<Q", 2**62)
    (tmp_path / "bad.bag").write_bytes(raw)
    with pytest.raises(ValueError, match=r"bad.bag: index_pos 4611686018427387904 lies past the end"):
        read_bag(tmp_path / "bad.bag")
    (mcap,) = write_bag(log, tmp_path / "m", 2, "mcap").glob("*.mcap")
    raw = bytearray(mcap.read_bytes())
    raw[9:17] = struct.pack("<Q", 2**60)
    (tmp_path / "bad.mcap").write_bytes(raw)
    with pytest.raises(ValueError, match=r"bad.mcap: an MCAP record \(opcode 0x01\) at byte 8 claims 1152921504606846976"):
        read_bag(tmp_path / "bad.mcap")
    assert len(read_bag(mcap)) == len(log) and len(read_bag(tmp_path / "a.bag")) == len(log)
