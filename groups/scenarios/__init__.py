"""The ARMAR scenarios, one package each, every file with one purpose.

- ``scenario.py``: builds the scenario's group (world, robot, coordination net, task) and runs
  it to a verdict; ``run`` is what `mcaframe run armar --scenario NAME` calls, ``build_group``
  the factory `mcaframe replay FILE TARGET` rebuilds from.
- ``task.py``: the task program the net gates (what each subsystem is asked to do).
- ``verdict.py``: the referees and the pass criteria.
- ``faults.py``, ``bench.py``, ...: fault injection, the scenario's `mcaframe bench`.
- ``common/``: what the scenarios share (running to a verdict, perception, a start trigger).

The coordination net of each scenario is in ``mcaframe.nets`` (``nets/<name>.py``).
"""
