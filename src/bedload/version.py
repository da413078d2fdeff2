"""The installed package's version, from its metadata (``bedload --version``, and the provenance
of every file the package writes)."""

from __future__ import annotations

from importlib import metadata

try:
    __version__ = metadata.version("bedload")
except metadata.PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"
