"""Rewrites an MCAP file with compressed chunks using the third-party `mcap`
Python package (not sweeper), the way `mcap convert --compression` and
rosbag2's MCAP storage plugin write them, for sweeper's tests:

    python3 recompress_mcap.py IN.mcap OUT.mcap zstd|lz4 [CHUNK_BYTES]

Every schema, channel (with its metadata) and message (log and publish time,
sequence) is copied as it is. Small chunks (default 64 KiB) make many of them.
Prints the compression of each chunk written, one per line, as the `mcap`
reader sees them in OUT.
"""
import sys

from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer


def main():
    src, dst, kind = sys.argv[1:4]
    chunk = int(sys.argv[4]) if len(sys.argv) > 4 else 64 * 1024
    comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4}[kind]
    with open(src, "rb") as f, open(dst, "wb") as o:
        w = Writer(o, chunk_size=chunk, compression=comp)
        w.start(profile="ros2", library="recompress_mcap.py")
        schemas, channels = {}, {}
        for schema, channel, msg in make_reader(f).iter_messages(log_time_order=False):
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = w.register_channel(
                    channel.topic,
                    channel.message_encoding,
                    schemas.get(channel.schema_id, 0),
                    channel.metadata,
                )
            w.add_message(channels[channel.id], msg.log_time, msg.data, msg.publish_time, msg.sequence)
        w.finish()
    with open(dst, "rb") as f:
        for rec in StreamReader(f, skip_magic=False, emit_chunks=True).records:
            if isinstance(rec, Chunk):
                print(rec.compression)


if __name__ == "__main__":
    main()
