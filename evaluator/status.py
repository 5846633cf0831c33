"""The status a run ends with (a :class:`Status`, written as its string value).

``ok`` (end of route or duration), ``diverged`` (|lateral error| or |heading error| over the
limits, or a non-finite state), ``left_road`` (SUMO maps the ego onto no lane), ``collision``
(the ego's body overlapped another vehicle's, or SUMO registered a collision of the ego),
``desync`` (SUMO's ego position differs from the plant's by more than the threshold),
``timeout`` (wall-clock limit) and ``error`` (an exception: a bug or broken input). A run that
fails never stops a campaign; only ``error`` makes its exit code non-zero.
"""

from __future__ import annotations

from enum import StrEnum


class Status(StrEnum):
    """How a run ended; a ``str`` equal to its value (``Status.OK == "ok"``), so files, rows
    and messages hold the plain strings."""

    OK = "ok"
    DIVERGED = "diverged"
    LEFT_ROAD = "left_road"
    COLLISION = "collision"
    DESYNC = "desync"
    TIMEOUT = "timeout"
    ERROR = "error"


STATUSES = tuple(status.value for status in Status)
"""Every status, in the order of the summary's ``n_<status>`` columns."""
