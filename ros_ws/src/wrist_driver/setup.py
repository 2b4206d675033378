from glob import glob

from setuptools import find_packages, setup

package_name = "wrist_driver"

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
        "Serial protocol, stepper driver lifecycle node and Arduino Mega firmware "
        "for the wrist's tendon motors."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "driver_node = wrist_driver.entry_points:driver_node",
        ],
    },
)
