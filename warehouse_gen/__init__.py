"""whgen's warehouse scene generator: scenes, depth maps, shards, pipeline and CLI.

The loader side (reading shards) needs numpy and h5py only.
"""

__version__ = "0.1.0"
