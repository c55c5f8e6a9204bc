"""A material's bake target on a mesh, compiled once and sampled many times: at points, or
with guaranteed bounds over UV boxes (pointwise, and on each box's mean). No bpy: built
from a plain `ir.Graph` and `mesh.MeshData` (`api.Sampler` builds them from a Blender object).
It implements the `contract.UVSampler` protocol with every capability.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..aa_core import RANGE_METHODS
from . import ir, mesh, udim
from .contract import JUMP_ANY, JUMP_AT_LIMIT, JUMP_BY_MEAN, Bounds, Capabilities
from .errors import UnsupportedOptionError
from .jumps import JumpRecorder, JumpSplitter, linear_mean_across, mean_across
from .mean_bounds import (
    apply_multi_means,
    input_weights,
    linear_of_form,
    mean_of_form,
    multi_geometry,
    pair_mean,
)
from .program import Program, compile_graph
from .tape import Simplifier, Tape, join_by_region, region_runs
from .values import cycles_finite, cycles_finite_bounds

METHODS = RANGE_METHODS
JUMP_PROBES = 1024   # the jump probe's boxes (centred on an R2 sequence)
PLASTIC = 1.32471795724474602596  # x^3 = x + 1: the R2 sequence's generalised golden ratio
JUMP_GAIN = 0.7      # the split pays when jump boxes get at most this share of their width
JUMP_FLAT = 0.05     # and its mean pays when their mean gets at most this share of it
JUMP_PROBE_MIN = 1 / 128  # texels are doubled up to this while too few probe boxes cross
# a jump (a split that pays on larger boxes pays on smaller ones, whose sides vary less)
JUMP_MIN_BOXES = 4   # ... on at least this many probe boxes


def _arithmetic(name: str) -> Any:
    from ..aa_core import arithmetic

    return arithmetic(name)


BUMPED = frozenset({"N", "I"})  # what a bump displacement changes (I = N in a bake)
DISPLACED = frozenset({"P", "object", "Ng", "N_object", "N_object_cycles"})  # and a true one


def _recorded(name: str, provider: Any, read: set[str]) -> Any:
    """`provider`, noting `name` in `read` when it is called."""
    def call():
        read.add(name)
        return provider()
    return call


def _range_checked(program: Program) -> bool:
    """Whether a node may refuse depending on a linked input's range (its function's
    ``range_checked_inputs``, e.g. a Noise Detail): such a refusal must come at
    construction, not from the first bounds() of a bake."""
    for step in program.steps:
        checked = getattr(step.fn, "range_checked_inputs", ())
        if any(spec[0] == "link" and ident in checked for ident, spec in step.inputs):
            return True
    return False


def missing_image_warnings(program: Program) -> list[str]:
    """One warning per image the target reads whose file could not be loaded."""
    out = []
    for step in program.steps:
        path = step.node.props.get("missing_file")
        if path is not None:
            out.append(f"image {step.node.props.get('image')!r} of node {step.node.name!r}: "
                       f"file {path!r} could not be loaded, baked as Cycles renders a missing "
                       "image (magenta: 1, 0, 1, alpha 1)")
    return out


def probe_points(n: int) -> np.ndarray:
    """(n, 2) points of the unit square from the R2 low-discrepancy sequence: even cover
    and no alignment with dyadic grids, so UV-aligned edges at power-of-two scales (a
    checker, a lattice) cross probe boxes as often as any others do."""
    k = np.arange(1, n + 1)[:, None]
    return np.mod(0.5 + k * np.array([1.0 / PLASTIC, 1.0 / PLASTIC**2]), 1.0)


class Sampler:
    """A bake target over a mesh domain; every unsupported node or setting raises here,
    before any sampling.

    target: "emit" or "Node Name:Input Name" (default: the one recorded in the graph's
    target node, else "emit"); name: the default file stem of a bake.
    ``simplify`` (default True): ``bounds(..., parent_tape=...)`` evaluates each box with
    the program simplified by what was decided over its parent box (see tape.Simplifier).
    """

    simplify: bool = True
    # bound boxes across one jump side by side (jumps): True every box the refiner offers,
    # False none, or the JUMP_AT_LIMIT | JUMP_BY_MEAN kinds of them; None: the kinds a
    # probe of small boxes finds it pays for (_jump_split_pays)
    split_jumps: bool | int | None = None
    capabilities = Capabilities(axis_weights=True, mean=True, tape=True, linear=True,
                                jumps=True)

    def __init__(self, graph: ir.Graph, data: mesh.MeshData, target: str | None = None,
                 name: str | None = None):
        self.graph = graph
        self.data = data
        self.program = compile_graph(graph)
        self.domain = mesh.MeshDomain(data)
        sink = graph.nodes.get(graph.target.node) if graph.target else None
        recorded = sink.props.get("target") if sink is not None else None
        self.target = target or recorded or "emit"
        parts = [p for p in (data.name, graph.material) if p]
        self.name = name or ("_".join(parts) if parts else "bake")
        self._setup()

    @classmethod
    def from_parts(cls, graph: ir.Graph, data: mesh.MeshData,
                   target: str | None = None) -> Sampler:
        """A sampler over a plain graph and mesh, e.g. a JSON-stored graph."""
        return Sampler(graph, data, target)

    def for_tile(self, tile: int) -> Sampler:
        """This target over UDIM tile `tile` alone, its UVs shifted into [0, 1]^2
        (udim.tile_data); named NAME.TILE."""
        sampler = Sampler(self.graph, udim.tile_data(self.data, tile), self.target,
                          f"{self.name}.{tile}")
        sampler.simplify = self.simplify
        sampler.split_jumps = self.split_jumps
        return sampler

    @classmethod
    def worker_class(cls) -> type[Sampler]:
        """The bpy-free class that rebuilds this sampler in a worker process."""
        return cls

    def worker_parts(self) -> tuple:
        """Plain data that ``from_worker_parts`` rebuilds this sampler from in another
        process (graph, mesh arrays and image pixels pickle; the compiled program is
        rebuilt there)."""
        return (self.worker_class(), self.graph, self.data, self.target, self.name,
                self.domain.bump_texel, self.simplify, self.split_kinds())

    @staticmethod
    def from_worker_parts(parts: tuple) -> Sampler:
        """The sampler ``worker_parts`` describes."""
        cls, graph, data, target, name, bump_texel, simplify, split_jumps = parts
        sampler = cls(graph, data, target, name)
        sampler.set_texel_size(bump_texel)
        sampler.simplify = simplify
        sampler.split_jumps = split_jumps
        return sampler

    def _setup(self) -> None:
        self.simplifier = Simplifier(self.program)
        self._split_verdict: int | None = None
        self._probe()

    @property
    def channels(self) -> int:
        return self.program.channels

    @property
    def is_colour(self) -> bool:
        """True when the target is colour data (saved as sRGB): the emission, or a colour
        (RGBA) or shader socket; vectors (normals, positions) and floats are Non-Color."""
        if self.target == "emit":
            return True
        sink = self.graph.nodes.get(self.graph.target.node)
        in_type = sink.input_types.get("Value") if sink is not None else None
        return self.channels == 3 and in_type in ("RGBA", "SHADER")

    def _probe(self) -> None:
        """Evaluate once at one point so that option errors surface at construction."""
        if self.domain.triangles == 0:
            return
        centre = self.domain.uv[:1].mean(axis=1)
        ar = _arithmetic("point")
        u, v = ar.inputs(centre, centre)
        ctx = self.domain.context(ar, np.zeros(1, dtype=np.int64), u, v)
        read: set[str] = set()
        ctx.providers = {name: _recorded(name, fn, read) for name, fn in ctx.providers.items()}
        self.program.run(ar, ctx)
        self._refuse_displaced(read)
        if _range_checked(self.program):  # a refusal that depends on a linked input's
            uv = self.domain.uv.reshape(-1, 2)  # range: one IA box over the whole domain
            self.bounds(uv.min(axis=0)[None], uv.max(axis=0)[None], "ia")

    def _refuse_displaced(self, read: set[str]) -> None:
        """A linked Material Output Displacement makes Cycles shade with a bumped normal
        (method Bump), a displaced surface (Displacement Only) or both, neither modelled: a
        target that reads what that changes is refused rather than baked as if undisplaced."""
        sink = self.graph.nodes.get(self.graph.target.node) if self.graph.target else None
        output = sink.props.get("displaced_by") if sink is not None else None
        if not output:
            return
        changed = BUMPED if output.endswith("(BUMP)") else BUMPED | DISPLACED
        if read & changed:
            raise UnsupportedOptionError(
                f"material {self.graph.material!r}: Material Output {output} has its "
                f"Displacement linked, so Cycles shades target {self.target!r} on a bumped "
                "or displaced surface, which Affine Bake does not model; unlink the "
                "Displacement to bake this target (the Displacement socket itself, and "
                "targets that read no normal or position, can be baked)")

    def points(self, uv: np.ndarray) -> np.ndarray:
        """The target at each UV point: (N, 2) -> (N, channels) float64, NaN off the mesh."""
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        tri, _ = self.domain.locate(uv)
        out = np.full((len(uv), self.channels), np.nan)
        hit = np.flatnonzero(tri >= 0)
        if len(hit):
            ar = _arithmetic("point")
            u, v = ar.inputs(uv[hit], uv[hit])
            values = self.program.run_channels(ar, self.domain.context(ar, tri[hit], u, v))
            out[hit] = cycles_finite(np.stack(
                [np.broadcast_to(np.asarray(c, dtype=np.float64), (len(hit),)) for c in values],
                axis=1))
        return out

    def on_faces(self, uv: np.ndarray) -> np.ndarray:
        """(N,) bool: the point lies on a face of the material (``points`` is not NaN)."""
        return self.domain.locate(uv)[0] >= 0

    def uv_island_bboxes(self) -> np.ndarray:
        """(I, 4) (umin, vmin, umax, vmax) of each UV island of the material's faces."""
        return self.domain.island_bboxes()

    def bounds(self, uv_lo: np.ndarray, uv_hi: np.ndarray, method: str = "aa", *,
               with_axis_weights: bool = False, with_mean: bool = False,
               with_tape: bool = False, parent_tape: Tape | None = None,
               with_linear: bool = False, split_rows: np.ndarray | None = None,
               chunk: int = 4096) -> Bounds:
        """Bounds of the target over each UV box [uv_lo, uv_hi] (each (N, 2)): ``lo``,
        ``hi`` (N, channels) contain the target's value at every point of the box that
        lies on a face of the material; NaN where the box meets no face.

        Each box is evaluated once per triangle it overlaps (on the box clipped to the
        triangle's UV bounding box) and the results are joined.

        ``with_axis_weights``: ``axis_weights`` (N, 2) >= 0, the absolute coefficients of
        the u and v input symbols summed over channels (max over the box's triangles): the
        part of the summed half-widths that halving the box along that axis halves; None
        for "ia" (no symbols). ``with_mean``: ``mean_lo``/``mean_hi``, the bounds on each
        box's mean (``mean_bounds``) from the same evaluation. ``parent_tape`` (a Tape of
        boxes containing these, row per box) evaluates each box with the program
        simplified by its parent's decisions; ``with_tape``: ``tape``, the boxes' own tape
        (pass rows of it to their sub-boxes). ``with_linear``: ``linear_lo``/``linear_hi``
        and ``gradient`` of each box inside one triangle (``mean_bounds.linear_of_form``).
        ``split_rows`` (N,) bool: the boxes that may be bounded side by side across a jump
        of floor() (jumps), when ``split_jumps`` (None: its probe) says so; without
        ``split_rows``, every box when ``split_jumps`` is True (no probe)."""
        return self._evaluate(uv_lo, uv_hi, method, chunk, weights=with_axis_weights,
                              mean=with_mean, tape=parent_tape, want_tape=with_tape,
                              linear=with_linear, split_rows=split_rows)

    def mean_bounds(self, uv_lo: np.ndarray, uv_hi: np.ndarray, method: str = "aa",
                    chunk: int = 4096) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on the MEAN of the target over each box (uniform in UV), each
        (N, channels).

        For a box that lies entirely inside one triangle (and meets no other), the
        affine form f = c + a_u e_u + a_v e_v + sum_k a_k e_k +- err holds at every point
        with e_u, e_v the exact box coordinates, which average to 0 over the box, and
        |e_k| <= 1: the mean is in c +- (sum_k |a_k| + err) (plus the rounding of the
        box centre), intersected with the pointwise bounds. A box met by several
        triangles that together cover it gets the area-weighted mean of the triangles'
        means, each over its polygon of the box (see mean_bounds.py). A box partly off
        the faces (or whose cover is not certified) and "ia" fall back to ``bounds()``."""
        b = self._evaluate(uv_lo, uv_hi, method, chunk, weights=False, mean=True,
                           tape=None, want_tape=False, linear=False, split_rows=None)
        return b.mean_lo, b.mean_hi

    def _split_at_jumps(self, method: str, plan, vals, tri, clo, chi, jumped: np.ndarray,
                        box: list) -> tuple[list, list | None]:
        """(box, means): `box` (per channel (lo, hi) of every pair row) intersected, on the
        rows `jumped`, with their bounds split at a jump (jumps.JumpSplitter), and per
        channel the (lo, hi) bounds on each pair's mean from the split's area shares
        (unbounded where none; None for "ia")."""
        rows = np.flatnonzero(jumped)
        m = len(rows)
        two = np.concatenate([rows, rows])
        ar = _arithmetic(method)
        u, v = ar.inputs(clo[two], chi[two])
        ctx = self.domain.context(ar, tri[two], u, v)
        symbolic = method != "ia"
        splitter = (JumpSplitter(ar, m, u, v, 0.5 * (chi[rows] - clo[rows])) if symbolic
                    else JumpSplitter(ar, m))
        try:
            target, _ = self.simplifier.run(ar, ctx, plan, None if vals is None else vals[two],
                                            trace=False)
        finally:
            splitter.remove()
        forms = list(target) if self.channels == 3 else [target]
        out, means = [], [] if symbolic else None
        for (blo, bhi), form in zip(box, forms, strict=True):
            slo, shi = (np.broadcast_to(b, (2 * m,)) for b in ar.bounds(form))
            lo, hi = blo.copy(), bhi.copy()
            with np.errstate(invalid="ignore"):
                lo[rows] = np.fmax(blo[rows], np.minimum(slo[:m], slo[m:]))
                hi[rows] = np.fmin(bhi[rows], np.maximum(shi[:m], shi[m:]))
            out.append((lo, hi))
            if symbolic:
                means.append(self._mean_across(splitter, form, u, v, clo[rows], chi[rows],
                                               (slo, shi), rows, len(blo)))
        return out, means

    @staticmethod
    def _mean_across(splitter, form, u, v, clo, chi, bounds, rows, n):
        """Per pair row, (lo, hi) of the mean of one channel over the boxes split at a
        jump (unbounded elsewhere): the sides' pointwise bounds weighted by their area
        shares, intersected with their linear parts weighted by the shares and moments."""
        m = splitter.m
        has = ~np.isnan(splitter.share_lo)
        s_lo, s_hi = splitter.share_lo[has], splitter.share_hi[has]
        slo, shi = bounds
        jlo, jhi = mean_across(s_lo, s_hi, (slo[:m][has], shi[:m][has]),
                               (slo[m:][has], shi[m:][has]))
        flo, fhi, grad = linear_of_form(form, u, v, 2 * m)
        offset = 2.0**-51 * (np.abs(clo) + np.abs(chi))[has] + 1e-300
        llo, lhi = linear_mean_across(
            s_lo, s_hi, splitter.moment[has], (flo[:m][has], fhi[:m][has], grad[:m][has]),
            (flo[m:][has], fhi[m:][has], grad[m:][has]), offset)
        mlo, mhi = np.full(n, -np.inf), np.full(n, np.inf)
        mlo[rows[has]], mhi[rows[has]] = np.fmax(jlo, llo), np.fmin(jhi, lhi)
        return mlo, mhi

    def split_kinds(self) -> int:
        """The kinds of box (JUMP_AT_LIMIT | JUMP_BY_MEAN) split at jumps: split_jumps, or
        (None) the jump probe's verdict at this texel size."""
        if self.split_jumps is not None:
            return JUMP_ANY * self.split_jumps if isinstance(self.split_jumps, bool) \
                else int(self.split_jumps)
        if self._split_verdict is None:
            self._split_verdict = self._jump_split_pays()
        return self._split_verdict

    def _jump_split_pays(self) -> int:
        """The kinds of box for which splitting at jumps tightens this target's bounds
        enough to pay for the two extra evaluations of each box across a jump, judged on a
        set of JUMP_PROBES boxes over the UV islands (the median over the boxes across a
        jump): JUMP_AT_LIMIT when, at half a texel, the split's bound is at most JUMP_GAIN
        of the plain one; JUMP_BY_MEAN when, at a texel, the split's mean bound is at most
        JUMP_FLAT of the plain bound (flat or linear sides: the area shares and moments
        certify the box; tried only when it holds at half a texel). Where fewer than
        JUMP_MIN_BOXES boxes cross a jump, the boxes are doubled, up to a texel of
        JUMP_PROBE_MIN, unless no box of that size jumps at all. Deterministic: a bake's
        every process decides alike."""
        if self.domain.triangles == 0:
            return 0
        texel = np.asarray(self.domain.bump_texel)
        half = self._jump_probe(0.5 * texel, mean=True)
        if len(half[0]) < JUMP_MIN_BOXES and texel.max() < JUMP_PROBE_MIN \
                and not self._jump_probe(0.5 * np.full(2, JUMP_PROBE_MIN), only_jumps=True):
            return 0  # no jump even across the largest probe boxes: spare the doubling
        while len(half[0]) < JUMP_MIN_BOXES and texel.max() < JUMP_PROBE_MIN:
            texel = 2.0 * texel  # few boxes cross a jump: larger boxes
            half = self._jump_probe(0.5 * texel, mean=True)
        if len(half[0]) < JUMP_MIN_BOXES:
            return 0
        limit = np.median(half[1] / half[0]) <= JUMP_GAIN
        by_mean = np.median(half[2] / half[0]) <= JUMP_FLAT  # smaller boxes: flatter sides
        if by_mean:
            whole = self._jump_probe(texel, mean=True)
            by_mean = (len(whole[0]) >= JUMP_MIN_BOXES
                       and np.median(whole[2] / whole[0]) <= JUMP_FLAT)
        return JUMP_AT_LIMIT * bool(limit or by_mean) | JUMP_BY_MEAN * bool(by_mean)

    def _jump_probe(self, size: np.ndarray, mean: bool = False, only_jumps: bool = False):
        """(plain widths, split widths, split mean widths or None) of the probe boxes of
        ``size`` across a jump: a run with the recorder notes the boxes that jump, only
        they are evaluated again, plain and split, and those the split changed are kept.
        ``only_jumps``: whether any box jumps, from the first run alone."""
        box = np.asarray(self.domain.island_bboxes(), dtype=np.float64).reshape(-1, 4)
        lo, hi = box[:, :2].min(axis=0), box[:, 2:].max(axis=0)
        centres = lo + probe_points(JUMP_PROBES) * (hi - lo)
        blo, bhi = centres - 0.5 * size, centres + 0.5 * size
        counted = dict(self.simplifier.counters)  # the probe is not the bake's work
        jumped = np.zeros(len(blo), dtype=bool)
        try:
            self.split_jumps = False  # which boxes jump: the recorder alone
            self._evaluate(blo, bhi, "aa", 4096, weights=False, mean=False, tape=None,
                           want_tape=False, linear=False, split_rows=None, jumped_out=jumped)
            if only_jumps:
                return bool(jumped.any())
            lo, hi = blo[jumped], bhi[jumped]
            plain = self.bounds(lo, hi, "aa", with_mean=mean)
            self.split_jumps = True
            split = self.bounds(lo, hi, "aa", with_mean=mean)
        finally:
            self.split_jumps = None
            self.simplifier.counters.update(counted)
        w_plain = (plain.hi - plain.lo).sum(axis=1)
        w_split = (split.hi - split.lo).sum(axis=1)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(w_plain) & (w_plain > 0)
            changed = w_split < w_plain  # the jump was a jump, not a rounding tie
            w_mean = None
            if mean:
                w_mean = (split.mean_hi - split.mean_lo).sum(axis=1)
                changed |= w_mean < (plain.mean_hi - plain.mean_lo).sum(axis=1)
        keep = ok & changed
        return w_plain[keep], w_split[keep], None if w_mean is None else w_mean[keep]

    def set_texel_size(self, size: tuple[float, float]) -> None:
        """Bump nodes differentiate the height over one texel of this UV size (and the jump
        probe probes boxes of half of it)."""
        size = (float(size[0]), float(size[1]))
        if size != self.domain.bump_texel:
            self._split_verdict = None
        self.domain.bump_texel = size

    def bake_warnings(self, resolution: tuple[int, int]) -> list[str]:
        """Images whose file is missing (baked magenta, as Cycles renders them) and a
        tangent-space normal target past Cycles' specular limit (bump.tilt_warnings)."""
        from .nodes.bump import tilt_warnings

        return [*missing_image_warnings(self.program), *tilt_warnings(self, tuple(resolution))]

    def _evaluate(self, uv_lo, uv_hi, method: str, chunk: int, weights: bool, mean: bool,
                  tape: Tape | None, want_tape: bool, linear: bool,
                  split_rows: np.ndarray | None, jumped_out: np.ndarray | None = None
                  ) -> Bounds:
        if method not in METHODS:
            raise ValueError(f"method {method!r} is not one of {METHODS}")
        uv_lo = np.asarray(uv_lo, dtype=np.float64).reshape(-1, 2)
        uv_hi = np.asarray(uv_hi, dtype=np.float64).reshape(-1, 2)
        n, c = len(uv_lo), self.channels
        lo = np.full((n, c), np.inf)
        hi = np.full((n, c), -np.inf)
        symbolic = method != "ia"
        w = np.zeros((n, 2)) if weights and symbolic else None
        region, tri, clo, chi = self.domain.pairs(uv_lo, uv_hi)
        simp = self.simplifier
        use_tape = self.simplify and (tape is not None or want_tape)
        if tape is None or not self.simplify:
            tape = Tape.none(n)
        psig = tape.sig[region]
        linear = linear and symbolic
        if mean or linear:
            npairs = np.bincount(region, minlength=n)
            single = (npairs[region] == 1) & self.domain.box_inside(tri, uv_lo[region],
                                                                    uv_hi[region])
        if linear:
            llo, lhi = np.full((n, c), -np.inf), np.full((n, c), np.inf)
            grad = np.zeros((n, c, 2))
        if mean:
            mlo, mhi = np.full((n, c), np.inf), np.full((n, c), -np.inf)
            multi = (multi_geometry(self.domain, c, region, tri, uv_lo, uv_hi)
                     if symbolic else None)
        order = np.argsort(psig, kind="stable")  # group pairs by inherited signature
        bounds_sig = np.flatnonzero(np.diff(psig[order])) + 1
        acc = None
        ar = _arithmetic(method)
        for group in np.split(order, bounds_sig):
            if not len(group):
                continue
            sig = int(psig[group[0]]) if use_tape else -1
            plan = simp.plan(sig)
            for s in range(0, len(group), chunk):
                rows = group[s:s + chunk]
                reg = region[rows]
                m = len(rows)
                u, v = ar.inputs(clo[rows], chi[rows])
                ctx = self.domain.context(ar, tri[rows], u, v)
                vals = tape.vals[reg] if plan is not None else None
                kinds = None if split_rows is None else (split_rows[reg] & self.split_kinds()) != 0
                splits = self.split_jumps is True if kinds is None else kinds.any()
                recorder = JumpRecorder(ar, m) if splits or jumped_out is not None else None
                try:
                    target, trace = simp.run(ar, ctx, plan, vals, inputs=(u, v),
                                             trace=use_tape)
                finally:
                    if recorder is not None:
                        recorder.remove()
                forms = list(target) if self.channels == 3 else [target]
                box = [tuple(np.broadcast_to(b, (m,)) for b in ar.bounds(f)) for f in forms]
                jumped = None if recorder is None else (
                    recorder.jumped if kinds is None else recorder.jumped & kinds)
                jump_means = None
                if jumped_out is not None:
                    jumped_out[reg[recorder.jumped]] = True
                if splits and jumped.any():
                    box, jump_means = self._split_at_jumps(method, plan, vals, tri[rows],
                                                           clo[rows], chi[rows], jumped, box)
                runs = region_runs(reg)  # pairs are sorted by region within a group
                for k, form in enumerate(forms):
                    blo, bhi = box[k]
                    join_by_region(np.minimum, lo[:, k], reg, blo, runs)
                    join_by_region(np.maximum, hi[:, k], reg, bhi, runs)
                    if linear and single[rows].any():
                        one = single[rows]
                        flo, fhi, fg = linear_of_form(form, u, v, m)
                        llo[reg[one], k], lhi[reg[one], k] = flo[one], fhi[one]
                        grad[reg[one], k] = fg[one]
                    if mean:
                        flo, fhi = mean_of_form(ar, form, u, v, blo, bhi, single[rows])
                        if jump_means is not None:  # a box inside one triangle only
                            jlo, jhi = jump_means[k]
                            one = single[rows]
                            jlo, jhi = np.fmax(flo, jlo), np.fmin(fhi, jhi)
                            one &= jlo <= jhi  # not crossed by rounding at zero width
                            flo, fhi = np.where(one, jlo, flo), np.where(one, jhi, fhi)
                        join_by_region(np.minimum, mlo[:, k], reg, flo, runs)
                        join_by_region(np.maximum, mhi[:, k], reg, fhi, runs)
                        if multi is not None:
                            multi["lo"][rows, k], multi["hi"][rows, k] = pair_mean(
                                form, u, v, blo, bhi, multi["cent"][rows],
                                multi["cent_err"][rows])
                if w is not None:
                    wk = input_weights(form_list=forms, u=u, v=v, m=m)
                    for axis in (0, 1):
                        join_by_region(np.maximum, w[:, axis], reg, wk[:, axis], runs)
                if use_tape:
                    acc = simp.record(ar, trace, reg, n, acc, (u, v))
        empty = lo > hi
        lo, hi, zeroed = cycles_finite_bounds(lo, hi, ~empty.any(axis=1))
        lo[empty] = np.nan
        hi[empty] = np.nan
        if w is not None:
            w[empty.any(axis=1)] = 0.0
        if not mean:
            mlo = mhi = None
        else:
            if multi is not None:
                mlo, mhi = apply_multi_means(mlo, mhi, region, multi, uv_lo, uv_hi)
            mlo, mhi = np.maximum(mlo, lo), np.minimum(mhi, hi)
            mlo[zeroed], mhi[zeroed] = lo[zeroed], hi[zeroed]
            mlo[empty], mhi[empty] = np.nan, np.nan
        own_tape = None
        if want_tape:
            own_tape = simp.decide(acc, tape, n) if use_tape else Tape.none(n)
        if not linear:
            llo = lhi = grad = None
        else:
            off = zeroed | empty.any(axis=1)  # the film may zero it, or no face
            llo[off], lhi[off], grad[off] = -np.inf, np.inf, 0.0
        return Bounds(lo, hi, axis_weights=w, mean_lo=mlo, mean_hi=mhi, tape=own_tape,
                      linear_lo=llo, linear_hi=lhi, gradient=grad)
