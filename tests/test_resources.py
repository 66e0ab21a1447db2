"""The shipped URDFs are found and load as robots."""

from __future__ import annotations

import pytest

from pinflex.exceptions import ConfigError
from pinflex.resources import urdf_path
from pinflex.rigid.model import RobotModel


def test_shipped_urdfs_load():
    """The shipped URDFs load with their closures, actuators and flexible links."""
    delta = RobotModel.from_file(urdf_path())
    assert delta.n_constraints == 18 and len(delta.actuated) == 3
    pair = RobotModel.from_file(urdf_path("link_pair.urdf"))
    assert len(pair.extension.flexible_links) == 1


def test_unknown_urdf_names_the_shipped_ones():
    """An unknown shipped URDF name is refused, listing the shipped ones."""
    with pytest.raises(ConfigError, match="no shipped URDF named 'nope.urdf'.*linear_delta.urdf"):
        urdf_path("nope.urdf")
