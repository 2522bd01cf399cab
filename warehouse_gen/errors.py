"""Library exceptions; the CLI turns them into one-line messages and exit codes."""

from __future__ import annotations

from .configbase import ConfigError


class WhgenError(Exception):
    """Base of whgen's runtime errors (bad data, refused operations)."""


class DatasetExistsError(WhgenError):
    """The output directory holds data that would be overwritten."""


class ShardError(WhgenError):
    """A shard file is missing, truncated, corrupted or does not match the manifest."""


class MeshImportError(WhgenError):
    """A mesh file that whgen cannot import (unreadable, empty, absurd, too large)."""


__all__ = ["ConfigError", "DatasetExistsError", "MeshImportError", "ShardError", "WhgenError"]
