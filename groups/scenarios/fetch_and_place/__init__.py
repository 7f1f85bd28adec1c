"""Scenario ``fetch-and-place`` (the demo): take a bottle from a person, drive, place it
(``scenario``: build, run, demo; ``task``: the task program; ``verdict``: the pass criteria;
``faults``: the board fault and the unmapped crate; ``bench``: `mcaframe bench mapping`)."""
