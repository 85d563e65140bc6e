"""Runs of packing sweeps collapsed to packings: the block design of the onset analysis.

A packing-fraction sweep is a block design: the same preparation seeds (packings) are used at
every gamma, and a second sweep at another plate friction reuses them.  The seed effect is
large (about +-12 % in ln <F> in the paper cell) and shared, so fitting replica means with
their standard errors both wastes the design and misstates the noise.  This module holds that
design: :func:`blocked_runs` collapses the runs to *packings* -- one (gamma, seed) pair,
whatever factor (``mu_b``) it ran at -- after estimating each factor's effect on ln <F> from
the contrasts inside packings (the factor scales the force; that is checked, not assumed), and
:class:`BlockedRuns` carries the packings with their seeds as blocks, which the law fits
(:mod:`analysis.laws`) and the onset verdict (:mod:`analysis.onset`) work on.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .errors import require


@dataclass(frozen=True)
class BlockedRuns:
    """Runs of a packing sweep collapsed to packings, each tagged with its seed (block).

    Attributes
    ----------
    gamma : (m,) ndarray
        Packing fraction of each packing [-].
    log_force : (m,) ndarray
        ln <F> of each packing, the mean over its runs after the factor effects [ln N].
    block : (m,) ndarray of int
        Index of each packing's seed into ``blocks``.
    blocks : tuple of str
        The seeds (block labels).
    runs : (m,) ndarray of int
        Runs behind each packing.
    factor_effect : dict of str to float
        ln <F> of each factor level relative to the first (reference) level [-].
    factor_se : dict of str to float
        Standard error of each ``factor_effect`` [-].
    run_sd : float
        Standard deviation of one run's ln <F> about its packing's value [-], from the
        contrasts inside packings (NaN when no packing has two runs).
    """

    gamma: np.ndarray
    log_force: np.ndarray
    block: np.ndarray
    blocks: tuple[str, ...]
    runs: np.ndarray
    factor_effect: dict[str, float] = field(default_factory=dict)
    factor_se: dict[str, float] = field(default_factory=dict)
    run_sd: float = float("nan")

    @property
    def n(self) -> int:
        """Number of packings [-]."""
        return int(self.gamma.size)

    def select(self, mask: ArrayLike) -> BlockedRuns:
        """Return the packings where ``mask`` is true (blocks relabelled, factors kept)."""
        m = np.asarray(mask, dtype=bool)
        used, block = np.unique(self.block[m], return_inverse=True)
        return BlockedRuns(
            self.gamma[m],
            self.log_force[m],
            block,
            tuple(self.blocks[i] for i in used),
            self.runs[m],
            self.factor_effect,
            self.factor_se,
            self.run_sd,
        )


def blocked_runs(
    gamma: ArrayLike, force: ArrayLike, block: ArrayLike, factor: ArrayLike | None = None
) -> BlockedRuns:
    """Collapse the runs of one or more packing sweeps to packings, with factor effects.

    Parameters
    ----------
    gamma : (n,) array_like
        Packing fraction of each run [-].
    force : (n,) array_like
        Mean drag force of each run [N], > 0.
    block : (n,) array_like
        Preparation seed (packing label) of each run; runs with equal gamma and block are
        the same packing.
    factor : (n,) array_like, optional
        Condition that scales the force without changing the packing (e.g. the plate
        friction mu_b); its first level in sorted order is the reference.

    Returns
    -------
    BlockedRuns

    Notes
    -----
    With runs y_r = ln F_r, packing u(r) and factor level l(r), the model is
    y_r = a_u(r) + c_l(r) + e_r.  The factor effects c are the least-squares solution of the
    within-packing contrasts (y and the factor dummies with each packing's mean removed), so
    they are identified only by packings that ran at two or more levels; each packing's value
    is then the mean of y_r - c_l(r) over its runs.  ``run_sd`` is the residual standard
    deviation of those contrasts, with the degrees of freedom they leave; with one level it is
    the scatter of repeated runs of a packing, and nan when no packing ran twice.

    Examples
    --------
    >>> g = [0.6, 0.6, 0.7, 0.7]
    >>> f = np.exp([0.0, -0.1, 1.0, 0.9])
    >>> b = blocked_runs(g, f, ["s1", "s1", "s1", "s1"], factor=[0.4, 0.3, 0.4, 0.3])
    >>> b.n, round(b.factor_effect["0.4"], 3), np.round(b.log_force, 3).tolist()  # at mu 0.3
    (2, 0.1, [-0.1, 0.9])
    """
    g = np.asarray(gamma, dtype=float)
    f = np.asarray(force, dtype=float)
    blk = np.asarray(block).astype(str)
    require(g.ndim == 1 and g.size == f.size == blk.size, "gamma, force and block: equal lengths")
    require(bool(np.all(np.isfinite(g))), "gamma must be finite")
    require(bool(np.all(np.isfinite(f) & (f > 0))), "force must be finite and > 0 [N]")
    y = np.log(f)
    pairs = [(round(float(gi), 9), str(bi)) for gi, bi in zip(g, blk, strict=True)]
    ukeys = sorted(set(pairs))  # packings in order of gamma, then seed
    index = {k: i for i, k in enumerate(ukeys)}
    unit = np.array([index[k] for k in pairs], dtype=int)
    effect, se, run_sd = {}, {}, float("nan")
    shift = np.zeros_like(y)
    if factor is not None:
        lev = np.asarray(factor).astype(str)
        require(lev.size == y.size, "factor must have one level per run")
        levels = sorted(set(lev.tolist()))
        if len(levels) > 1:
            X = np.column_stack([(lev == lv).astype(float) for lv in levels[1:]])
            Xw, yw = _demean(X, unit), _demean(y[:, None], unit)[:, 0]
            rank = np.linalg.matrix_rank(Xw)
            require(
                rank == X.shape[1],
                f"factor levels {levels} never share a packing: their effect on <F> cannot "
                "be told from the packings' own",
            )
            c, *_ = np.linalg.lstsq(Xw, yw, rcond=None)
            dof = y.size - len(ukeys) - rank
            resid = yw - Xw @ c
            if dof > 0:
                s2 = float(resid @ resid) / dof
                run_sd = float(np.sqrt(s2))
                cov = s2 * np.linalg.inv(Xw.T @ Xw)
                se = {lv: float(np.sqrt(cov[i, i])) for i, lv in enumerate(levels[1:])}
            effect = {lv: float(c[i]) for i, lv in enumerate(levels[1:])}
            shift = X @ c
    counts = np.bincount(unit)
    value = np.bincount(unit, weights=y - shift) / counts
    dof = y.size - len(ukeys)
    if not effect and dof > 0:
        # one level: the scatter of repeated runs of a packing, when any packing ran twice
        resid = y - value[unit]
        run_sd = float(np.sqrt(resid @ resid / dof))
    ug = np.array([k[0] for k in ukeys])
    ub = [k[1] for k in ukeys]
    blocks, bidx = np.unique(ub, return_inverse=True)
    return BlockedRuns(ug, value, bidx, tuple(blocks), counts, effect, se, run_sd)


def _demean(X: np.ndarray, group: np.ndarray) -> np.ndarray:
    counts = np.bincount(group)
    means = np.stack([np.bincount(group, weights=col) / counts for col in X.T], axis=1)
    return X - means[group]
