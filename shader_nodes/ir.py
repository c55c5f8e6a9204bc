"""A plain, bpy-free description of a shader node graph: what the translator builds and
the evaluator walks. Serialisable to JSON, so graphs can be stored and tested without Blender."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Link:
    """An input fed by another node's output."""

    node: str
    output: str


@dataclass
class Node:
    """One shader node.

    `type` is Blender's bl_idname (e.g. "ShaderNodeTexNoise"); `props` holds its
    non-socket settings as plain data (enums as strings, ramps and curves as lists);
    `inputs` maps input socket identifiers to a constant (float or list of floats)
    or a Link; `input_types`/`output_types` give each socket's type
    ("VALUE", "VECTOR", "RGBA", "SHADER", "INT", "BOOLEAN").
    """

    name: str
    type: str
    props: dict[str, Any] = field(default_factory=dict)
    inputs: dict[str, Any] = field(default_factory=dict)
    input_types: dict[str, str] = field(default_factory=dict)
    output_types: dict[str, str] = field(default_factory=dict)
    label: str = ""
    # the outputs a compiled program reads (set by compile_graph; None: all, and not JSON)
    read_outputs: frozenset[str] | None = None

    def link(self, identifier: str) -> Link | None:
        value = self.inputs.get(identifier)
        return value if isinstance(value, Link) else None

    def reads(self, output: str) -> bool:
        """Whether the program reads `output`: a node function may skip the others."""
        return self.read_outputs is None or output in self.read_outputs


@dataclass
class Graph:
    """Nodes by name plus the output socket that the bake target reads."""

    nodes: dict[str, Node] = field(default_factory=dict)
    target: Link | None = None
    material: str = ""

    def add(self, node: Node) -> Node:
        self.nodes[node.name] = node
        return node

    def to_json(self) -> str:
        data = asdict(self)
        for nd in data["nodes"].values():
            del nd["read_outputs"]
        return json.dumps(_encode(data), indent=1, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> Graph:
        data = _decode(json.loads(text))
        nodes = {name: Node(**nd) for name, nd in data["nodes"].items()}
        return cls(nodes=nodes, target=data["target"], material=data.get("material", ""))


def _encode(obj: Any) -> Any:
    if isinstance(obj, dict):
        if set(obj) == {"node", "output"}:
            return {"$link": [obj["node"], obj["output"]]}
        return {k: _encode(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_encode(v) for v in obj]
    if isinstance(obj, np.ndarray):  # e.g. an Image Texture's pixels
        return {"$array": obj.tolist(), "dtype": str(obj.dtype)}
    return obj


def _decode(obj: Any) -> Any:
    if isinstance(obj, dict):
        if set(obj) == {"$link"}:
            return Link(*obj["$link"])
        if set(obj) == {"$array", "dtype"}:
            return np.asarray(obj["$array"], dtype=obj["dtype"])
        return {k: _decode(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_decode(v) for v in obj]
    return obj
