"""ament_python package flatservo_sim; also installs with plain pip (pip install src/flatservo_sim)."""
from setuptools import find_packages, setup

PACKAGE = "flatservo_sim"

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
        "plant_node = flatservo_sim.plant_node:main",
    ]},
    zip_safe=True,
    maintainer="flatservo maintainers",
    maintainer_email="maintainers@flatservo.invalid",
    description="The plant of flatservo and its in-process twin: quadrotor (eq. 1-2) and car (eq. 36-38) models, the plant node "
                "(wind, look-alike traffic, command guard) and the in-process closed-loop simulator.",
    license="Apache-2.0",
    python_requires=">=3.10",
)
