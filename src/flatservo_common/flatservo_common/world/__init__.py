"""The world a run happens in, as plain data and models (no ROS): the scenario schema (scenario), the car
and its target (car_model), wheel-speed profiles (profiles), wind (wind), occluders and camera faults
(occlusion), the vehicle parameters (vehicle) and the altitude geofence (geofence)."""
