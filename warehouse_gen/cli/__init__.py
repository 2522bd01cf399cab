"""The ``whgen`` command line: thin click commands over library functions."""

from .main import main

__all__ = ["main"]
