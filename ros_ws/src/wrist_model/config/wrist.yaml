# The default PRISMA Hand II wrist (paper §III.A and Table I; DESIGN.md §2 and §4), read by
# WristModel.from_yaml(). SI units (m, kg, N, s, rad). Where the paper is silent or implausible the value
# below is an assumption, and the comment says so and why.

geometry:
  n_discs: 5               # paper: 5 PLA discs; disc 1 on the fixed platform (wrist_base), disc 5 carries the hand
  disc_gap: 0.020          # m, paper: "placed 2 cm apart" (face to face)
  disc_thickness: 0.005    # m, ASSUMED: the paper's "5 cm thickness" would make a 28 cm wrist for a 0.34 kg
                           # hand; 5 mm is what a 3D-printed PLA disc of this size usually is
  disc_radius: 0.05        # m, paper: "5 cm in radius" (kept: read as 5 cm diameter, the springs would give
                           # a bending stiffness of ~0.4 N·m/rad, too little to hold the hand upright)
  # pitch = gap + thickness = 25 mm; the rod runs from the centre of disc 1 to the centre of disc 5 (0.1 m)

springs:
  rate: 2500.0             # N/m, Table I (2.5 N/mm), axial rate of one spring over one gap
  peripheral_radius: 0.04  # m, ASSUMED: the 4 peripheral springs sit on the quadrant diagonals at 80 % of
                           # the disc radius; the tendons run inside them, so this is also the tendon offset
  central: true            # paper: 4 peripheral + 1 central spring
  lateral_ratio: 0.5       # k_shear / k_axial, ASSUMED: a short compression spring fixed at both ends is about
                           # half as stiff sideways as axially; only GA and GJ depend on it
  mass: 0.0008             # kg per spring per gap, ASSUMED: steel wire spring of ~0.8 g over 2 cm

discs:
  density: 1240.0          # kg/m³, PLA
  fill_fraction: 0.8       # ASSUMED: holes for springs/tendons and printing infill remove ~20 % of the material

hand:
  mass: 0.339              # kg, paper §I
  com_offset: [0.0, 0.0, 0.085]  # m from the centre of disc 5, ASSUMED: half of a ~17 cm hand along the axis
  size: [0.03, 0.08, 0.17] # m, ASSUMED box for the hand's rotary inertia: thickness (x, palm), width (y), length (z)
  max_payload: 0.5         # kg, paper: designed for a payload up to 0.5 kg, held at the hand's centre of mass

tendons:
  # DESIGN.md §2 (paper numbering), quadrant signs of (x, y): +x palm (flexion), +y thumb (radial)
  quadrants:
    tendon_1: [-1, 1]      # radial + extension
    tendon_2: [1, 1]       # radial + flexion
    tendon_3: [0, 0]       # central
    tendon_4: [-1, -1]     # ulnar + extension
    tendon_5: [1, -1]      # ulnar + flexion
  # offset of tendon i = peripheral_radius * quadrant / sqrt(2) (the diagonal), the central one on the axis

model:
  strains: [kx, ky, nz]    # bending about x and y, and stretch: the tendons compress the springs noticeably.
                           # Torsion and shear are left out: no tendon excites them and the discs resist them.
  order: {kx: 2, ky: 2, nz: 0}   # Legendre orders (degrees 0..order): n_dof = 3 + 3 + 1 = 7
  n_gauss: 6               # Gauss points; with the 3 interior disc stations the grid has 11 nodes
  gravity: [0.0, 0.0, -9.81]     # m/s², ASSUMED pose: forearm vertical, hand up (the test-rig pose)
  damping_time: 0.05       # s, ASSUMED Kelvin–Voigt time constant of the springs and rubbing discs (D = t_d K)

motors:
  driven_tendons: [tendon_1, tendon_2, tendon_4, tendon_5]   # motor_1..motor_4 (DESIGN.md §2)
  step_angle: 0.031415926535897934   # rad, 1.8° full step (Table I)
  microsteps: 32           # DM542 setting: its DIP switches must be set to 6400 pulses/rev (firmware config.h
                           # MICROSTEPS_PER_REV = 6400; the driver refuses a firmware that reports another).
                           # Every microstep rings the wrist's ~6 Hz tendon mode (bench/bench_mode.py), so the
                           # step size sets the rate error's floor. Measured through the simulated graph
                           # (computed torque, nominal smooth motions): 8 -> 16 took the rate RMSE from 0.380 to
                           # 0.222 deg/s (before SET_MOTION_FINE); 16 -> 32 from 0.131 to 0.093 deg/s, angle
                           # 0.018 -> 0.017 deg (graph subset, BENCHMARKS.md). 32 needs 6112 steps/s at
                           # max_speed 6 rad/s, inside the firmware's MAX_STEP_RATE 10000 (firmware 1.5.0: 5000
                           # before); 64 would need 12223, and max_speed cannot drop: the 50 deg in 2 s motions
                           # need close to 6 rad/s of the spools.
  max_torque: 0.35         # N·m (Table I)
  spool_radius: 0.008      # m, ASSUMED spool on the motor shaft: 0.35 N·m / 8 mm = 43.75 N maximum tension
  max_speed: 6.0           # rad/s, ASSUMED usable stepper speed under load
  tendon_stiffness: 3000.0 # N/m, ASSUMED braided line of ~0.3 m free length (EA ≈ 900 N)
  pretension: 2.0          # N, keeps every tendon taut
