"""A process and its descendants as /proc shows them: resident memory and CPU time."""

from __future__ import annotations

import os
from dataclasses import dataclass

PAGE_KB = os.sysconf("SC_PAGE_SIZE") // 1024
TICKS = os.sysconf("SC_CLK_TCK")


@dataclass(frozen=True)
class ProcessSample:
    """One process: its parent, resident memory (kB) and CPU time so far (user + system, s)."""

    parent: int
    rss_kb: int
    cpu_s: float


def process_tree(root: int) -> dict[int, ProcessSample]:
    """``root`` and all its descendants, pid -> sample (processes gone meanwhile left out)."""
    table: dict[int, ProcessSample] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as handle:
                fields = handle.read().rsplit(")", 1)[1].split()
            with open(f"/proc/{entry}/statm") as handle:
                rss_kb = int(handle.read().split()[1]) * PAGE_KB
        except (OSError, IndexError, ValueError):
            continue
        table[int(entry)] = ProcessSample(int(fields[1]), rss_kb, (int(fields[11]) + int(fields[12])) / TICKS)
    children: dict[int, list[int]] = {}
    for pid, sample in table.items():
        children.setdefault(sample.parent, []).append(pid)
    tree: dict[int, ProcessSample] = {}
    stack = [root]
    while stack:
        pid = stack.pop()
        if pid in table:
            tree[pid] = table[pid]
        stack.extend(children.get(pid, []))
    return tree
