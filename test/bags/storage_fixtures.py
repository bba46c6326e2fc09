#!/usr/bin/env python3
"""Writes ROS 2 bags of known messages with third-party writers, for bag_storage_test.

    storage_fixtures.py OUT_DIR

Each bag is written by `rosbags` (rosbags.rosbag2.Writer) or by Foxglove's `mcap` package, and
next to it goes `<name>.json`: per message, in storage order, its topic, log time (ns) and the
hex of its serialized CDR bytes (rosbags' serialize_cdr, exactly the bytes given to the writer).

    sqlite3/            rosbags, storage sqlite3 (one .db3 and metadata.yaml)
    mcap_plain/         rosbags, MCAP, chunks uncompressed
    mcap_zstd/          rosbags, MCAP, chunks zstd (CompressionMode.STORAGE)
    message_zstd/       rosbags, sqlite3, each message zstd (CompressionMode.MESSAGE)
    lz4.mcap            mcap, chunks lz4 (chunk CRCs, a summary with statistics)
    zstd_small.mcap     mcap, chunks zstd of at most 1 KiB (many chunks)
    unchunked.mcap      mcap, no chunks, the channels not repeated in the summary
    other_encodings.mcap  mcap, lz4, with channels of encodings json and protobuf besides
    split/              two sqlite3 files written by rosbags, one metadata.yaml listing both
"""

import json
import shutil
import sys
from pathlib import Path

try:
    from mcap.writer import CompressionType
    from mcap.writer import Writer as McapWriter
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
    from rosbags.typesys import Stores, get_typestore
    from ruamel.yaml import YAML
except ImportError as e:
    sys.exit(f'{sys.executable}: {e}: run scripts/install-deps')

TYPESTORE = get_typestore(Stores.ROS2_HUMBLE)
STRING = 'std_msgs/msg/String'
SCAN = 'sensor_msgs/msg/LaserScan'
TOPICS = [('/chatter', STRING), ('/scan', SCAN), ('/scan_rear', SCAN)]


def make_string(i):
    return TYPESTORE.types[STRING](data=f'hello {i} ' + 'x' * (i % 7))


def make_scan(i, frame):
    import numpy as np

    time = TYPESTORE.types['builtin_interfaces/msg/Time']
    header = TYPESTORE.types['std_msgs/msg/Header'](stamp=time(sec=100 + i, nanosec=i * 1000),
                                                    frame_id=frame)
    n = 5 + i % 11
    return TYPESTORE.types[SCAN](
        header=header, angle_min=-1.5, angle_max=1.5, angle_increment=3.0 / n,
        time_increment=0.0, scan_time=0.1, range_min=0.05, range_max=30.0,
        ranges=np.array([1.0 + 0.25 * k + i for k in range(n)], dtype=np.float32),
        intensities=np.array([float(k) for k in range(n // 2)], dtype=np.float32))


def messages(count, start_ns=1_700_000_000_000_000_000):
    """(topic, type, log time, CDR bytes) in write order; times never decrease, some repeat."""
    out = []
    for i in range(count):
        topic, msgtype = TOPICS[i % 3]
        msg = make_string(i) if msgtype == STRING else make_scan(i, topic.strip('/'))
        stamp = start_ns + (i - (1 if i % 5 == 4 else 0)) * 5_000_000
        out.append((topic, msgtype, stamp, bytes(TYPESTORE.serialize_cdr(msg, msgtype))))
    return out


def write_json(path, msgs):
    rows = [{'topic': t, 'log_time': s, 'data': d.hex()} for t, _, s, d in msgs]
    path.write_text(json.dumps(rows, indent=0))


def write_rosbags(path, msgs, plugin, mode=None):
    writer = Writer(path, version=9, storage_plugin=plugin)
    if mode is not None:
        writer.set_compression(mode, CompressionFormat.ZSTD)
    with writer:
        conns = {t: writer.add_connection(t, ty, typestore=TYPESTORE) for t, ty in TOPICS}
        for topic, _, stamp, data in msgs:
            writer.write(conns[topic], stamp, data)


def write_mcap(path, msgs, compression, chunk_size, others=(), **options):
    """`others`: (topic, message encoding) channels of messages that are not in `msgs`."""
    with open(path, 'wb') as stream:
        writer = McapWriter(stream, compression=compression, chunk_size=chunk_size, **options)
        writer.start(profile='ros2', library='storage_fixtures')
        channels = {}
        for topic, msgtype in TOPICS:
            schema = writer.register_schema(msgtype, 'ros2msg', b'')
            channels[topic] = writer.register_channel(topic, 'cdr', schema)
        for topic, encoding in others:
            schema = writer.register_schema('other/msg/Thing', 'ros2msg', b'')
            channels[topic] = writer.register_channel(topic, encoding, schema)
        for seq, (topic, _, stamp, data) in enumerate(msgs):
            for other, _ in others:
                writer.add_message(channels[other], log_time=stamp, data=b'{}', publish_time=stamp)
            writer.add_message(channels[topic], log_time=stamp, data=data, publish_time=stamp,
                               sequence=seq)
        writer.finish()


def write_split(path, msgs):
    """Two rosbags sqlite3 bags made into one: their files and one metadata.yaml."""
    half = len(msgs) // 2
    parts = [msgs[:half], msgs[half:]]
    path.mkdir()
    yaml = YAML(typ='safe')
    infos = []
    for k, part in enumerate(parts):
        tmp = path.parent / f'split_part{k}'
        write_rosbags(tmp, part, StoragePlugin.SQLITE3)
        infos.append(yaml.load((tmp / 'metadata.yaml').read_text())['rosbag2_bagfile_information'])
        (tmp / 'split_part{}.db3'.format(k)).rename(path / f'split_{k}.db3')
        shutil.rmtree(tmp)
    info = infos[0]
    info['relative_file_paths'] = ['split_0.db3', 'split_1.db3']
    info['files'] = [dict(f, path=f'split_{k}.db3') for k, i in enumerate(infos) for f in i['files']]
    info['message_count'] = sum(i['message_count'] for i in infos)
    for topic in info['topics_with_message_count']:
        name = topic['topic_metadata']['name']
        topic['message_count'] = sum(t['message_count'] for i in infos
                                     for t in i['topics_with_message_count']
                                     if t['topic_metadata']['name'] == name)
    with open(path / 'metadata.yaml', 'w') as out:
        yaml.dump({'rosbag2_bagfile_information': info}, out)


def main():
    out = Path(sys.argv[1])
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    msgs = messages(60)
    for name, plugin, mode in [('sqlite3', StoragePlugin.SQLITE3, None),
                               ('mcap_plain', StoragePlugin.MCAP, None),
                               ('mcap_zstd', StoragePlugin.MCAP, CompressionMode.STORAGE),
                               ('message_zstd', StoragePlugin.SQLITE3, CompressionMode.MESSAGE)]:
        write_rosbags(out / name, msgs, plugin, mode)
        write_json(out / f'{name}.json', msgs)
    write_mcap(out / 'lz4.mcap', msgs, CompressionType.LZ4, 1024 * 1024)
    write_json(out / 'lz4.json', msgs)
    write_mcap(out / 'zstd_small.mcap', msgs, CompressionType.ZSTD, 1024)
    write_json(out / 'zstd_small.json', msgs)
    write_mcap(out / 'unchunked.mcap', msgs, CompressionType.NONE, 1024, use_chunking=False,
               repeat_channels=False, repeat_schemas=False)
    write_json(out / 'unchunked.json', msgs)
    write_mcap(out / 'other_encodings.mcap', msgs, CompressionType.LZ4, 4096,
               others=[('/json', 'json'), ('/protobuf', 'protobuf')])
    write_json(out / 'other_encodings.json', msgs)
    write_split(out / 'split', msgs)
    write_json(out / 'split.json', msgs)


if __name__ == '__main__':
    main()
