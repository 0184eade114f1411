"""Spreading independent cases over processes, with results that do not depend on how.

The sweeps (:func:`arso.robustness.robustness`, :func:`arso.compare.compare`,
:func:`arso.paper.replicate`) split their cases into tasks fixed by the inputs alone, never
by the number of workers, and every case carries its own seed, so ``jobs=1`` and
``jobs=8`` give bit-identical results. Each worker limits BLAS to one thread: the matrices
are small, and one BLAS thread pool per process on top of the processes would oversubscribe
the cores.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any, TypeVar

__all__ = ["default_jobs", "check_jobs", "parallel_map", "parallel_calls", "iter_calls"]

T = TypeVar("T")
R = TypeVar("R")


def default_jobs() -> int:
    """Number of cores this process may run on (the default ``jobs`` of the sweeps).

    Returns
    -------
    int
        At least 1.

    Examples
    --------
    >>> default_jobs() >= 1
    True
    """
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def check_jobs(jobs: int | None) -> int:
    """The number of worker processes for a ``jobs`` argument.

    Parameters
    ----------
    jobs : int or None
        Processes to use; ``None`` for :func:`default_jobs`.

    Returns
    -------
    int
        ``jobs``, or the default.

    Raises
    ------
    ValueError
        If ``jobs`` is not a positive whole number.
    """
    if jobs is None:
        return default_jobs()
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a positive whole number of processes, got {jobs!r}")
    return jobs


def _in_process(workers: int, tasks: int) -> bool:
    """Whether the work runs in this process: one job, one task, or no ``fork``."""
    return workers == 1 or tasks <= 1 or "fork" not in multiprocessing.get_all_start_methods()


def _limit_blas(initializer: Callable[..., None] | None, initargs: tuple[Any, ...]) -> None:
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")
    if initializer is not None:
        initializer(*initargs)


def parallel_map(function: Callable[[T], R], tasks: Iterable[T], jobs: int | None = None, *,
                 initializer: Callable[..., None] | None = None, initargs: tuple[Any, ...] = ()) -> Iterator[R]:
    """``map(function, tasks)`` over ``jobs`` processes, results in task order.

    The workers are forked, so they inherit the parent's imports and whatever
    ``initializer``'s arguments refer to (designs with closures included); only the tasks
    and the results are pickled, and ``function`` must be a module-level function. With
    one job, a single task, or on a platform that cannot fork, everything runs in this
    process (``initializer`` is called here first), with BLAS limited to one thread as in
    the workers.

    Parameters
    ----------
    function : callable
        Applied to each task.
    tasks : iterable
        The tasks, each a complete description of its work (seed included).
    jobs : int, optional
        Worker processes (default :func:`default_jobs`).
    initializer : callable, optional
        Run once in each worker before its first task (e.g. to receive shared data).
    initargs : tuple, optional
        Arguments of ``initializer``.

    Returns
    -------
    iterator
        ``function(task)`` for each task, in order.

    Raises
    ------
    ValueError
        If ``jobs`` is not a positive whole number.

    Examples
    --------
    >>> list(parallel_map(abs, [-1, 2, -3], jobs=1))
    [1, 2, 3]
    """
    workers = check_jobs(jobs)
    items: Sequence[T] = list(tasks)
    if _in_process(workers, len(items)):
        yield from _here([functools.partial(function, item) for item in items], initializer, initargs)
        return
    context = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max_workers=min(workers, len(items)), mp_context=context, initializer=_limit_blas,
                             initargs=(initializer, initargs)) as pool:
        yield from pool.map(function, items)


_CALLS: list[Callable[[], Any]] = []


def _share_calls(calls: list[Callable[[], Any]]) -> None:
    _CALLS[:] = calls


def _call(index: int) -> Any:
    return _CALLS[index]()


def parallel_calls(calls: Sequence[Callable[[], R]], jobs: int | None = None) -> list[R]:
    """Runs unlike pieces of work (each a call without arguments) over ``jobs`` processes.

    The calls reach the forked workers by inheritance, so they may be closures over
    anything (designs, records, figures to draw); only their results are pickled. The
    workers take the calls in the order given: put the longest first, so that they finish
    together.

    Parameters
    ----------
    calls : sequence of callable
        ``call() -> result``, each a complete piece of work.
    jobs : int, optional
        Worker processes (default :func:`default_jobs`).

    Returns
    -------
    list
        ``call()`` for each call, in order.

    Raises
    ------
    ValueError
        If ``jobs`` is not a positive whole number.

    Examples
    --------
    >>> parallel_calls([lambda: 1 + 1, lambda: "two"], jobs=1)
    [2, 'two']
    """
    return list(iter_calls(calls, jobs))


def iter_calls(calls: Sequence[Callable[[], R]], jobs: int | None = None) -> Iterator[R]:
    """:func:`parallel_calls` with the results as they come, in order.

    The workers start on every call at once (before the first result is asked for) and go
    on while the caller uses the first results, so the caller can do other work in the
    meantime. With one job (or one call, or no ``fork``) each call runs in this process
    when its result is asked for. Read the iterator to its end: that closes the workers.

    Parameters
    ----------
    calls : sequence of callable
        ``call() -> result``, each a complete piece of work, longest first.
    jobs : int, optional
        Worker processes (default :func:`default_jobs`).

    Returns
    -------
    iterator
        ``call()`` for each call, in order.

    Raises
    ------
    ValueError
        If ``jobs`` is not a positive whole number.

    Examples
    --------
    >>> results = iter_calls([lambda: 1, lambda: 2, lambda: 3], jobs=1)
    >>> next(results), list(results)
    (1, [2, 3])
    """
    items = list(calls)
    workers = check_jobs(jobs)
    if _in_process(workers, len(items)):
        return _here(items)
    # Submitted now, so that the workers start before the first result is read.
    pool = ProcessPoolExecutor(max_workers=min(workers, len(items)), mp_context=multiprocessing.get_context("fork"),
                               initializer=_limit_blas, initargs=(_share_calls, (items,)))
    return _Collect(pool, [pool.submit(_call, index) for index in range(len(items))])


def _here(calls: list[Callable[[], R]], initializer: Callable[..., None] | None = None,
          initargs: tuple[Any, ...] = ()) -> Iterator[R]:
    """The calls in this process, as a worker would run them (``initializer`` first)."""
    from threadpoolctl import threadpool_limits

    # One BLAS thread here too, so that the results match the workers' bit for bit.
    with threadpool_limits(limits=1, user_api="blas"):
        if initializer is not None:
            initializer(*initargs)
        for call in calls:
            yield call()


class _Collect(Iterator[R]):
    """The futures' results in order; the pool is shut down with the last (or the first error)."""

    def __init__(self, pool: ProcessPoolExecutor, futures: list[Future[R]]) -> None:
        self._pool = pool
        self._futures = futures[::-1]

    def __next__(self) -> R:
        if not self._futures:
            raise StopIteration
        try:
            return self._futures.pop().result()
        except BaseException:
            self._futures.clear()
            raise
        finally:
            if not self._futures:
                self._pool.shutdown(cancel_futures=True)
