"""ament_python package flatservo_bringup; also installs with plain pip (pip install src/flatservo_bringup)."""
from setuptools import find_packages, setup

PACKAGE = "flatservo_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="flatservo maintainers",
    maintainer_email="maintainers@flatservo.invalid",
    description="Bring-up of flatservo: the graph's process layouts and node parameters (from the scenario), starting, "
                "supervising and stopping the node processes, onboard and ground on two network namespaces, and the end-of-run "
                "report; scripts/run_graph.py is its command line.",
    license="Apache-2.0",
    python_requires=">=3.10",
)
