# Parameters of the ArUco tracker node (aruco_tracker tracker_node). The node loads this installed file for its
# defaults; a params file or --ros-args -p overrides any of them. Units: SI and rad.
aruco_tracker:
  ros__parameters:
    # image_transport's transport of the camera images: "raw" subscribes to camera/image_raw
    # (sensor_msgs/Image), "compressed" to camera/image_raw/compressed (sensor_msgs/CompressedImage, JPEG or
    # PNG: "jpeg", "png" or compressed_image_transport's "bgr8; jpeg compressed bgr8", decoded with OpenCV).
    # Read-only: set it at start (-p image_transport:=compressed or a params file).
    image_transport: raw
    # Marker layout (markers per body, body -> disc transforms, default camera); "" = the package's
    # config/marker_layout.yaml.
    layout_file: ""
    # Wrist description (wrist_model's format): the discs the markers sit on; "" = wrist_model's
    # config/wrist.yaml, the one the controller, the driver and the sim read.
    wrist_config: ""
    # true: the camera images are already rectified; use camera_info.p (left 3x3) and no distortion.
    # false: use camera_info.k and camera_info.d (plumb_bob or rational_polynomial).
    image_is_rectified: false
    # Corner refinement: "edges" (line fits to the black square's four edges; the most accurate here),
    # "subpix" (OpenCV cornerSubPix), "contour", "apriltag" (accurate but ~100 ms a frame), "none".
    corner_refinement: edges
    corner_refinement_window: 4           # half window of OpenCV's sub-pixel refinement (px), 1..20
    # One 7 px adaptive-threshold window (OpenCV default: 3..23 step 10, three passes, 1.7x slower here).
    adaptive_threshold_window_min: 7      # OpenCV adaptiveThreshWinSizeMin (px, odd >= 3)
    adaptive_threshold_window_max: 7      # OpenCV adaptiveThreshWinSizeMax (px)
    adaptive_threshold_window_step: 10    # OpenCV adaptiveThreshWinSizeStep (px)
    min_marker_perimeter_rate: 0.03       # smallest marker perimeter, fraction of the larger image side
    # Constant-velocity Kalman filter of the angles: white-acceleration density q (rad^2/s^3), one frame's
    # angle noise sigma (rad), and the gap (s) without both bodies after which the filter restarts.
    acceleration_density: 2.0
    measurement_std: 0.0015
    max_gap: 0.5
    # Seconds without both bodies in view before /diagnostics turns WARN (no angles are published meanwhile).
    lost_warn_after: 0.2
    # /diagnostics publishing period (s); >= 1 Hz as the project requires.
    diagnostics_period: 1.0
    # Once images have come, this long without one (s, steady time) is an ERROR on /diagnostics, reported at
    # once (the camera, or under sim time the simulator, has stopped). The camera runs at 30 Hz.
    image_timeout: 0.5
    # camera_info is refused if K's principal point lies farther than this fraction of its width (height)
    # from the image's centre: intrinsics of another image size (1280x720 ones on 640x480 put it 0.5 off).
    max_principal_point_offset: 0.2
    # Gates on every frame's fit (aruco_tracker.gates). A rejected frame publishes no joint state, feeds no
    # filter, is counted by reason (rejected_reprojection / _range / _jump) and named on /diagnostics (WARN).
    # A body's fit error (px: its markers' RMS reprojection error, weighted as in the fit, x sqrt(2n/(2n-6))
    # for n corners) beyond this is rejected; clean views with the "edges" refinement stay at <= 0.16 px
    # (default sequence) and <= 0.9 px (10 mm markers, 320x240); raise it for the "subpix" or "none" ones.
    max_reprojection_error: 1.0
    # The wrist's range of flexion and deviation (rad; 50 deg, wrist_control.trajectories.LIMIT) and the
    # margin beyond it still accepted (rad; 25 deg: the GVS rod reaches 72 deg under high tension). The wrong
    # solution of an ambiguous single-marker view lands at 80-110 deg of bend or tens of degrees of torsion.
    wrist_limit: 0.872665
    range_margin: 0.436332
    max_torsion: 0.174533                 # |torsion| (omega_z, rad; 10 deg) beyond which a fit is rejected
    # Fastest wrist rotation (rad/s) and the noise allowance (rad; 3 deg): a turn larger than
    # max_wrist_rate * dt + jump_tolerance since the last accepted measurement is rejected as a jump. The
    # allowance grows with dt, so after a run of rejections the tracker re-acquires (at most pi / rate s).
    max_wrist_rate: 5.0
    jump_tolerance: 0.0523599
