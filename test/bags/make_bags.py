#!/usr/bin/env python3
"""Writes the bag test fixtures with third-party writers: the scans dumped by
navmap_bag_fixture (JSON lines) into ROS 1 bags (rosbags: chunks stored, bz2, lz4), ROS 2
bags (rosbags: sqlite3, MCAP with chunks stored or zstd) and a lone MCAP file with lz4 chunks
(Foxglove's mcap writer).

    make_bags.py SCANS.jsonl OUT_PREFIX [--odom odom|tf] [--extra-scan-topic] [--odom-lead S]

writes OUT_PREFIX-ros1.bag, -ros1-bz2.bag, -ros1-lz4.bag, -ros2-sqlite3/, -ros2-mcap/,
-ros2-mcap-zstd/ and -mcap-lz4.mcap.

Topics: /scan (sensor_msgs/LaserScan, frame "laser"), /tf_static (base_link -> laser, the
log's sensor pose) and the odometry: with --odom odom, /odom (nav_msgs/Odometry, odom ->
base_link); with --odom tf, /tf (odom -> base_footprint) and base_footprint -> base_link on
/tf_static. Each odometry message has the scan's stamp and is written just before it.
Beam statuses become the readings REP 117 gives them (+inf no return, -inf too close, NaN
no measurement) unless the reading itself already says so.
"""

import argparse
import json
import math
import shutil
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.rosbag2.enums import CompressionMode, CompressionFormat
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

VALID, NOT_FINITE, NON_POSITIVE, BELOW_MIN, MAX_RANGE = range(5)


def stamp_of(t):
    sec = math.floor(t)
    nsec = int(round((t - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return int(sec), nsec


def reading(r, status, range_min, range_max):
    """The float32 reading that the bag reader classifies as `status`."""
    if status == VALID:
        return r
    if status == MAX_RANGE:
        return r if r is not None and r >= range_max else math.inf
    if status == NON_POSITIVE:
        return r if r is not None and r <= 0 else math.nan
    if status == BELOW_MIN:
        return r if r is not None and 0 < r < range_min else -math.inf
    return math.nan


def quaternion(theta):
    return 0.0, 0.0, math.sin(theta / 2), math.cos(theta / 2)


class Messages:
    """The messages of one scan dump, for one type store (ROS 1 or ROS 2)."""

    def __init__(self, typestore, ros1):
        self.ts = typestore
        self.ros1 = ros1
        t = typestore.types
        self.Header = t['std_msgs/msg/Header']
        self.Time = t['builtin_interfaces/msg/Time']
        self.LaserScan = t['sensor_msgs/msg/LaserScan']
        self.Odometry = t['nav_msgs/msg/Odometry']
        self.TFMessage = t['tf2_msgs/msg/TFMessage']
        self.TransformStamped = t['geometry_msgs/msg/TransformStamped']
        self.Transform = t['geometry_msgs/msg/Transform']
        self.Vector3 = t['geometry_msgs/msg/Vector3']
        self.Quaternion = t['geometry_msgs/msg/Quaternion']
        self.Pose = t['geometry_msgs/msg/Pose']
        self.Point = t['geometry_msgs/msg/Point']
        self.PoseWithCovariance = t['geometry_msgs/msg/PoseWithCovariance']
        self.Twist = t['geometry_msgs/msg/Twist']
        self.TwistWithCovariance = t['geometry_msgs/msg/TwistWithCovariance']

    def header(self, t, frame, seq=0):
        sec, nsec = stamp_of(t)
        stamp = self.Time(sec=sec, nanosec=nsec)
        if self.ros1:
            return self.Header(seq=seq, stamp=stamp, frame_id=frame)
        return self.Header(stamp=stamp, frame_id=frame)

    def serialize(self, msg):
        if self.ros1:
            return self.ts.serialize_ros1(msg, msg.__msgtype__)
        return self.ts.serialize_cdr(msg, msg.__msgtype__)

    def scan(self, s, seq, frame='laser'):
        n = len(s['ranges'])
        range_min = s['range_min'] or 0.0
        range_max = s['range_max'] if s['range_max'] is not None else math.inf
        ranges = np.array([reading(r, st, range_min, range_max)
                           for r, st in zip(s['ranges'], s['status'])], dtype=np.float32)
        a0, a1 = s['angle_min'], s['angle_max']
        return self.LaserScan(
            header=self.header(s['stamp'], frame, seq),
            angle_min=float(np.float32(a0)), angle_max=float(np.float32(a1)),
            angle_increment=float(np.float32((a1 - a0) / (n - 1))),
            time_increment=0.0, scan_time=0.0,
            range_min=float(np.float32(range_min)), range_max=float(np.float32(range_max)),
            ranges=ranges, intensities=np.array([], dtype=np.float32))

    def transform(self, t, parent, child, pose):
        x, y, theta = pose
        qx, qy, qz, qw = quaternion(theta)
        return self.TransformStamped(
            header=self.header(t, parent), child_frame_id=child,
            transform=self.Transform(translation=self.Vector3(x=x, y=y, z=0.0),
                                     rotation=self.Quaternion(x=qx, y=qy, z=qz, w=qw)))

    def tf(self, transforms):
        return self.TFMessage(transforms=transforms)

    def odometry(self, t, pose, seq):
        x, y, theta = pose
        qx, qy, qz, qw = quaternion(theta)
        return self.Odometry(
            header=self.header(t, 'odom', seq), child_frame_id='base_link',
            pose=self.PoseWithCovariance(
                pose=self.Pose(position=self.Point(x=x, y=y, z=0.0),
                               orientation=self.Quaternion(x=qx, y=qy, z=qz, w=qw)),
                covariance=np.zeros(36)),
            twist=self.TwistWithCovariance(
                twist=self.Twist(linear=self.Vector3(x=0.0, y=0.0, z=0.0),
                                 angular=self.Vector3(x=0.0, y=0.0, z=0.0)),
                covariance=np.zeros(36)))


def stream(scans, m, odom, extra_scan_topic, lead=0.0):
    """(topic, type, receive time ns, serialized bytes) in writing order."""
    first = scans[0]['stamp']
    statics = [m.transform(first, 'base_link', 'laser', scans[0]['sensor'])]
    if odom == 'tf':
        statics.append(m.transform(first, 'base_footprint', 'base_link', (0.0, 0.0, 0.0)))
    t0 = stamp_of(first)
    yield '/tf_static', m.TFMessage.__msgtype__, t0[0] * 10**9 + t0[1], m.serialize(m.tf(statics))
    for k, s in enumerate(scans):
        sec, nsec = stamp_of(s['stamp'])
        ns = sec * 10**9 + nsec
        if s['odom'] is not None:
            t = s['stamp'] - lead
            osec, onsec = stamp_of(t)
            ons = osec * 10**9 + onsec
            if odom == 'odom':
                yield '/odom', m.Odometry.__msgtype__, ons, m.serialize(m.odometry(t, s['odom'], k))
            else:
                msg = m.tf([m.transform(t, 'odom', 'base_footprint', s['odom'])])
                yield '/tf', m.TFMessage.__msgtype__, ons, m.serialize(msg)
        yield '/scan', m.LaserScan.__msgtype__, ns, m.serialize(m.scan(s, k))
        if extra_scan_topic:
            yield '/scan_rear', m.LaserScan.__msgtype__, ns, m.serialize(m.scan(s, k, 'rear_laser'))


def write_rosbags(writer, ts, messages):
    """Writes (topic, type, receive time, bytes) with a rosbags writer, one connection a topic."""
    with writer:
        conns = {}
        for topic, msgtype, ns, data in messages:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=ts)
            writer.write(conns[topic], ns, data)


def ros1_typestore():
    ts = get_typestore(Stores.ROS1_NOETIC)
    if 'tf2_msgs/msg/TFMessage' not in ts.types:  # not in rosbags' Noetic store
        ts.register(get_types_from_msg('geometry_msgs/TransformStamped[] transforms',
                                       'tf2_msgs/msg/TFMessage'))
    return ts


def write_ros1(path, scans, compression, odom, extra, lead):
    ts = ros1_typestore()
    m = Messages(ts, ros1=True)
    path.unlink(missing_ok=True)
    writer = Writer1(path)
    writer.chunk_threshold = 32 * 1024  # many chunks, as a long recording has
    if compression:
        writer.set_compression(compression)
    write_rosbags(writer, ts, stream(scans, m, odom, extra, lead))


def write_ros2(path, scans, storage, zstd_chunks, odom, extra, lead):
    ts = get_typestore(Stores.ROS2_HUMBLE)
    m = Messages(ts, ros1=False)
    shutil.rmtree(path, ignore_errors=True)
    writer = Writer2(path, version=8, storage_plugin=storage)
    if zstd_chunks:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    write_rosbags(writer, ts, stream(scans, m, odom, extra, lead))


def write_mcap_lz4(path, scans, odom, extra, lead):
    from mcap.writer import CompressionType, Writer
    ts = get_typestore(Stores.ROS2_HUMBLE)
    m = Messages(ts, ros1=False)
    with open(path, 'wb') as f:
        writer = Writer(f, compression=CompressionType.LZ4, chunk_size=64 * 1024)
        writer.start(profile='ros2', library='navmap test fixtures')
        channels = {}
        for seq, (topic, msgtype, ns, data) in enumerate(stream(scans, m, odom, extra, lead)):
            if topic not in channels:
                schema = writer.register_schema(
                    name=msgtype, encoding='ros2msg',
                    data=ts.generate_msgdef(msgtype, ros_version=2)[0].encode())
                channels[topic] = writer.register_channel(topic=topic, message_encoding='cdr',
                                                          schema_id=schema)
            writer.add_message(channel_id=channels[topic], log_time=ns, publish_time=ns,
                               data=data, sequence=seq)
        writer.finish()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('scans')
    parser.add_argument('prefix')
    parser.add_argument('--odom', choices=['odom', 'tf'], default='odom')
    parser.add_argument('--extra-scan-topic', action='store_true')
    parser.add_argument('--odom-lead', type=float, default=0.0)
    args = parser.parse_args()
    with open(args.scans) as f:
        scans = [json.loads(line) for line in f if line.strip()]
    prefix = args.prefix
    o, e, lead = args.odom, args.extra_scan_topic, args.odom_lead
    write_ros1(Path(prefix + '-ros1.bag'), scans, None, o, e, lead)
    write_ros1(Path(prefix + '-ros1-bz2.bag'), scans, Writer1.CompressionFormat.BZ2, o, e, lead)
    write_ros1(Path(prefix + '-ros1-lz4.bag'), scans, Writer1.CompressionFormat.LZ4, o, e, lead)
    write_ros2(Path(prefix + '-ros2-sqlite3'), scans, StoragePlugin.SQLITE3, False, o, e, lead)
    write_ros2(Path(prefix + '-ros2-mcap'), scans, StoragePlugin.MCAP, False, o, e, lead)
    write_ros2(Path(prefix + '-ros2-mcap-zstd'), scans, StoragePlugin.MCAP, True, o, e, lead)
    write_mcap_lz4(Path(prefix + '-mcap-lz4.mcap'), scans, o, e, lead)
    print(f'make_bags.py: {len(scans)} scans into {prefix}-*')


if __name__ == '__main__':
    main()
