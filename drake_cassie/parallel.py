"""The one parallel runner: spawned worker processes, one thread each.

Every simulation builds its own diagrams, so studies parallelise over
processes (``spawn``: no Drake or torch state is forked). Workers run with
one BLAS/OpenMP/torch thread each: the workers are the parallelism.

    with WorkerPool(2, initializer=setup, initargs=(config,)) as pool:
        results = pool.map(function, jobs)          # in job order
    results = parallel_map(function, jobs, workers=2)   # a one-shot pool

``workers <= 1`` runs in this process (the initializer too), which keeps
tracebacks and debuggers simple. ``function`` and ``initializer`` must be
importable (module-level). Ray (``experiments.campaign --engine ray``)
scales the same jobs past one machine.
"""

from __future__ import annotations

import multiprocessing
import os
from typing import Callable, Iterable, Sequence

START_METHOD = "spawn"
SINGLE_THREAD_ENVIRONMENT = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                             "OPENBLAS_NUM_THREADS": "1"}


def _single_threaded(initializer, initargs) -> None:
    try:
        import torch
        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover - torch is a core dependency
        pass
    if initializer is not None:
        initializer(*initargs)


class WorkerPool:
    """``workers`` spawned processes kept alive across ``map`` calls (``close`` ends them)."""

    def __init__(self, workers: int, *, initializer: Callable | None = None,
                 initargs: tuple = ()):
        if workers < 1:
            raise ValueError(f"workers must be at least 1; got {workers}")
        self.workers = workers
        self._initializer, self._initargs = initializer, initargs
        self._pool = None
        self._initialized_here = False

    def _start(self):
        if self.workers <= 1:
            if not self._initialized_here and self._initializer is not None:
                self._initializer(*self._initargs)
            self._initialized_here = True
            return None
        if self._pool is None:
            saved = {k: os.environ.get(k) for k in SINGLE_THREAD_ENVIRONMENT}
            os.environ.update(SINGLE_THREAD_ENVIRONMENT)  # inherited by the spawned workers
            try:
                self._pool = multiprocessing.get_context(START_METHOD).Pool(
                    self.workers, initializer=_single_threaded,
                    initargs=(self._initializer, self._initargs))
            finally:
                for key, value in saved.items():
                    if value is None:
                        os.environ.pop(key, None)
                    else:
                        os.environ[key] = value
        return self._pool

    def imap(self, function: Callable, jobs: Sequence, *, ordered: bool = True,
             chunksize: int = 1) -> Iterable:
        """Results as they come (in job order if ``ordered``)."""
        pool = self._start()
        if pool is None:
            return map(function, jobs)
        if ordered:
            return pool.imap(function, jobs, chunksize=chunksize)
        return pool.imap_unordered(function, jobs, chunksize=chunksize)

    def map(self, function: Callable, jobs: Sequence, *, progress=None) -> list:
        """``[function(j) for j in jobs]`` on the workers; ``progress(iterator, total)`` wraps
        the results as they arrive (e.g. a tqdm bar)."""
        results = self.imap(function, jobs)
        if progress is not None:
            results = progress(results, len(jobs))
        return list(results)

    def close(self) -> None:
        """Let the workers finish and stop them."""
        if self._pool is not None:
            self._pool.close()
            self._pool.join()
            self._pool = None

    def terminate(self) -> None:
        """Stop the workers now (after an error or an interrupt)."""
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None

    def __enter__(self) -> "WorkerPool":
        return self

    def __exit__(self, kind, error, traceback) -> None:
        if kind is None:
            self.close()
        else:
            self.terminate()


def parallel_map(function: Callable, jobs: Sequence, workers: int, **options) -> list:
    """``[function(j) for j in jobs]`` on a one-shot pool of ``workers`` processes."""
    jobs = list(jobs)
    with WorkerPool(max(1, min(workers, len(jobs) or 1)), **options) as pool:
        return pool.map(function, jobs)
