"""ARMAR's failure codes in words: what a subsystem's task interface reports with ``status``
-1 (its ``failure`` output), for verdicts and logs."""

from __future__ import annotations

from .arm import FAILURES as ARM_FAILURES
from .driver_fault import FAIL_DRIVER_FAULT
from .head import FAIL_NOT_SEEN, FAIL_OUT_OF_RANGE
from .platform import FAIL_NO_PATH

FAILURES: dict[str, dict[int, str]] = {
    "left_arm": ARM_FAILURES,
    "right_arm": ARM_FAILURES,
    "head": {FAIL_OUT_OF_RANGE: "target out of range", FAIL_NOT_SEEN: "object not seen",
             FAIL_DRIVER_FAULT: "driver fault"},
    "platform": {FAIL_NO_PATH: "no path", FAIL_DRIVER_FAULT: "driver fault"},
    "torso": {FAIL_DRIVER_FAULT: "driver fault"},
}


def failure_name(subsystem: str, code: float) -> str:
    """``"nothing held"`` for the right arm's code 2; ``"code 7"`` for one without a name."""
    return FAILURES.get(subsystem, {}).get(int(code), f"code {code:g}")
