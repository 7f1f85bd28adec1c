"""Property: random acyclic groups compute what a naive element-by-element interpreter does."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mcaframe import Group, Module


class Affine(Module):
    """so = W @ si + b + 0.5 * previous so: stateful, so ordering mistakes show up."""

    def __init__(self, name, n_in, n_out, weights, bias):
        super().__init__(name, sensor_inputs=[f"i{k}" for k in range(n_in)],
                         sensor_outputs=[f"o{k}" for k in range(n_out)])
        self.weights = np.array(weights).reshape(n_out, n_in) if n_in else np.zeros((n_out, 0))
        self.bias = np.array(bias)
        self._previous = np.zeros(n_out)

    def sense(self):
        value = self.weights @ self.si + self.bias + 0.5 * self._previous
        self._previous = value
        self.so[:] = value


@st.composite
def random_graphs(draw):
    count = draw(st.integers(2, 7))
    specs = []
    for m in range(count):
        n_in = draw(st.integers(0, 3)) if m else 0
        n_out = draw(st.integers(1, 3))
        weights = draw(st.lists(st.integers(-3, 3), min_size=n_in * n_out,
                                max_size=n_in * n_out))
        bias = draw(st.lists(st.integers(-3, 3), min_size=n_out, max_size=n_out))
        group = draw(st.integers(0, 2))
        specs.append((n_in, n_out, weights, bias, group))
    links = {}  # (dst, input) -> (src, output), src < dst keeps it acyclic
    for dst, (n_in, *_rest) in enumerate(specs):
        for k in range(n_in):
            if draw(st.booleans()):
                src = draw(st.integers(0, dst - 1))
                links[(dst, k)] = (src, draw(st.integers(0, specs[src][1] - 1)))
    return specs, links


def _build(specs, links):
    """Modules spread over subgroups; cross-group links go through exports, as users wire."""
    root = Group("root")
    groups = [root.add(Group(f"g{k}")) for k in range(3)]
    modules = []
    for m, (n_in, n_out, weights, bias, g) in enumerate(specs):
        modules.append(groups[g].add(Affine(f"m{m}", n_in, n_out, weights, bias)))
    exported_out, exported_in = set(), set()
    for (dst, k), (src, o) in sorted(links.items()):
        gs, gd = specs[src][4], specs[dst][4]
        if gs == gd:
            groups[gs].sensor_edge(modules[src], modules[dst], {f"o{o}": f"i{k}"})
            continue
        out_name, in_name = f"m{src}_o{o}", f"m{dst}_i{k}"
        if (src, o) not in exported_out:
            groups[gs].export("so", modules[src], [f"o{o}"], rename={f"o{o}": out_name})
            exported_out.add((src, o))
        groups[gd].export("si", modules[dst], [f"i{k}"], rename={f"i{k}": in_name})
        exported_in.add((dst, k))
        root.sensor_edge(groups[gs], groups[gd], {out_name: in_name})
    return root, modules


def _reference(specs, links, cycles):
    """Element by element, modules in index order (a valid topological order by construction)."""
    outputs = [[0.0] * n_out for (_, n_out, *_r) in specs]
    previous = [[0.0] * n_out for (_, n_out, *_r) in specs]
    history = []
    for _ in range(cycles):
        for m, (n_in, n_out, weights, bias, _g) in enumerate(specs):
            inputs = []
            for k in range(n_in):
                if (m, k) in links:
                    src, o = links[(m, k)]
                    inputs.append(outputs[src][o])
                else:
                    inputs.append(0.0)
            new = []
            for r in range(n_out):
                total = float(bias[r]) + 0.5 * previous[m][r]
                for c in range(n_in):
                    total += weights[r * n_in + c] * inputs[c]
                new.append(total)
            previous[m] = new
            outputs[m] = list(new)
        history.append([list(o) for o in outputs])
    return history


@settings(max_examples=60, deadline=None)
@given(random_graphs())
def test_random_acyclic_groups_match_reference(graph):
    specs, links = graph
    root, modules = _build(specs, links)
    plan = root.compile()
    expected = _reference(specs, links, cycles=3)
    for cycle in range(3):
        plan.cycle()
        for m, module in enumerate(modules):
            assert np.allclose(module.so, expected[cycle][m], rtol=0, atol=1e-9), (cycle, m)
