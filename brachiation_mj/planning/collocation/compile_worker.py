"""The background compile of a solver-cache entry: ``python -m
brachiation_mj.planning.collocation.compile_worker MARKER``.

Started by :func:`.cache.build_in_background`: reads the pickled key and
:class:`~.spec.ProblemSpec` from the marker file, builds the problem with ``cache="build"``
(which compiles it and writes the entry atomically, :func:`.cache.store`) at low priority,
and removes the marker however it ends.
"""

from __future__ import annotations

import os
import pickle
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    marker = Path(args[0])
    try:
        try:
            os.nice(10)
        except OSError:
            pass
        job = pickle.loads(marker.read_bytes())
        from brachiation_mj.planning.collocation.problem import CollocationProblem

        prob = CollocationProblem(job["spec"], cache="build")
        return 0 if prob.cache_key == job["key"] and prob.cache_path is not None else 1
    finally:
        marker.unlink(missing_ok=True)


if __name__ == "__main__":
    sys.exit(main())
