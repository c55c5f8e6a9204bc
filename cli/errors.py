"""What a command tells the shell: exit codes, and the error the user must fix."""

from __future__ import annotations

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2


class BadInput(Exception):
    """Input the user must fix; printed as one line and exit code 2."""
