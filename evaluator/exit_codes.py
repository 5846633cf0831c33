"""The exit codes of ``evaluate`` (one table, also in docs/CAMPAIGN.md, "Exit codes").

| code | meaning |
| --- | --- |
| 0 | done: every run has a result and none has status ``error`` |
| 1 | some run has status ``error`` (a bug or a broken input; the message is in ``kpis.csv``, the traceback in the run's record and with ``--debug``) |
| 2 | bad input: a bad file, key, value or option, an output folder holding another campaign or in use by one; one line on stderr, nothing written |
| 3 | the campaign's ``criteria:`` failed (:mod:`evaluator.campaign.criteria`): a run not ``ok`` or out of bounds, none with status ``error`` |
| 4 | a file could not be written (disk full, read-only folder, no permission); one line naming the path |
| 130 | interrupted by SIGINT (Ctrl-C); finished runs are kept, the same command resumes |
| 143 | interrupted by SIGTERM; as 130 |
"""

from __future__ import annotations

import enum


class ExitCode(enum.IntEnum):
    """See the module docstring."""

    OK = 0
    RUN_ERRORS = 1
    BAD_INPUT = 2
    CRITERIA_FAILED = 3
    WRITE_ERROR = 4
    SIGINT = 128 + 2
    SIGTERM = 128 + 15


def interrupted(signum: int) -> int:
    """The exit code for a campaign stopped by signal ``signum`` (128 + the signal number,
    as a shell reports it)."""
    return 128 + signum
