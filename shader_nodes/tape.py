"""Tape simplification per region: what a box's range evaluation decided (constants,
passed-through mixes, ordered min/max, clamps) simplifies the program its sub-boxes run."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from . import ir
from .errors import UnsupportedOptionError
from .program import Context, Liveness, Program, Step, fetch, unbounded_where_non_finite
from .values import Closure, Lazy, Unsupported, resolve

# Tape simplification per region (as range-driven renderers of implicit surfaces do):
# after a range evaluation over a box, whatever is decided over that box stays decided
# over every sub-box, so the sub-boxes can run a simplified program:
#
# * a node output whose bound has width 0 over the box is a constant there: it is
#   substituted by that constant and the nodes only it needed are not evaluated;
# * a Mix / Mix Shader whose (clamped) factor is surely 0 or surely 1, a Math
#   Minimum / Maximum whose operands are ordered, a Clamp whose value is surely inside
#   (or beyond) its limits, passes one input through: the other inputs' subgraphs are
#   pruned.
#
# A region's decisions form its *signature*; a batch of sub-boxes is grouped by the
# signature inherited from its parent and each group runs its own pruned program.
# Soundness: a decision taken over the parent box P holds at every point of P, hence of
# every child C ⊂ P (child (box, triangle) pairs are a subset of the parent's, each on a
# sub-box of the parent's clipped box), and a region with several pairs keeps only the
# decisions taken identically in all of them.

MIX_SLACK = 2.0**-23  # float32 a + t (b - a) at t = 1 is b within 2^-23 (|a| + |b|)
# A factor within FAC_TOL of 0 or 1 counts as decided: range arithmetic keeps a rounding
# halo around exact constants (each operation widens by 2^-21 relative, so a Checker
# factor is e.g. [0, 9.5e-7]). The pass-through is then widened by
# (delta + MIX_SLACK) (|other input| + |passed value|), delta = the factor's actual
# distance from the decided end over the region: that covers a + t (b - a), a (1 - t) + b t
# for every such t, float32 rounding included. Sound for any delta; FAC_TOL only limits
# the tightness lost.
FAC_TOL = 1e-5
# A node output is folded over a box (replaced by its range there: always sound) when
# its width is below FOLD_REL max(1, |lo|, |hi|) and, in AA/RAA, it has no first-order
# dependence on the box (|u, v symbol coefficients| <= FOLD_DEP x width): a rounding halo
# around a constant, not a small but varying value that the children would narrow.
FOLD_REL = 1e-5
FOLD_DEP = 1e-3


@dataclass(frozen=True)
class PruneRule:
    """How a node can pass one input through: ``decide(r)`` maps the recorded input
    ranges ``r[ident] = (lo, hi)`` (each (N,)) to a choice index per row (-1 = undecided);
    ``choices[i]`` is the input passed to ``out``; ``slack[i]``: widen the passed value by
    (delta + MIX_SLACK) (|others[i]| + |value|) (a mix at a factor within delta of 0 or 1;
    ``decide`` then returns (choice, delta))."""

    out: str
    watch: tuple[str, ...]
    choices: tuple[str, ...]
    decide: Callable[[dict], Any]
    slack: tuple[bool, ...] = (False, False)
    others: tuple[str | None, ...] = (None, None)


def _mix_decide(fac: str, clamped: bool):
    import numpy as np

    def decide(r):
        lo, hi = r[fac]
        zero = hi <= FAC_TOL
        one = lo >= 1.0 - FAC_TOL
        d0 = np.maximum(hi, 0.0)
        d1 = np.maximum(1.0 - lo, 0.0)
        if not clamped:
            zero &= lo >= -FAC_TOL
            one &= hi <= 1.0 + FAC_TOL
            d0 = np.maximum(d0, -lo)
            d1 = np.maximum(d1, hi - 1.0)
        choice = np.where(zero, 0, np.where(one, 1, -1))
        return choice, np.where(zero, d0, np.where(one, d1, np.inf))
    return decide


def _order_decide(a: str, b: str, smaller: bool):
    import numpy as np

    def decide(r):
        (alo, ahi), (blo, bhi) = r[a], r[b]
        first = ahi <= blo if smaller else alo >= bhi
        second = bhi <= alo if smaller else blo >= ahi
        return np.where(first, 0, np.where(second, 1, -1))
    return decide


def _clamp_decide(r):
    import numpy as np

    (vlo, vhi), (mnlo, mnhi), (mxlo, mxhi) = r["Value"], r["Min"], r["Max"]
    inside = (vlo >= mnhi) & (vhi <= mxlo)
    below = (vhi <= mnlo) & (mnhi <= mxlo)
    above = vlo >= mxhi
    return np.where(inside, 0, np.where(below, 1, np.where(above, 2, -1)))


def prune_rule(node: ir.Node) -> PruneRule | None:
    """The pass-through rule of a node, or None (node semantics as in nodes/*.py)."""
    p = node.props
    if node.type == "ShaderNodeMixShader":
        return PruneRule("Shader", ("Fac",), ("Shader", "Shader_001"), _mix_decide("Fac", True),
                         (True, True), ("Shader_001", "Shader"))
    if node.type == "ShaderNodeMix":
        dt = p.get("data_type", "FLOAT")
        clamped = bool(p.get("clamp_factor", True))
        if dt == "VECTOR" and p.get("factor_mode", "UNIFORM") != "UNIFORM":
            return None
        if dt == "RGBA" and (p.get("blend_type", "MIX") != "MIX" or p.get("clamp_result")):
            return None
        suffix = {"FLOAT": "Float", "VECTOR": "Vector", "RGBA": "Color"}.get(dt)
        if suffix is None:
            return None
        a, b = f"A_{suffix}", f"B_{suffix}"
        return PruneRule(f"Result_{suffix}", ("Factor_Float",), (a, b),
                         _mix_decide("Factor_Float", clamped), (True, True), (b, a))
    if node.type == "ShaderNodeMixRGB":
        if p.get("blend_type", "MIX") != "MIX" or p.get("use_clamp", False):
            return None
        return PruneRule("Color", ("Fac",), ("Color1", "Color2"), _mix_decide("Fac", True),
                         (True, True), ("Color2", "Color1"))
    if node.type == "ShaderNodeMath" and not p.get("use_clamp", False):
        op = p.get("operation", "ADD")
        if op in ("MINIMUM", "MAXIMUM") and "Value_001" in node.inputs:
            return PruneRule("Value", ("Value", "Value_001"), ("Value", "Value_001"),
                             _order_decide("Value", "Value_001", op == "MINIMUM"))
    if node.type == "ShaderNodeClamp" and p.get("clamp_type", "MINMAX") == "MINMAX":
        return PruneRule("Result", ("Value", "Min", "Max"), ("Value", "Min", "Max"),
                         _clamp_decide, (False, False, False), (None, None, None))
    return None


@dataclass
class Tape:
    """Per region: the signature id of what was decided over it (-1: nothing) and the
    values its simplified program needs (folded constants, magnitudes of pruned inputs),
    packed per signature (NaN padding). Opaque to callers: pass a region's tape rows to
    the evaluation of its sub-boxes (``take`` / ``concat`` follow the regions)."""

    sig: Any  # (N,) int64
    vals: Any  # (N, V) float64

    def __len__(self) -> int:
        return len(self.sig)

    @staticmethod
    def none(n: int) -> Tape:
        import numpy as np

        return Tape(np.full(n, -1, dtype=np.int64), np.zeros((n, 0)))

    def take(self, index) -> Tape:
        return Tape(self.sig[index], self.vals[index])

    @staticmethod
    def concat(parts: list[Tape]) -> Tape:
        import numpy as np

        if not parts:
            return Tape.none(0)
        v = max(p.vals.shape[1] for p in parts)
        vals = [np.pad(p.vals, ((0, 0), (0, v - p.vals.shape[1])), constant_values=np.nan)
                for p in parts]
        return Tape(np.concatenate([p.sig for p in parts]), np.concatenate(vals))


@dataclass
class Plan:
    """A simplified program: the steps still evaluated, the folded outputs (with their
    column in the packed values) and the pass-through nodes (choice, slack column)."""

    steps: list[Step]
    folds: list[tuple[int, tuple[str, str], str, int]]  # (key index, key, kind, column)
    passes: list[tuple[int, str, int, int]]  # (rule index, node, choice, column or -1)
    width: int  # packed values per region
    live: Liveness | None = field(default=None, repr=False)


class Simplifier:
    """Tape simplification for one Program (see the comment above ``PruneRule``).

    ``record`` turns one traced evaluation of (box, triangle) pairs into per-region
    decisions (joined over each region's pairs and merged with the decisions inherited
    from its parent) and packs them as a ``Tape``; ``plan(sig)`` is the pruned program
    of a signature; ``run`` evaluates a plan. Signatures are registered here, so tapes
    are only meaningful for the Simplifier (Sampler) that made them."""

    def __init__(self, program: Program):
        import numpy as np

        self.program = program
        self.by_name = {s.node.name: s for s in program.steps}
        target_key = (program.target.node, program.target.output)
        keys: dict[tuple[str, str], None] = {}
        readers: dict[str, set[str]] = {}
        for s in program.steps:
            for _, spec in s.inputs:
                if spec[0] == "link":
                    keys[spec[1]] = None
                    readers.setdefault(spec[1][0], set()).add(spec[1][1])
        keys[target_key] = None
        self.keys = list(keys)
        self.key_index = {k: i for i, k in enumerate(self.keys)}
        self.target_key = target_key
        self.kinds: list[str | None] = [None] * len(self.keys)  # structure seen first
        self.rules: list[tuple[str, PruneRule]] = []
        for s in program.steps:
            rule = prune_rule(s.node)
            if rule is None or readers.get(s.node.name, set()) - {rule.out}:
                continue
            if not all(i in dict(s.inputs) for i in rule.choices + rule.watch):
                continue
            self.rules.append((s.node.name, rule))
        self.sigs: dict[bytes, int] = {}
        self.sig_rows: list[tuple[Any, Any]] = []  # (fold mask (K,), choice (R,))
        self._plans: dict[int, Plan] = {}
        self._np = np
        # rows evaluated, node evaluations done, and what the full program would have done
        self.counters = {"rows": 0, "node_rows": 0, "full_node_rows": 0, "pruned_rows": 0}

    # ----------------------------------------------------------------- plans
    def plan(self, sig: int) -> Plan | None:
        if sig < 0:
            return None
        if sig not in self._plans:
            self._plans[sig] = self._make_plan(sig)
        return self._plans[sig]

    def _make_plan(self, sig: int) -> Plan:
        fold, choice = self.sig_rows[sig]
        folds, col = [], 0
        folded = set()
        for k in self._np.flatnonzero(fold):
            kind = self.kinds[k]
            folds.append((int(k), self.keys[k], kind, col))
            folded.add(self.keys[k])
            col += 2 * _NCOMP[kind]
        passes, chosen = [], {}
        for r in self._np.flatnonzero(choice >= 0):
            name, rule = self.rules[r]
            c = int(choice[r])
            slack = col if rule.slack[c] else -1
            col += 2 if rule.slack[c] else 0
            passes.append((int(r), name, c, slack))
            chosen[name] = rule.choices[c]
        need: set[str] = set()
        stack = [] if self.target_key in folded else [self.target_key[0]]
        while stack:
            name = stack.pop()
            if name in need:
                continue
            need.add(name)
            for ident, spec in self.by_name[name].inputs:
                if name in chosen and ident != chosen[name]:
                    continue
                if spec[0] == "link" and spec[1] not in folded:
                    stack.append(spec[1][0])
        steps = [s for s in self.program.steps if s.node.name in need]
        return Plan(steps, folds, passes, col, Liveness.of(steps, {self.target_key}, chosen))

    # ----------------------------------------------------------------- running
    def run(self, ar: Any, ctx: Context, plan: Plan | None, vals: Any = None,
            inputs: tuple | None = None, trace: bool = True):
        """Evaluate ``plan`` (None: the whole program) over a batch whose rows carry the
        packed values ``vals`` (P, V); returns (target value, trace) for ``record``.

        Each value is dropped after its last reader. ``trace=False``: nothing is kept for
        ``record`` (trace None). With ``inputs`` (the batch's (u, v) forms) a traced value
        is kept only as its summary (bounds per component and input dependence, what
        ``record`` reads), so memory stays flat in the graph's size; without, traced
        values are kept whole."""
        values: dict[tuple[str, str], Any] = {}
        live = self.program.liveness if plan is None else plan.live
        traced = set(self.key_index) if trace else set()
        summarise = trace and inputs is not None
        rule_inputs: dict[int, dict] = {}
        n = ctx.n
        steps = self.program.steps if plan is None else plan.steps
        cnt = self.counters
        cnt["rows"] += n
        cnt["node_rows"] += n * len(steps)
        cnt["full_node_rows"] += n * len(self.program.steps)
        cnt["pruned_rows"] += n if plan is not None else 0
        passes = {} if plan is None else {name: (r, c, col) for r, name, c, col in plan.passes}
        if plan is not None:
            for _, key, kind, col in plan.folds:
                values[key] = _fold_value(ar, kind, vals[:, col:col + 2 * _NCOMP[kind]], n)
        rule_of = {name: i for i, (name, _) in enumerate(self.rules)}
        prog = self.program
        for i, step in enumerate(steps):
            name = step.node.name
            try:
                if name in passes:
                    r, c, col = passes[name]
                    rule = self.rules[r][1]
                    spec = dict(step.inputs)[rule.choices[c]]
                    out_val = fetch(ar, spec, values, n)
                    if col >= 0:
                        out_val = _widen(ar, out_val, vals[:, col], vals[:, col + 1])
                    out = {rule.out: out_val}
                else:
                    inp = {ident: fetch(ar, spec, values, n) for ident, spec in step.inputs}
                    if trace and name in rule_of:
                        r = rule_of[name]
                        rule_inputs[r] = (_RuleSummary.of(ar, self.rules[r][1], inp, n)
                                          if summarise else inp)
                    out = step.fn(ar, step.node, inp, ctx)
            except UnsupportedOptionError as exc:
                raise UnsupportedOptionError(
                    f"material {prog.material!r}, node {name!r} ({step.node.type}): {exc}. "
                    "Change that setting or replace the node.") from exc
            except Exception as exc:
                exc.add_note(f"while evaluating node {name!r} ({step.node.type}) of "
                             f"material {prog.material!r} in {getattr(ar, 'name', ar)!r}")
                raise
            for key, value in out.items():
                if (name, key) in live.stored or (name, key) in traced:
                    values.setdefault((name, key), value)
            for key in live.free[i]:
                value = values.pop(key)
                if key in traced:
                    values[key] = _summary(ar, value, inputs, n) if summarise else value
        target = unbounded_where_non_finite(ar, ctx, resolve(values[self.target_key]))
        return target, ((values, rule_inputs, ctx.non_finite) if trace else None)

    # ----------------------------------------------------------------- recording
    def record(self, ar: Any, trace, region: Any, n_regions: int, acc: dict | None,
               inputs: tuple = ()):
        """Accumulate one traced chunk of pairs (rows -> ``region``) into ``acc``, the
        per-region joins of every recorded range; returns ``acc``. ``inputs``: the input
        forms (u, v) of the chunk, to tell constants from small varying values."""
        np = self._np
        values, rule_inputs, non_finite = trace
        m = len(region)
        if acc is None:
            k, r = len(self.keys), len(self.rules)
            acc = {"lo": np.full((n_regions, k, 3), np.inf),
                   "hi": np.full((n_regions, k, 3), -np.inf),
                   "seen": np.zeros((n_regions, k), dtype=np.int32),
                   "dep": np.zeros((n_regions, k), dtype=np.int8),
                   "pairs": np.zeros(n_regions, dtype=np.int32),
                   "rseen": np.zeros((n_regions, r), dtype=np.int32),
                   "rlo": {}, "rhi": {}, "mag": {},
                   "non_finite": np.zeros(n_regions, dtype=bool)}
        if non_finite is not None:  # a NaN may reach anything: nothing is decided there
            acc["non_finite"][np.asarray(region)[non_finite]] = True
        uniq = region_runs(region)
        join_by_region(np.add, acc["pairs"], region, 1, uniq)
        for i, key in enumerate(self.keys):
            if key not in values:
                continue
            summ = values[key]
            if not isinstance(summ, _Summary):
                summ = _summary(ar, summ, inputs, m)
            if summ is None:
                continue
            if self.kinds[i] is None:
                self.kinds[i] = summ.kind
            elif self.kinds[i] != summ.kind:
                self.kinds[i] = "mixed"
            if self.kinds[i] == "mixed":
                continue
            for c, (lo, hi, dep) in enumerate(summ.parts):
                join_by_region(np.minimum, acc["lo"][:, i, c], region, lo, uniq)
                join_by_region(np.maximum, acc["hi"][:, i, c], region, hi, uniq)
                if dep is not None:
                    join_by_region(np.maximum, acc["dep"][:, i], region, dep, uniq)
            join_by_region(np.add, acc["seen"][:, i], region, 1, uniq)
        for r, inp in rule_inputs.items():
            rule = self.rules[r][1]
            if not isinstance(inp, _RuleSummary):
                inp = _RuleSummary.of(ar, rule, inp, m)
            join_by_region(np.add, acc["rseen"][:, r], region, 1, uniq)
            for ident in rule.watch:
                lo, hi = inp.bounds[ident]
                lo_acc = acc["rlo"].setdefault((r, ident), np.full(n_regions, np.inf))
                hi_acc = acc["rhi"].setdefault((r, ident), np.full(n_regions, -np.inf))
                join_by_region(np.minimum, lo_acc, region, lo, uniq)
                join_by_region(np.maximum, hi_acc, region, hi, uniq)
            for other in {o for o in rule.others if o is not None}:
                mag = inp.mags[other]
                acc_m = acc["mag"].setdefault((r, other), np.zeros(n_regions))
                join_by_region(np.maximum, acc_m, region, mag, uniq)
        return acc

    def decide(self, acc: dict | None, parent: Tape, n_regions: int) -> Tape:
        """The tape of each region: its own decisions joined over its pairs, plus the
        pass-throughs inherited from ``parent`` (nodes pruned there were not run)."""
        np = self._np
        k, r = len(self.keys), len(self.rules)
        fold = np.zeros((n_regions, k), dtype=bool)
        choice = np.full((n_regions, r), -1, dtype=np.int8)
        kk = np.full((n_regions, r), np.nan)  # delta + MIX_SLACK of a slack pass
        rr = np.full((n_regions, r), np.nan)  # kk x |other input|
        if acc is not None:
            pairs = acc["pairs"][:, None]
            lo, hi = acc["lo"], acc["hi"]
            for i in range(k):
                nc = _NCOMP.get(self.kinds[i], -1)
                if nc < 0:
                    continue
                a, b = lo[:, i, :nc], hi[:, i, :nc]
                with np.errstate(invalid="ignore"):
                    scale = np.maximum(1.0, np.maximum(np.abs(a), np.abs(b)))
                    same = (b - a <= FOLD_REL * scale) & np.isfinite(a) & np.isfinite(b)
                same &= (acc["dep"][:, i] == 0)[:, None]
                fold[:, i] = same.all(axis=1) & (acc["seen"][:, i] == pairs[:, 0]) \
                    & (pairs[:, 0] > 0)
            for j, (_, rule) in enumerate(self.rules):
                if (j, rule.watch[0]) not in acc["rlo"]:
                    continue
                ranges = {w: (acc["rlo"][(j, w)], acc["rhi"][(j, w)]) for w in rule.watch}
                res = rule.decide(ranges)
                ch, delta = res if isinstance(res, tuple) else (res, np.zeros(n_regions))
                ch = np.asarray(ch, dtype=np.int8)
                ch[(acc["pairs"] == 0) | (acc["rseen"][:, j] != acc["pairs"])] = -1
                for c, other in enumerate(rule.others):
                    if rule.slack[c] and other is not None:
                        pick = ch == c
                        k = delta[pick] + MIX_SLACK
                        kk[pick, j] = k
                        rr[pick, j] = k * acc["mag"][(j, other)][pick]
                choice[:, j] = ch
            fold[acc["non_finite"]] = False
            choice[acc["non_finite"]] = -1
        # inherited pass-throughs
        for s in np.unique(parent.sig[parent.sig >= 0]):
            plan = self.plan(int(s))
            rows = np.flatnonzero(parent.sig == s)
            for j, _, c, col in plan.passes:
                choice[rows, j] = c
                if col >= 0:
                    kk[rows, j] = parent.vals[rows, col]
                    rr[rows, j] = parent.vals[rows, col + 1]
        return self._pack(fold, choice, acc, kk, rr)

    def _sig_id(self, fold, choice) -> int:
        """The signature id of one region's decisions, registered when new."""
        key = fold.tobytes() + choice.tobytes()
        if key not in self.sigs:
            self.sigs[key] = len(self.sig_rows)
            self.sig_rows.append((fold.copy(), choice.copy()))
        return self.sigs[key]

    def export_tape(self, tape: Tape) -> tuple:
        """`tape` for another Simplifier of the same program (in a worker process):
        signature ids are local, so they travel as their (fold, choice) rows, with the
        structure kinds their plans read."""
        np = self._np
        used = np.unique(tape.sig[tape.sig >= 0])
        return (used, [self.sig_rows[int(s)] for s in used], list(self.kinds), tape.sig,
                tape.vals)

    def import_tape(self, data: tuple) -> Tape:
        """The Tape that another Simplifier's `export_tape` packed, in this one's ids."""
        np = self._np
        used, rows, kinds, sig, vals = data
        self.kinds = [mine if mine is not None else theirs
                      for mine, theirs in zip(self.kinds, kinds, strict=True)]
        ids = np.array([self._sig_id(fold, choice) for fold, choice in rows] + [-1],
                       dtype=np.int64)
        return Tape(ids[np.where(sig >= 0, np.searchsorted(used, sig), len(used))], vals)

    def _pack(self, fold, choice, acc, kk, rr) -> Tape:
        np = self._np
        n = len(fold)
        sig = np.full(n, -1, dtype=np.int64)
        some = fold.any(axis=1) | (choice >= 0).any(axis=1)
        if not some.any():
            return Tape(sig, np.zeros((n, 0)))
        rows = np.flatnonzero(some)
        packed = np.concatenate([np.packbits(fold[rows], axis=1),
                                 (choice[rows] + 1).astype(np.uint8)], axis=1)
        width = packed.shape[1]
        if width <= 8:  # one uint64 per row: a fast integer unique
            pad = np.zeros((len(rows), 8), dtype=np.uint8)
            pad[:, :width] = packed
            _, first, inv = np.unique(pad.view(np.uint64).reshape(-1), return_index=True,
                                      return_inverse=True)
        else:
            _, first, inv = np.unique(np.ascontiguousarray(packed).view(
                np.dtype((np.void, width))).reshape(-1), return_index=True,
                return_inverse=True)
        inv = np.asarray(inv).reshape(-1)
        ids = np.asarray([self._sig_id(fold[rows[f]], choice[rows[f]]) for f in first],
                         dtype=np.int64)
        sig[rows] = ids[inv]
        width = max(self.plan(int(s)).width for s in ids)
        vals = np.full((n, width), np.nan)
        for s in ids:
            plan = self.plan(int(s))
            sel = np.flatnonzero(sig == s)
            for i, _, kind, col in plan.folds:
                nc = _NCOMP[kind]
                vals[sel, col:col + 2 * nc:2] = acc["lo"][sel, i, :nc]
                vals[sel, col + 1:col + 2 * nc:2] = acc["hi"][sel, i, :nc]
            for j, _, _, col in plan.passes:
                if col >= 0:
                    vals[sel, col] = kk[sel, j]
                    vals[sel, col + 1] = rr[sel, j]
        return Tape(sig, vals)


def region_runs(region: Any):
    """For a non-decreasing ``region``: (True, None) when strictly increasing, else
    (run starts, run regions); None when unsorted (``ufunc.at`` then)."""
    import numpy as np

    if not len(region):
        return True, None
    d = np.diff(region)
    if (d > 0).all():
        return True, None
    if (d < 0).any():
        return None
    starts = np.concatenate([[0], np.flatnonzero(d) + 1])
    return starts, region[starts]


def join_by_region(op: Any, acc: Any, region: Any, vals: Any, runs: Any) -> None:
    """acc[region] = op(acc[region], vals) with the rows of one region joined: plain
    fancy indexing when the regions are distinct, ``reduceat`` over runs of equal
    regions, ``ufunc.at`` otherwise."""
    import numpy as np

    if runs is None:
        op.at(acc, region, vals)
    elif runs[1] is None:
        acc[region] = op(acc[region], vals)
    else:
        starts, regs = runs
        red = op.reduceat(np.broadcast_to(vals, region.shape), starts)
        acc[regs] = op(acc[regs], red)


_NCOMP = {"scalar": 1, "tuple": 3, "closure": 3, "none": 0}


def _components(value: Any):
    """(kind, list of scalar parts) of a value that can be folded, else None."""
    if isinstance(value, Lazy):
        if not value._done:
            return None
        value = value._value
    if isinstance(value, Closure):
        if value.emission is None:
            return "none", []
        return "closure", list(value.emission)
    if isinstance(value, tuple):
        return ("tuple", list(value)) if len(value) == 3 else None
    if value is None or isinstance(value, (Unsupported, str)):
        return None
    return "scalar", [value]


@dataclass
class _Summary:
    """What ``record`` reads of a traced value: its kind and, per component, (lo, hi,
    input dependence or None), each (m,)."""

    kind: str
    parts: list


def _summary(ar: Any, value: Any, inputs: tuple | None, m: int) -> _Summary | None:
    import numpy as np

    found = _components(value)
    if found is None:
        return None
    parts = []
    for x in found[1]:
        lo, hi = ar.bounds(x)
        dep = _depends(x, inputs or (), lo, hi, m)
        parts.append((np.broadcast_to(lo, (m,)), np.broadcast_to(hi, (m,)), dep))
    return _Summary(found[0], parts)


@dataclass
class _RuleSummary:
    """What ``record`` reads of a prune rule's inputs: bounds of the watched inputs and
    magnitudes of the others, each (m,)."""

    bounds: dict
    mags: dict

    @staticmethod
    def of(ar: Any, rule: PruneRule, inp: dict, m: int) -> _RuleSummary:
        return _RuleSummary({i: _scalar_bounds(ar, inp[i], m) for i in rule.watch},
                            {o: _magnitude(ar, inp[o], m) for o in rule.others
                             if o is not None})


def _fold_value(ar: Any, kind: str, cols: Any, n: int) -> Any:
    """The folded value from its (lo, hi) column pairs: a constant where lo == hi, else
    a fresh range form."""
    import numpy as np

    consts = []
    for c in range(0, cols.shape[1], 2):
        lo, hi = cols[:, c], cols[:, c + 1]
        consts.append(ar.const(lo, n) if np.array_equal(lo, hi) else ar.from_range(lo, hi))
    if kind == "scalar":
        return consts[0]
    if kind == "tuple":
        return tuple(consts)
    if kind == "closure":
        return Closure(tuple(consts))
    return Closure(None)


def _scalar_bounds(ar: Any, x: Any, m: int):
    import numpy as np

    lo, hi = ar.bounds(x)
    return np.broadcast_to(lo, (m,)), np.broadcast_to(hi, (m,))


def _magnitude(ar: Any, value: Any, m: int):
    """(m,) bound on max |component| of a value (inf when unknown)."""
    import numpy as np

    if isinstance(value, Closure):
        value = value.emission
        if value is None:
            return np.zeros(m)
    parts = value if isinstance(value, tuple) else (value,)
    out = np.zeros(m)
    for x in parts:
        lo, hi = _scalar_bounds(ar, x, m)
        out = np.maximum(out, np.maximum(np.abs(lo), np.abs(hi)))
    return np.where(np.isnan(out), np.inf, out)


def _depends(x: Any, inputs: tuple, lo: Any, hi: Any, m: int):
    """(m,) int8: 1 where affine form x has a first-order dependence on the inputs
    (|input coefficients| > FOLD_DEP x width); None when x carries no symbols."""
    import numpy as np

    ids = getattr(x, "ids", None)
    coef = getattr(x, "coef", None)
    if ids is None or coef is None or not inputs:
        return None
    dep = np.zeros(m)
    for axis, inp in enumerate(inputs):
        sym = getattr(inp, "ids", None)
        if sym is None or len(sym) <= axis:
            continue
        hit = np.flatnonzero(ids == sym[axis])
        if len(hit):
            dep = dep + np.abs(coef[hit[0]])
    with np.errstate(invalid="ignore"):
        return (dep > FOLD_DEP * np.broadcast_to(hi - lo, (m,))).astype(np.int8)


def _widen(ar: Any, value: Any, k: Any, rest: Any):
    """value ± (rest + k |value|), rest = k |other|, k = delta + MIX_SLACK: a mix of value
    and the other input at a factor within delta of value's end (float32 included)."""
    import numpy as np

    def one(x):
        lo, hi = ar.bounds(x)
        r = np.nan_to_num(rest, nan=np.inf) + np.nan_to_num(k, nan=np.inf) * np.maximum(
            np.abs(lo), np.abs(hi))
        r = np.where(np.isnan(r), np.inf, r)
        return ar.linear(0.0, [(1.0, x)], r)

    if isinstance(value, Closure):
        return value if value.emission is None else Closure(tuple(one(x) for x in value.emission))
    if isinstance(value, tuple):
        return tuple(one(x) for x in value)
    return one(value)
