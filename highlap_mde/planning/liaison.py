"""The liaison graph G = (N, E) of section III-B, with subassemblies as bit masks.

Component ``i`` of the assembly is bit ``1 << i``; a subassembly (a node of the
AND/OR graph) is the integer with the bits of its components set. An edge joins
two components iff they have a physical contact (``PC_ij`` not empty).

>>> g = LiaisonGraph(3, [(0, 1), (1, 2)])
>>> g.connected(0b101), g.connected(0b011)
(False, True)
>>> [bin(c) for c in g.components(0b101)]
['0b1', '0b100']
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence

__all__ = ["LiaisonGraph", "bits", "popcount", "lowest"]


def popcount(mask: int) -> int:
    """The number of components in a subassembly mask."""
    return mask.bit_count()


def lowest(mask: int) -> int:
    """The mask of the lowest set bit (``mask`` must not be 0)."""
    return mask & -mask


def bits(mask: int) -> Iterator[int]:
    """The component indices of a mask, in increasing order."""
    while mask:
        low = mask & -mask
        yield low.bit_length() - 1
        mask ^= low


class LiaisonGraph:
    """An undirected simple graph over ``n`` components, adjacency as bit masks."""

    def __init__(self, n: int, edges: Iterable[tuple[int, int]], names: Sequence[str] | None = None) -> None:
        self.n = n
        self.adjacency = [0] * n
        self.names = list(names) if names is not None else [str(i) for i in range(n)]
        self.edges: set[tuple[int, int]] = set()
        for i, j in edges:
            if i == j:
                continue
            if not (0 <= i < n and 0 <= j < n):
                raise ValueError(f"edge ({i}, {j}) outside 0..{n - 1}")
            self.adjacency[i] |= 1 << j
            self.adjacency[j] |= 1 << i
            self.edges.add((min(i, j), max(i, j)))

    @property
    def full(self) -> int:
        """The mask of the whole assembly."""
        return (1 << self.n) - 1

    def neighbours(self, mask: int) -> int:
        """Components adjacent to ``mask`` and not in it."""
        out = 0
        for i in bits(mask):
            out |= self.adjacency[i]
        return out & ~mask

    def reach(self, seed: int, within: int) -> int:
        """The component of ``within`` that contains the (non-empty) ``seed``."""
        comp = seed & within
        frontier = comp
        adj = self.adjacency
        while frontier:
            new = 0
            for i in bits(frontier):
                new |= adj[i]
            new &= within & ~comp
            comp |= new
            frontier = new
        return comp

    def connected(self, mask: int) -> bool:
        """Whether the subgraph induced by ``mask`` is connected (the empty set is not)."""
        if not mask:
            return False
        return self.reach(lowest(mask), mask) == mask

    def components(self, mask: int) -> list[int]:
        """The connected components of the subgraph induced by ``mask``."""
        out = []
        rest = mask
        while rest:
            comp = self.reach(lowest(rest), rest)
            out.append(comp)
            rest &= ~comp
        return out

    def label(self, mask: int) -> str:
        """The component names of a mask, comma separated."""
        return ", ".join(self.names[i] for i in bits(mask))
