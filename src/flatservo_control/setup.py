"""ament_python package flatservo_control; also installs with plain pip (pip install src/flatservo_control)."""
import re
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "flatservo_control"
DESCRIPTION = " ".join(re.search(r"<description>(.*?)</description>", (Path(__file__).parent / "package.xml").read_text(),
                                      re.S).group(1).split())  # the one description: package.xml's

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    entry_points={"console_scripts": [
        "ibvs_node = flatservo_control.ibvs_node:main",
        "controller_node = flatservo_control.controller_node:main",
    ]},
    zip_safe=True,
    maintainer="flatservo maintainers",
    maintainer_email="maintainers@flatservo.invalid",
    description=DESCRIPTION,
    license="Apache-2.0",
    python_requires=">=3.10",
)
