"""The numbers of the report: descriptives, paired Wilcoxon tests, tests against neutral, order effects.

Effect sizes are rank-biserial correlations: for the signed-rank test the matched-pairs
rank-biserial r = (R+ - R-) / (R+ + R-) over the non-zero differences; for Mann-Whitney
r = 2U / (n1 n2) - 1. Both run from -1 to 1 and need no normal approximation, which
matters with 6 participants. With more than two order groups, Kruskal-Wallis H with
epsilon squared = H / (n - 1).
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Describe:
    """Mean, sample SD, median and range of one item's answers."""

    n: int
    mean: float
    sd: float
    median: float
    low: float
    high: float


def describe(values: list[float]) -> Describe:
    """Descriptives of a list of numbers (SD with n - 1; 0 for fewer than two)."""
    if not values:
        return Describe(0, float("nan"), float("nan"), float("nan"), float("nan"), float("nan"))
    sd = statistics.stdev(values) if len(values) > 1 else 0.0
    return Describe(len(values), statistics.fmean(values), sd, statistics.median(values), min(values), max(values))


@dataclass(frozen=True)
class SignedRank:
    """A Wilcoxon signed-rank test of differences a - b (or a - neutral)."""

    n: int
    """Pairs with a non-zero difference."""
    w: float
    """The smaller of R+ and R- (scipy's two-sided statistic)."""
    p: float
    method: str
    """'exact' or 'approx' (normal approximation; scipy picks it with ties or zeros)."""
    r_rank_biserial: float
    """Matched-pairs rank-biserial correlation, (R+ - R-) / (R+ + R-)."""


def signed_rank(differences: list[float]) -> SignedRank | None:
    """Wilcoxon signed-rank on differences (zeros dropped); None when every difference is zero."""
    from scipy import stats

    d = np.array([x for x in differences if x != 0], dtype=float)
    if len(d) == 0:
        return None
    ranks = stats.rankdata(np.abs(d))
    r_plus, r_minus = float(ranks[d > 0].sum()), float(ranks[d < 0].sum())
    method = "exact" if len(np.unique(np.abs(d))) == len(d) and len(d) <= 50 else "approx"
    result = stats.wilcoxon(d, method=method)
    return SignedRank(len(d), float(result.statistic), float(result.pvalue), method,
                      (r_plus - r_minus) / (r_plus + r_minus))


@dataclass(frozen=True)
class RankSum:
    """A Mann-Whitney U test between two groups."""

    n1: int
    n2: int
    u: float
    p: float
    r_rank_biserial: float
    """2U / (n1 n2) - 1: positive when group 1 tends higher."""


def rank_sum(group1: list[float], group2: list[float]) -> RankSum | None:
    """Mann-Whitney U, two-sided (None when a group is empty)."""
    from scipy import stats

    if not group1 or not group2:
        return None
    result = stats.mannwhitneyu(group1, group2, alternative="two-sided")
    u = float(result.statistic)
    return RankSum(len(group1), len(group2), u, float(result.pvalue), 2 * u / (len(group1) * len(group2)) - 1)


@dataclass(frozen=True)
class KruskalWallis:
    """A Kruskal-Wallis H test across three or more groups."""

    sizes: tuple[int, ...]
    h: float
    p: float
    epsilon_squared: float
    """Effect size H / (n - 1), from 0 to 1."""


def kruskal_wallis(groups: list[list[float]]) -> KruskalWallis | None:
    """Kruskal-Wallis across the non-empty groups (None with fewer than two, or all values equal)."""
    from scipy import stats

    used = [g for g in groups if g]
    values = [v for g in used for v in g]
    if len(used) < 2 or len(set(values)) < 2:
        return None
    result = stats.kruskal(*used)
    n = len(values)
    return KruskalWallis(tuple(len(g) for g in used), float(result.statistic), float(result.pvalue),
                         float(result.statistic) / (n - 1))
