from setuptools import find_packages, setup

package_name = "wrist_parameters"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools", "pyyaml"],
    zip_safe=True,
    maintainer="Wrist developers",
    maintainer_email="wrist-dev@example.com",
    description=(
        "Node parameters as data: specs, their YAML defaults, cross-parameter rules, and the batch "
        "protocol (validate the whole candidate, build, then apply) every node of the wrist uses."
    ),
    license="Apache-2.0",
)
