"""Running independent parts of a map on threads.

Embree's casts, the compiled loops (:mod:`labels.radio.kernels`) and numpy's loops over large
arrays release the GIL, so a map's parts run in parallel on threads of one process: the
Monte-Carlo chunks and gather batches (each with its own random stream and output), the plane
images' sequences and the diffraction blocks (summed by the caller in item order). Results
come back in item order, so the map is the same on any number of threads.
"""

from __future__ import annotations


def parallel_map(fn, items, threads: int):
    """``[fn(i) for i in items]`` in order, on ``threads`` threads when more than one."""
    items = list(items)
    if threads <= 1 or len(items) <= 1:
        return [fn(i) for i in items]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=threads) as pool:
        return list(pool.map(fn, items))
