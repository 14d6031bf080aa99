"""Both mu bounds of a matrix or a frequency response, with scalings and perturbation.

``mu_bounds(M, structure)`` is the one call the rest of the package uses: the mixed
upper bound with its D, G scalings (``maglev_control.robust.upper``), then the lower
bound with its achieving ``Delta`` (``maglev_control.robust.lower``), the lower bound's
power iteration seeded from the upper bound's worst-case direction.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from maglev_control.robust.blocks import BlockStructure, as_structure
from maglev_control.robust.errors import DimensionError
from maglev_control.robust.lower import LowerBound, LowerBoundOptions, mu_lower_bound
from maglev_control.robust.upper import UpperBound, UpperBoundOptions, mu_upper_bound


@dataclass(frozen=True)
class MuOptions:
    """Options of ``mu_bounds``; ``lower=None`` skips the lower bound."""

    upper: UpperBoundOptions = field(default_factory=UpperBoundOptions)
    lower: LowerBoundOptions | None = field(default_factory=LowerBoundOptions)


@dataclass(frozen=True)
class MuBounds:
    """Upper and lower mu bounds per frequency (both (F,)) and their certificates.

    ``freq_rad_s`` (F,) is ``None`` for a plain matrix. ``scalings`` holds the D, G
    scalings of the upper bound, ``perturbation`` the achieving ``Delta`` of the lower.
    """

    upper: np.ndarray
    lower: np.ndarray
    structure: BlockStructure
    scalings: UpperBound
    perturbation: LowerBound | None
    freq_rad_s: np.ndarray | None = None

    @property
    def gap(self) -> np.ndarray:
        """Relative gap ``(upper - lower) / upper`` per frequency (0 where upper is 0)."""
        return np.where(
            self.upper > 0, (self.upper - self.lower) / np.where(self.upper > 0, self.upper, 1), 0.0
        )

    @property
    def peak_index(self) -> int:
        return int(np.argmax(self.upper))

    @property
    def upper_peak(self) -> float:
        return float(np.max(self.upper))

    @property
    def lower_peak(self) -> float:
        return float(np.max(self.lower))

    @property
    def peak_freq_rad_s(self) -> float | None:
        return None if self.freq_rad_s is None else float(self.freq_rad_s[self.peak_index])

    def block_d(self) -> np.ndarray:
        """Per-block D-scale magnitudes (F, K), the last block normalised to 1.

        For a repeated scalar block the geometric mean of its D block's eigenvalues
        (square-rooted), i.e. the scalar that a scalar-times-identity fit should match.
        """
        lz = self.scalings.l_z
        cols = []
        for zs in self.structure.z_slices:
            blk = lz[:, zs, zs]
            r = blk.shape[-1]
            logdet = np.sum(np.log(np.abs(np.diagonal(blk, axis1=1, axis2=2))), axis=1)
            cols.append(np.exp(logdet / r))
        return np.stack(cols, axis=1)

    def block_g(self) -> np.ndarray:
        """Per-block ``G~`` (F, K): mean diagonal of the scaled G of real blocks, else 0.

        ``G~ / beta`` is Young's ``G`` at bound ``beta`` (see ``upper``).
        """
        gt = self.scalings.g_tilde
        cols = []
        for blk, ws, zs in zip(
            self.structure.blocks, self.structure.w_slices, self.structure.z_slices, strict=True
        ):
            if blk.kind == "real":
                cols.append(np.real(np.mean(np.diagonal(gt[:, ws, zs], axis1=1, axis2=2), axis=1)))
            else:
                cols.append(np.zeros(gt.shape[0]))
        return np.stack(cols, axis=1)


def worst_direction(scalings: UpperBound, m: np.ndarray) -> np.ndarray:
    """Top eigenvector of the scaled upper-bound matrix, in ``w`` coordinates (F, n_w)."""
    n = scalings.scaled(m)
    gt = scalings.g_tilde
    nh = np.conj(np.swapaxes(n, -1, -2))
    c = nh @ n + 1j * (gt @ n - nh @ np.conj(np.swapaxes(gt, -1, -2)))
    _, v = np.linalg.eigh(0.5 * (c + np.conj(np.swapaxes(c, -1, -2))))
    lw_inv_h = np.conj(np.swapaxes(np.linalg.inv(scalings.l_w), -1, -2))
    return np.einsum("fij,fj->fi", lw_inv_h, v[:, :, -1])


def mu_bounds(
    m: np.ndarray,
    blocks: BlockStructure | str,
    *,
    freq_rad_s: np.ndarray | None = None,
    options: MuOptions | None = None,
) -> MuBounds:
    """Upper and lower bounds of the structured singular value.

    Parameters
    ----------
    m : array_like, shape (n_z, n_w) or (F, n_z, n_w)
        Matrix or frequency response of the M-Delta loop ``z = M w``, ``w = Delta z``.
    blocks : BlockStructure or str
        The structure of ``Delta`` (``"r1 r1 r1 c1 c1"``, see ``BlockStructure``).
    freq_rad_s : array_like, shape (F,), optional
        Frequencies of ``m`` in rad/s (kept for peaks and plots).
    options : MuOptions, optional

    Returns
    -------
    MuBounds
        ``lower <= mu <= upper`` per frequency; ``lower`` is zero if skipped.

    Examples
    --------
    >>> import numpy as np
    >>> b = mu_bounds(np.array([[2.0, 1.0], [1.0, 2.0]]), "c1 c1")
    >>> round(float(b.upper[0]), 6), round(float(b.lower[0]), 6)
    (3.0, 3.0)
    """
    opts = options or MuOptions()
    structure = as_structure(blocks)
    mm = structure.check_matrix(m)
    freq = None
    if freq_rad_s is not None:
        freq = np.asarray(freq_rad_s, dtype=float).reshape(-1)
        if freq.shape[0] != mm.shape[0]:
            raise DimensionError("freq_rad_s", f"has {freq.shape[0]} entries for {mm.shape[0]} matrices")
    ub = mu_upper_bound(mm, structure, opts.upper)
    lb = None
    lower = np.zeros_like(ub.upper)
    if opts.lower is not None:
        lb = mu_lower_bound(mm, structure, opts.lower, start_w=worst_direction(ub, mm), upper=ub.upper)
        lower = lb.lower
    return MuBounds(
        upper=ub.upper, lower=lower, structure=structure, scalings=ub, perturbation=lb, freq_rad_s=freq
    )
