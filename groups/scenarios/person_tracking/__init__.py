"""Scenario ``person-tracking``: head, arms and platform follow a person by sight and sound
(``scenario``: build and run; ``task``: the task program and its referee; ``bearing``: the
bearing referee; ``verdict``: the pass criteria; ``bench``: `mcaframe bench tracking`)."""
