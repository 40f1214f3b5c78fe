"""The campaign's environment failures: not bad input, but a world that does not cooperate."""

from __future__ import annotations

from rpfc.errors import RpfcError

__all__ = ["CampaignEnvironmentError"]


class CampaignEnvironmentError(RpfcError, OSError):
    """The output folder is locked by another campaign, the Dask scheduler is unreachable,
    or the cluster has (or lost) every worker.

    Finished chunks are kept; the message says whether to rerun with ``--resume``.

    Examples
    --------
    >>> e = CampaignEnvironmentError("scheduler tcp://10.0.0.1:8786 unreachable")
    >>> isinstance(e, OSError), isinstance(e, RpfcError), str(e)
    (True, True, 'scheduler tcp://10.0.0.1:8786 unreachable')
    """
