import xml.etree.ElementTree as ET

import numpy as np
import pybullet as p

from hexa_gym.envs.tilted_hexarotor import URDF_PATH, TiltedHexarotorEnv
from hexa_gym.model.params import HexarotorParams


def test_urdf_inertial_equals_default_params():
    params = HexarotorParams()
    inertial = ET.parse(URDF_PATH).getroot().find("link/inertial")
    assert float(inertial.find("mass").get("value")) == params.mass
    I = inertial.find("inertia")
    np.testing.assert_allclose([float(I.get(k)) for k in ("ixx", "iyy", "izz")], params.inertia)
    np.testing.assert_allclose([float(I.get(k)) for k in ("ixy", "ixz", "iyz")], 0.0)


def test_engine_mass_and_inertia_come_from_params():
    params = HexarotorParams(mass=2.5, inertia=(0.04, 0.05, 0.11))
    env = TiltedHexarotorEnv(params=params)
    info = p.getDynamicsInfo(env._body, -1, physicsClientId=env.client_id)
    np.testing.assert_allclose(info[0], 2.5)
    np.testing.assert_allclose(info[2], (0.04, 0.05, 0.11))
    env.close()
