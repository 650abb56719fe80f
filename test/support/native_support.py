# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Which path answered a Harness's joint states: the compiled callback or Python (a helper module).

The compiled path (invdyn_ros.node.native_path) counts what it publishes; everything it leaves to
Python passes through its ring, whose head and tail are words of its table.
"""
from typing import Callable

from node_harness import Harness


def compiled(h: Harness) -> int:
    """Return how many torques the node's compiled path has published."""
    assert h.node.native is not None, 'the node runs the Python hot path'
    return h.node.native.counts()[1]


def settle(h: Harness) -> None:
    """
    Wait until nothing waits for Python: the ring drained, the fast context rewritten.

    The hot lock is held by whoever runs a torque-path callback and the sync after it (the hot
    thread, the executor's inputs); the ring's tail moves only after that sync.
    """
    native = h.node.native
    table, k = native._table, native._k

    def idle() -> bool:
        with h.node.hot_lock:
            return int(table[k.R_HEAD]) == int(table[k.R_TAIL])
    h.wait(idle, 'the Python side of the compiled path idle')


def first_then_compiled(h: Harness, one: Callable[[], None], n: int,
                        first: bool = True) -> None:
    """
    Run ``one()`` (a state sent, its answer checked) 1 + ``n`` times.

    With ``first`` the first one must be Python's (a layout new to the node) and the ``n``
    after it the compiled path's, each; without, all ``n`` must be compiled.
    """
    if first:
        before = compiled(h)
        one()
        settle(h)
        assert compiled(h) == before, 'the first message of a layout was answered compiled'
    settle(h)
    before = compiled(h)
    for _ in range(n):
        one()
    h.wait(lambda: compiled(h) >= before + n, f'{n} compiled answers')
    assert compiled(h) == before + n, f'{compiled(h) - before} compiled answers, not {n}'
