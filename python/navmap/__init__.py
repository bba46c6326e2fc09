"""navmap: 2D laser scan segmentation and incremental polygonal navigation maps.

The three segmenters of Siadat et al. (SEF, LT, IEPF), batch and successive; the incremental
mapper (segmentation, Ceres scan-to-map correlation with an odometry prior, map merging); the
map's queries; the log readers (CARMEN, MRPT rawlog, ROS bags); the relations metric.

    import navmap
    mapper = navmap.IncrementalMapper()
    for scan in navmap.open_log("data/sena_telecom_one_loop.rawlog"):
        step = mapper.process(scan)

Parameters are objects with the C++ field names (``navmap.IepfParams(merge=False)``) or keyword
arguments of the component (``navmap.IepfSegmenter(merge=False)``); broken rules raise
``ValueError`` (``navmap.InvalidArgument``) with the C++ message, unreadable files
``navmap.ParseError`` (a ``ValueError`` too) naming the file and the line. docs/python.md has
the whole API.
"""

from ._navmap import *  # noqa: F401,F403

__version__ = "0.1.0"

__all__ = [name for name in dir() if not name.startswith("_")]
