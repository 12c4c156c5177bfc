"""DDS domain ids for process sets running at the same time.

Two runs in one domain would hear each other (same topic names), so every
process set gets a domain no other live set uses: on this host, also across
sweeps run at the same time, by an exclusive flock on /tmp/lpzsweep-domains/<id>.
The lock's file descriptor is inherited by the run's processes: if the sweep is
killed (kill -9), the domain stays taken until the last orphan process is gone.

Ids 140..232 by default (the RTPS port formula ends at 232; the tests use 20..70 and
110..130); LPZ_SWEEP_DOMAINS=first-last changes the range.
"""

import fcntl
import os

LOCK_DIR = os.environ.get("LPZ_SWEEP_LOCK_DIR", "/tmp/lpzsweep-domains")


def domain_range():
    first, last = os.environ.get("LPZ_SWEEP_DOMAINS", "140-232").split("-")
    return range(int(first), int(last) + 1)


class Domain:
    def __init__(self, domain_id, fd):
        self.id, self.fd = domain_id, fd

    def release(self):
        if self.fd is not None:
            os.close(self.fd)  # the lock goes when the children's copies are gone too
            self.fd = None


def acquire():
    """A free domain, or None when every id of the range is taken."""
    os.makedirs(LOCK_DIR, exist_ok=True)
    for domain_id in domain_range():
        fd = os.open(os.path.join(LOCK_DIR, str(domain_id)), os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        return Domain(domain_id, fd)
    return None
