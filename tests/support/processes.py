"""What tests of worker processes ask of the operating system."""

from __future__ import annotations

import os


def gone(pids: list[int]) -> bool:
    """Whether none of the processes exists any more (exited and reaped)."""
    for pid in pids:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            continue
        return False
    return True
