"""Independent, resumable tasks on Dask: the campaign runner every long job of hitgeom uses.

A task is a call ``fn(item, **kwargs)`` that stores its own result (atomically) and returns
quickly when that result exists already, so the state of a campaign is what its directory
holds: a killed or interrupted campaign restarted with the same call submits the same tasks and
the finished ones cost nothing. :func:`run_tasks` runs them on a local Dask cluster (one
single-threaded worker process per core) or on any Dask scheduler, shows a progress bar with
ETA, and collects failures instead of stopping at the first: one task's failure never loses the
others' results.
"""

from __future__ import annotations

import os


def dask_client(scheduler=None, n_workers: int | None = None):
    """(client, cluster): a client of ``scheduler`` (an address or a Client; cluster None), or
    of a new local cluster of ``n_workers`` single-threaded processes (default: one per core)."""
    from dask.distributed import Client, LocalCluster

    if isinstance(scheduler, Client):
        return scheduler, None
    if scheduler is not None:
        return Client(scheduler), None
    n = n_workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0")
    return Client(cluster), cluster


def run_tasks(fn, items, *, keys, kwargs=None, scheduler=None, n_workers: int | None = None,
              progress: bool = True, desc: str = "tasks", unit: str = "task", total: int | None = None,
              inline: bool | None = None) -> dict:
    """Run ``fn(item, **kwargs)`` for every item; returns the failures.

    Parameters
    ----------
    fn : callable
        A module-level function (Dask pickles it); it must store its own result.
    items : sequence
        One per task.
    keys : sequence of str
        A unique name per task (Dask keys; the failures are reported under them).
    kwargs : dict, optional
        Keyword arguments of every call.
    scheduler : str or distributed.Client, optional
        An existing Dask scheduler (e.g. ``tcp://host:8786``, one started by dask-jobqueue on a
        SLURM cluster). Default: a local cluster.
    n_workers : int, optional
        Workers of the local cluster (default: one per core).
    progress : bool
        A progress bar of tasks done, with ETA (tqdm, stderr).
    desc, unit : str
        The bar's label and unit.
    total : int, optional
        The bar's total when the campaign has more tasks than these (those done before count
        as done); default ``len(items)``.
    inline : bool, optional
        Run in this process, one after another, instead of on Dask; default: when there is
        no scheduler and at most one task or ``n_workers == 1`` (a cluster is not worth
        starting).

    Returns
    -------
    dict
        ``key -> "ExceptionType: message"`` for every task that raised (empty when all
        succeeded).
    """
    items, keys = list(items), list(keys)
    if len(items) != len(keys) or len(set(keys)) != len(keys):
        raise ValueError("run_tasks: one unique key per item is needed")
    kwargs = kwargs or {}
    failed: dict = {}
    if not items:
        return failed
    total = len(items) if total is None else total
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=total, initial=total - len(items), unit=unit, desc=desc, dynamic_ncols=True)

    def done(key, exc=None):
        if exc is not None:
            failed[key] = f"{type(exc).__name__}: {exc}"
            if bar is not None:
                bar.set_postfix(failed=len(failed))
        elif bar is not None:
            bar.update(1)

    if inline is None:
        inline = scheduler is None and (len(items) <= 1 or n_workers == 1)
    try:
        if inline:
            for item, key in zip(items, keys):
                try:
                    fn(item, **kwargs)
                except Exception as exc:  # one task's failure must not stop the others
                    done(key, exc)
                else:
                    done(key)
            return failed
        from dask.distributed import as_completed

        client, cluster = dask_client(scheduler, n_workers)
        try:
            futures = [client.submit(fn, item, key=key, pure=False, **kwargs) for item, key in zip(items, keys)]
            for fut in as_completed(futures):
                try:
                    fut.result()
                except Exception as exc:  # reported after the others finished
                    done(fut.key, exc)
                else:
                    done(fut.key)
        finally:
            if client is not scheduler:  # a client made here, not the caller's
                client.close()
            if cluster is not None:
                cluster.close()
    finally:
        if bar is not None:
            bar.close()
    return failed
