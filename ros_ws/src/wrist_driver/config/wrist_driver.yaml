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
    # [configure] What paces the STATUS polls that become /wrist/motor_state (each poll also feeds the
    # firmware watchdog):
    #   node: a timer on the node's clock asks the I/O thread for one poll every status_period, and its reply
    #         is published stamped with the node time it was asked at: one motor state per poll, its stamp
    #         when the device was asked (within one exchange, <= 6 ms at 115200 Bd: a command in flight, then
    #         the poll). On the simulated rig (sim time, lockstep) that is exactly the emulated device's state
    #         at that sim time. The I/O thread polls by itself only when no STATUS went out for
    #         heartbeat_period (instead of a heartbeat: the device stays supervised while the node clock
    #         stands still); those replies are never published.
    #   wall: the I/O thread polls every status_period of wall time, and a node-clock timer republishes the
    #         newest reply stamped with the node time then (up to a period after it was read).
    status_clock: node
    # [configure] Status poll period (s) = /wrist/motor_state period, on the clock status_clock names. Not
    # below 0.02 on the real board: at 115200 Bd a STATUS exchange is 6.0 ms of the link and a SET_MOTION
    # 4.7 ms (bench/driver.md), so the controller's 100 Hz commands and 50 Hz polls keep it 77 % busy, and
    # 100 Hz polls would need 107 %. The simulated rig's pty has no baud rate: the sim graph polls at its
    # clock's 0.01 s.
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
    # [start-up] The wrist description (wrist_model's format) the mapping comes from; "" = wrist_model's
    # config/wrist.yaml, the file the controller, the tracker, the model and the sim read. Read-only.
    wrist_config: ""
    # Not in this file: motor_tendons, spool_radius, microsteps_per_rev, zero_lengths, zero_tension,
    # tendon_compliance, max_speed and motor_torque describe the wrist's hardware, so their defaults are
    # derived from wrist_config at start (wrist_model.transmission; the zero lengths from the model's statics
    # at the pretension), never copied: `ros2 param get` shows them. [configure] An override (params file,
    # -p) still wins; the driver names each one that disagrees with the description (WARN at start,
    # mapping_overrides in /diagnostics).
    # [configure] +1 if positive steps reel the tendon in, -1 if the motor is mounted the other way.
    motor_directions: [1, 1, 1, 1]
    # [configure] Step count of each motor at its zero (where the tendon has zero_lengths at zero_tension).
    zero_offset_steps: [0, 0, 0, 0]
    # [configure] Spool travel limits (rad); commands beyond them are refused, not clipped. +-1.5 turns:
    # +-2 pi x 1.5 x spool_radius of cable (+-75 mm on wrist.yaml's 8 mm spools), well beyond the +-50 deg
    # wrist range.
    travel_min: -9.42477796
    travel_max: 9.42477796
    # [configure] Shaft acceleration limit (rad/s^2): max_speed reached within 0.05 s (with wrist.yaml's
    # 6 rad/s).
    max_acceleration: 125.663706

    # --- command envelope (wrist_driver/commands.py, supervision.py) ---------------------------------
    # What a TendonCommand may ask, from the wrist description (wrist_model config/wrist.yaml) and the motors
    # (Table I); a command outside is refused, counted by reason (refused_tension, refused_length,
    # refused_travel), never clipped. Lengths are checked at the command and 50 ms ahead along its rates.
    # The largest tension a command may ask is motor_torque / spool_radius (both from the description: 0.35
    # N m / 8 mm = 43.75 N); beyond it the motor stalls. Negative tensions are refused too (tendons only pull).
    # [configure] How far a driven tendon may be commanded below (shortening) or above (lengthening) its
    # zero length (m). The statics of the wrist description over every combination of 0..43.75 N on the
    # four motors (within the +-50 deg range or not) make a tendon at most 80.5 mm shorter than at the 2 N
    # zero (86.8 mm with the 0.5 kg payload: three tendons at the motors' limit pull the fourth in): shorter
    # is a length no tension the motors hold reaches, and the motor stalls trying (the spool travel, +-75 mm
    # at 8 mm, is the tighter bound here). They make it at most 30.8 mm longer (39.7 mm with the payload: the
    # outside of a bend); a tendon paid out further only goes slack, which stalls nothing, and the kinematic
    # PID baseline (wrist_control) holds its 50 deg poses by overshooting its kinematic angle, paying the
    # outside tendons out by up to 45 mm (measured over make demo's study): 60 mm leaves it 15 mm. These
    # four length limits are margins chosen over the description's statics and the controllers' behaviour,
    # not derived at start (that takes a search over tension combinations): wrist_driver's
    # test/test_driver_wrist_description.py checks the description's statics against them.
    tendon_shortening_limit: 0.09
    tendon_lengthening_limit: 0.06
    # [configure] The same for the mean of the four driven tendons' lengths (m): the four sit at the corners
    # of a square around the axis, so a bend shortens some and lengthens the opposite ones by as much and the
    # mean is the length of the axis, which only compression changes. All four at 43.75 N compress it by
    # 53.4 mm (with or without payload): a shorter mean is a stall, and four tendons reeled in 70 mm
    # together (issue 13: every motor stalled at 43.75 N) are refused here. All four slack (0 N) let it
    # extend 2.6 mm; a longer mean is slack paid out, which stalls nothing: 30 mm of it allowed (the
    # controllers' commands stay within 0.5 mm over make demo's study).
    backbone_shortening_limit: 0.056
    backbone_lengthening_limit: 0.03
    # [configure] No accepted command for this long (s) while active: the driver holds the motors where
    # they are (SET_MOTION to the last positions read, zero velocity), counts it (command_watchdog_holds),
    # /diagnostics goes WARN "no command for X s (holding)", and the commanding publisher is released (a
    # command from another publisher is refused while one commands: refused_second_source). 0.1 s = 10 of
    # the controller's 10 ms periods. On the node's clock, the one the commands are stamped on: sim time
    # under the simulated rig, where the lockstep may hold /clock still (paused: nothing is due, nothing
    # trips).
    command_watchdog: 0.1
    # [configure] Rate limit: between two consecutive commands (by their stamps) a spool may move at most
    # command_speed_factor x max_speed; a target further away is moved only that far toward it and counted
    # (commands_rate_limited; the first command after activation, a hold or a re-zero is not limited: the
    # firmware ramps to it). Not 1: the motors cannot follow faster than max_speed anyway, and the
    # controller's governed steps ask more of wrist.yaml's 6 rad/s spools (9.0 rad/s over make demo's study
    # in process, 12.0 rad/s through the sim graph with the tracker's noise; their velocities are limited
    # to max_speed and counted as commands_feedforward_limited): limiting those would change nothing the
    # motors do. 3: what it stops is a jump, a target no motor reaches in the time the stamps allow (0 -> 50 deg in
    # 10 ms asks some 300 rad/s; the controller's adaptation, updating its model, moves every length by
    # 4.6 mm in one 10 ms tick on the mismatched rig: 57 rad/s, limited and counted).
    command_speed_factor: 3.0
    # [configure] A spool's step target moves only once its commanded angle is more than 0.5 + this many
    # microsteps from it (0: plain rounding). Plain rounding chattered: in make demo's 3 s holds each motor's
    # target changed 9-26 times, mostly one step back and forth as the feedback's noise moved the command across a
    # half step, and every step rings the wrist on its elastic tendons (6-7 Hz). At 16 microsteps 0.3 about
    # halved those changes; through the graph (computed torque, nominal) it took the smooth motions' rate RMSE
    # 0.204 -> 0.191 deg/s (angle 0.020 -> 0.021 deg) and the steps' SSE 0.010-0.014 -> 0.007-0.013 deg; 0.6
    # left more error there (SSE 0.014 deg). At 32 microsteps (half the cable per step) 0.6 is about the band
    # 0.3 was: graph subset, computed torque, nominal smooth motions, seeds 0-2: rate RMSE 0.084 (0.3) ->
    # 0.078 (0.6) -> 0.083 deg/s (0.9), SSE 0.011 deg at each, angle 0.017 deg.
    step_hysteresis: 0.6
