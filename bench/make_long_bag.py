#!/usr/bin/env python3
"""A long bag of the shape a modern scanner records, for bench/bag_read: 40 Hz of 1081-beam
LaserScans over 270 deg (a Hokuyo UTM-30LX), with nav_msgs/Odometry at 40 Hz, written by rosbags
(ROS 1 stored and lz4; ROS 2 sqlite3 and MCAP) for a given duration.

    make_long_bag.py OUT_PREFIX [--seconds 3600]
"""

import argparse
import math
import shutil
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.typesys import Stores, get_typestore

RATE_HZ = 40
BEAMS = 1081


def messages(ts, ros1, seconds):
    t = ts.types
    Header, Time = t['std_msgs/msg/Header'], t['builtin_interfaces/msg/Time']
    LaserScan, Odometry = t['sensor_msgs/msg/LaserScan'], t['nav_msgs/msg/Odometry']
    P, Q = t['geometry_msgs/msg/Point'], t['geometry_msgs/msg/Quaternion']
    pose = t['geometry_msgs/msg/PoseWithCovariance']
    twist = t['geometry_msgs/msg/TwistWithCovariance']
    V, Tw, Po = t['geometry_msgs/msg/Vector3'], t['geometry_msgs/msg/Twist'], t['geometry_msgs/msg/Pose']
    ser = ts.serialize_ros1 if ros1 else ts.serialize_cdr
    rng = np.random.default_rng(1)
    base = 2.0 + 8.0 * np.abs(np.sin(np.linspace(0, 7, BEAMS)))
    start = 1_700_000_000
    for k in range(int(seconds * RATE_HZ)):
        ns = start * 10**9 + k * (10**9 // RATE_HZ)
        stamp = Time(sec=ns // 10**9, nanosec=ns % 10**9)
        h = (lambda f: Header(seq=k, stamp=stamp, frame_id=f)) if ros1 else (lambda f: Header(stamp=stamp, frame_id=f))
        a = 0.01 * k
        odom = Odometry(header=h('odom'), child_frame_id='base_link',
                        pose=pose(pose=Po(position=P(x=0.02 * k, y=0.0, z=0.0),
                                          orientation=Q(x=0.0, y=0.0, z=math.sin(a / 2), w=math.cos(a / 2))),
                                  covariance=np.zeros(36)),
                        twist=twist(twist=Tw(linear=V(x=0.0, y=0.0, z=0.0), angular=V(x=0.0, y=0.0, z=0.0)),
                                    covariance=np.zeros(36)))
        yield '/odom', Odometry.__msgtype__, ns, ser(odom, Odometry.__msgtype__)
        ranges = (base + 0.01 * rng.standard_normal(BEAMS)).astype(np.float32)
        scan = LaserScan(header=h('laser'), angle_min=-2.356194490192345, angle_max=2.356194490192345,
                         angle_increment=0.004363323129985824, time_increment=1.7e-05, scan_time=0.025,
                         range_min=0.1, range_max=30.0, ranges=ranges, intensities=np.zeros(0, np.float32))
        yield '/scan', LaserScan.__msgtype__, ns, ser(scan, LaserScan.__msgtype__)


def write(writer, ts, ros1, seconds):
    conns = {}
    with writer:
        for topic, msgtype, ns, data in messages(ts, ros1, seconds):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=ts)
            writer.write(conns[topic], ns, data)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('prefix')
    p.add_argument('--seconds', type=float, default=3600)
    a = p.parse_args()
    ts1, ts2 = get_typestore(Stores.ROS1_NOETIC), get_typestore(Stores.ROS2_HUMBLE)
    for name, compression in (('ros1.bag', None), ('ros1-lz4.bag', Writer1.CompressionFormat.LZ4)):
        path = Path(f'{a.prefix}-{name}')
        path.unlink(missing_ok=True)
        w = Writer1(path)
        if compression:
            w.set_compression(compression)
        write(w, ts1, True, a.seconds)
    for name, plugin in (('ros2-sqlite3', StoragePlugin.SQLITE3), ('ros2-mcap', StoragePlugin.MCAP)):
        path = Path(f'{a.prefix}-{name}')
        shutil.rmtree(path, ignore_errors=True)
        write(Writer2(path, version=8, storage_plugin=plugin), ts2, False, a.seconds)
    print(f'make_long_bag.py: {a.seconds:g} s at {RATE_HZ} Hz into {a.prefix}-*')


if __name__ == '__main__':
    main()
