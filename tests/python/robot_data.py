"""Where example-robot-data's URDFs are: the robots/ directory that PyPI's example-robot-data
installs under cmeel.prefix (or ROBODYN_URDF_DIR), shared by the tests that load them."""

from __future__ import annotations

import os
import sys
import sysconfig

PROBE = os.path.join("ur_description", "urdf", "ur5_robot.urdf")


def robots_dir(probe: str = PROBE) -> str | None:
    """The directory holding `probe` (a path below robots/), or None without the data."""
    candidates = [os.environ.get("ROBODYN_URDF_DIR", "")]
    try:
        from example_robot_data.utils import getModelPath  # PyPI example-robot-data-loaders

        candidates.append(getModelPath(probe))
    except Exception:  # no module, or it cannot find its data: fall back to the paths
        pass
    for p in list(sys.path) + [sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]:
        candidates.append(os.path.join(p, "cmeel.prefix", "share", "example-robot-data", "robots"))
        candidates.append(os.path.join(p, "..", "..", "..", "share", "example-robot-data", "robots"))
    candidates.append(os.path.join(sys.prefix, "share", "example-robot-data", "robots"))
    for c in candidates:
        if c and os.path.isfile(os.path.join(c, probe)):
            return os.path.normpath(c)
    return None
