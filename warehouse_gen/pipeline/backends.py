"""Where shard tasks run: this machine (joblib processes) or a Dask cluster.

Every task is a pure function of its arguments (explicit seeds), writes one shard atomically
into the shared output directory and returns its record; results arrive in completion order.
The bytes written do not depend on the backend or the number of workers.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

from warehouse_gen.errors import WhgenError

BACKENDS = ("local", "dask")
#: Seconds to wait for a Dask scheduler before giving up with a clear message.
SCHEDULER_TIMEOUT_S = 10


def run_tasks(
    fn: Callable, tasks: list[tuple], *, workers: int = 1, backend: str = "local", scheduler=None
) -> Iterator:
    """Yield ``fn(*args)`` for every ``args`` in ``tasks``, in completion order.

    Parameters
    ----------
    workers : int
        Local processes (``local``), or workers of a temporary local Dask cluster (``dask``
        without ``scheduler``).
    backend : {"local", "dask"}
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); implies ``dask``.
    """
    if scheduler:
        backend = "dask"
    if backend not in BACKENDS:
        raise WhgenError(f"unknown backend {backend!r} (choose {', '.join(BACKENDS)})")
    if not tasks:
        return
    if backend == "local":
        yield from _local(fn, tasks, workers)
    else:
        yield from _dask(fn, tasks, workers, scheduler)


def runs_in_process(
    n_tasks: int, *, workers: int = 1, backend: str = "local", scheduler=None
) -> bool:
    """Whether :func:`run_tasks` runs ``n_tasks`` tasks in this process (callbacks passed to the
    tasks then reach the caller directly)."""
    return backend == "local" and not scheduler and (workers == 1 or n_tasks <= 1)


#: joblib's process pool (loky, with psutil installed) replaces a worker whose memory grew by
#: 300 MB after its first task, as a leak guard, and warns when tasks are waiting. A radio worker
#: holds that much by design (a 128 px map's Embree scene, photon maps and compiled loops:
#: about 500 MB), so the replacement after a shard is routine (a second of start-up against
#: minutes of maps) and the warning would only alarm.
LOKY_REPLACED_WORKER = "A worker stopped while some jobs were given to the executor"


def _local(fn, tasks, workers):
    if runs_in_process(len(tasks), workers=workers):
        for args in tasks:
            yield fn(*args)
        return
    import warnings

    from joblib import Parallel, delayed

    parallel = Parallel(n_jobs=min(workers, len(tasks)), return_as="generator_unordered")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=LOKY_REPLACED_WORKER, category=UserWarning)
        yield from parallel(delayed(fn)(*args) for args in tasks)


def _dask(fn, tasks, workers, scheduler):
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise WhgenError(
            "the dask backend needs dask.distributed: pip install 'dask[distributed]' "
            "(in a clone of whgen: pip install -e '.[dask]')"
        ) from None
    cluster = None
    try:
        if scheduler:
            try:
                client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s")
            except (OSError, TimeoutError) as err:
                raise WhgenError(f"cannot reach the Dask scheduler at {scheduler}: {err}") from None
        else:
            cluster = LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
            client = Client(cluster)
        with client:
            check_versions(client)
            futures = [client.submit(fn, *args, pure=False) for args in tasks]
            for future in as_completed(futures):
                yield future.result()
    finally:
        if cluster is not None:
            cluster.close()


def check_versions(client) -> None:
    """Refuse to run when a worker has another whgen (or another Python package set)."""
    from warehouse_gen import __version__

    def worker_version():
        import warehouse_gen

        return warehouse_gen.__version__

    try:
        found = client.run(worker_version)
    except Exception as err:  # a worker without whgen raises ModuleNotFoundError remotely
        raise WhgenError(f"Dask workers cannot run whgen ({type(err).__name__}: {err})") from None
    if not found:
        raise WhgenError("the Dask cluster has no workers")
    bad = {addr: v for addr, v in found.items() if v != __version__}
    if bad:
        addr, v = next(iter(bad.items()))
        raise WhgenError(
            f"whgen version mismatch: this client runs {__version__}, worker {addr} runs {v} "
            f"({len(bad)} of {len(found)} workers differ); install the same whgen everywhere"
        )
    try:
        client.get_versions(check=True)
    except ValueError as err:  # dask reports mismatched core packages
        raise WhgenError(f"Dask cluster package mismatch: {str(err).splitlines()[0]}") from None
