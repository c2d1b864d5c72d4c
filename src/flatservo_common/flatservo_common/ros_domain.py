"""Domain leases: an exclusive ROS domain id per run or test on this host (flock), so parallel runs
and tests never share a domain."""
from __future__ import annotations

import fcntl
import os


DOMAIN_RANGE = range(1, 102)  # ROS 2 domain ids usable on one host: 0..101 (0 left to the user)


MAX_DOMAIN_ID = 232  # the highest id whose ports fit in 16 bits (ROS 2 docs, "The ROS_DOMAIN_ID"); 102-214 may meet ephemeral ports


class DomainLease:
    """An exclusive ROS domain id on this host, held by an flock'ed file until released, so that
    parallel runs and tests never share a domain."""

    def __init__(self, preferred: int | None = None, lock_dir: str = "/tmp"):
        self.fd = None
        ids = [preferred] if preferred is not None else list(DOMAIN_RANGE)
        if preferred is None:  # spread parallel callers: start at a pid-dependent offset
            k = os.getpid() % len(ids)
            ids = ids[k:] + ids[:k]
        for i in ids:
            fd = os.open(os.path.join(lock_dir, f"flatservo-ros-domain-{i}.lock"), os.O_CREAT | os.O_RDWR, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                continue
            self.fd, self.domain_id = fd, i
            return
        raise RuntimeError("no free ROS domain id" if preferred is None else f"ROS domain {preferred} is in use by another flatservo run")

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
