"""Where chunks are computed besides the calling process: a local process pool whose
workers die with their parent, and a Dask cluster watched for unreachable schedulers and
lost workers.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from rpfc.campaign.errors import CampaignEnvironmentError
from rpfc.errors import ScenarioError, SimulationError

if TYPE_CHECKING:  # Dask is an extra, imported when a campaign uses it
    from multiprocessing.context import SpawnContext

    from distributed import Client, Future, LocalCluster

__all__ = ["DASK_CONNECT_TIMEOUT", "DASK_WORKER_WAIT", "die_with_parent", "spawn_context"]

#: Seconds to wait for a ``--scheduler`` to answer before failing.
DASK_CONNECT_TIMEOUT = 5.0
#: Seconds a cluster may have no worker before the campaign stops (finished chunks kept).
DASK_WORKER_WAIT = 60.0

_PR_SET_PDEATHSIG = 1  # linux/prctl.h
_RESUME = "finished chunks are kept; rerun with --resume to finish the campaign"


def spawn_context() -> SpawnContext:
    """The ``spawn`` multiprocessing context (no fork of a process holding numba threads)."""
    import multiprocessing

    return multiprocessing.get_context("spawn")


def die_with_parent(parent_pid: int, poll: float = 0.5) -> None:
    """Pool-worker initializer: end this process when ``parent_pid`` is gone.

    On Linux the kernel sends SIGKILL at the parent's death (``prctl(PR_SET_PDEATHSIG)``);
    everywhere a daemon thread also polls :func:`os.getppid` every ``poll`` seconds, which
    covers other systems and a parent that died before the ``prctl`` call.
    """
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the thread remains
            pass
    if os.getppid() != parent_pid:
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(poll)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="rpfc-parent-watch", daemon=True).start()


def dask_client(
    scheduler: str | None, dask_local: int | None, connect_timeout: float
) -> tuple[Client, LocalCluster | None]:
    """(client, cluster or None); an unreachable scheduler fails within ``connect_timeout``."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:
        raise SimulationError(
            "Dask execution needs the optional extra: pip install 'rpfc[distributed]'"
        ) from exc
    if scheduler:
        try:
            return Client(scheduler, timeout=connect_timeout), None
        except ValueError as exc:  # not an address: bad input, not an unreachable host
            raise ScenarioError(
                f"--scheduler {scheduler!r} is not a Dask scheduler address "
                f"(e.g. tcp://HOST:8786): {exc}; nothing was written"
            ) from None
        except (OSError, TimeoutError) as exc:
            raise CampaignEnvironmentError(
                f"Dask scheduler {scheduler} did not answer within {connect_timeout:g} s "
                f"({type(exc).__name__}); nothing was written"
            ) from None
    cluster = LocalCluster(
        n_workers=dask_local,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    )
    return Client(cluster), cluster


def _n_workers(client: Client) -> int:
    try:
        return len(client.scheduler_info().get("workers", {}))
    except Exception:  # the scheduler itself went away
        return 0


def run_on_dask(
    client: Client,
    submit: Callable[[int], Future],
    pending: list[int],
    done: Callable[[int, list[dict[str, Any]]], None],
    worker_wait: float,
    poll: float = 0.5,
) -> None:
    """Submit every pending chunk, hand each result to ``done`` as it arrives.

    ``submit(i)`` returns the future of chunk ``i``. With no worker for
    ``worker_wait`` seconds (none at the start, or all lost), or a chunk cancelled or
    killed with its workers, the remaining futures are cancelled and
    :class:`CampaignEnvironmentError` says to ``--resume``.
    """
    from dask.distributed import wait

    def no_workers() -> CampaignEnvironmentError:
        return CampaignEnvironmentError(
            f"the Dask cluster had no worker for {worker_wait:g} s; {_RESUME}"
        )

    try:
        client.wait_for_workers(1, timeout=worker_wait)
    except (TimeoutError, OSError):
        raise no_workers() from None
    futs = {submit(i): i for i in pending}
    left = set(futs)
    empty_since: float | None = None
    try:
        while left:
            try:
                finished, _ = wait(list(left), timeout=poll, return_when="FIRST_COMPLETED")
            except TimeoutError:  # nothing finished within poll seconds
                finished = set()
            except Exception as gone:  # the scheduler forgot them (their data was lost)
                if not _lost_worker(gone):
                    raise
                raise CampaignEnvironmentError(
                    f"the Dask cluster lost the chunks in flight ({type(gone).__name__}); "
                    + _RESUME
                ) from None
            progress = False
            for fut in finished:
                if fut.status in ("lost", "pending"):  # its result left with a worker:
                    continue  # the scheduler computes it again when a worker is there
                if fut.status == "finished":
                    try:  # the result may leave with its worker while we fetch it
                        rows = fut.result(timeout=max(poll, 1.0))
                    except TimeoutError:
                        continue  # lost meanwhile: computed again when a worker is there
                    left.discard(fut)
                    progress = True
                    done(futs[fut], rows)
                    continue
                left.discard(fut)  # an error or cancelled chunk: stop
                failure = fut.exception() if fut.status == "error" else None
                if fut.status == "error" and not _lost_worker(failure):
                    raise SimulationError(
                        f"a chunk failed ({type(failure).__name__}: {failure}); {_RESUME}"
                    ) from failure
                raise CampaignEnvironmentError(
                    f"the Dask cluster lost the workers of a chunk ({fut.status}); {_RESUME}"
                )
            if progress:
                empty_since = None
                continue
            if finished:  # only lost results: do not spin
                time.sleep(poll)
            if _n_workers(client) == 0:
                empty_since = empty_since or time.monotonic()
                if time.monotonic() - empty_since > worker_wait:
                    raise no_workers()
            else:
                empty_since = None
    except BaseException:
        for fut in left:
            fut.cancel()
        raise


def _lost_worker(exc: BaseException | None) -> bool:
    name = type(exc).__name__
    return name in (
        "KilledWorker",
        "FutureCancelledError",
        "FuturesCancelledError",
        "CancelledError",
        "CommClosedError",
    )
