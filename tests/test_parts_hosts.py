"""Parts on two hosts: each part in a network namespace of its own (its own interfaces and its
own loopback), the two joined by a veth pair, linked over the pair's addresses by `--listen` and
`--connect` as between two computers. In lock-step they compute what one process with the same
boundaries computes.

The namespaces are made by the test (as root, with iproute2's `ip`) and removed after it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from mcaframe.executor import Executor
from mcaframe.parts import load_deployment
from mcaframe.parts.boundary import LocalBoundary

TESTS = Path(__file__).parent
SUBNET = "10.213.{}.{}"


def _ip(*args: str) -> None:
    result = subprocess.run(["ip", *args], capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {result.stderr.strip()}")


@pytest.fixture
def two_hosts():
    """Namespaces (host_a, host_b) and their addresses on the veth pair between them."""
    if os.geteuid() != 0:
        raise RuntimeError("the two-host parts test makes network namespaces: run it as root")
    tag = os.getpid() % 100_000
    hosts = (f"mcaframe-a-{tag}", f"mcaframe-b-{tag}")
    ends = (f"mcva{tag}", f"mcvb{tag}")
    net = tag % 250
    addresses = (SUBNET.format(net, 1), SUBNET.format(net, 2))
    made: list[str] = []
    try:
        for host in hosts:
            _ip("netns", "add", host)
            made.append(host)
        _ip("link", "add", ends[0], "netns", hosts[0], "type", "veth", "peer", "name", ends[1],
            "netns", hosts[1])
        for host, end, address in zip(hosts, ends, addresses, strict=True):
            _ip("-n", host, "addr", "add", f"{address}/30", "dev", end)
            _ip("-n", host, "link", "set", end, "up")
            _ip("-n", host, "link", "set", "lo", "up")
        yield hosts, addresses
    finally:
        for host in made:  # deleting a namespace deletes its end of the pair, and so the pair
            subprocess.run(["ip", "netns", "del", host], capture_output=True, check=False)


def _part(host: str, name: str, pair_file: Path, share: Path, prefix: str,
          endpoints: list[str]) -> subprocess.Popen:
    argv = ["ip", "netns", "exec", host, sys.executable, "-m", "mcaframe", "part", name,
            "--target", "parts_targets:pair", "--deployment", str(pair_file), "--sim",
            "--duration", "0.5", "--rate", "100", "--prefix", prefix, "--share", str(share),
            *endpoints]
    return subprocess.Popen(argv, cwd=TESTS, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, env=dict(os.environ, PYTHONUNBUFFERED="1"))


def test_parts_on_two_hosts_compute_what_one_process_computes(two_hosts, tmp_path):
    import parts_targets

    (host_a, host_b), (address_a, address_b) = two_hosts
    pair_file = tmp_path / "pair.toml"
    pair_file.write_text(parts_targets.PAIR_DEPLOYMENT)
    plan = parts_targets.pair().compile(deployment=load_deployment(pair_file))
    Executor(plan, 100.0, "sim", observers=[LocalBoundary(plan)], print_table=False,
             log=lambda line: None).run(duration=0.5)
    alone = {leaf.path: {**leaf.named("so"), **leaf.named("co")} for leaf in plan.leaves}

    prefix = f"test/hosts/{os.getpid()}"
    shares = {name: tmp_path / f"{name}.json" for name in ("fast", "slow")}
    # the slow part listens on host B; the fast part on host A connects to it
    processes = {
        "slow": _part(host_b, "slow", pair_file, shares["slow"], prefix,
                      ["--listen", f"tcp/{address_b}:7447"]),
        "fast": _part(host_a, "fast", pair_file, shares["fast"], prefix,
                      ["--listen", f"tcp/{address_a}:7447",
                       "--connect", f"tcp/{address_b}:7447"]),
    }
    outputs = {}
    try:
        for name, process in processes.items():
            out, err = process.communicate(timeout=90)
            outputs[name] = (process.returncode, err.decode(errors="replace")[-2000:])
    finally:
        for process in processes.values():
            if process.poll() is None:
                process.kill()
                process.wait()
    assert {name: code for name, (code, _) in outputs.items()} == {"fast": 0, "slow": 0}, outputs
    part = {name: json.loads(path.read_text())["part"] for name, path in shares.items()}
    assert part["fast"]["cycles"] == part["slow"]["cycles"] == 50
    assert part["fast"]["outputs"]["robot/counter"] == alone["robot/counter"]
    assert part["slow"]["outputs"]["robot/reader"] == alone["robot/reader"]
    assert part["slow"]["channels"]["fast->slow"]["received"] == 50

