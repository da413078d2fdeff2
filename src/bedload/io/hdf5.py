"""Opening HDF5 files for reading with one clear error line for every way they can be bad.

Run files are written in SWMR mode (``bedload.io.runfile``): while the writer has the file
open, and after a writer was killed, the superblock still says "open for write" and a plain
read-only open is refused. Such files are opened as SWMR readers, which see everything the
writer flushed. A SWMR reader does not check the file length, so the length is checked here
against the end-of-file address stored in the superblock: a truncated file gives an error
instead of reads that wait for data that will never come.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

import h5py

from bedload.errors import RunFileError

SIGNATURE = b"\x89HDF\r\n\x1a\n"


def open_hdf5(path: str | Path, what: str = "file") -> h5py.File:
    """Open ``path`` read-only; ``what`` ("run file", "checkpoint") names it in errors."""
    path = Path(path)
    if not path.exists():
        raise RunFileError(f"{path}: no such {what}")
    if path.is_dir():
        raise RunFileError(f"{path}: is a folder, not a {what}")
    try:
        with path.open("rb") as f:
            head = f.read(64)
    except OSError as exc:
        raise RunFileError(f"{path}: cannot read the {what} ({exc.strerror})") from None
    if not head.startswith(SIGNATURE):
        raise RunFileError(f"{path}: not an HDF5 file, so not a bedload {what}")
    try:
        return h5py.File(path, "r")
    except (OSError, RuntimeError) as exc:  # garbage after the signature can give either
        message = str(exc)
    if "already open for write" in message or "lock" in message:
        stored = _stored_end_of_file(head)
        size = os.path.getsize(path)
        if stored is not None and size < stored:
            raise RunFileError(
                f"{path}: truncated {what} ({size} of {stored} bytes; its writer was killed or "
                "the copy is incomplete)"
            )
        try:
            return h5py.File(path, "r", swmr=True)
        except (OSError, RuntimeError) as exc:
            message = str(exc)
    if "truncated" in message:
        raise RunFileError(f"{path}: truncated {what} ({message.split('(', 1)[-1].rstrip(')')})")
    raise RunFileError(f"{path}: corrupt {what} ({message})")


FORMATS = {
    "bedload-run": ("format", "a bedload run file (`bedload run`)"),
    "bedload-checkpoint": ("format", "a bedload checkpoint (`bedload run --resume`)"),
    "bedload-profiles": ("kind", "a bedload profiles file (`bedload upscale`)"),
}
"""Root attribute value -> (attribute, what the file is): the HDF5 files bedload writes."""


def describe(file: h5py.File) -> str:
    """What an open HDF5 file is, for messages that refuse it ("an empty HDF5 file" ...)."""
    for value, (attribute, text) in FORMATS.items():
        stored = file.attrs.get(attribute)
        if isinstance(stored, bytes):
            stored = stored.decode(errors="replace")
        if stored == value:
            return text
    if not len(file) and not len(file.attrs):
        return "an empty HDF5 file"
    return "an HDF5 file that bedload did not write"


def _stored_end_of_file(head: bytes) -> int | None:
    """End-of-file address of a version 2/3 superblock (the one ``libver="latest"`` writes)."""
    version = head[8]
    if version not in (2, 3):
        return None
    size_of_offsets = head[9]
    fmt = {4: "<I", 8: "<Q"}.get(size_of_offsets)
    if fmt is None:
        return None
    # signature 8, version, offset size, length size, flags: 12 bytes; then base address,
    # superblock extension address, end-of-file address
    start = 12 + 2 * size_of_offsets
    return int(struct.unpack(fmt, head[start:start + size_of_offsets])[0])


def _rot(x: int, k: int) -> int:
    return ((x << k) | (x >> (32 - k))) & 0xFFFFFFFF


def lookup3(data: bytes, initval: int = 0) -> int:
    """Bob Jenkins' lookup3 ``hashlittle``, the checksum HDF5 stores after its metadata
    (``H5_checksum_lookup3``)."""
    mask = 0xFFFFFFFF
    a = b = c = (0xDEADBEEF + len(data) + initval) & mask
    pos, length = 0, len(data)
    while length > 12:
        a = (a + int.from_bytes(data[pos:pos + 4], "little")) & mask
        b = (b + int.from_bytes(data[pos + 4:pos + 8], "little")) & mask
        c = (c + int.from_bytes(data[pos + 8:pos + 12], "little")) & mask
        a = (a - c) & mask; a ^= _rot(c, 4); c = (c + b) & mask  # noqa: E702
        b = (b - a) & mask; b ^= _rot(a, 6); a = (a + c) & mask  # noqa: E702
        c = (c - b) & mask; c ^= _rot(b, 8); b = (b + a) & mask  # noqa: E702
        a = (a - c) & mask; a ^= _rot(c, 16); c = (c + b) & mask  # noqa: E702
        b = (b - a) & mask; b ^= _rot(a, 19); a = (a + c) & mask  # noqa: E702
        c = (c - b) & mask; c ^= _rot(b, 4); b = (b + a) & mask  # noqa: E702
        pos += 12
        length -= 12
    if length == 0:
        return c
    tail = data[pos:] + bytes(12 - length)
    a = (a + int.from_bytes(tail[0:4], "little")) & mask
    b = (b + int.from_bytes(tail[4:8], "little")) & mask
    c = (c + int.from_bytes(tail[8:12], "little")) & mask
    c ^= b; c = (c - _rot(b, 14)) & mask  # noqa: E702
    a ^= c; a = (a - _rot(c, 11)) & mask  # noqa: E702
    b ^= a; b = (b - _rot(a, 25)) & mask  # noqa: E702
    c ^= b; c = (c - _rot(b, 16)) & mask  # noqa: E702
    a ^= c; a = (a - _rot(c, 4)) & mask  # noqa: E702
    b ^= a; b = (b - _rot(a, 14)) & mask  # noqa: E702
    c ^= b; c = (c - _rot(b, 24)) & mask  # noqa: E702
    return c


def open_by_another_process(path: Path) -> int | None:
    """The id of another process that has ``path`` open (Linux ``/proc``), or None."""
    target = path.resolve()
    proc = Path("/proc")
    if not proc.is_dir():
        return None
    for entry in proc.iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            for fd in (entry / "fd").iterdir():
                if Path(os.readlink(fd)) == target:
                    return int(entry.name)
        except OSError:  # gone, or not ours to look at
            continue
    return None


def clear_write_flag(path: str | Path) -> bool:
    """Clear the "open for write" flags a killed writer left in a version 2/3 superblock (what
    HDF5's ``h5clear -s`` does), so that a plain ``h5py.File(path, "r")`` opens the file.
    Returns False when nothing was set. Refuses a file that is not HDF5, a truncated file, a
    superblock whose checksum does not match (it is rewritten only when it was read right) and
    a file that another process of this machine has open (a SWMR writer drops HDF5's file
    lock, so ``/proc`` is asked; elsewhere that check is skipped)."""
    path = Path(path)
    with open_hdf5(path, "file"):  # one-line errors for missing, non-HDF5, truncated files
        pass
    holder = open_by_another_process(path)
    if holder is not None:
        raise RunFileError(f"{path}: still open by process {holder}; left as it is")
    with path.open("r+b") as f:
        head = f.read(64)
        version, size_of_offsets = head[8], head[9]
        if version not in (2, 3) or size_of_offsets not in (4, 8):
            raise RunFileError(f"{path}: superblock version {version}: no write flags to clear")
        end = 12 + 4 * size_of_offsets
        stored = int.from_bytes(head[end:end + 4], "little")
        if lookup3(head[:end]) != stored:
            raise RunFileError(f"{path}: superblock checksum does not match; left as it is")
        if head[11] == 0:
            return False
        fixed = head[:11] + b"\x00" + head[12:end]
        f.seek(0)
        f.write(fixed + lookup3(fixed).to_bytes(4, "little"))
        f.flush()
        os.fsync(f.fileno())
    return True
