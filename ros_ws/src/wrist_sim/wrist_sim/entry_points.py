"""The package's node executables (setup.py console_scripts): see ``wrist_model.process``."""

from wrist_model.process import start


def sim_node() -> None:
    start("wrist_sim.sim_node:main")
