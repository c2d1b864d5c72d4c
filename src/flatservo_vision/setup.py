"""ament_python package flatservo_vision; also installs with plain pip (pip install src/flatservo_vision)."""
from setuptools import find_packages, setup

PACKAGE = "flatservo_vision"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    entry_points={"console_scripts": [
        "camera_node = flatservo_vision.camera_node:main",
        "detector_node = flatservo_vision.detector_node:main",
    ]},
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="flatservo maintainers",
    maintainer_email="maintainers@flatservo.invalid",
    description="Camera geometry for flatservo: gimbaled down-facing pinhole camera (eq. 8), projection, CameraInfo fields.",
    license="Apache-2.0",
    python_requires=">=3.10",
)
