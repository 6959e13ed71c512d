"""The paper's claims (SPEC.md section 5), each computed from stored trials.

Every claim is evaluated from the per-trial numbers of ``summary.TrialStats``, never
written by hand: a run where a claim fails says so. Where a claim compares the controllers
a one-sided Mann-Whitney U test (``scipy.stats.mannwhitneyu``) gives the p-value of
"SEEKER is better" per robot count and over all robot counts pooled. A trial that never
reached 40 % counts, for the test and the means of times, as reaching it one log interval
after the end (later than any trial that did). Claim 2 (Fig. 7a) compares, per robot count,
the minimum over the trials of each trial's peak (highest logged) completion: the paper's
"highest percentage completion that is reached or exceeded in all five trials", which need
not be kept to the end.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import mannwhitneyu

from patchsort.experiments.summary import LEVEL, Cell, TrialStats

PROXIMAL, SEEKER = "proximal", "seeker"
ALPHA = 0.05

YES, NO, UNTESTED = "reproduced", "not reproduced", "not tested"


@dataclass(frozen=True)
class Claim:
    """One claim: the paper's words, this run's verdict, the numbers behind it, the test."""

    name: str
    text: str
    verdict: str
    evidence: str
    test: str


def _p(a: Sequence[float], b: Sequence[float], alternative: str) -> float:
    """One-sided Mann-Whitney U p-value of ``a`` vs ``b`` (nan if a side is empty)."""
    if not len(a) or not len(b):
        return math.nan
    if np.ptp(np.concatenate([a, b])) == 0:
        return 1.0  # all values equal: no evidence either way
    return float(mannwhitneyu(a, b, alternative=alternative).pvalue)


def _pf(p: float) -> str:
    return "n/a" if math.isnan(p) else f"{p:.3g}"


def _mean(x: Sequence[float]) -> float:
    return float(np.mean(x)) if len(x) else math.nan


class _Table:
    """Per controller and robot count, the trials (only controller x robots experiments)."""

    def __init__(self, cells: list[Cell], group_names: Sequence[str]) -> None:
        self.by: dict[tuple[str, int], tuple[TrialStats, ...]] = {}
        for c in cells:
            g = dict(zip(group_names, c.group, strict=True))
            self.by[(str(g["controller"]), int(g["robots"]))] = c.trials
        self.robots = sorted({r for (_, r) in self.by})
        self.both = [r for r in self.robots if (PROXIMAL, r) in self.by and (SEEKER, r) in self.by]
        self.steps = max((t.steps for ts in self.by.values() for t in ts), default=0)

    def final(self, ctrl: str, r: int) -> list[float]:
        return [t.final for t in self.by[(ctrl, r)]]

    def peak(self, ctrl: str, r: int) -> list[float]:
        """Each trial's highest logged completion (the level it reached, kept or not)."""
        return [t.peak for t in self.by[(ctrl, r)]]

    def t40(self, ctrl: str, r: int) -> list[float]:
        """Times to 40 %, never-reached counted as one log interval after the end."""
        late = self.steps + 100
        return [float(t.t40) if t.t40 is not None else float(late) for t in self.by[(ctrl, r)]]


def _compare(tab: _Table, name: str, text: str, stat: str) -> Claim:
    """SEEKER better than PROXIMAL at every robot count, on mean final, min peak or t40."""
    parts, tests, ok = [], [], True
    pooled_s: list[float] = []
    pooled_p: list[float] = []
    for r in tab.both:
        if stat == "t40":
            s, p = tab.t40(SEEKER, r), tab.t40(PROXIMAL, r)
            vs, vp = _mean(s), _mean(p)
            better = vs < vp
            pv = _p(s, p, "less")
            parts.append(f"{r} robots: {vs:.0f} vs {vp:.0f} steps ({vp / max(vs, 1):.1f}x)")
        else:
            pick = tab.peak if stat == "min" else tab.final
            s, p = pick(SEEKER, r), pick(PROXIMAL, r)
            vs, vp = (min(s), min(p)) if stat == "min" else (_mean(s), _mean(p))
            better = vs > vp
            pv = _p(s, p, "greater")
            parts.append(f"{r} robots: {vs:.1f} % vs {vp:.1f} %")
        pooled_s += s
        pooled_p += p
        ok = ok and better
        tests.append(f"{r}: p={_pf(pv)}")
    pooled = _p(pooled_s, pooled_p, "less" if stat == "t40" else "greater")
    if stat == "t40":
        ok = ok and pooled < ALPHA  # "much sooner": at every count, and significant overall
    verdict = YES if ok else NO
    if not tab.both:
        return Claim(name, text, UNTESTED, "needs both proximal and seeker trials", "—")
    test = "—" if stat == "min" else (
        f"one-sided Mann-Whitney U, SEEKER {'sooner' if stat == 't40' else 'higher'}: "
        + "; ".join(tests) + f"; pooled p={_pf(pooled)}")
    return Claim(name, text, verdict, "SEEKER vs PROXIMAL: " + "; ".join(parts), test)


def _hundred(tab: _Table, r: int = 3) -> Claim:
    text = (f"with {r} robots some SEEKER trials reach 100 % (at some logged step, not "
            "necessarily kept) while PROXIMAL never does")
    if (SEEKER, r) not in tab.by or (PROXIMAL, r) not in tab.by:
        return Claim("hundred", text, UNTESTED, f"needs both controllers with {r} robots", "—")
    s = sum(t.reached_100 for t in tab.by[(SEEKER, r)])
    p = sum(t.reached_100 for t in tab.by[(PROXIMAL, r)])
    ok = s > 0 and p == 0
    ev = (f"reached 100 % at some logged step: SEEKER {s} of {len(tab.by[(SEEKER, r)])}, "
          f"PROXIMAL {p} of {len(tab.by[(PROXIMAL, r)])} trials")
    return Claim("hundred", text, YES if ok else NO, ev, "—")


def _peaks(tab: _Table) -> Claim:
    text = "PROXIMAL peaks at 3 robots and SEEKER at 4 (mean completion at the end)"
    want = {PROXIMAL: 3, SEEKER: 4}
    if not {3, 4} <= set(tab.both) or len(tab.both) < 3:
        return Claim("peaks", text, UNTESTED, "needs both controllers at 3, 4 and at least one "
                     "other robot count", "—")
    parts, ok = [], True
    for ctrl, r_want in want.items():
        means = {r: _mean(tab.final(ctrl, r)) for r in tab.both}
        peak = max(means, key=lambda r: means[r])
        ok = ok and peak == r_want
        parts.append(f"{ctrl.upper()} peaks at {peak} ("
                     + ", ".join(f"{r}: {m:.1f}" for r, m in means.items()) + ")")
    return Claim("peaks", text, YES if ok else NO, "; ".join(parts), "—")


def _common_level(tab: _Table) -> Claim:
    text = (f"every trial of both controllers reaches {LEVEL:.0f} % (the highest level all "
            "the paper's trials reached)")
    trials = [t for (c, _), ts in tab.by.items() if c in (PROXIMAL, SEEKER) for t in ts]
    if not tab.both:
        return Claim("level", text, UNTESTED, "needs both proximal and seeker trials", "—")
    lowest = min(t.peak for t in trials)
    reached = sum(t.t40 is not None for t in trials)
    ev = (f"{reached} of {len(trials)} trials reached {LEVEL:.0f} %; the highest level every "
          f"trial reached is {lowest:.1f} %")
    return Claim("level", text, YES if reached == len(trials) else NO, ev, "—")


def paper_claims(cells: list[Cell], group_names: Sequence[str]) -> list[Claim]:
    """The claims of SPEC.md section 5 (plus the paper's 40 % level), in the paper's order.

    Claims are evaluated only for an experiment whose grid varies controller and robot
    count alone; any other grid field makes every claim "not tested".
    """
    extra = [n for n in group_names if n not in ("controller", "robots")]
    tab = _Table(cells, group_names)
    claims = [
        _compare(tab, "mean", "SEEKER's mean completion at the end beats PROXIMAL's for every "
                 "robot count (Fig. 5)", "mean"),
        _compare(tab, "min", "SEEKER's minimum completion over the trials (each trial's peak, "
                 "the level all trials reached) is higher for every robot count (Fig. 7a)",
                 "min"),
        _compare(tab, "t40", f"SEEKER reaches {LEVEL:.0f} % much sooner: \"dramatic "
                 "acceleration\" (Fig. 7b)", "t40"),
        _hundred(tab),
        _peaks(tab),
        _common_level(tab),
    ]
    if extra:
        claims = [Claim(c.name, c.text, UNTESTED, "the grid varies " + ", ".join(extra), "—")
                  for c in claims]
    return claims
