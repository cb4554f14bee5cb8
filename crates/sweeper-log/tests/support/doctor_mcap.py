"""Structural check of an MCAP file, written from the MCAP specification
alone (Python standard library, no sweeper code and no MCAP library), in
the spirit of the official `mcap doctor`, which cannot be installed here:

    python3 doctor_mcap.py FILE.mcap

- leading and trailing magic; the Header first, the Footer last;
- every record's length stays inside its container;
- chunks: the uncompressed size and CRC match, every inner record parses,
  every message's log time lies within the chunk's stated time range;
- every message names a channel defined before it, every channel a schema
  (the `ros2` profile needs one, encoded `ros2msg`, messages `cdr`);
- every MessageIndex entry points at a message of its channel with its log
  time, and indexes every message of that channel in the chunk;
- DataEnd's data-section CRC and the Footer's summary CRC;
- the summary: schemas and channels equal to the data section's, one
  ChunkIndex per chunk with the chunk's offset, length, times, sizes and
  message-index offsets, Statistics equal to what was counted, and every
  SummaryOffset group holding only records of its opcode.

Prints one `ok:` line, or every problem found and exits 1.
"""
import struct
import sys
import zlib

MAGIC = b"\x89MCAP0\r\n"
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK = 1, 2, 3, 4, 5, 6
MESSAGE_INDEX, CHUNK_INDEX, STATISTICS, SUMMARY_OFFSET, DATA_END = 7, 8, 11, 14, 15


class Body:
    """A cursor over one record's body; running past its end is an error."""

    def __init__(self, data, what):
        self.d, self.i, self.what = data, 0, what

    def take(self, n):
        if self.i + n > len(self.d):
            raise ValueError(f"{self.what}: field runs past the record's end")
        b = self.d[self.i : self.i + n]
        self.i += n
        return b

    def u8(self):
        return self.take(1)[0]

    def u16(self):
        return struct.unpack("<H", self.take(2))[0]

    def u32(self):
        return struct.unpack("<I", self.take(4))[0]

    def u64(self):
        return struct.unpack("<Q", self.take(8))[0]

    def string(self):
        return self.take(self.u32()).decode("utf-8")

    def bytes32(self):
        return self.take(self.u32())

    def rest(self):
        return self.take(len(self.d) - self.i)

    def map(self, key, value):
        inner = Body(self.take(self.u32()), self.what + " map")
        out = {}
        while inner.i < len(inner.d):
            k = key(inner)
            out[k] = value(inner)
        return out


def records(data, start, end, where):
    """(offset, opcode, body) of each record in data[start:end]."""
    i = start
    while i < end:
        if i + 9 > end:
            raise ValueError(f"{where}: record header cut at byte {i}")
        op, n = struct.unpack("<BQ", data[i : i + 9])
        if i + 9 + n > end:
            raise ValueError(f"{where}: record 0x{op:02x} at byte {i} is {n} bytes, past the end")
        yield i, op, data[i + 9 : i + 9 + n]
        i += 9 + n


def schema_of(b):
    r = Body(b, "Schema")
    return r.u16(), (r.string(), r.string(), r.bytes32())


def channel_of(b):
    r = Body(b, "Channel")
    cid, sid = r.u16(), r.u16()
    topic, enc = r.string(), r.string()
    meta = r.map(Body.string, Body.string)
    return cid, (sid, topic, enc, tuple(sorted(meta.items())))


def decompress(kind, data, size):
    if kind == "":
        return data
    if kind == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if kind == "lz4":
        import lz4.frame

        return lz4.frame.decompress(data)
    raise ValueError(f"unknown chunk compression {kind!r}")


def doctor(data):
    problems = []
    if not (data.startswith(MAGIC) and data.endswith(MAGIC)) or len(data) < 2 * len(MAGIC):
        return ["leading or trailing magic missing"]
    end = len(data) - len(MAGIC)
    top = list(records(data, len(MAGIC), end, "file"))
    if not top or top[0][1] != HEADER:
        problems.append("the first record is not a Header")
    else:
        h = Body(top[0][2], "Header")
        profile = h.string()
        if profile != "ros2":
            problems.append(f"profile {profile!r}, not 'ros2'")
    if not top or top[-1][1] != FOOTER:
        return problems + ["the last record is not a Footer"]
    f = Body(top[-1][2], "Footer")
    summary_start, summary_offset_start, summary_crc = f.u64(), f.u64(), f.u32()

    schemas, channels = {}, {}
    chunks = {}  # offset -> facts to compare with its ChunkIndex
    counts = {}  # channel id -> messages
    n_messages, t_min, t_max = 0, None, None
    data_end_at = None
    last_chunk = None

    def define(table, kind, key, value, where):
        if key in table and table[key] != value:
            problems.append(f"{where}: {kind} {key} redefined differently")
        table[key] = value

    def message(b, where, lo=None, hi=None):
        nonlocal n_messages, t_min, t_max
        r = Body(b, "Message")
        cid, _seq, log_time, _pub = r.u16(), r.u32(), r.u64(), r.u64()
        if cid not in channels:
            problems.append(f"{where}: message on undefined channel {cid}")
        if lo is not None and not (lo <= log_time <= hi):
            problems.append(f"{where}: log time {log_time} outside the chunk's {lo}..{hi}")
        counts[cid] = counts.get(cid, 0) + 1
        n_messages += 1
        t_min = log_time if t_min is None else min(t_min, log_time)
        t_max = log_time if t_max is None else max(t_max, log_time)
        return cid, log_time

    for off, op, b in top[1:-1]:
        if data_end_at is not None:
            break
        where = f"record 0x{op:02x} at byte {off}"
        if op == SCHEMA:
            define(schemas, "schema", *schema_of(b), where)
        elif op == CHANNEL:
            define(channels, "channel", *channel_of(b), where)
        elif op == MESSAGE:
            message(b, where)
        elif op == CHUNK:
            r = Body(b, "Chunk")
            lo, hi, size, crc = r.u64(), r.u64(), r.u64(), r.u32()
            kind = r.string()
            packed = r.take(r.u64())
            inner = decompress(kind, packed, size)
            if len(inner) != size:
                problems.append(f"{where}: {len(inner)} bytes uncompressed, header says {size}")
            if crc != 0 and zlib.crc32(inner) != crc:
                problems.append(f"{where}: uncompressed CRC mismatch")
            at = {}  # offset in chunk -> (channel, log time)
            for ioff, iop, ib in records(inner, 0, len(inner), where):
                iwhere = f"{where}, inner record at {ioff}"
                if iop == SCHEMA:
                    define(schemas, "schema", *schema_of(ib), iwhere)
                elif iop == CHANNEL:
                    define(channels, "channel", *channel_of(ib), iwhere)
                elif iop == MESSAGE:
                    at[ioff] = message(ib, iwhere, lo, hi)
                else:
                    problems.append(f"{iwhere}: opcode 0x{iop:02x} inside a chunk")
            last_chunk = off
            chunks[off] = {
                "length": 9 + len(b),
                "times": (lo, hi),
                "compression": kind,
                "sizes": (len(packed), size),
                "messages": at,
                "indexes": {},
            }
        elif op == MESSAGE_INDEX:
            if last_chunk is None:
                problems.append(f"{where}: MessageIndex before any chunk")
                continue
            r = Body(b, "MessageIndex")
            cid = r.u16()
            entries = Body(r.bytes32(), "MessageIndex entries")
            c = chunks[last_chunk]
            c["indexes"][cid] = off
            listed = set()
            while entries.i < len(entries.d):
                t, moff = entries.u64(), entries.u64()
                listed.add(moff)
                if c["messages"].get(moff) != (cid, t):
                    problems.append(f"{where}: entry ({t}, {moff}) is no message of channel {cid}")
            missing = [o for o, (ch, _) in c["messages"].items() if ch == cid and o not in listed]
            if missing:
                problems.append(f"{where}: {len(missing)} messages of channel {cid} not indexed")
        elif op == DATA_END:
            data_end_at = off
            want = Body(b, "DataEnd").u32()
            if want != 0 and zlib.crc32(data[:off]) != want:
                problems.append("DataEnd: data-section CRC mismatch")
    if data_end_at is None:
        problems.append("no DataEnd record")
    for cid, (sid, topic, enc, _) in channels.items():
        if sid not in schemas:
            problems.append(f"channel {cid} ({topic}): schema {sid} undefined")
        elif schemas[sid][1] != "ros2msg" or enc != "cdr":
            problems.append(f"channel {cid} ({topic}): {schemas[sid][1]}/{enc}, not ros2msg/cdr")

    if summary_start == 0:
        problems.append("no summary section")
    else:
        footer_at = top[-1][0]
        if summary_crc != 0 and zlib.crc32(data[summary_start : footer_at + 9 + 16]) != summary_crc:
            problems.append("Footer: summary CRC mismatch")
        groups_end = summary_offset_start or footer_at
        summary = list(records(data, summary_start, groups_end, "summary"))
        indexed = set()
        stats = None
        for off, op, b in summary:
            where = f"summary record 0x{op:02x} at byte {off}"
            if op == SCHEMA:
                sid, value = schema_of(b)
                if schemas.get(sid) != value:
                    problems.append(f"{where}: schema {sid} differs from the data section's")
            elif op == CHANNEL:
                cid, value = channel_of(b)
                if channels.get(cid) != value:
                    problems.append(f"{where}: channel {cid} differs from the data section's")
            elif op == CHUNK_INDEX:
                r = Body(b, "ChunkIndex")
                lo, hi, start, length = r.u64(), r.u64(), r.u64(), r.u64()
                mi = r.map(Body.u16, Body.u64)
                _mi_len, kind, packed, size = r.u64(), r.string(), r.u64(), r.u64()
                c = chunks.get(start)
                if c is None:
                    problems.append(f"{where}: no chunk at byte {start}")
                    continue
                indexed.add(start)
                got = (length, (lo, hi), kind, (packed, size), mi)
                want = (c["length"], c["times"], c["compression"], c["sizes"], c["indexes"])
                if got != want:
                    problems.append(f"{where}: says {got}, the chunk is {want}")
            elif op == STATISTICS:
                r = Body(b, "Statistics")
                stats = (r.u64(), r.u16(), r.u32(), r.u32(), r.u32(), r.u32(), r.u64(), r.u64())
                stats += (r.map(Body.u16, Body.u64),)
        if set(chunks) != indexed:
            problems.append(f"{len(set(chunks) - indexed)} chunks without a ChunkIndex")
        if stats is None:
            problems.append("no Statistics record")
        else:
            want = (n_messages, len(schemas), len(channels), 0, 0, len(chunks))
            want += (t_min or 0, t_max or 0, {k: v for k, v in counts.items()})
            if (stats[:3], stats[5:]) != (want[:3], want[5:]):
                problems.append(f"Statistics say {stats}, counted {want}")
        if summary_offset_start:
            by_start = {off: (op, 9 + len(b)) for off, op, b in summary}
            for off, op, b in records(data, summary_offset_start, footer_at, "summary offsets"):
                if op != SUMMARY_OFFSET:
                    continue
                r = Body(b, "SummaryOffset")
                gop, gstart, glen = r.u8(), r.u64(), r.u64()
                i = gstart
                while i < gstart + glen:
                    if i not in by_start or by_start[i][0] != gop:
                        problems.append(f"SummaryOffset 0x{gop:02x}: byte {i} is no such record")
                        break
                    i += by_start[i][1]
    return problems or [
        f"ok: {n_messages} messages on {len(channels)} channels in {len(chunks)} chunks"
    ]


def main():
    with open(sys.argv[1], "rb") as f:
        data = f.read()
    try:
        out = doctor(data)
    except (ValueError, UnicodeDecodeError, struct.error) as e:
        out = [str(e)]
    for line in out:
        print(line)
    sys.exit(0 if out[0].startswith("ok:") else 1)


if __name__ == "__main__":
    main()
