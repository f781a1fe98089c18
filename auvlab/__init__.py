"""auvlab: plan a path for an underactuated AUV and follow it, stage by stage.

Rebuilds Path Planning under Constraints and Path Following Control of Autonomous
Underwater Vehicle with Dynamical Uncertainties and Wave Disturbances (J. Intell. Robot.
Syst., 2020): IPSO-SP planning, the REMUS 100 model, a virtual target with a disturbance
observer, LTV-MPC guidance, adaptive dynamical sliding-mode control, LOS guidance, waves.
"""

__version__ = "0.1.0"
