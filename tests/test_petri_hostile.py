"""Hostile nets get one-line errors naming file, line and element, never tracebacks: a marking
of 10^26, 200,000 nested pages, a 100,000-digit count, oversized weights and capacities."""

from __future__ import annotations

import pytest

from mcaframe.cli import main
from mcaframe.petri import NetBuilder, NetStructureError, PetriError, PNMLError, analyse
from mcaframe.petri.net import MAX_TOKENS
from mcaframe.petri.pnml import read_pnml

HUGE = 10 ** 26


def pnml(body: str) -> str:
    return ('<?xml version="1.0"?>\n<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml">'
            f'\n<net id="n" type="http://www.pnml.org/version-2009/grammar/ptnet">\n{body}\n'
            '</net>\n</pnml>\n')


def one_line_error(tmp_path, capsys, text: str) -> str:
    path = tmp_path / "hostile.pnml"
    path.write_text(text)
    assert main(["net", "check", str(path)]) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"mcaframe: error: {path}:")
    return lines[0]


def test_marking_of_ten_to_the_26_is_refused(tmp_path, capsys):
    text = pnml('<page id="pg">\n<place id="a">\n<initialMarking><text>'
                f'{HUGE}</text></initialMarking>\n</place>\n</page>')
    error = one_line_error(tmp_path, capsys, text)
    assert ":5 (element 'a'):" in error
    assert f"initial marking {HUGE} exceeds the limit of {MAX_TOKENS} tokens" in error


def test_two_hundred_thousand_nested_pages_are_refused(tmp_path, capsys):
    depth = 200_000
    text = pnml('<page id="pg">' * depth + '<place id="a"/>' + '</page>' * depth)
    error = one_line_error(tmp_path, capsys, text)
    assert ":4 (element 'pg'):" in error and "nested more than 256 elements deep" in error


def test_nested_pages_within_the_limit_are_read():
    depth = 200
    net = read_pnml(pnml('<page id="pg">' * depth + '<place id="a"/><place id="b"/>'
                         + '</page>' * depth))
    assert [p.id for p in net.places] == ["a", "b"]


def test_a_number_of_a_hundred_thousand_digits_is_refused_without_echoing_it(tmp_path,
                                                                               capsys):
    text = pnml('<place id="a"><initialMarking><text>' + "9" * 100_000
                + '</text></initialMarking></place>')
    error = one_line_error(tmp_path, capsys, text)
    assert "(element 'a'): initialMarking has 100000 characters" in error
    assert len(error) < 300


def test_oversized_arc_weight_names_the_arc(tmp_path, capsys):
    text = pnml('<place id="a"/>\n<transition id="t"/>\n'
                f'<arc id="x" source="a" target="t"><inscription><text>{HUGE}</text>'
                '</inscription></arc>')
    error = one_line_error(tmp_path, capsys, text)
    assert ":6 (element 'x'):" in error and f"inscription must be from 1 to {MAX_TOKENS}" in error


def test_oversized_capacity_is_refused(tmp_path, capsys):
    text = pnml('<place id="a">\n<toolspecific tool="mcaframe" version="1"><capacity>'
                f'{HUGE}</capacity></toolspecific></place>')
    error = one_line_error(tmp_path, capsys, text)
    assert ":4 (element 'a'):" in error and f"capacity {HUGE} exceeds the limit" in error


def test_largest_allowed_marking_is_analysed_exactly():
    net = (NetBuilder("big", mode="pt").place("a", initial=MAX_TOKENS).place("b")
           .transition("t", ["a"], ["b"]).build())
    state = net.new_state()
    state.fire("t")
    assert state.tokens("a") == MAX_TOKENS - 1 and state.tokens("b") == 1
    small = (NetBuilder("two", mode="pt").place("a", initial=300).place("b")
             .transition("t", ["a"], ["b"]).transition("u", ["b"], ["a"]).build())
    report = analyse(small)
    assert report.states == 301 and report.bounds == {"a": 300, "b": 300} and report.ok


@pytest.mark.parametrize("build", [
    lambda: NetBuilder("n", mode="pt").place("a", initial=HUGE),
    lambda: NetBuilder("n", mode="pt").place("a", capacity=HUGE),
    lambda: NetBuilder("n", mode="pt").place("a").transition("t", {"a": HUGE}, []),
    lambda: NetBuilder("n", mode="pt").place("a").transition("t", [], {"a": MAX_TOKENS})
    .transition("u", [("a", MAX_TOKENS), ("a", 1)], []),
])
def test_oversized_counts_in_python_are_structure_errors(build):
    with pytest.raises(NetStructureError, match="exceeds the limit"):
        build()


def test_oversized_marking_given_to_a_run_state_is_refused():
    net = NetBuilder("n", mode="pt").place("a").build()
    with pytest.raises(PetriError, match="marking puts"):
        net.new_state(marking={"a": HUGE})
    with pytest.raises(PNMLError):
        read_pnml(pnml(f'<place id="a"><initialMarking><text>{HUGE}</text></initialMarking>'
                       '</place>'))
