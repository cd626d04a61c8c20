"""Animations of runs: the robots drawn to scale, their trails and the reference's ghost (MP4 and GIF).

``frame_rgb`` draws one instant (an environment's ``rgb_array``); ``animate`` writes a directory's runs as
``animation.mp4`` and ``animation.gif``; ``report_gif`` makes the small GIF a report embeds.
"""

from neurotrack.workflows.animate.drawing import Renderer, frame_rgb
from neurotrack.workflows.animate.workflow import Animation, animate, report_gif

__all__ = ["Animation", "Renderer", "animate", "frame_rgb", "report_gif"]
