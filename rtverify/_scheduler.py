"""Connecting to a Dask scheduler: address check and a bounded connect timeout.

Kept free of the rest of the package (it imports only ``distributed``, lazily) so that the
CLI can check a ``--scheduler`` address within seconds, before any heavy import or work.
"""

from __future__ import annotations

__all__ = ["SCHEDULER_TIMEOUT_S", "SchedulerError", "check_scheduler_address",
           "connect_scheduler"]

#: Seconds allowed to connect to a Dask scheduler.
SCHEDULER_TIMEOUT_S = 3.0


class SchedulerError(ValueError):
    """The Dask scheduler address is malformed or the scheduler cannot be reached."""


def check_scheduler_address(address: str) -> None:
    """Raise SchedulerError unless ``address`` reads like ``tcp://host:port``.

    Parameters
    ----------
    address : str
        Scheme, host and port, e.g. ``"tcp://10.0.0.5:8786"`` (``tls://``, ``ws://``,
        ``inproc://`` are accepted as Dask defines them).
    """
    from distributed.comm import parse_address
    from distributed.comm.addressing import parse_host_port
    try:
        scheme, loc = parse_address(address, strict=True)
        if scheme in ("tcp", "tls", "ws", "wss", "ucx"):
            host, port = parse_host_port(loc)
            if not host or not 0 < int(port) < 65536:
                raise ValueError(address)
    except (ValueError, TypeError):
        raise SchedulerError(f"`scheduler` must be a Dask scheduler address like "
                             f"tcp://host:8786, got {address!r}") from None


def connect_scheduler(address: str, timeout_s: float = SCHEDULER_TIMEOUT_S):
    """A ``dask.distributed.Client`` connected to ``address`` within ``timeout_s`` seconds.

    Raises
    ------
    SchedulerError
        Malformed address (at once) or no scheduler reached within ``timeout_s``.
    """
    check_scheduler_address(address)
    from dask.distributed import Client
    try:
        return Client(address, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"cannot connect to the Dask scheduler at {address!r} within "
                             f"{timeout_s:g} s ({exc})") from None
