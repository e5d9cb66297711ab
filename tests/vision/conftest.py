import pytest

from realant_edu.robot import standing_joint_angles


@pytest.fixture
def joint_angles():
    """Standing: hips 0, ankles at the stand angle (rad)."""
    return standing_joint_angles()
