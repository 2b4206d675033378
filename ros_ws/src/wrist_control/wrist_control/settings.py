"""The controller node's parameters (ROS-free): the specs, the rules between them, and where their defaults
live.

The node declares these (wrist_parameters); the tuning tool and the benchmarks read the same YAML through them.
"""

from __future__ import annotations

from pathlib import Path

from wrist_parameters.specs import ParameterSpec, ordered

from .loop import MODES

GAINS = {"minimum": 0.0, "maximum": 1e6, "length": 2}
SPECS = (
    ParameterSpec("mode", "control law", kind="string", choices=MODES),
    ParameterSpec("rate", "control loop rate", minimum=1.0, maximum=1000.0, unit="Hz", read_only=True),
    ParameterSpec(
        "wrist_config", "wrist model YAML; empty = wrist_model's default", kind="string", read_only=True
    ),
    ParameterSpec(
        "kp", "computed-torque proportional gains per joint", kind="float_array", unit="1/s^2", **GAINS
    ),
    ParameterSpec(
        "ki", "computed-torque integral gains per joint", kind="float_array", unit="1/s^3", **GAINS
    ),
    ParameterSpec(
        "kd", "computed-torque derivative gains per joint", kind="float_array", unit="1/s", **GAINS
    ),
    ParameterSpec("pid_kp", "kinematic PID proportional gains", kind="float_array", **GAINS),
    ParameterSpec("pid_ki", "kinematic PID integral gains", kind="float_array", unit="1/s", **GAINS),
    ParameterSpec("pid_kd", "kinematic PID derivative gains", kind="float_array", unit="s", **GAINS),
    ParameterSpec(
        "integral_limit",
        "anti-windup bound of the computed-torque error integral",
        minimum=1e-6,
        maximum=10.0,
        unit="rad*s",
    ),
    ParameterSpec(
        "pid_integral_limit",
        "anti-windup bound of the kinematic PID's error integral",
        minimum=1e-6,
        maximum=10.0,
        unit="rad*s",
    ),
    ParameterSpec(
        "feedback_notch_frequency",
        "computed torque: notch on the feedback error at the wrist's tendon mode; 0 = none",
        minimum=0.0,
        maximum=500.0,
        unit="Hz",
    ),
    ParameterSpec(
        "feedback_notch_damping",
        "computed torque: the notch's damping ratio (its -3 dB band is 2 x this x the frequency wide)",
        minimum=0.01,
        maximum=10.0,
    ),
    ParameterSpec(
        "min_tension", "pretension, lowest commanded tension", minimum=0.0, maximum=100.0, unit="N"
    ),
    ParameterSpec("max_tension", "highest commanded tension", minimum=0.1, maximum=200.0, unit="N"),
    ParameterSpec(
        "max_rate",
        "governor: fastest desired joint rate (a faster reference is slowed to it)",
        minimum=0.01,
        maximum=100.0,
        unit="rad/s",
    ),
    ParameterSpec(
        "max_acceleration",
        "governor: largest desired joint acceleration",
        minimum=0.1,
        maximum=10000.0,
        unit="rad/s^2",
    ),
    ParameterSpec(
        "adaptation", "estimate the rig's spring rate and payload online (computed torque)", kind="bool"
    ),
    ParameterSpec(
        "adaptation_memory",
        "forgetting time of the adaptation's recursive least squares",
        minimum=0.1,
        maximum=1e6,
        unit="s",
    ),
    ParameterSpec(
        "adaptation_smoothing",
        "time the law takes to put a new adaptation estimate in force (two lags of half this); 0 = at once",
        minimum=0.0,
        maximum=100.0,
        unit="s",
    ),
    ParameterSpec(
        "feedback_prediction",
        "carry each joint state from its stamp to now: along the desired motion, its measured rate, or not",
        kind="string",
        choices=("desired", "measured", "none"),
    ),
    ParameterSpec(
        "estimator",
        "fuse the camera's joint states with the spools' positions (wrist/tendon_state) through the model",
        kind="bool",
    ),
    ParameterSpec(
        "estimator_camera_std", "estimator: one image's angle noise", minimum=1e-7, maximum=1.0, unit="rad"
    ),
    ParameterSpec(
        "estimator_motor_std",
        "estimator: noise of the angles the spools give (microsteps, linearisation)",
        minimum=1e-7,
        maximum=1.0,
        unit="rad",
    ),
    ParameterSpec(
        "estimator_acceleration_density",
        "estimator: spectral density of the accelerations its constant-rate model does not know",
        minimum=1e-9,
        maximum=1e6,
        unit="rad^2/s^3",
    ),
    ParameterSpec(
        "estimator_bias_density",
        "estimator: spectral density of the drift between the spools' picture and the wrist (stretch)",
        minimum=1e-12,
        maximum=1.0,
        unit="rad^2/s",
    ),
    ParameterSpec(
        "estimator_gate",
        "estimator: a camera angle farther from the prediction than this many standard deviations is refused",
        minimum=1.0,
        maximum=100.0,
    ),
    ParameterSpec(
        "actuation_timeout",
        "motor-state age (the driver's) beyond which the commands count as not reaching the motors; 0 = never",
        minimum=0.0,
        maximum=10.0,
        unit="s",
    ),
    ParameterSpec(
        "feedback_timeout",
        "joint-state age that puts the loop on hold",
        minimum=0.001,
        maximum=10.0,
        unit="s",
    ),
)


#: What must hold between them (a change that breaks one is refused with its reason, nothing changes).
def _notch_below_nyquist(values) -> str | None:
    frequency, rate = values["feedback_notch_frequency"], values["rate"]
    if frequency == 0.0 or frequency < rate / 2.0:
        return None
    return (
        f"feedback_notch_frequency ({frequency} Hz) must be 0 or below half the loop rate ({rate / 2.0} Hz)"
    )


RULES = (ordered("min_tension", "max_tension", unit="N"), _notch_below_nyquist)


def default_params_path() -> Path:
    """The package's config/wrist_control.yaml (source tree or symlink install, else the share directory)."""
    here = Path(__file__).resolve().parent.parent / "config" / "wrist_control.yaml"
    if here.is_file():
        return here
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("wrist_control")) / "config" / "wrist_control.yaml"
