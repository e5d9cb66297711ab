"""Simulated RealAnt bodies: MuJoCo and PyBullet backends built from :mod:`realant_edu.robot`."""
