"""bench_loop's cases in alternating rounds: best and median CPU time of each tree.

``python benchmarks/bench_loop_rounds.py [--old REV] [--rounds N] CASE ...`` runs each
named case of benchmarks/bench_loop.py in a fresh interpreter of the old tree (``REV``,
``git archive`` into a temporary directory) and of this worktree, N rounds, the order
reversed every other round (old, new / new, old), and prints the best and the median CPU
time of each and their ratios. For a kernel change whose effect is smaller than
bench_loop's best-of-5 scatter on shared cores.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_loop as B  # noqa: E402


def rounds(cases: list[str], old: Path, n: int) -> dict:
    """{case: {"old": [cpu s], "new": [cpu s]}} over n alternating rounds."""
    res = {c: {"old": [], "new": []} for c in cases}
    for k in range(n):
        order = (("old", old), ("new", B.ROOT))
        for c in cases:
            for name, tree in (order if k % 2 == 0 else order[::-1]):
                res[c][name].append(B.time_code(tree, B.CASE_CODE[c])[2])
    return res


def main(args: list[str]) -> None:
    rev, n = "8ed7eb8", 8
    if "--old" in args:
        i = args.index("--old")
        rev, args = args[i + 1], args[:i] + args[i + 2:]
    if "--rounds" in args:
        i = args.index("--rounds")
        n, args = int(args[i + 1]), args[:i] + args[i + 2:]
    with tempfile.TemporaryDirectory() as tmp:
        res = rounds(args, B._old_tree(Path(tmp), rev), n)
    for c, r in res.items():
        o, w = sorted(r["old"]), sorted(r["new"])
        print(f"{c}: old best {o[0]:.4f} s median {o[n // 2]:.4f} s; new best {w[0]:.4f} s "
              f"median {w[n // 2]:.4f} s; speed new/old best {o[0] / w[0]:.3f} median "
              f"{o[n // 2] / w[n // 2]:.3f} ({n} rounds against {rev})")


if __name__ == "__main__":
    main(sys.argv[1:])
