"""realant_edu: learn real-world robot RL on RealAnt, in simulation, on a virtual robot, and on the real one."""

__version__ = "0.1.0"
