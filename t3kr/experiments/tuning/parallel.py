"""Where the trials run: in this process, or on Dask workers (a local cluster or a scheduler).

The client (this process) owns the studies: it asks Optuna for a trial, submits the
evaluation, and tells the result when it comes back. `Executor.submit` returns a future;
`Executor.next_done` gives the next finished one.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import Future

from t3kr import checks
from t3kr.errors import T3KRError
from t3kr.experiments.tuning.study import MissingExtraError

POLL_INTERVAL = 0.02
"""How often a Dask executor looks for finished trials [s] (a trial takes 0.1 s or more)."""
NO_WORKER_TIMEOUT = 60.0
"""How long a Dask executor waits with no worker alive before it gives up [s]."""


class InProcess:
    """Evaluate each submitted call at once, here (one worker, no Dask)."""

    workers = 1

    def __init__(self) -> None:
        self._done: deque = deque()

    def submit(self, function: Callable, *args) -> Future:
        """Run `function(*args)` now; its finished future."""
        future: Future = Future()
        try:
            future.set_result(function(*args))
        except Exception as error:  # noqa: BLE001  # re-raised by future.result() on the client
            future.set_exception(error)
        self._done.append(future)
        return future

    def next_done(self) -> Future:
        """The oldest finished future not returned yet."""
        return self._done.popleft()


class DaskExecutor:
    """Evaluate on the workers of a Dask client (`pure=False`: every trial is a new task).

    Args:
        client: a `distributed.Client`.
    """

    def __init__(self, client, no_worker_timeout: float = NO_WORKER_TIMEOUT) -> None:
        from distributed import as_completed

        self.client = client
        self.workers = max(1, len(client.scheduler_info().get("workers", {})))
        self.no_worker_timeout = no_worker_timeout
        self._pending = as_completed()
        self._ready: deque = deque()

    def submit(self, function: Callable, *args):
        """Submit `function(*args)` to the cluster; its Dask future."""
        future = self.client.submit(function, *args, pure=False)
        self._pending.add(future)
        return future

    def next_done(self):
        """The next finished future (blocks until one is).

        Raises:
            T3KRError: the cluster has had no worker for `no_worker_timeout` seconds (every
                worker died, e.g. on a task it could not unpickle): the wait is bounded.
        """
        alone_since = None
        while not self._ready:
            self._ready.extend(self._pending.next_batch(block=False))
            if self._ready:
                break
            if self.client.scheduler_info().get("workers"):
                alone_since = None
            else:
                alone_since = alone_since or time.monotonic()
                if time.monotonic() - alone_since > self.no_worker_timeout:
                    raise T3KRError(
                        f"the Dask cluster has had no worker for {self.no_worker_timeout:g} s: "
                        "the trials in flight are lost (see the workers' logs); --resume continues"
                    )
            time.sleep(POLL_INTERVAL)
        return self._ready.popleft()


@contextlib.contextmanager
def executor(workers: int = 1, scheduler: str | None = None, verbose: bool = False) -> Iterator:
    """An executor for `workers` local processes, or for the Dask cluster at `scheduler`.

    One worker and no scheduler evaluate in this process; otherwise a Dask `LocalCluster`
    on 127.0.0.1 (processes, one thread each, dashboard on 127.0.0.1, its link printed on
    stderr) or a `Client(scheduler)`: one code path for both (docs/design.md#one-code-path-for-any-cluster).

    Unless `verbose`, distributed's own log records are silenced but for the critical ones.

    Raises:
        ParameterError: workers < 1.
        MissingExtraError: Dask is needed and not installed.
    """
    checks.integer("--workers", workers, low=1)
    if workers == 1 and scheduler is None:
        yield InProcess()
        return
    try:
        from t3kr.experiments.campaign.runner import dask_client  # the campaign's cluster, one code path
    except ImportError as error:
        raise MissingExtraError("parallel trials need Dask: pip install 't3kr[campaign]'") from error
    with dask_client(workers, scheduler, verbose=verbose) as client:
        if scheduler is None:
            print(f"dask dashboard: {client.dashboard_link}", file=sys.stderr)
        yield DaskExecutor(client)
