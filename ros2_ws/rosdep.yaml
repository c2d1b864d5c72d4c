# rosdep keys flatservo's package.xml files use that ros/rosdistro's rosdep/python.yaml does not define
# (checked against rosdistro at 2026-08-22: it has python3-rosbags-pip, but no key for the Python
# bindings of lz4 or mcap, nor for backports.zstd). Add this file to rosdep's sources once:
#   echo "yaml file://$PWD/ros2_ws/rosdep.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/50-flatservo.list
#   rosdep update && rosdep install --from-paths ros2_ws/src --ignore-src -y
# tests/test_package_deps.py checks that every key a package.xml declares is either upstream or here,
# and that the distribution it installs provides the module the code imports.
python3-lz4-pip:
  debian:
    pip:
      packages: [lz4]
  ubuntu:
    pip:
      packages: [lz4]
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
python3-backports-zstd-pip:
  debian:
    pip:
      packages: [backports.zstd]
  ubuntu:
    pip:
      packages: [backports.zstd]
# stonesoup (flatservo_vision.identity), added 2026-12-18 without a look at rosdistro (not reachable from
# here): if rosdistro has a key for it, use that one instead.
python3-stonesoup-pip:
  debian:
    pip:
      packages: [stonesoup]
  ubuntu:
    pip:
      packages: [stonesoup]
# numba (flatservo_common.jit, the compiled core), added 2026-12-24 without a look at rosdistro (not reachable
# from here; the distributions' python3-numba is older than the pinned 0.68.1): pip's.
python3-numba-pip:
  debian:
    pip:
      packages: [numba]
  ubuntu:
    pip:
      packages: [numba]
