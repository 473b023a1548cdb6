"""A run's ROS_DOMAIN_ID, held for its length: a lock file for our own runs, and a check that no DDS participant
of anyone else holds the domain's port.

The locks are flocks on `<LOCK_DIR>/<domain>.lock` (`ARM_LOCK_DIR`, default /tmp/arm_stack_domains), shared by
every process of the machine. A flock belongs to the open file, not to a process: the run's processes inherit
its descriptor (`fd`), so the domain stays leased until the last process holding it has ended, however each
ended (even by SIGKILL).
"""
from __future__ import annotations

import fcntl
import os
import socket
from pathlib import Path

from arm_bringup.launch_error import LaunchError

DOMAIN_RANGE = range(1, 101)
LOCK_DIR = Path(os.environ.get("ARM_LOCK_DIR", "/tmp/arm_stack_domains"))


def participant_port(domain: int) -> int:
    """RTPS: the unicast port of participant 0 of `domain` (PB + DG·d + d1 = 7400 + 250·domain + 10)."""
    return 7400 + 250 * domain + 10


def domain_port_free(domain: int) -> bool:
    """Whether no participant holds the domain's first unicast port on this machine."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", participant_port(domain)))
        except OSError:
            return False
    return True


def _locked(domain: int):
    """The open lock file of `domain`, locked for us, or None when another process holds it."""
    handle = open(LOCK_DIR / f"{domain}.lock", "w")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        return None
    return handle


def search_order(preferred: int | None) -> list[int]:
    """Every domain of DOMAIN_RANGE once, from `preferred` (else one chosen by our pid, so that runs started
    together try different ones first) round to the one before it."""
    order = list(DOMAIN_RANGE)
    start = (os.getpid() % len(order)) if preferred is None else order.index(preferred)
    return order[start:] + order[:start]


class DomainLease:
    """Holds a ROS_DOMAIN_ID (`domain`) until `release()`.

    Parameters
    ----------
    preferred : int, optional
        The domain to try first.
    exact : bool
        That domain or none, and no port check: a user's explicit choice, where other participants may be on
        purpose.

    Raises
    ------
    LaunchError
        When the exact domain is held by another run of ours, or every domain of the range is taken.
    """

    def __init__(self, preferred: int | None = None, exact: bool = False):
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        if exact:
            self._handle = _locked(preferred)
            if self._handle is None:
                raise LaunchError(f"ROS_DOMAIN_ID {preferred} is in use by another run of ours")
            self.domain = preferred
            return
        for domain in search_order(preferred):
            handle = _locked(domain)
            if handle is None:
                continue
            if domain_port_free(domain):
                self.domain, self._handle = domain, handle
                return
            handle.close()
        raise LaunchError(f"no free ROS_DOMAIN_ID in {DOMAIN_RANGE[0]}-{DOMAIN_RANGE[-1]}")

    @property
    def fd(self) -> int:
        """The lock's descriptor: a process that inherits it holds the lease until it ends."""
        return self._handle.fileno()

    def release(self) -> None:
        """This process lets go of the lease; it ends once no process it started still holds `fd`."""
        self._handle.close()
