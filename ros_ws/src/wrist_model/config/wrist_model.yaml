# Defaults of the wrist_model node (model_node). The node loads this installed file for its defaults;
# override with --params-file or -p. SI units and radians.
wrist_model:
  ros__parameters:
    # Wrist description (YAML, see config/wrist.yaml for every value and assumption). Empty: the package's
    # own config/wrist.yaml. Changing it at run time reloads the model; a file that does not load is refused.
    wrist_config: ""
    # Frame of the markers and poses (DESIGN.md §2: the centre of disc 1).
    base_frame: wrist_base
    # Period of /wrist_model/markers (s): discs, backbone and tendons of the last computed configuration.
    markers_period: 0.5
    # Period of /diagnostics (s); at least 1 Hz.
    diagnostics_period: 0.5
    # Residual tolerance of the statics Newton solver, relative to the elastic force scale.
    statics_tolerance: 1.0e-10
    # Wall time (s) one statics request may take (a typical solve takes 1-3 ms, a hard one ~20 ms); beyond
    # it the answer is success=false saying how far the load stepping got.
    statics_time_budget: 0.25
    # Largest tendon tension (N) a request may carry. 0: the motors' stall tension in the wrist description,
    # motors.max_torque / motors.spool_radius (43.75 N by default): no motor can pull harder.
    max_tension: 0.0
    # Largest statics payload (kg). 0: twice the wrist description's design payload hand.max_payload (1 kg).
    max_payload_mass: 0.0
    # Not parameters, derived from the wrist description's geometry (wrist_model/service.py RequestLimits):
    # q (requests and statics results) must keep every disc rim's stretch nu +- |kappa| r within
    # [disc_thickness / pitch, 1 + disc_gap / pitch] (rims neither touching nor a gap more than doubled), and
    # no strain rate in qd may sweep that range faster than 1 ms.
