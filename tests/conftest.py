import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(scope="session")
def spec():
    from armpose.model.spec import load_model

    return load_model()


@pytest.fixture(scope="session")
def armpose_solver():
    from armpose import ArmPose

    return ArmPose()
