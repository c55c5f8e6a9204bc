"""Compile an `ir.Graph` once into a `Program` (nodes in topological order, each input
resolved to a constant or an earlier output), then run it many times, over points or
boxes, with any arithmetic `ar` and a geometry `Context`."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from . import ir, registry
from .errors import BakeInputError, UnsupportedOptionError
from .values import CONVERT, TARGET, VECTOR_TYPES, Closure, Unsupported, constant, convert, resolve


@dataclass
class Context:
    """Geometry of one batch of N evaluations, given lazily by attribute name.

    `providers[name]()` returns that attribute as a tuple of forms, built on first use:
    "P" (world position), "object" (object-space position), "generated", "N" (shading
    normal, world, unit), "Ng" (true normal), "I" (incoming: towards the viewer, world,
    unit), "uv" (the render UV map, (u, v, 0)), "uv:<name>", "color:<name>" (linear RGBA).
    `object_info` holds the baked object's "location", "color", "random", "matrix_world",
    "matrix_world_inv". A light field varies "I" by passing its own provider.

    `non_finite` marks the rows where a node knows Cycles may compute NaN or inf
    (`mark_non_finite`): a range cannot carry NaN through later nodes (0 * unbounded is 0
    for real numbers, NaN in Cycles), so those rows' target is made unbounded.
    """

    n: int
    providers: Mapping[str, Callable[[], Any]] = field(default_factory=dict)
    object_info: Mapping[str, Any] = field(default_factory=dict)
    _cache: dict[str, Any] = field(default_factory=dict, repr=False)
    non_finite: np.ndarray | None = None

    def attr(self, name: str) -> Any:
        """The attribute `name` for the batch; KeyError names the available ones."""
        if name not in self._cache:
            if name not in self.providers:
                have = sorted(self.providers)
                raise KeyError(f"attribute {name!r} is not available; have {have}")
            self._cache[name] = self.providers[name]()
        return self._cache[name]

    def has(self, name: str) -> bool:
        return name in self.providers

    def mark_non_finite(self, rows: np.ndarray) -> None:
        """Rows (bool, (n,)) where Cycles may compute a non-finite value at some node."""
        rows = np.broadcast_to(np.asarray(rows, dtype=bool), (self.n,))
        self.non_finite = rows.copy() if self.non_finite is None else self.non_finite | rows


def unbounded_where_non_finite(ar: Any, ctx: Context, value: Any) -> Any:
    """The target `value` (a form or a tuple of forms), unbounded on the rows some node
    marked non-finite; unchanged for point arithmetic, which carries NaN itself."""
    rows = ctx.non_finite
    if rows is None or not rows.any() or ar.name == "point":
        return value
    anything = ar.from_range(np.where(rows, -np.inf, 0.0), np.where(rows, np.inf, 0.0))
    if isinstance(value, tuple):
        return tuple(c + anything for c in value)
    return value + anything


@dataclass
class Step:
    """One node to evaluate: its function and, per input identifier, how to get the value:
    ("const", value, socket type) or ("link", (node, output), from type, to type)."""

    node: ir.Node
    fn: Callable[..., dict[str, Any]]
    inputs: list[tuple[str, tuple]]


Observer = Callable[[Step, dict[str, Any], float], None]


@dataclass
class Program:
    """A graph compiled for repeated evaluation; `run` returns the target value."""

    steps: list[Step]
    target: ir.Link
    target_type: str
    material: str = ""
    _live: Liveness | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def channels(self) -> int:
        return 3 if self.target_type in VECTOR_TYPES else 1

    @property
    def liveness(self) -> Liveness:
        """When each value dies (computed once): see `Liveness`."""
        if self._live is None:
            self._live = Liveness.of(self.steps, {(self.target.node, self.target.output)})
        return self._live

    def run(self, ar: Any, ctx: Context, observe: Observer | None = None) -> Any:
        """Evaluate every step in order over `ar`; returns the target's value (a form, or
        a 3-tuple of forms for colours and vectors). Each value is dropped after its last
        reader, so memory follows the live values, not the graph's size. `observe(step,
        outputs, seconds)` sees every step's outputs and the time its node took."""
        values: dict[tuple[str, str], Any] = {}
        live = self.liveness
        for i, step in enumerate(self.steps):
            start = time.perf_counter() if observe is not None else 0.0
            try:
                inp = {ident: fetch(ar, spec, values, ctx.n) for ident, spec in step.inputs}
                out = step.fn(ar, step.node, inp, ctx)
            except UnsupportedOptionError as exc:
                error = UnsupportedOptionError(
                    f"material {self.material!r}, node {step.node.name!r} "
                    f"({step.node.type}): {exc}. Change that setting or replace the node.")
                error.node = step.node.name
                raise error from exc
            except Exception as exc:
                exc.add_note(f"while evaluating node {step.node.name!r} ({step.node.type}) "
                             f"of material {self.material!r} in {getattr(ar, 'name', ar)!r}")
                raise
            if observe is not None:
                observe(step, out, time.perf_counter() - start)
            for key, value in out.items():
                if (step.node.name, key) in live.stored:
                    values[(step.node.name, key)] = value
            for key in live.free[i]:
                del values[key]
        target = resolve(values[(self.target.node, self.target.output)])
        return unbounded_where_non_finite(ar, ctx, target)

    def run_channels(self, ar: Any, ctx: Context) -> list[Any]:
        """The target as a list of `channels` forms."""
        value = self.run(ar, ctx)
        if self.channels == 3:
            return list(value)
        return [value]


@dataclass
class Liveness:
    """Per step of a step list, the value keys whose last reader it is (`free[i]`, dropped
    after step i runs), and the keys worth storing at all (`stored`: read by a later step,
    or kept for the caller). A pass-through node (`chosen`: node -> the one input it
    passes) reads only that input."""

    free: list[list[tuple[str, str]]]
    stored: set[tuple[str, str]]

    @staticmethod
    def of(steps: list[Step], keep: set, chosen: Mapping[str, str] | None = None) -> Liveness:
        chosen = chosen or {}
        last: dict[tuple[str, str], int] = {}
        for i, step in enumerate(steps):
            only = chosen.get(step.node.name)
            for ident, spec in step.inputs:
                if spec[0] == "link" and (only is None or ident == only):
                    last[spec[1]] = i
        free: list[list[tuple[str, str]]] = [[] for _ in steps]
        for key, i in last.items():
            if key not in keep:
                free[i].append(key)
        return Liveness(free, set(last) | set(keep))


def fetch(ar: Any, spec: tuple, values: dict, n: int) -> Any:
    if spec[0] == "const":
        return constant(ar, spec[1], spec[2], n)
    if spec[0] == "program":  # a compiled upstream subgraph, run by the node itself
        return spec[1]
    _, key, from_type, to_type = spec
    if key not in values:
        raise BakeInputError(f"node {key[0]!r} has no output {key[1]!r}")
    value = resolve(values[key])
    if isinstance(value, Unsupported):
        raise UnsupportedOptionError(f"output {key[1]!r} of node {key[0]!r}: {value.reason}")
    return convert(ar, value, from_type, to_type, n)


def compile_graph(graph: ir.Graph, roots: Iterable[str] = ()) -> Program:
    """Order the nodes the target needs (depth-first, inputs first) and bind functions;
    `roots`: more nodes to evaluate with what they need (their outputs reach `run`'s
    observer only)."""
    from .nodes import load_all

    load_all()
    if graph.target is None:
        raise BakeInputError(f"graph of material {graph.material!r} has no target")
    order: list[str] = []
    state: dict[str, int] = {}

    def visit(name: str) -> None:
        if state.get(name) == 2:
            return
        if state.get(name) == 1:
            raise BakeInputError(f"material {graph.material!r} has a node cycle at {name!r}")
        state[name] = 1
        for value in graph.nodes[name].inputs.values():
            if isinstance(value, ir.Link):
                visit(value.node)
        state[name] = 2
        order.append(name)

    roots = tuple(roots)
    for name in (*roots, graph.target.node):
        visit(name)
    read = _read_outputs(graph, order, set(roots))
    steps = [_step(graph, replace(graph.nodes[name], read_outputs=read.get(name)))
             for name in order]
    target_node = graph.nodes[graph.target.node]
    target_type = target_node.output_types.get(graph.target.output, "VALUE")
    return Program(steps, graph.target, target_type, graph.material)


def _read_outputs(graph: ir.Graph, order: list[str], roots: set[str]) -> dict:
    """Per node of `order`, the outputs that later nodes or the target read; a root (whose
    every output reaches the observer) is left out: it computes all."""
    read: dict[str, set[str]] = {graph.target.node: {graph.target.output}}
    for name in order:
        for value in graph.nodes[name].inputs.values():
            if isinstance(value, ir.Link):
                read.setdefault(value.node, set()).add(value.output)
    return {name: frozenset(outs) for name, outs in read.items() if name not in roots}


def _step(graph: ir.Graph, node: ir.Node) -> Step:
    fn = registry.NODE_FUNCTIONS.get(node.type)
    if fn is None:
        from .errors import UnsupportedNodeError

        raise UnsupportedNodeError(f"material {graph.material!r}: node {node.name!r} has "
                                   f"unsupported type {node.type}: "
                                   f"{registry.unsupported_reason(node.type)}")
    hook = getattr(fn, "compile_hook", None)
    if hook is not None:  # a node function that needs the graph: hook(graph, node) -> node
        node = hook(graph, node)  # (e.g. Principled: which inputs Cycles folds to constants)
    specs = []
    for ident, value in node.inputs.items():
        to_type = node.input_types.get(ident, "VALUE")
        if isinstance(value, ir.Link):
            src = graph.nodes[value.node]
            from_type = src.output_types.get(value.output, to_type)
            specs.append((ident, ("link", (value.node, value.output), from_type, to_type)))
        else:
            specs.append((ident, ("const", value, to_type)))
    for ident in getattr(fn, "subprograms", ()):  # e.g. Bump: its Height at offset points
        link = node.link(ident)
        if link is not None:
            sub = compile_graph(ir.Graph(graph.nodes, link, graph.material))
            specs.append((f"{ident}@program", ("program", sub)))
    return Step(node, fn, specs)


# --------------------------------------------------------------------------- IR-only nodes
@registry.node(CONVERT)
def convert_node(ar: Any, node: ir.Node, inp: dict, ctx: Context) -> dict[str, Any]:
    """An implicit conversion between socket types (inserted by the translator)."""
    return {"Value": convert(ar, inp["Value"], node.props["from"], node.props["to"], ctx.n)}


@registry.node(TARGET)
def target_node(ar: Any, node: ir.Node, inp: dict, ctx: Context) -> dict[str, Any]:
    """The bake target: a socket's value, or for a shader socket its emission colour."""
    value = inp.get("Value")
    if isinstance(value, Closure):
        if value.emission is None:
            zero = ar.const(0.0, ctx.n)
            return {"Value": (zero, zero, zero)}
        return {"Value": value.emission}
    return {"Value": value}
