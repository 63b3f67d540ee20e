"""Field logs in and out: ROS 1 / ROS 2 bags and MCAP (``rosbags``, ``pip install asvrl[ros]``) and
ArduPilot DataFlash logs (pymavlink, ``pip install asvrl[mavlink]``) into the identification log
(:class:`asvrl.sysid.ManoeuvreLog`), and logs and missions written back as bags. Names load on
first use (:mod:`asvrl._lazy`)."""

from asvrl._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    "BagTopics": "ros", "DRIVE_MSGDEF": "ros", "read_bag": "ros", "read_scans": "ros", "write_bag": "ros",
    "write_mission_bag": "ros",
    "DataFlashFields": "dataflash", "read_dataflash": "dataflash", "ned_to_world": "dataflash",
})  # fmt: skip
