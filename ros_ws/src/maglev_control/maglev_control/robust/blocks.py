"""Block structures of the uncertainty ``Delta`` in the M-Delta loop.

Convention (used everywhere in ``maglev_control.robust``): ``Delta = diag(Delta_1, ...,
Delta_K)`` with ``Delta_k`` of shape ``(rows_k, cols_k)``; the loop is ``z = M w``,
``w = Delta z``, so ``M`` has shape ``(n_z, n_w) = (sum cols_k, sum rows_k)`` and
``mu`` asks for the smallest ``Delta`` making ``det(I - M Delta) = 0``.

Block kinds (spec token in brackets):

* ``real`` (``rK``): ``delta I_K`` with ``delta`` real, a repeated real parameter;
* ``complex`` (``cK``): ``delta I_K`` with ``delta`` complex, a repeated complex scalar;
* ``full`` (``fPxQ``): a full complex ``P x Q`` block.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from typing import Literal

import numpy as np

from maglev_control.robust.errors import BlockStructureError

BlockKind = Literal["real", "complex", "full"]
_TOKEN = re.compile(r"^(?:(?P<kind>[rc])(?P<rep>\d+)|f(?P<p>\d+)(?:x(?P<q>\d+))?)$")


@dataclass(frozen=True)
class Block:
    """One diagonal block of ``Delta``: ``rows`` x ``cols`` (equal for scalar kinds)."""

    kind: BlockKind
    rows: int
    cols: int

    def __post_init__(self) -> None:
        if self.kind not in ("real", "complex", "full"):
            raise BlockStructureError("kind", f"must be 'real', 'complex' or 'full', not {self.kind!r}")
        if int(self.rows) < 1 or int(self.cols) < 1:
            raise BlockStructureError("size", f"block sizes must be >= 1, got {self.rows}x{self.cols}")
        if self.kind != "full" and self.rows != self.cols:
            raise BlockStructureError("size", f"a {self.kind} scalar block must be square")

    @property
    def is_scalar(self) -> bool:
        """True for repeated scalar blocks (``real``/``complex``)."""
        return self.kind != "full"

    @property
    def token(self) -> str:
        """The spec token of this block (``r2``, ``c1``, ``f2x3``)."""
        if self.kind == "full":
            return f"f{self.rows}x{self.cols}"
        return f"{self.kind[0]}{self.rows}"


@dataclass(frozen=True)
class BlockStructure:
    """An ordered tuple of ``Block`` with index helpers.

    ``w_slices[k]`` / ``z_slices[k]`` select the rows of ``w`` (columns of ``M``) and
    of ``z`` (rows of ``M``) that belong to block ``k``.
    """

    blocks: tuple[Block, ...]

    def __post_init__(self) -> None:
        if len(self.blocks) == 0:
            raise BlockStructureError("blocks", "a block structure needs at least one block")
        object.__setattr__(self, "blocks", tuple(self.blocks))

    # -- construction ---------------------------------------------------------------
    @classmethod
    def from_spec(cls, spec: str | list[str] | tuple[str, ...]) -> BlockStructure:
        """Parse ``"r1 r1 c1 f2x2"`` (or a list of tokens); ``fP`` means ``fPxP``."""
        tokens = spec.replace(",", " ").split() if isinstance(spec, str) else list(spec)
        if not tokens:
            raise BlockStructureError("spec", "empty block specification")
        blocks = []
        for tok in tokens:
            m = _TOKEN.match(tok.strip().lower())
            if m is None:
                raise BlockStructureError(tok, "expected rK, cK or fPxQ with positive integers")
            if m.group("kind"):
                rep = int(m.group("rep"))
                if rep < 1:
                    raise BlockStructureError(tok, "repeat count must be >= 1")
                blocks.append(Block("real" if m.group("kind") == "r" else "complex", rep, rep))
            else:
                p = int(m.group("p"))
                q = int(m.group("q") or p)
                if p < 1 or q < 1:
                    raise BlockStructureError(tok, "full block sizes must be >= 1")
                blocks.append(Block("full", p, q))
        return cls(tuple(blocks))

    # -- sizes and indices ------------------------------------------------------------
    @property
    def spec(self) -> str:
        return " ".join(b.token for b in self.blocks)

    @property
    def n_w(self) -> int:
        """Number of columns of ``M`` (sum of block row counts)."""
        return sum(b.rows for b in self.blocks)

    @property
    def n_z(self) -> int:
        """Number of rows of ``M`` (sum of block column counts)."""
        return sum(b.cols for b in self.blocks)

    @property
    def w_slices(self) -> tuple[slice, ...]:
        return _slices([b.rows for b in self.blocks])

    @property
    def z_slices(self) -> tuple[slice, ...]:
        return _slices([b.cols for b in self.blocks])

    @property
    def has_real(self) -> bool:
        return any(b.kind == "real" for b in self.blocks)

    def __len__(self) -> int:
        return len(self.blocks)

    def complexified(self) -> BlockStructure:
        """The same structure with every real block made complex."""
        return BlockStructure(
            tuple(Block("complex", b.rows, b.cols) if b.kind == "real" else b for b in self.blocks)
        )

    def without_last(self) -> BlockStructure:
        """All blocks but the last (e.g. drop the performance block for robust stability)."""
        if len(self.blocks) < 2:
            raise BlockStructureError("blocks", "cannot drop the only block")
        return BlockStructure(self.blocks[:-1])

    def appended(self, block: Block) -> BlockStructure:
        return BlockStructure((*self.blocks, block))

    # -- matrices ---------------------------------------------------------------------
    def check_matrix(self, m: np.ndarray, name: str = "M") -> np.ndarray:
        """Return ``m`` as complex ``(F, n_z, n_w)``; raise naming ``name`` if it does not fit."""
        arr = np.asarray(m)
        if arr.ndim == 2:
            arr = arr[None]
        if arr.ndim != 3 or arr.shape[1:] != (self.n_z, self.n_w):
            raise BlockStructureError(
                name,
                f"has shape {np.shape(m)}, the structure {self.spec!r} needs "
                f"({self.n_z}, {self.n_w}) or (F, {self.n_z}, {self.n_w})",
            )
        arr = arr.astype(complex)
        if not np.all(np.isfinite(arr)):
            raise BlockStructureError(name, "has non-finite entries")
        return arr

    def assemble(self, parts: list[np.ndarray]) -> np.ndarray:
        """Block-diagonal ``Delta`` of shape ``(..., n_w, n_z)`` from per-block parts.

        ``parts[k]`` has shape ``(..., rows_k, cols_k)`` (all with the same leading shape).
        """
        lead = np.shape(parts[0])[:-2]
        out = np.zeros((*lead, self.n_w, self.n_z), dtype=complex)
        for ws, zs, part in zip(self.w_slices, self.z_slices, parts, strict=True):
            out[..., ws, zs] = part
        return out

    def block_norm(self, delta: np.ndarray) -> np.ndarray:
        """``max_k sigma_max(Delta_k)`` for ``delta`` of shape ``(..., n_w, n_z)``."""
        d = np.asarray(delta)
        norms = [
            np.linalg.norm(d[..., ws, zs], ord=2, axis=(-2, -1))
            for ws, zs in zip(self.w_slices, self.z_slices, strict=True)
        ]
        return np.max(np.stack(norms, axis=-1), axis=-1)

    def contains(self, delta: np.ndarray, *, atol: float = 1e-9) -> bool:
        """True if ``delta`` (``(n_w, n_z)``) has this block-diagonal structure."""
        d = np.asarray(delta)
        if d.shape != (self.n_w, self.n_z):
            return False
        mask = np.zeros(d.shape, dtype=bool)
        scale = max(float(np.max(np.abs(d))), 1.0)
        for blk, ws, zs in zip(self.blocks, self.w_slices, self.z_slices, strict=True):
            mask[ws, zs] = True
            part = d[ws, zs]
            if blk.is_scalar:
                val = part[0, 0]
                if not np.allclose(part, val * np.eye(blk.rows), atol=atol * scale):
                    return False
                if blk.kind == "real" and abs(val.imag) > atol * scale:
                    return False
        return bool(np.all(np.abs(d[~mask]) <= atol * scale))

    def random_delta(self, rng: np.random.Generator, *, size: float = 1.0) -> np.ndarray:
        """A random ``Delta`` of this structure with every block of norm ``size``."""
        parts: list[np.ndarray] = []
        for blk in self.blocks:
            if blk.kind == "real":
                parts.append(np.eye(blk.rows) * size * rng.choice([-1.0, 1.0]) * rng.uniform(0.2, 1.0))
            elif blk.kind == "complex":
                parts.append(np.eye(blk.rows) * size * np.exp(2j * np.pi * rng.uniform()))
            else:
                a = rng.normal(size=(blk.rows, blk.cols)) + 1j * rng.normal(size=(blk.rows, blk.cols))
                parts.append(size * a / np.linalg.norm(a, 2))
        return self.assemble(parts)


def _slices(sizes: list[int]) -> tuple[slice, ...]:
    edges = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    return tuple(slice(int(a), int(b)) for a, b in itertools.pairwise(edges))


def as_structure(blocks: BlockStructure | str | list[str] | tuple[str, ...]) -> BlockStructure:
    """Accept a ``BlockStructure`` or a spec string / token list."""
    if isinstance(blocks, BlockStructure):
        return blocks
    return BlockStructure.from_spec(blocks)
