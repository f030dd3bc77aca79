"""Reading an MCAP bag the way rosbag2 does: from its summary, or by a scan when it has none.

A bag is a `.mcap` file, or a bag directory (`metadata.yaml` next to `<bag>_0.mcap`).

A finalised file ends with a summary (schemas, channels, statistics, chunk and metadata
indexes), a footer and the magic; `mcap.reader.make_reader(file)` reads it through the
summary. A file whose recorder was killed (SIGKILL, power loss) has none: the summary is
only written at close. Its data section is still a sequence of complete records up to
the last chunk the recorder flushed, then a cut-off record. `make_reader` on the
seekable file fails (it looks for the footer first), and
`make_reader(non_seekable).iter_messages()` sorts every message before yielding, so it
dies on the cut too. What reads it is a linear scan that stops at the cut:

    reader = mcap.reader.NonSeekingReader(open(path, 'rb'))
    try:
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            ...
    except mcap.exceptions.EndOfFile:
        pass    # the cut-off record at the end of a killed recording

which is what `BagReader` does for such a file (`truncated` is then true).
"""
import io
import struct
from pathlib import Path

import yaml
from mcap.exceptions import EndOfFile, InvalidMagic, McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from push_bringup.bag_metadata import (MCAP_METADATA_KEY, MCAP_METADATA_NAME, ROS_DISTRO,
                                       STORAGE_ID, BagSummary, TopicSummary, parse_metadata_yaml)

MAGIC = bytes([137, 77, 67, 65, 80, 48, 13, 10])
# A footer record: opcode (1) + length (8) + summary_start, summary_offset_start (8 + 8) + crc (4).
FOOTER_RECORD_SIZE = 1 + 8 + 8 + 8 + 4


class BagError(Exception):
    """A bag that cannot be read or played; the message names the file and the cause."""


class TruncatedBag(BagError):
    """A file without summary and footer (a killed recording), refused when asked to."""


def resolve_bag_file(path):
    """The .mcap file of a bag given as a file or a bag directory."""
    path = Path(path)
    if path.is_dir():
        metadata = path / 'metadata.yaml'
        if metadata.is_file():
            try:
                files = parse_metadata_yaml(metadata.read_text())['relative_file_paths']
            except (ValueError, KeyError, TypeError, yaml.YAMLError) as error:
                raise BagError(f'{metadata}: not rosbag2 bag metadata ({error})') from None
            if len(files) != 1:
                raise BagError(f'{path}: bags split into {len(files)} files are not supported')
            return path / files[0]
        candidates = sorted(path.glob('*.mcap'))
        if len(candidates) != 1:
            raise BagError(f'{path}: a bag directory needs metadata.yaml or exactly one .mcap file '
                           f'(found {len(candidates)})')
        return candidates[0]
    if not path.exists():
        raise BagError(f'{path}: no such file or bag directory')
    return path


class BagReader:
    """An open MCAP bag: its channels, schemas, messages, statistics and rosbag2 metadata.

    allow_truncated: read a file without summary (a killed recording) up to its last
    complete record; if false, such a file raises BagError.
    """

    def __init__(self, path, allow_truncated=True):
        self.path = resolve_bag_file(path)
        try:
            self._stream = open(self.path, 'rb')
        except OSError as error:
            raise BagError(f'{self.path}: {error.strerror}') from None
        try:
            self.truncated = not self._check_ends()
            if self.truncated and not allow_truncated:
                raise TruncatedBag(
                    f'{self.path}: truncated MCAP file (no summary and footer: the recording '
                    'was not finalised); it is readable up to its last complete chunk')
            self._summary = None if self.truncated else self._read_summary()
            self._scanned = None
        except BaseException:
            self._stream.close()
            raise

    def close(self):
        self._stream.close()

    def __enter__(self):
        return self

    def __exit__(self, *_):
        self.close()

    # ------------------------------------------------------------------ structure
    def _check_ends(self):
        """Check the leading magic; return whether the file ends with footer and magic."""
        head = self._stream.read(len(MAGIC))
        if head != MAGIC:
            raise BagError(f'{self.path}: not an MCAP file (it does not start with the MCAP magic)')
        size = self._stream.seek(0, io.SEEK_END)
        if size < 2 * len(MAGIC) + FOOTER_RECORD_SIZE:
            return False
        self._stream.seek(size - len(MAGIC) - FOOTER_RECORD_SIZE)
        tail = self._stream.read()
        return tail[-len(MAGIC):] == MAGIC and tail[0] == 0x02 and \
            struct.unpack('<Q', tail[1:9])[0] == FOOTER_RECORD_SIZE - 9

    def _read_summary(self):
        self._stream.seek(0)
        try:
            summary = SeekingReader(self._stream).get_summary()
        except (McapError, struct.error, ValueError) as error:
            raise BagError(f'{self.path}: corrupt MCAP summary ({error})') from None
        if summary is None or summary.statistics is None:
            # A valid file written without a summary or statistics: count by a scan.
            return None
        return summary

    def _scan(self):
        """One linear pass over the file: schemas, channels, metadata, counts, times."""
        if self._scanned is not None:
            return self._scanned
        scan = {'schemas': {}, 'channels': {}, 'metadata': [], 'counts': {}, 'start': None, 'end': None}
        for kind, record in self._records():
            if kind == 'schema':
                scan['schemas'][record.id] = record
            elif kind == 'channel':
                scan['channels'][record.id] = record
            elif kind == 'metadata':
                scan['metadata'].append(record)
            elif kind == 'message':
                scan['counts'][record.channel_id] = scan['counts'].get(record.channel_id, 0) + 1
                scan['start'] = record.log_time if scan['start'] is None else min(scan['start'], record.log_time)
                scan['end'] = record.log_time if scan['end'] is None else max(scan['end'], record.log_time)
        self._scanned = scan
        return scan

    def _records(self):
        """Every schema, channel, metadata and message record in file order, up to a cut."""
        kinds = {Schema: 'schema', Channel: 'channel', Metadata: 'metadata', Message: 'message'}
        self._stream.seek(0)
        try:
            for record in StreamReader(self._stream).records:
                kind = kinds.get(type(record))
                if kind:
                    yield kind, record
                if isinstance(record, Footer):
                    return
        except EndOfFile:
            return      # the cut-off record of a killed recording
        except struct.error as error:
            # A cut that leaves under 8 bytes of a record's length field: mcap's stream
            # reader unpacks the short read instead of raising EndOfFile.
            if self.truncated and self._stream.tell() >= self.path.stat().st_size:
                return
            raise BagError(f'{self.path}: corrupt MCAP data ({error})') from None
        except (InvalidMagic, McapError, ValueError) as error:
            raise BagError(f'{self.path}: corrupt MCAP data ({error})') from None

    @property
    def schemas(self):
        return self._summary.schemas if self._summary else self._scan()['schemas']

    @property
    def channels(self):
        return self._summary.channels if self._summary else self._scan()['channels']

    def rosbag2_metadata(self):
        """The last `rosbag2` metadata record's bag information (a dict), or None."""
        if self._summary is not None:
            self._stream.seek(0)
            records = list(SeekingReader(self._stream).iter_metadata())
        else:
            records = self._scan()['metadata']
        texts = [r.metadata.get(MCAP_METADATA_KEY) for r in records if r.name == MCAP_METADATA_NAME]
        texts = [t for t in texts if t]
        if not texts:
            return None
        try:
            return parse_metadata_yaml(texts[-1])
        except (ValueError, yaml.YAMLError):
            return None

    def summary(self):
        """What `ros2 bag info` shows: counts from the Statistics record (or the scan)."""
        if self._summary is not None:
            statistics = self._summary.statistics
            counts = dict(statistics.channel_message_counts)
            start, end, total = (statistics.message_start_time, statistics.message_end_time,
                                 statistics.message_count)
        else:
            scan = self._scan()
            counts, total = scan['counts'], sum(scan['counts'].values())
            start, end = scan['start'] or 0, scan['end'] or 0
        metadata = self.rosbag2_metadata() or {}
        topics = []
        for channel_id, channel in sorted(self.channels.items()):
            schema = self.schemas.get(channel.schema_id)
            topics.append(TopicSummary(
                name=channel.topic, type=schema.name if schema else '',
                message_count=counts.get(channel_id, 0),
                offered_qos_profiles=channel.metadata.get('offered_qos_profiles', '[]'),
                type_description_hash=channel.metadata.get('topic_type_hash', ''),
                serialization_format=channel.message_encoding))
        return BagSummary(files=[self.path.name], size=self.path.stat().st_size,
                          start_ns=start, end_ns=end, message_count=total, topics=topics,
                          storage_id=metadata.get('storage_identifier', STORAGE_ID),
                          ros_distro=metadata.get('ros_distro', ROS_DISTRO),
                          truncated=self.truncated)

    # ------------------------------------------------------------------ messages
    def messages(self, topics=None):
        """(channel, message) for each message, in log-time order for a finalised file
        (through the chunk indexes), in file order (the order received) for a truncated one."""
        topics = None if topics is None else set(topics)
        if self._summary is not None:
            self._stream.seek(0)
            reader = SeekingReader(self._stream)
            try:
                for _, channel, message in reader.iter_messages(topics=topics, log_time_order=True):
                    yield channel, message
            except (McapError, struct.error, ValueError) as error:
                raise BagError(f'{self.path}: corrupt MCAP data ({error})') from None
            return
        channels = {}
        for kind, record in self._records():
            if kind == 'channel':
                channels[record.id] = record
            elif kind == 'message':
                channel = channels[record.channel_id]
                if topics is None or channel.topic in topics:
                    yield channel, record
