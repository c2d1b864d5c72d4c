"""ament_python package flatservo_experiments; also installs with plain pip (pip install src/flatservo_experiments)."""
from setuptools import find_packages, setup

PACKAGE = "flatservo_experiments"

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
    description="Experiments of flatservo: evaluation of a run, summaries, latency timing, figures, sweeps and their reports, "
                "and video of a recorded run.",
    license="Apache-2.0",
    python_requires=">=3.10",
)
