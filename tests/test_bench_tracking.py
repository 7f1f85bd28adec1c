"""`mcaframe bench tracking`: every module of the hearing chain is timed; no timing asserts."""

from __future__ import annotations

import json

from mcaframe.cli import main
from mcaframe.groups.scenarios.person_tracking import bench as tracking_bench


def test_each_module_of_the_chain_has_its_figures_and_shares_add_up():
    result = tracking_bench.measure(seconds=0.3)
    assert result["cycles"] == 30
    assert list(result["modules"]) == list(tracking_bench.CHAIN)
    shares = [m["share"] for m in result["modules"].values()]
    assert all(0.0 < share < 1.0 for share in shares)
    assert abs(sum(shares) - result["chain_share"]) < 2e-3
    assert result["chain_p50_us"] == round(sum(m["p50_us"] for m in result["modules"].values()),
                                           1)


def test_cli_json(capsys):
    assert main(["bench", "tracking", "--seconds", "0.2", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["cycles"] == 20 and "localiser" in result["modules"]
