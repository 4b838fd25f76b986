import os
import pathlib

import numpy as np
import pytest

ARTIFACTS = pathlib.Path(os.environ.get("DMFLAB_ARTIFACTS", pathlib.Path(__file__).resolve().parents[1] / "artifacts"))


@pytest.fixture(scope="session")
def artifacts_dir():
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))
