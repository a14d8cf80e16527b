"""The segment search with a speculative second SOCP (core/min_time/segment.py ``search``): the
same bracket and the same probes asked for as the sequential search, for any pattern of answers
(feasibility is not exactly monotone with pass-through points), and an error in a speculative
solve the search never needs is not raised."""

import threading

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slosh_cli.core.min_time.segment import search


@settings(max_examples=300, deadline=None)
@given(n_lo=st.integers(1, 40), span=st.integers(0, 300),
       feasible=st.sets(st.integers(1, 400), max_size=60),
       threshold=st.integers(1, 400), hint=st.one_of(st.none(), st.integers(0, 400)))
def test_speculation_changes_nothing_but_the_rounds(n_lo, span, feasible, threshold, hint):
    n_cap = n_lo + span

    def solution(n):  # a threshold with a few stray feasible (and infeasible) N
        return "x" if (n >= threshold) != (n in feasible) else None

    seq = search(solution, n_lo, n_cap, hint, workers=1)
    par = search(solution, n_lo, n_cap, hint, workers=2)
    assert seq[:2] == par[:2]
    assert seq[2] == par[2]  # the same N asked for, with the same answers


def test_speculative_probes_run_beside_the_asked_one():
    seen = set()

    def solution(n):
        seen.add(threading.get_ident())
        return "x" if n >= 57 else None

    lo, hi, asked = search(solution, 10, 200, None, workers=2)
    assert (lo, hi) == (56, 57)
    assert len(seen) == 2


def test_an_error_in_an_unneeded_speculative_solve_is_not_raised():
    def answer(n):
        return "x" if n >= 57 else None

    needed = set(search(answer, 10, 200, 40, workers=1)[2])
    wasted = []

    def solution(n):
        if n not in needed:
            wasted.append(n)
            raise RuntimeError("a failure in a probe the search does not need")
        return answer(n)

    assert search(solution, 10, 200, 40, workers=2)[:2] == (56, 57)
    assert wasted  # some guess was wrong, and its error stayed unseen


def test_an_error_the_search_needs_is_raised():
    def solution(n):
        raise RuntimeError("solver failure")

    with pytest.raises(RuntimeError):
        search(solution, 10, 100, None, workers=2)
