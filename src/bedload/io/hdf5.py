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
