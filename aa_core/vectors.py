"""Cycles' float3 helpers on 3-tuples of forms, written once over an arithmetic's scalar
operations (each arithmetic keeps its own `normalize`, whose zero test differs)."""

from __future__ import annotations


class VectorOps:
    """Mixin: `vec, dot, cross, length, distance, reflect` for any arithmetic with `sqrt`
    and `normalize`."""

    def vec(self, x, y, z):
        return (x, y, z)

    def dot(self, a, b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    def cross(self, a, b):
        return (
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        )

    def length(self, a):
        return self.sqrt(self.dot(a, a))

    def distance(self, a, b):
        return self.length(tuple(x - y for x, y in zip(a, b, strict=True)))

    def reflect(self, i, n):
        """Cycles reflect(incident, normal) with the normal normalized first."""
        u = self.normalize(n)
        d = self.dot(i, u)
        return tuple(ic - 2.0 * (uc * d) for ic, uc in zip(i, u, strict=True))
