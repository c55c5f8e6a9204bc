"""Every measured table and figure in README.md and docs/ is rendered from docs/data JSON.

A marked block (``<!-- table:NAME -->`` … ``<!-- /table -->``) must equal what
bench/doc_tables.py renders from the JSON the benchmark scripts wrote, and a table outside
the blocks that holds digits must be one of the reference tables listed in PROSE_TABLES
(file formats, node lists, error cases: not measurements)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))

import doc_tables  # noqa: E402

# header line of each table that states facts of the code, not a measurement
PROSE_TABLES = {
    "baking.md": {"| key | file | content |", "| preset | R | G | B | A | file |"},
    "lightfield.md": {"| module | what |"},
    "api.md": {"| exception | when |", "| node | outputs |", "| node | outputs and limits |"},
    "design.md": {"| folder | bpy | what it is |"},
    "stability.md": {"| file | what |", "| input | Cycles | Affine Bake | test |",
                     "| case | what happens | test |"},
    "README.md": {"| folder | bpy | what |"},
    "versions.md": {"| what | versions | node / place | how handled |",
                    "| what | versions | node | measured |"},
}


def _tables(text: str) -> list[list[str]]:
    """The markdown tables of ``text`` outside marked blocks, each as its lines."""
    text = doc_tables.BLOCK.sub("", text)
    tables, current = [], []
    for line in text.splitlines() + [""]:
        if line.startswith("|"):
            current.append(line)
        elif current:
            tables.append(current)
            current = []
    return tables


@pytest.mark.parametrize("path", doc_tables.DOCS, ids=lambda p: p.name)
def test_marked_blocks_equal_their_json(path):
    for name, body in doc_tables.blocks(path.read_text()):
        assert name in doc_tables.BLOCKS, f"{path.name}: unknown block {name!r}"
        assert body == doc_tables.BLOCKS[name](), (
            f"{path.name}: block {name!r} differs from its JSON; "
            "run python bench/doc_tables.py")


@pytest.mark.parametrize("path", doc_tables.DOCS, ids=lambda p: p.name)
def test_every_table_with_numbers_is_rendered_or_prose(path):
    allowed = PROSE_TABLES.get(path.name, set())
    for table in _tables(path.read_text()):
        rows = table[2:]
        if any(ch.isdigit() for row in rows for ch in row):
            assert table[0] in allowed, (
                f"{path.name}: a table with figures is neither rendered from docs/data "
                f"nor listed as prose: {table[0]}")


def test_every_block_is_used_and_every_data_file_read():
    used = {name for path in doc_tables.DOCS for name, _ in doc_tables.blocks(path.read_text())}
    assert used == set(doc_tables.BLOCKS), set(doc_tables.BLOCKS) ^ used
    read = {p.stem for p in doc_tables.DATA.glob("*.json")}
    assert read == set(doc_tables.DATA_FILES), read ^ set(doc_tables.DATA_FILES)
