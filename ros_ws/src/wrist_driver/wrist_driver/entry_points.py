"""The package's node executables (setup.py console_scripts): the driver evaluates the model's statics once
at start (its mapping's zero lengths), so it starts like the model's other users: see ``wrist_model.process``."""

from wrist_model.process import start


def driver_node() -> None:
    start("wrist_driver.driver_node:main")
