# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Pairing messages of two topics: by equal header stamps, or the latest one not after a time.

All times are integer nanoseconds; answers are index arrays into the source, -1 for no match.
"""
from __future__ import annotations

import numpy as np


def stamps_usable(stamps: np.ndarray) -> bool:
    """Return True when every header stamp is set (non-zero), so stamps can pair messages."""
    return bool(stamps.size) and bool(np.all(stamps > 0))


def match_equal(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """For each dst time, the index of a src message with exactly that time (the last such)."""
    if not src.size:
        return np.full(dst.shape, -1, dtype=np.intp)
    order = np.argsort(src, kind='stable')
    ordered = src[order]
    pos = np.searchsorted(ordered, dst, side='right') - 1
    hit = (pos >= 0) & (ordered[np.maximum(pos, 0)] == dst)
    return np.where(hit, order[np.maximum(pos, 0)], -1)


def hold_last(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """
    For each dst time, the index of the latest src message at or before it (zero-order hold).

    Ties in src keep the message that came last in the bag, as a subscriber would.
    """
    if not src.size:
        return np.full(dst.shape, -1, dtype=np.intp)
    order = np.argsort(src, kind='stable')
    pos = np.searchsorted(src[order], dst, side='right') - 1
    return np.where(pos >= 0, order[np.maximum(pos, 0)], -1)


def pair(src_stamp: np.ndarray, src_log: np.ndarray, dst_stamp: np.ndarray,
         dst_log: np.ndarray, exact: bool) -> tuple[np.ndarray, str, np.ndarray]:
    """
    Pair dst samples with src messages; return (indices, how, age [ns] of each partner).

    With header stamps on both sides: equal stamps (`exact`) or the latest stamp not after the
    sample's stamp; samples left without a partner by an exact match fall back to the latest
    message logged before them. Without stamps: the latest message logged before the sample.
    The age is the sample's time minus its partner's on the time base that paired them.
    """
    by_stamp = stamps_usable(src_stamp) and stamps_usable(dst_stamp)
    idx, age, fallback = pair_rows(src_stamp, src_log, dst_stamp, dst_log, exact, by_stamp)
    return idx, pairing(exact, by_stamp, fallback), age


def pair_rows(src_stamp: np.ndarray, src_log: np.ndarray, dst_stamp: np.ndarray,
              dst_log: np.ndarray, exact: bool,
              by_stamp: bool) -> tuple[np.ndarray, np.ndarray, int]:
    """
    Pair as `pair` does, on the time base given (`by_stamp`: header stamps, else receive times).

    Returns (indices, age [ns], how many exact matches fell back to the receive time). A chunked
    check decides `by_stamp` once for the whole bag and pairs each chunk with this.
    """
    if not src_log.size:  # nothing to pair with (yet): every sample is left without
        return (np.full(dst_log.shape, -1, dtype=np.intp), np.zeros(dst_log.shape, np.int64),
                int(dst_log.size) if by_stamp and exact else 0)
    if by_stamp:
        if exact:
            idx = match_equal(src_stamp, dst_stamp)
            age = np.zeros(dst_stamp.shape, dtype=np.int64)
            miss = idx < 0
            if np.any(miss):
                idx[miss] = hold_last(src_log, dst_log[miss])
                age[miss] = dst_log[miss] - src_log[np.maximum(idx[miss], 0)]
            return idx, age, int(np.sum(miss))
        idx = hold_last(src_stamp, dst_stamp)
        return idx, dst_stamp - src_stamp[np.maximum(idx, 0)], 0
    idx = hold_last(src_log, dst_log)
    return idx, dst_log - src_log[np.maximum(idx, 0)], 0


def pairing(exact: bool, by_stamp: bool, fallback: int) -> str:
    """Name how messages were paired (for reports), given `pair_rows`' arguments and count."""
    if not by_stamp:
        return 'receive time'
    if not exact:
        return 'latest stamp'
    return 'equal stamps' if not fallback else f'equal stamps ({fallback} by receive time)'
