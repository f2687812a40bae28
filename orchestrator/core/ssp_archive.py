"""An SSP archive unpacked safely: entries that leave the archive, links, duplicates,
encrypted entries and zip bombs are refused, each entry checked before any is written and
the bytes actually decompressed counted against the limits (`xmlsafe.ArchiveLimits`)."""
from __future__ import annotations

import lzma
import posixpath
import re
import stat
import zipfile
import zlib
from pathlib import Path

from .errors import SspError
from .xmlsafe import MIB, ArchiveLimits

_CHUNK_BYTES = 1 * MIB
# What reading a corrupt entry raises: bad CRC or header, truncated data, bad deflate/bzip2/lzma
# stream, unsupported compression or encryption.
_ENTRY_READ_ERRORS = (zipfile.BadZipFile, EOFError, OSError, RuntimeError, NotImplementedError,
                      ValueError, zlib.error, lzma.LZMAError)


_DRIVE_LETTER = re.compile(r"^[A-Za-z]:")


def unsafe_entry_reason(name: str) -> str | None:
    """Why an archive entry name may not be extracted, or None when it is safe."""
    if not name:
        return "empty entry name"
    if "\x00" in name:
        return "NUL character in entry name"
    if "\\" in name:
        return "backslash in entry name"
    if name.startswith("/"):
        return "absolute entry path"
    if _DRIVE_LETTER.match(name):
        return "drive letter in entry path"
    if ".." in name.split("/"):
        return "'..' component in entry path"
    if not _name_parts(name):
        return "entry names no file"
    return None


def extract(archive: Path, workdir: Path, limits: ArchiveLimits,
             wanted: set[str] | None = None) -> set[str]:
    """Extract `archive` under `workdir`, refusing unsafe names and enforcing `limits`. Every
    entry is checked; only those named in `wanted` (normalized names; None: all) are written.
    Returns the normalized names of all entries."""
    label = str(archive)
    try:
        zip_file = zipfile.ZipFile(archive)
    except zipfile.BadZipFile:
        raise SspError("not a zip archive (an .ssp must be a zip file)", file=label) from None
    except OSError as error:
        raise SspError(f"cannot read the archive: {error.strerror}", file=label) from None
    with zip_file:
        entries = zip_file.infolist()
        if len(entries) > limits.max_entries:
            raise SspError(f"too many entries (limit {limits.max_entries})", file=label,
                           element="entry count", value=len(entries))
        declared_total = 0
        targets: set[str] = set()
        for info in entries:
            name = info.orig_filename
            reason = unsafe_entry_reason(name)
            if reason is None and stat.S_ISLNK(info.external_attr >> 16):
                reason = "symbolic link entry"
            if reason is None and info.flag_bits & 0x1:
                reason = "encrypted entry"
            if reason is None and info.file_size > limits.max_entry_bytes:
                reason = (f"entry declares {info.file_size} bytes, above the per-entry limit of "
                          f"{limits.max_entry_bytes}")
            normalized = posixpath.normpath(name)
            if reason is None and normalized in targets:
                reason = "duplicate entry"
            if reason is not None:
                raise SspError(f"archive entry refused: {reason}", file=label,
                               element=f"entry {name!r}", value=name)
            targets.add(normalized)
            declared_total += info.file_size
        if declared_total > limits.max_total_bytes:
            raise SspError(f"entries declare {declared_total} bytes in total, above the limit of "
                           f"{limits.max_total_bytes}", file=label, element="total size",
                           value=declared_total)

        workdir.mkdir(parents=True, exist_ok=True)
        root = workdir.resolve()
        written_total = 0
        for info in entries:
            name = info.orig_filename
            if wanted is not None and posixpath.normpath(name) not in wanted:
                continue
            target = root.joinpath(*_name_parts(name))
            if not target.parent.resolve().is_relative_to(root):
                raise SspError("archive entry escapes the working directory", file=label,
                               element=f"entry {name!r}", value=name)
            try:
                if info.is_dir():
                    target.mkdir(parents=True, exist_ok=True)
                    continue
                target.parent.mkdir(parents=True, exist_ok=True)
                written_total += _copy_entry(zip_file, info, target, written_total, limits,
                                             label)
            except SspError:
                if target.is_file():
                    target.unlink()
                raise
            except _ENTRY_READ_ERRORS as error:
                if target.is_file():
                    target.unlink()
                raise SspError(f"corrupt or unwritable archive entry: {error}", file=label,
                               element=f"entry {name!r}", value=name) from None
    return targets


def _name_parts(name: str) -> list[str]:
    return [part for part in name.split("/") if part not in ("", ".")]


def _copy_entry(zip_file, info, target: Path, written_before: int, limits: ArchiveLimits,
                label: str) -> int:
    """Write one entry to `target`, counting the bytes actually decompressed; return the count."""
    name = info.orig_filename
    written = 0
    with zip_file.open(info) as source, open(target, "wb") as sink:
        while chunk := source.read(_CHUNK_BYTES):
            written += len(chunk)
            if written > limits.max_entry_bytes:
                raise SspError(f"entry holds more than the per-entry limit of "
                               f"{limits.max_entry_bytes} bytes", file=label,
                               element=f"entry {name!r}", value=written)
            if written_before + written > limits.max_total_bytes:
                raise SspError(f"archive holds more than the total limit of "
                               f"{limits.max_total_bytes} bytes", file=label,
                               element=f"entry {name!r}", value=written_before + written)
            sink.write(chunk)
    return written
