"""MCAP writer options chosen as `ros2 bag record` (rosbag2 jazzy, storage `mcap`) does.

rosbag2's MCAP plugin writes uncompressed chunks by default, and takes its writer options
from a storage preset profile (`--storage-preset-profile`) and/or a YAML storage config
file (`--storage-config-file`, the fields of mcap::McapWriterOptions), the file overlaid
on the preset. This module maps both onto `mcap.writer.Writer` keyword arguments.

What the Python writer cannot honour is refused with the field's name rather than
silently ignored; the one approximation is the compression level: the Python writer
compresses zstd at zstandard's default level (3), so `zstd_fast` (rosbag2: "Fastest")
and `zstd_small` (rosbag2: "Slowest") differ here in chunk size only, and a
`compressionLevel` in a config file is refused.

`--compression-mode message` is refused as rosbag2 refuses it for MCAP ("consider chunk
compression"); `file` mode is not implemented by this recorder and is refused too.
"""
from pathlib import Path

import yaml
from mcap.writer import CompressionType

# McapWriterOptions' default chunk size (768 KiB), which rosbag2 keeps.
DEFAULT_CHUNK_SIZE = 786432

PRESET_PROFILES = ('none', 'fastwrite', 'zstd_fast', 'zstd_small')
COMPRESSION_MODES = ('none', 'file', 'message')
COMPRESSION_FORMATS = ('zstd',)
_COMPRESSIONS = {'None': CompressionType.NONE, 'Lz4': CompressionType.LZ4, 'Zstd': CompressionType.ZSTD}
# Config-file fields (McapWriterOptions) and the writer argument each sets.
_BOOL_FIELDS = {'noChunking': ('use_chunking', False), 'noStatistics': ('use_statistics', False),
                'noSummaryOffsets': ('use_summary_offsets', False), 'enableDataCRC': ('enable_data_crcs', True)}


class StorageOptionsError(ValueError):
    """A preset, config file or compression option this recorder cannot honour."""


def _preset(profile):
    if profile in (None, '', 'none'):
        return {}
    if profile == 'fastwrite':
        return {'use_chunking': False, 'enable_crcs': False}
    if profile == 'zstd_fast':
        return {'compression': CompressionType.ZSTD}
    if profile == 'zstd_small':
        return {'compression': CompressionType.ZSTD, 'chunk_size': 4 * 1024 * 1024}
    raise StorageOptionsError(f"--storage-preset-profile: unknown MCAP storage preset profile {profile!r} "
                              f"(valid options are {', '.join(map(repr, PRESET_PROFILES))})")


def _from_config(path):
    try:
        config = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise StorageOptionsError(f'--storage-config-file: cannot read {path}: {error}') from None
    if config is None:
        return {}
    if not isinstance(config, dict):
        raise StorageOptionsError(f'--storage-config-file: {path}: expected a mapping of McapWriterOptions fields')
    options = {}
    for key, value in config.items():
        if key == 'chunkSize':
            if not isinstance(value, int) or isinstance(value, bool) or value <= 0:
                raise StorageOptionsError(f'{path}: chunkSize: must be a positive integer (bytes), got {value!r}')
            options['chunk_size'] = value
        elif key == 'compression':
            if value not in _COMPRESSIONS:
                raise StorageOptionsError(f"{path}: compression: must be one of {', '.join(_COMPRESSIONS)}, "
                                          f'got {value!r}')
            options['compression'] = _COMPRESSIONS[value]
        elif key in _BOOL_FIELDS:
            if not isinstance(value, bool):
                raise StorageOptionsError(f'{path}: {key}: must be true or false, got {value!r}')
            argument, when_true = _BOOL_FIELDS[key]
            options[argument] = when_true if value else not when_true
        else:
            raise StorageOptionsError(
                f"{path}: {key}: not supported by this recorder (supported: chunkSize, compression, "
                f"{', '.join(_BOOL_FIELDS)})")
    return options


def writer_options(preset_profile=None, config_file=None, compression_mode='none', compression_format=''):
    """Keyword arguments for mcap.writer.Writer, as rosbag2 would configure its writer."""
    mode = (compression_mode or 'none').lower()
    if mode not in COMPRESSION_MODES:
        raise StorageOptionsError(f"--compression-mode: must be one of {', '.join(COMPRESSION_MODES)}, got {mode!r}")
    if compression_format and mode == 'none':
        raise StorageOptionsError('Invalid choice: Cannot specify compression format without a compression mode.')
    if mode == 'message':
        raise StorageOptionsError("--compression-mode message: MCAP storage does not support message compression; "
                                  "use chunk compression (--storage-preset-profile zstd_fast, or "
                                  "'compression: Zstd' in a --storage-config-file)")
    if mode == 'file':
        raise StorageOptionsError('--compression-mode file: not implemented by this recorder; '
                                  'use chunk compression (--storage-preset-profile zstd_fast)')
    options = {'chunk_size': DEFAULT_CHUNK_SIZE, 'compression': CompressionType.NONE}
    options.update(_preset(preset_profile))
    if config_file:
        options.update(_from_config(config_file))
    return options
