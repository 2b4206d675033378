# Defaults of the wrist_driver node (driver_node). The node loads this installed file for its defaults;
# override with --params-file or -p. Units are SI and radians; steps are DM542 microsteps.
# Parameters marked [configure] are read by the configure transition: change them while unconfigured
# (the node refuses changes while configured, saying so). [start-up] ones are read once when the node starts.
wrist_driver:
  ros__parameters:
    # --- start-up ---------------------------------------------------------------------------------
    # [start-up] Run configure and activate by itself at start (graph runs, the simulated rig). Off by default
    # for rig safety: on the real rig an operator (or a supervisor) activates the motors deliberately through
    # /wrist_driver/change_state (lifecycle_msgs/srv/ChangeState).
    autostart: false
    # [start-up] Period of /diagnostics (s); at least 1 Hz.
    diagnostics_period: 0.5

    # --- serial link (PROTOCOL.md) ---------------------------------------------------------------
    # [configure] Serial device. Prefer the stable /dev/serial/by-id/ path: the driver reopens it by name
    # after the Mega re-enumerates, whatever ttyACM number it gets.
    port: /dev/serial/by-id/usb-Arduino__www.arduino.cc__0042_wrist-if00
    # [configure] Baud rate; must match the firmware's (firmware/src/config.h, 115200). Irrelevant on a pty.
    baud_rate: 115200
    # [configure] Time to wait for the reply to one request (s); a request is retried this often.
    reply_timeout: 0.05
    # [configure] Retransmissions of a request before the link counts as lost.
    max_retries: 3
    # [configure] How long configure keeps saying HELLO (s): opening the port resets the Mega and its
    # bootloader ignores the first ~1.5 s.
    handshake_timeout: 4.0
    # [configure] Pause between reconnection attempts while the device is gone (s).
    reconnect_period: 0.5
    # [configure] Status poll period (s) = /wrist/motor_state period. Each poll also feeds the watchdog.
    status_period: 0.02
    # [configure] Heartbeat period when there is nothing else to send (s); well inside the firmware's 200 ms
    # watchdog.
    heartbeat_period: 0.05
    # [configure] After a reconnect, carry on with the device's step counts if it is the same boot of the
    # firmware (HELLO_REPLY boot_id unchanged, uptime not gone back: its counters never stopped). Never onto
    # another boot: after a reboot (or with another board on the port) the counters restart at 0 while the
    # shafts may have moved, so the motors stay disabled and /diagnostics asks for a re-zero
    # (/wrist_driver/zero), whatever this says. false = treat every reconnect like a reboot (re-zero after
    # each). The name is historical: no old count is ever written onto a device (PROTOCOL.md, host recovery).
    restore_positions_after_reset: true

    # --- commands ---------------------------------------------------------------------------------
    # Commands older than this (header.stamp vs the node clock, s) are refused as stale; also the tolerance for
    # stamps in the future.
    command_timeout: 0.5
    # Diagnostics turn WARN when the last reply is older than this (s).
    ack_age_warn: 0.25

    # --- tendon <-> motor mapping (wrist_driver/mapping.py) --------------------------------------
    # [configure] Tendon (1..5) driven by each motor; DESIGN.md section 2: motors 1..4 drive tendons 1, 2, 4, 5.
    motor_tendons: [1, 2, 4, 5]
    # [configure] Spool radius on the motor shaft (m). Assumed: the paper gives none (a coupler per motor).
    spool_radius: 0.006
    # [configure] Microsteps per shaft revolution: 200 full steps (1.8 deg) x 8 (DM542 DIP switches). Must equal
    # what the firmware reports in its handshake, or configure fails.
    microsteps_per_rev: 1600
    # [configure] +1 if positive steps reel the tendon in, -1 if the motor is mounted the other way.
    motor_directions: [1, 1, 1, 1]
    # [configure] Step count of each motor at its zero (where the tendon has zero_lengths at zero_tension).
    zero_offset_steps: [0, 0, 0, 0]
    # [configure] Tendon length between base and tip discs at the zero (m): the straight wrist (4 gaps of 2 cm
    # plus discs; assumed 0.1 m, matching wrist_model's default rod length).
    zero_lengths: [0.1, 0.1, 0.1, 0.1]
    # [configure] Tension at the zero (N): the pretension the tendons were tightened to.
    zero_tension: 2.0
    # [configure] Tendon compliance (m/N): stretch per newton over the free length (L / EA). 0 = inextensible.
    tendon_compliance: 0.0
    # [configure] Spool travel limits (rad); commands beyond them are refused, not clipped. +-1.5 turns =
    # +-57 mm of cable at 6 mm radius, well beyond the +-50 deg wrist range.
    travel_min: -9.42477796
    travel_max: 9.42477796
    # [configure] Shaft speed limit (rad/s): 2 rev/s, where a 0.35 N m stepper still has most of its torque.
    # A command's velocity feedforward (its length_rates / tension_rates) beyond it is limited to it and
    # counted (commands_feedforward_limited in /diagnostics), not refused.
    max_speed: 12.5663706
    # [configure] Shaft acceleration limit (rad/s^2).
    max_acceleration: 125.663706
