"""Render docs/ladder.gif: the ladder video's stick style on a 6-bar traversal (4 swings, each
hand twice, seed 0), 480x270, 25 fps, 2x slow motion.

    MUJOCO_GL=egl python docs/ladder_gif.py [OUT.gif]
"""

import sys
from pathlib import Path

from brachiation_mj.render import ladder_video

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("ladder.gif")
result, recording = ladder_video.record_gait(6, seed=0)
info = ladder_video.render_ladder(recording, out, ladder_video.LadderVideoOptions(width=480, height=270))
print(
    f"{info.path}: {info.frames} frames, {info.path.stat().st_size / 1e6:.2f} MB, "
    f"{result.outcome.status}, rendered in {info.render_seconds:.1f} s"
)
