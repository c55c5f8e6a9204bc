"""Worker processes that refine tiles (bake.tiles) of a bake in parallel.

Workers are started with the spawn method (a fresh interpreter: it works the same inside
Blender's UI, `blender -b`, and the bpy module, on Linux, Windows and macOS) and import
only the bpy-free core. They are not started by importing this module by name: inside
Blender the package is `bl_ext.<repo>.affine_bake`, which a fresh interpreter cannot
import, so each worker runs the script `_worker_boot.py`, which makes the package
importable under the parent's name and calls `serve`. The sampler travels as plain data
(`Sampler.worker_parts`: IR graph, mesh arrays, image pixels) and is rebuilt once per worker.

`WorkerPool.run(tiles)` is a generator: it hands tiles to idle workers, yields the merged
progress while they work (polling with a short timeout, so a modal operator stays
responsive) and returns the results in tile order. An error in a worker, a worker that
dies, `close()` (cancel) or the parent process ending stop every worker at once.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import runpy
import signal
import sys
import threading
import traceback
import types
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from multiprocessing.connection import wait
from pathlib import Path
from typing import Any

import numpy as np

from ..shader_nodes.tape import Tape
from . import tiles as tiles_mod
from .refine import evaluate_bounds
from .tiles import Tile, TileResult

BOOT = Path(__file__).with_name("_worker_boot.py")
POLL_S = 0.05  # the longest `run` waits for a worker before yielding
STOP_S = 0.5   # how long a stopping worker may take before it is killed
PACKAGE = __name__.rpartition(".bake.")[0]  # "affine_bake" or "bl_ext.<repo>.affine_bake"


def resolve_jobs(jobs: int | None) -> int:
    """Worker processes for `jobs`: None or 0 means one per core."""
    return int(jobs) if jobs else max(1, os.cpu_count() or 1)


class WorkerError(RuntimeError):
    """A worker process failed; the message says which tile and why."""


class WorkerPool:
    """`workers` processes holding the sampler `parts`; see the module doc."""

    def __init__(self, parts: tuple, workers: int) -> None:
        payload = pickle.dumps(parts, protocol=pickle.HIGHEST_PROTOCOL)
        self._procs: list = []
        self._conns: list = []
        self.peak_rss = 0
        self.bpy_loaded = False
        try:
            for _ in range(workers):
                proc, mine = spawn_worker("serve", payload)
                self._procs.append(proc)
                self._conns.append(mine)
        except BaseException:
            self.close()
            raise
        self.pids = [p.pid for p in self._procs]
        self.size = workers
        self._ready: set[int] = set()
        self._payload = payload
        self._generation = 0  # of the sampler tiles are refined with
        self._loaded = [0] * workers  # the generation each worker holds

    def load(self, parts: tuple) -> None:
        """Refine the next tiles with the sampler `parts` describes: each worker rebuilds
        it before its next tile (a pool serves a PBR set's maps, UDIM tiles and a batch's
        objects in turn, started once)."""
        payload = pickle.dumps(parts, protocol=pickle.HIGHEST_PROTOCOL)
        if payload != self._payload:
            self._payload = payload
            self._generation += 1

    def _send(self, w: int, kind: str, body: Any, message: bytes | None = None) -> None:
        """(kind, body) to worker w (or `message`, that pair pickled once for several)."""
        if self._loaded[w] != self._generation:
            self._conns[w].send(("load", self._payload))
            self._loaded[w] = self._generation
        if message is None:
            self._conns[w].send((kind, body))
        else:
            self._conns[w].send_bytes(message)

    def run(self, tiles: list[Tile]) -> Iterator[tuple[float, int, int]]:
        """Refine every tile; yields (settled area, region evaluations, certain evaluations)
        summed over the tiles; returns the TileResults in tile order. WorkerError when a
        worker fails."""
        queue = list(range(len(tiles)))[::-1]
        busy: dict[int, int] = {}  # worker -> tile
        shown: dict[int, tuple[float, int, int]] = {}
        results: list[TileResult | None] = [None] * len(tiles)
        left = len(tiles)
        while left:
            for w in sorted(self._ready - set(busy)):
                if not queue:
                    break
                busy[w] = queue.pop()
                self._send(w, "tile", tiles[busy[w]])
            for w in self._wait():
                kind, tile, body = self._receive(w, busy.get(w))
                if kind == "ready":
                    self._ready.add(w)
                elif kind == "progress":
                    shown[tile] = body
                else:  # done
                    results[tile] = body
                    shown[tile] = (tiles[tile].area, body.stats.area_samples,
                                   body.stats.area_samples)
                    self.peak_rss = max(self.peak_rss, body.peak_rss)
                    self.bpy_loaded |= body.bpy_loaded
                    del busy[w]
                    left -= 1
            yield (sum(a for a, _, _ in shown.values()), sum(n for _, n, _ in shown.values()),
                   sum(c for _, _, c in shown.values()))
        return results

    def call(self, kind: str, requests: list, here: Callable[[Any], Any] | None = None
             ) -> list:
        """Each request on an idle worker (``serve``'s `kind`), waiting for all: the
        results in request order. With `here`, this process takes the next request itself
        (``here(request)``) whenever every worker is busy. WorkerError when a worker
        fails."""
        todo = list(enumerate(requests))[::-1]
        busy: dict[int, int] = {}  # worker -> request
        results: list = [None] * len(requests)
        while todo or busy:
            for w in sorted(self._ready - set(busy)):
                if not todo:
                    break
                busy[w], body = todo.pop()
                self._send(w, kind, body)
            if here is not None and todo and len(busy) == len(self._ready) > 0:
                i, body = todo.pop()
                results[i] = here(body)
            for w in self._wait():
                answer, _, body = self._receive(w, None)
                if answer == "ready":
                    self._ready.add(w)
                elif answer == "done":
                    results[busy.pop(w)] = body
        return results

    def setup(self, function: str, *args: Any) -> None:
        """Give every worker a state for "state" requests: ``function`` ("module.path:name"
        under the package) called on the worker's sampler and `args` (plain data)."""
        body = (function, args)
        message = pickle.dumps(("setup", body), protocol=pickle.HIGHEST_PROTOCOL)
        for w in range(self.size):
            self._send(w, "setup", body, message)

    def _wait(self) -> list[int]:
        """Workers with a message (or that ended) within POLL_S."""
        ready = wait(self._conns + [p.sentinel for p in self._procs], timeout=POLL_S)
        hit = {i for i, c in enumerate(self._conns) if c in ready}
        ended = {i for i, p in enumerate(self._procs) if p.sentinel in ready}
        return sorted(hit | {i for i in ended if not self._conns[i].poll()})

    def _receive(self, w: int, tile: int | None) -> tuple:
        try:
            kind, body = self._conns[w].recv()
        except (EOFError, OSError):
            self._procs[w].join(STOP_S)
            code = self._procs[w].exitcode
            raise WorkerError(f"bake worker {self.pids[w]} ended unexpectedly (exit code "
                              f"{code}{', out of memory?' if code in (-9, 137) else ''})"
                              ) from None
        if kind == "error":
            error, text = body
            where = f"refining tile {tile}" if tile is not None else "starting"
            raise error from WorkerError(f"bake worker {self.pids[w]} failed {where}:\n{text}")
        return kind, tile, body

    def close(self) -> None:
        """Stop every worker (at most about STOP_S each) and reap it: none stays behind."""
        for conn in self._conns:
            conn.close()
        _stop(self._procs)
        self._procs, self._conns = [], []


def _stop(procs: list) -> None:
    """Terminate `procs`, then reap each within about STOP_S (killed past it)."""
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    for proc in procs:
        proc.join(STOP_S)
        if proc.is_alive():
            proc.kill()
            proc.join()


def spawn_worker(entry: str, payload: bytes) -> tuple[Any, Any]:
    """(process, connection) of a fresh worker running this module's `entry`(conn,
    payload) through the boot script."""
    ctx = multiprocessing.get_context("spawn")
    mine, theirs = ctx.Pipe()
    with _bare_main():
        proc = ctx.Process(
            target=runpy.run_path, args=(str(BOOT),), daemon=True,
            kwargs={"run_name": "__affine_bake_worker__", "init_globals": {
                "WORKER": {"package": PACKAGE, "folder": str(BOOT.parent.parent),
                           "conn": theirs, "parts": payload, "entry": entry}}})
        proc.start()
    theirs.close()
    return proc, mine


def call_message(function: str, *args: Any) -> bytes:
    """A call of `function` ("module.path:name" under the package) on `args` (plain data),
    pickled once for `BackgroundCall.submit`: its hash tells calls apart."""
    return pickle.dumps((function, args), pickle.HIGHEST_PROTOCOL)


class BackgroundCall:
    """One worker process that runs a core function on request while the caller (the UI)
    goes on: `submit`, then `poll` until it says done; a new `submit` while busy waits
    for the one before. `close` stops it."""

    def __init__(self) -> None:
        self._proc, self._conn = spawn_worker("serve_calls", b"")
        self.busy = False

    def submit(self, message: bytes) -> None:
        """Run the call `message` (`call_message`); the worker unpickles it as it arrives."""
        self._conn.send_bytes(message)
        self.busy = True

    def poll(self) -> tuple[bool, Any]:
        """(done, result): re-raises the function's error; WorkerError if the worker died."""
        if not self.busy or not self._conn.poll():
            if self.busy and not self._proc.is_alive():
                self.busy = False
                raise WorkerError(f"background worker {self._proc.pid} ended unexpectedly")
            return False, None
        self.busy = False
        kind, body = self._conn.recv()
        if kind == "error":
            raise body[0] from WorkerError(body[1])
        return True, body

    @property
    def alive(self) -> bool:
        return self._proc is not None and self._proc.is_alive()

    def close(self) -> None:
        self._conn.close()
        _stop([self._proc])


class PooledBounds:
    """`refine.evaluate_bounds` with a chunk's rows shared out over the workers of `pool`
    and put back in order: a row's bound depends on that row alone, so the result is that
    of one process, while the refinement's budget and order stay in the caller's Refiner.
    Part j of k (one per worker: a call of the sampler has a fixed cost) takes rows j,
    j + k, … (neighbouring rows cost alike). Tapes travel as `Simplifier.export_tape`."""

    MIN_ROWS = 256  # per part: fewer rows are evaluated here (sending them costs more)

    def __init__(self, pool: WorkerPool) -> None:
        self.pool = pool
        self.rows = 0  # evaluated on the workers

    def __call__(self, sampler, lo, hi, method: str, weights: bool, tape=None,
                 want_tape: bool = False, mean: bool = False, linear: bool = False,
                 split_rows=None):
        n = len(lo)
        k = min(self.pool.size, n // self.MIN_ROWS)
        if k < 2:
            return evaluate_bounds(sampler, lo, hi, method, weights, tape, want_tape, mean,
                                   linear, split_rows)
        rows = [np.arange(j, n, k) for j in range(k)]
        requests = [(lo[r], hi[r], method, weights,
                     None if tape is None else sampler.simplifier.export_tape(tape.take(r)),
                     want_tape, mean, linear, None if split_rows is None else split_rows[r])
                    for r in rows]
        parts = self.pool.call("bounds", requests)
        self.rows += n
        return _joined_bounds(sampler, parts, np.argsort(np.concatenate(rows)))


def remote_bounds(sampler, request: tuple) -> tuple:
    """A worker's part of `PooledBounds`: the tapes in and out as portable data."""
    lo, hi, method, weights, tape, want_tape, mean, linear, split_rows = request
    if tape is not None:
        tape = sampler.simplifier.import_tape(tape)
    blo, bhi, w, own, means, lin = evaluate_bounds(sampler, lo, hi, method, weights, tape,
                                                   want_tape, mean, linear, split_rows)
    own = None if own is None else sampler.simplifier.export_tape(own)
    return blo, bhi, w, own, means, lin


def _joined_bounds(sampler, parts: list[tuple], order: np.ndarray) -> tuple:
    """`evaluate_bounds`' tuple of the row parts, their concatenation's rows taken in
    `order`."""
    def join(i):
        if parts[0][i] is None:
            return None
        if isinstance(parts[0][i], tuple):
            return tuple(np.concatenate([p[i][j] for p in parts])[order]
                         for j in range(len(parts[0][i])))
        return np.concatenate([p[i] for p in parts])[order]

    tape = None
    if parts[0][3] is not None:
        tape = Tape.concat([sampler.simplifier.import_tape(p[3]) for p in parts]).take(order)
    return join(0), join(1), join(2), tape, join(4), join(5)


@contextmanager
def _bare_main():
    """Spawn re-imports the parent's __main__ in every worker (a user's script, Blender's,
    `python -m affine_bake` itself), which would run it again and load bpy: workers start
    from an empty one."""
    main = sys.modules["__main__"]
    sys.modules["__main__"] = types.ModuleType("__main__")
    try:
        yield
    finally:
        sys.modules["__main__"] = main


class SharedWorkers:
    """One WorkerPool that several bakes use in turn (the maps of a PBR set, its UDIM tiles,
    a batch's objects): started by the first bake that needs workers, loaded with each
    bake's sampler, closed by its owner (and on any error or cancel, since a failed worker
    has ended). ``pids``: every worker process it started."""

    def __init__(self) -> None:
        self._pool: WorkerPool | None = None
        self.pids: list[int] = []

    def pool(self, parts: tuple, workers: int) -> WorkerPool:
        """The running pool loaded with `parts` (a new one if none runs or its size differs)."""
        if self._pool is not None and self._pool.size != workers:
            self.close()
        if self._pool is None:
            self._pool = WorkerPool(parts, workers)
            self.pids += self._pool.pids
        else:
            self._pool.load(parts)
        return self._pool

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool = None


# the worker side ------------------------------------------------------------------------
def serve(conn, payload: bytes) -> None:
    """A worker's life: rebuild the sampler, then refine the tiles, evaluate the chunks and
    answer the state's requests it is sent (rebuilding the sampler when another is
    loaded) until its connection closes; an error is sent back and ends the worker."""
    _worker_setup()
    state = None
    try:
        sampler = _rebuild(payload)
        conn.send(("ready", None))
        while True:
            try:
                kind, body = conn.recv()
            except (EOFError, OSError):
                return
            if kind == "load":
                sampler = _rebuild(body)
                continue
            if kind == "bounds":
                conn.send(("done", remote_bounds(sampler, body)))
                continue
            if kind == "pairs":  # a light field's chunk (lightfield.sampler4d.shared_pairs)
                conn.send(("done", sampler.evaluate_chunk(*body)))
                continue
            if kind == "setup":  # WorkerPool.setup: the state "state" requests call
                function, args = body
                state = _function(function)(sampler, *args)
                continue
            if kind == "state":
                conn.send(("done", state(*body)))
                continue
            result = tiles_mod.refine(sampler, body,
                                      lambda *progress: conn.send(("progress", progress)))
            conn.send(("done", result))
    except Exception as exc:  # sent to the parent, which raises it
        try:
            conn.send(("error", (_picklable(exc), traceback.format_exc())))
        except (OSError, EOFError):
            pass


def _function(spec: str) -> Callable:
    """The function "module.path:name" names under the package."""
    import importlib

    module, _, name = spec.partition(":")
    return getattr(importlib.import_module(f"{PACKAGE}.{module}"), name)


def _rebuild(payload: bytes):
    """The sampler that `worker_parts` pickled: its class (parts[0]) rebuilds it (a texture
    `shader_nodes.sampler.Sampler` or a `lightfield.sampler4d.LightFieldSampler`)."""
    parts = pickle.loads(payload)
    return parts[0].from_worker_parts(parts)


def serve_calls(conn, _payload: bytes) -> None:
    """A background worker's life: run each function it is sent and send back its result
    (or its error) until its connection closes."""
    _worker_setup()
    while True:
        try:
            function, args = conn.recv()
        except (EOFError, OSError):
            return
        try:
            conn.send(("done", _function(function)(*args)))
        except Exception as exc:
            conn.send(("error", (_picklable(exc), traceback.format_exc())))


def _picklable(exc: Exception) -> Exception:
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:
        return WorkerError(f"{type(exc).__name__}: {exc}")


def _worker_setup() -> None:
    """Ctrl-C cancels through the parent, not here; the worker ends with its parent
    (Blender closed or killed)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def watch():
        parent.join()
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()
