"""Static (noise-free) tracker error at the closed loop's hold poses, ±50° of pure flexion or deviation.

In the closed loop the wrist settles where the tracker reads zero error, so its steady-state error there is the
tracker's systematic error, not its noise. The hand is then fitted through one face-on marker (24°) and the
centre marker at 58°, whose foreshortened edges the edge fit turned by 0.03-0.04 px at the corners: one area
estimate around the mid-level crossing left part of the crossing's phase error in (``edge_refinement``,
``AREA_STEPS``). Before, the tracked hand was off by up to 0.035° at these poses (0.020° after).
"""

from __future__ import annotations

import numpy as np
import pytest

from aruco_tracker.kinematics import disc_poses, tip_pose
from aruco_tracker.tracker import WristTracker

#: the GVS rod's arc under tension, shorter than the layout's 80 mm (test_aruco_oblique_weighting: ~79 mm)
ARC_LENGTH = 0.079
BEND = np.radians(50.0)


@pytest.mark.parametrize(
    "flexion, deviation",
    [(BEND, 0.0), (-BEND, 0.0), (0.0, BEND), (0.0, -BEND)],
    ids=["flexion", "extension", "radial", "ulnar"],
)
def test_tracked_static_error_at_the_hold_poses_is_within_a_fortieth_of_a_degree(
    layout, renderer, flexion, deviation
):
    clean = renderer.with_options(noise_sigma=0.0)
    T_base_tip = tip_pose(flexion, deviation, ARC_LENGTH)
    stations = np.asarray(layout.wrist.disc_stations) * ARC_LENGTH / layout.wrist.length
    image = clean.render_pose(T_base_tip, disc_poses(flexion, deviation, stations, ARC_LENGTH))
    tracker = WristTracker(layout)
    errors = []
    for frame in range(4):  # acquisition, then the held pose tracked from the frame before's fit
        result = tracker.process(image, frame / 30.0, clean.camera)
        assert result.angles is not None, frame
        if frame > 0:
            errors.append((result.angles.flexion - flexion, result.angles.deviation - deviation))
    assert np.degrees(np.abs(errors)).max() <= 0.025, np.degrees(errors)
