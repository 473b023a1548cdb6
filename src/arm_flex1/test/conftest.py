"""What flex1's parameter schemas are held to: the parameter reference users read, docs/parameters.md."""
import pytest
from parameter_reference import check_against_reference


@pytest.fixture
def parameter_reference():
    return check_against_reference
