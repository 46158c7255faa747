"""The best-first search of the paper's Section 3.5 over qualitative states, bounded by work.

The launch fan [−89°, 89°] is cut into sectors of ``sector_deg``; each sector has its own
priority queue (f = h + g_weight·g, h the zone distance to the target) and every round pops up
to ``batch_quota`` states over the live sectors, so that no part of the fan starves while the
heuristic pulls another towards the target (the paper: shots far from the shortest path are
found late). The popped batch is expanded together (:class:`planner.transitions.Transitions`);
its successors are pushed unless an identical state was seen, or merged into a queued state of
the same zone, entry edge and parabola family whose angles they touch (an exact union); states
whose launch angles lie inside intervals already found are pruned when popped.

The search stops when the queues are empty, ``patience`` expansions after the last solution
that opened a new region of launch angles, or at ``max_expansions`` — all counted, so the
result does not depend on the machine's load; ``deadline`` (a ``time.monotonic()`` value) is a
safety net checked once per round. Deterministic: ties break by insertion order, turn points by
serial number, no hash order. Angles in degrees CCW from +x, y up; zones [row, col].
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass
from typing import Literal

from planner.intervals import merge_intervals
from planner.params import SearchParams
from planner.space import ZoneSpace
from planner.transitions import Child, Event, Goal, State, Transitions
from planner.turns import Motion, Turn, launch_intervals

#: why a search stopped
StopReason = Literal["exhausted", "patience", "max_expansions", "deadline"]


@dataclass(frozen=True)
class Solution:
    """One goal path of the qualitative search.

    ``interval`` (lo_deg, hi_deg): launch angles (deg CCW from +x, y up) of this path.
    ``turn_points``: the rebound/slide points in image px (y down), origin and target excluded.
    ``expansions``: the expansion count when it was found. ``motions``: the motion of each
    turn ("BOUNCE"/"SLIDE"). ``refined``: the sub-intervals the numeric refinement confirmed
    near it (empty without refinement).
    """

    interval: tuple[float, float]
    turn_points: tuple[tuple[float, float], ...]
    expansions: int
    motions: tuple[str, ...] = ()
    refined: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        lo, hi = self.interval
        if not lo <= hi:
            raise ValueError(f"solution interval must have lo <= hi, got {self.interval}")


@dataclass(frozen=True)
class SearchOutcome:
    """What :func:`run_search` found: the solutions in the order found, the states expanded,
    the expansion count at the first solution (None if none), the expanded zones (row, col) in
    order, and why it stopped."""

    solutions: tuple[Solution, ...]
    expansions: int
    first_solution: int | None
    visited: tuple[tuple[int, int], ...]
    stop: StopReason


#: priority-queue entry: (f, insertion number, state)
_Entry = tuple[float, int, State]


class SearchState:
    """Everything a running search knows, in one object.

    ``heaps``: one priority queue per launch sector; ``counter``: insertion number (ties);
    ``seen``: keys of every state pushed (duplicates are dropped); ``open_fans``: queued FLY and
    BOUNCE states by zone, entry, motion and turn point (for merging adjacent fans);
    ``spent``: states popped per sector; ``solutions``/``found``/``merged_found``: the goals
    reached, their launch intervals, and those merged (for pruning); ``first_solution`` and
    ``last_new_region``: expansion counts when the first solution and the last one in a new
    region of launch angles were found; ``expansions``; ``visited``: expanded zones in order.
    """

    def __init__(self, space: ZoneSpace, params: SearchParams, v0: float, n_sectors: int) -> None:
        self.space, self.p, self.v0 = space, params, v0
        self.heaps: list[list[_Entry]] = [[] for _ in range(n_sectors)]
        self.counter = 0
        self.seen: set[tuple[float, ...]] = set()
        self.open_fans: dict[tuple[float, ...], list[State]] = {}
        self.spent = [0] * n_sectors
        self.solutions: list[Solution] = []
        self.found: list[tuple[float, float]] = []
        self.merged_found: tuple[tuple[float, float], ...] = ()
        self.first_solution: int | None = None
        self.last_new_region = 0
        self.expansions = 0
        self.visited: list[tuple[int, int]] = []

    def seed(self, st: State, sector: int, h: float) -> None:
        """Queue a launch state of ``sector`` (no duplicate test: sectors are disjoint)."""
        st.sector = sector
        self.counter += 1
        heapq.heappush(self.heaps[sector], (h, self.counter, st))

    def push(self, st: State, sector: int, h: float | None = None) -> None:
        """Queue a successor in ``sector`` unless seen before or merged into a queued state."""
        p = self.p
        key: tuple[float, ...]
        if st.motion == Motion.SLIDE:
            key = (st.r, st.c, 2, round(math.degrees(math.atan2(st.ty, st.tx)) / 5.0),
                   round(st.v / (0.02 * self.v0)))
        else:
            key = (st.r, st.c, st.entry, int(st.motion), st.turn.serial,
                   round(st.lo, 4), round(st.hi, 4))
        if key in self.seen:
            return
        self.seen.add(key)
        if p.merge_fans and st.motion != Motion.SLIDE:
            # the same zone, entry edge and parabola family, reached by an adjacent part of
            # the fan through another zone path: one state with the union of both angles
            mkey = (*key[:5], sector) if p.merge_within_sector else key[:5]
            for q in self.open_fans.get(mkey, ()):
                if not q.popped and st.lo <= q.hi + 1e-9 and st.hi >= q.lo - 1e-9:
                    q.lo, q.hi = min(q.lo, st.lo), max(q.hi, st.hi)
                    return
            self.open_fans.setdefault(mkey, []).append(st)
        st.sector = sector
        self.counter += 1
        f = (self.space.heur(st.r, st.c) if h is None else h) + p.g_weight * st.g
        heapq.heappush(self.heaps[sector], (f, self.counter, st))

    def covered(self, ivs: list[tuple[float, float]]) -> bool:
        """Every interval of ``ivs`` lies inside a launch interval already found."""
        m = self.merged_found
        return bool(m) and all(any(a - 1e-6 <= lo and hi <= b + 1e-6 for a, b in m)
                               for lo, hi in ivs)

    def launch_set(self, st: State) -> list[tuple[float, float]]:
        """The launch intervals (deg) a state stands for."""
        if st.turn.parent is None:
            return [(st.lo, st.hi)]
        if st.motion == Motion.SLIDE:
            return [st.turn.domain()]
        return launch_intervals(st.turn, st.lo, st.hi, self.p.backpropagate)

    def record_goal(self, turn: Turn, lo: float, hi: float) -> None:
        """A goal reached by the parabolas leaving ``turn`` at [lo, hi]: a solution per launch
        interval, unless all of them are covered by solutions already found."""
        ivs = launch_intervals(turn, lo, hi, self.p.backpropagate)
        if not ivs or self.covered(ivs):
            return
        pts, mots = turn.path()
        nov = self.p.novelty_deg
        for a, b in ivs:
            if all(a > fb + nov or b < fa - nov for fa, fb in self.found):
                self.last_new_region = self.expansions
            self.solutions.append(Solution((a, b), pts, self.expansions, mots))
            self.found.append((a, b))
        self.merged_found = merge_intervals(self.found, gap=1e-6)
        if self.first_solution is None:
            self.first_solution = self.expansions

    def live(self) -> list[int]:
        """The sectors with states left."""
        return [k for k in range(len(self.heaps)) if self.heaps[k]]

    def pop_batch(self, live: list[int], max_expansions: int) -> list[State]:
        """This round's states: up to ``batch_quota`` over the sectors served (all live ones,
        or the ``round_sectors`` best by fair share), never past ``max_expansions``."""
        p = self.p
        if p.round_sectors and len(live) > p.round_sectors:
            # fair share: the sectors whose best state is closest to the target, penalised by
            # what they have already spent
            ranked = sorted(live, key=lambda k: (self.heaps[k][0][0]
                                                 + p.share_penalty * self.spent[k], k))
            chosen = sorted(ranked[:p.round_sectors])
        else:
            chosen = live
        quota = max(1, p.batch_quota // len(chosen))
        batch: list[State] = []
        for k in chosen:
            hp = self.heaps[k]
            taken = 0
            while hp and taken < quota and self.expansions + len(batch) < max_expansions:
                _, _, st = heapq.heappop(hp)
                st.popped = True
                if self.merged_found and self.covered(self.launch_set(st)):
                    continue  # pruned: inside a launch interval already found
                batch.append(st)
                taken += 1
            self.spent[k] += taken
        return batch

    def apply(self, events: list[Event], sector: int) -> None:
        """Queue the successors and record the goals of one expanded state, in order."""
        for ev in events:
            if isinstance(ev, Child):
                self.push(ev.state, sector, ev.h)
            elif isinstance(ev, Goal):
                self.record_goal(ev.turn, ev.lo, ev.hi)


def run_search(moves: Transitions, origin: tuple[float, float], max_expansions: int,
               deadline: float | None = None) -> SearchOutcome:
    """Best-first search from the launch point ``origin`` (image px) over the states of
    ``moves`` (see the module docstring); at most ``max_expansions`` states are expanded."""
    space, p = moves.space, moves.p
    width = p.sector_deg if p.sector_deg > 0 else 178.0
    n_sec = max(1, int(math.ceil(178.0 / width - 1e-9)))
    s = SearchState(space, p, moves.v0, n_sec)
    r0, c0 = space.grid.zone_of(*origin)
    root = moves.new_turn(float(origin[0]), float(origin[1]), moves.v0, 1, (-89.0, 89.0),
                          (-89.0, 89.0), False, None, Motion.FLY)
    h0 = space.heur(r0, c0)
    for k in range(n_sec):
        lo = -89.0 + k * width
        s.seed(State(r0, c0, -1, Motion.FLY, root, lo, min(lo + width, 89.0), 0.0, None), k, h0)
    live = s.live()
    stop: StopReason | None = None
    while live and s.expansions < max_expansions:
        if deadline is not None and time.monotonic() > deadline:
            stop = "deadline"
            break
        if p.patience and s.solutions and s.expansions - s.last_new_region > p.patience:
            stop = "patience"
            break
        batch = s.pop_batch(live, max_expansions)
        if batch:
            s.expansions += len(batch)
            s.visited.extend((st.r, st.c) for st in batch)
            flying = []
            for st in batch:
                if st.motion == Motion.SLIDE:
                    s.apply(moves.slide(st), st.sector)
                else:
                    flying.append(st)
            for cr in moves.crossings(flying):
                s.apply(moves.fly(cr), cr[0].sector)
        live = s.live()
    if stop is None:
        stop = "max_expansions" if s.expansions >= max_expansions else "exhausted"
    return SearchOutcome(tuple(s.solutions), s.expansions, s.first_solution,
                         tuple(s.visited), stop)
