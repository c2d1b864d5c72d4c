"""The target car: kinematic model eq. 36 driven by wheel speeds (eq. 37 / eq. 38). No ROS.

The integrator lives with the scenario schema (flatservo_common.world.car_motion.Car), where the
scenario checks and the world generator use it too; the plant takes it from here.
"""
from flatservo_common.world.car_motion import Car

__all__ = ["Car"]
