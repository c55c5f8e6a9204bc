"""Tiles of a bake on a Dask distributed cluster (`scheduler` / `--scheduler ADDRESS`).

The same tiles as the local worker pool (bake.pool), refined by `tiles.refine` on the
cluster's workers, so the leaves and the texture are bit-identical to a one-process bake.
The sampler travels once per bake as plain data (`Sampler.worker_parts`, pickled and
broadcast to every worker) and is rebuilt once per worker process and bake. Dask is an
optional dependency, not bundled in the extension: `pip install distributed` where the bake
runs, and on every worker, with this package importable there under the same name
(`python -m affine_bake`; see docs/baking.md for starting a cluster).

`ClusterTiles.run(tiles)` has the pool's contract: a generator that yields (settled area,
region evaluations) of the finished tiles while the cluster works and returns the
TileResults in tile order; `close()` cancels what is left.
"""

from __future__ import annotations

import hashlib
import pickle
import threading
import time
from collections.abc import Iterator

from ..shader_nodes.errors import BakeInputError
from .tiles import Tile, TileResult

POLL_S = 0.05  # the longest `run` waits for a tile before yielding
CONNECT_S = 10.0  # how long to wait for the scheduler


class ClusterError(BakeInputError):
    """The cluster cannot be used; the message says why and what to do."""


def _distributed():
    try:
        import distributed
    except ImportError:
        raise ClusterError(
            "--scheduler needs Dask's distributed package, which the extension does not "
            "bundle: install it into the Python that bakes (pip install distributed) and on "
            "every cluster worker, or bake without --scheduler") from None
    return distributed


class ClusterTiles:
    """A connection to the Dask scheduler at `address` holding the sampler `parts`."""

    def __init__(self, address: str, parts: tuple) -> None:
        distributed = _distributed()
        try:
            self.client = distributed.Client(address, timeout=CONNECT_S,
                                             set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise ClusterError(f"no Dask scheduler answers at {address!r} ({exc}); start "
                               "one (dask scheduler) and its workers (dask worker "
                               f"{address}), or bake without --scheduler") from None
        payload = pickle.dumps(parts, protocol=pickle.HIGHEST_PROTOCOL)
        self._key = hashlib.sha256(payload).hexdigest()
        self._parts = self.client.scatter(payload, broadcast=True, hash=False)
        self.workers = max(1, sum(self.client.nthreads().values()))
        self.peak_rss = 0  # not measured on a cluster
        self._futures: list = []

    def run(self, tiles: list[Tile]) -> Iterator[tuple[float, int, int]]:
        """Refine every tile on the cluster; yields progress, returns the TileResults."""
        self._futures = [self.client.submit(refine_tile, self._key, self._parts, tile,
                                            pure=False) for tile in tiles]
        while True:
            done = [(t, f) for t, f in zip(tiles, self._futures, strict=True)
                    if f.status != "pending"]
            failed = next((f for _, f in done if f.status == "error"), None)
            if failed is not None:
                failed.result()  # raises the worker's exception here
            finished = [(t, f.result()) for t, f in done if f.status == "finished"]
            if len(finished) == len(tiles):
                return [r for _, r in finished]
            evaluations = sum(r.stats.area_samples for _, r in finished)
            yield sum(t.area for t, _ in finished), evaluations, evaluations
            time.sleep(POLL_S)

    def close(self) -> None:
        """Cancel the tiles not yet refined and close the connection."""
        try:
            if self._futures:
                self.client.cancel(self._futures)
        finally:
            self._futures = []
            self.client.close()


# the worker side ------------------------------------------------------------------------
_SAMPLERS: dict[tuple, object] = {}  # (bake, thread) -> the sampler, in a worker process


def refine_tile(key: str, payload: bytes, tile: Tile) -> TileResult:
    """Run on a cluster worker: the sampler `payload` describes (rebuilt once per bake and
    worker thread: a sampler is not shared between threads), refining one tile."""
    from ..shader_nodes.sampler import Sampler
    from . import tiles

    mine = (key, threading.get_ident())
    if mine not in _SAMPLERS:
        for old in [k for k in _SAMPLERS if k[0] != key]:
            del _SAMPLERS[old]
        _SAMPLERS[mine] = Sampler.from_worker_parts(pickle.loads(payload))
    return tiles.refine(_SAMPLERS[mine], tile)
