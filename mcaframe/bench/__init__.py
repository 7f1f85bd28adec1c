"""Benchmarks behind `mcaframe bench ...`: each file registers one benchmark subcommand.

Benchmarks compare cases side by side in one process (ratios), never against fixed times:
the machines this runs on are shared and noisy.
"""
