# Marker layout of the ArUco tracker: the markers on the two rigid bodies, the fixed transforms from the
# bodies to the wrist's discs, and the default camera.
# Units: m and rad. Frames (DESIGN.md §2): wrist_base at the centre of disc 1, z along the undeformed wrist
# toward the hand, +x palm side, +y thumb side; wrist_tip at the centre of disc 5.
# A marker's frame is OpenCV's: origin at the marker centre, x to the right and y up in the printed marker,
# z out of the printed face. Its corners (top-left, top-right, bottom-right, bottom-left) are at
# (-s/2, s/2, 0), (s/2, s/2, 0), (s/2, -s/2, 0), (-s/2, -s/2, 0) for a marker of side s (the black square).
# Poses are {translation: [x, y, z], rpy: [roll, pitch, yaw]} with R = Rz(yaw) Ry(pitch) Rx(roll).

# OpenCV predefined dictionary (cv2.aruco.DICT_*). 4x4 bits: the largest cells for a given marker size.
dictionary: DICT_4X4_50

# The wrist's discs (how many, how far apart, how large) are not described here: they come from the wrist
# description, wrist_model's config/wrist.yaml (5 discs 25 mm apart, 0.1 m from disc 1 to disc 5, 5 cm radius).

bodies:
  # The base body: four markers on the fixed platform around disc 1, outside the discs (5 cm radius) as the
  # camera sees them across the range, tilted 20 deg toward the axis so that
  # the body is not planar (a planar target seen face-on pins its tilt poorly).
  base:
    disc: 1                                     # the body is rigidly attached to disc 1 (wrist_base)
    # Fixed transform body -> disc 1: the pose of the body frame in the disc 1 frame (the mechanical drawing;
    # aruco-calibrate refines the hand's transform from neutral-pose frames).
    pose_in_disc: {translation: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
    markers:
      - {id: 0, size: 0.03, translation: [0.08, 0.08, 0.0], rpy: [0.349, -0.349, 0.0]}
      - {id: 1, size: 0.03, translation: [-0.08, 0.08, 0.0], rpy: [0.349, 0.349, 0.0]}
      - {id: 2, size: 0.03, translation: [-0.08, -0.08, 0.0], rpy: [-0.349, 0.349, 0.0]}
      - {id: 3, size: 0.03, translation: [0.08, -0.08, 0.0], rpy: [-0.349, -0.349, 0.0]}
  # The hand body: a small pyramid on the hand side of disc 5, a flat centre marker and four markers on
  # faces tilted 30 deg outward, so that some faces stay well in view across +-50 deg in both joints.
  hand:
    disc: 5                                     # rigidly attached to disc 5 (wrist_tip)
    pose_in_disc: {translation: [0.0, 0.0, 0.015], rpy: [0.0, 0.0, 0.0]}
    markers:
      - {id: 10, size: 0.02, translation: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
      - {id: 11, size: 0.02, translation: [0.025, 0.0, -0.0075], rpy: [0.0, 0.524, 0.0]}
      - {id: 12, size: 0.02, translation: [0.0, 0.025, -0.0075], rpy: [-0.524, 0.0, 0.0]}
      - {id: 13, size: 0.02, translation: [-0.025, 0.0, -0.0075], rpy: [0.0, -0.524, 0.0]}
      - {id: 14, size: 0.02, translation: [0.0, -0.025, -0.0075], rpy: [0.524, 0.0, 0.0]}

# The default camera: intrinsics for the renderer and for the tracker until a camera_info arrives, and the
# renderer's camera pose. On the wrist axis, 0.28 m beyond the hand's markers (0.395 m from wrist_base: the
# 0.1 m wrist and the 15 mm pyramid below it), looking back at it (optical z = -z).
camera:
  width: 640
  height: 480
  K: [600.0, 0.0, 319.5, 0.0, 600.0, 239.5, 0.0, 0.0, 1.0]   # row-major 3x3 (px)
  D: [-0.05, 0.02, 0.0, 0.0, 0.0]                            # plumb_bob k1 k2 p1 p2 k3
  frame_id: camera_optical_frame
  pose_in_base: {translation: [0.0, 0.0, 0.395], rpy: [3.14159265358979, 0.0, 0.0]}
