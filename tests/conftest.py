import numpy as np
import pytest

from slosh_cli.core.liquid.model import LiquidModel


@pytest.fixture
def glass() -> LiquidModel:
    """The paper's glass of milk (tank theory: R = 35 mm, h = 80 mm)."""
    return LiquidModel(omega_n=22.7, xi=0.008)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def invoke(*args):
    """Run the slosh CLI in-process; returns click's Result (exit_code, stdout, stderr)."""
    from click.testing import CliRunner

    from slosh_cli.cli.main import main

    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)
