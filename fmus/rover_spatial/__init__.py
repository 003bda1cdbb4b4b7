"""rover_spatial: the six-wheeled rocker-bogie rover in three dimensions (MuJoCo).

Modules
-------
spatial_model
    The rover in MuJoCo's model format: both sides of rover_planar's geometry and
    masses, the differential between the rockers.
spatial_multibody
    The MuJoCo model stepped with the wheel loads of the co-simulation interface.
linkage, drive, wheel_load
    Shared with rover_planar (one file each in fmus/common): the side's geometry, the
    motors, the wheel load inside a communication step.
"""
