"""The campaign's environment failures: not bad input, but a world that does not cooperate."""

from __future__ import annotations

from rpfc.errors import EnvironmentFailureError

__all__ = ["CampaignEnvironmentError"]


class CampaignEnvironmentError(EnvironmentFailureError):
    """The output folder is locked by another campaign, the Dask scheduler is unreachable,
    or the cluster has (or lost) every worker.

    Finished chunks are kept; the message says whether to rerun with ``--resume``. The
    ``rpfc`` command exits with the environment-failure code (8, docs/failures.md).

    Examples
    --------
    >>> e = CampaignEnvironmentError("scheduler tcp://10.0.0.1:8786 unreachable")
    >>> isinstance(e, OSError), e.exit_code, str(e)
    (True, 8, 'scheduler tcp://10.0.0.1:8786 unreachable')
    """
