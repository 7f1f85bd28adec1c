"""The shipped nets have one source, their Python: each PNML file is what the Python writes, and
loading a net by name runs its Python."""

from __future__ import annotations

from importlib import resources

import pytest

from mcaframe.nets import available_nets, load_net, python_nets
from mcaframe.nets import table2 as edited_net
from mcaframe.nets.regenerate import main, pnml_text, regenerate, stale_files
from mcaframe.petri import Net
from mcaframe.petri.pnml import read_pnml

SHIPPED = resources.files("mcaframe.nets")


def test_every_python_net_is_shipped_as_pnml_and_every_pnml_has_its_python():
    pnml = sorted(e.name[:-5] for e in SHIPPED.iterdir() if e.name.endswith(".pnml"))
    assert pnml == python_nets()
    assert "table2" in pnml
    # tasks now: nets/tasks/fetch_and_place.toml, person_tracking.toml, dual_arm.toml
    assert not {"fetch_and_place", "person_tracking", "dual_arm", "dual_arm_no_sync"} & set(pnml)
    assert available_nets() == pnml


@pytest.mark.parametrize("name", python_nets())
def test_the_shipped_pnml_is_byte_for_byte_what_the_python_writes(name):
    shipped = (SHIPPED / f"{name}.pnml").read_text(encoding="utf-8")
    assert shipped == pnml_text(name), (
        f"nets/{name}.pnml differs from mcaframe.nets.{name}.build(): "
        "run python -m mcaframe.nets.regenerate")
    assert f"mcaframe.nets.{name}.build()" in shipped.split("\n")[1]  # the note says whence
    back = read_pnml(shipped.encode())
    net = load_net(name)
    assert [(p.id, p.initial, p.group) for p in back.places] == \
        [(p.id, p.initial, p.group) for p in net.places]
    assert [(t.id, t.event, t.inputs, t.outputs) for t in back.transitions] == \
        [(t.id, t.event, t.inputs, t.outputs) for t in net.transitions]


def test_an_edit_of_the_python_is_what_load_net_returns_and_check_reports(tmp_path,
                                                                          monkeypatch):
    for name in python_nets():
        (tmp_path / f"{name}.pnml").write_text(pnml_text(name), encoding="utf-8")
    assert stale_files(tmp_path) == [] and main(["--check", "--directory", str(tmp_path)]) == 0
    original = edited_net.build

    def edited() -> Net:
        net = original()
        return Net(net.name, net.places, net.transitions[:-1], mode=net.mode, rule=net.rule,
                   doc=net.doc)

    monkeypatch.setattr(edited_net, "build", edited)
    assert len(load_net("table2").transitions) == len(original().transitions) - 1
    assert stale_files(tmp_path) == [tmp_path / "table2.pnml"]
    assert main(["--check", "--directory", str(tmp_path)]) == 1
    assert regenerate(tmp_path) == [tmp_path / "table2.pnml"]
    assert stale_files(tmp_path) == []
    again = read_pnml(tmp_path / "table2.pnml")
    assert len(again.transitions) == len(original().transitions) - 1


def test_check_names_a_missing_pnml(tmp_path, capsys):
    assert main(["--check", "--directory", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "table2.pnml: is missing" in err and "python -m mcaframe.nets.regenerate" in err
