from glob import glob

from setuptools import find_packages, setup

package_name = "wrist_model"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools", "numpy", "scipy", "pyyaml"],
    zip_safe=True,
    maintainer="Wrist developers",
    maintainer_email="wrist-dev@example.com",
    description="GVS Cosserat-rod model of the soft continuum wrist (ROS-free library) and its service node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "model_node = wrist_model.entry_points:model_node",
            "wrist-model = wrist_model.cli:main",
        ],
    },
)
