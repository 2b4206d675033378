from glob import glob

from setuptools import find_packages, setup

package_name = "wrist_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Wrist developers",
    maintainer_email="wrist-dev@example.com",
    description=(
        "The simulated rig: plant dynamics, firmware emulation on a pseudo-terminal, camera "
        "rendering and /clock."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim_node = wrist_sim.entry_points:sim_node",
        ],
    },
)
