"""REMUS 100 model: rotation (17) against scipy, model (18) against its formula, the coupled
plant's structure, and the fin-sign trap."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from auvlab.model.vehicle import (
    CoupledPlant,
    NominalModel,
    body_to_inertial,
    kinematics,
    make_plant,
    propeller_speed,
)
from auvlab.settings.scenario import PlantSettings, Remus100

RNG = np.random.default_rng(7)


@pytest.mark.parametrize("theta,psi", [(0.0, 0.0), (0.3, -1.2), (-0.7, 2.9), (1.2, -3.0)])
def test_J1_is_the_zyx_rotation_with_zero_roll(theta, psi):
    expected = Rotation.from_euler("ZYX", [psi, theta, 0.0]).as_matrix()
    assert np.allclose(np.array(body_to_inertial(theta, psi)), expected, atol=1e-14)


def test_kinematics_adds_wave_velocity_and_maps_yaw_rate():
    theta, psi = 0.2, 0.9
    nu = np.array([1.1, 0.05, -0.03])
    wave = (0.1, -0.2, 0.05)
    rates = kinematics(theta, psi, *nu, 0.02, 0.04, wave)
    R = Rotation.from_euler("ZYX", [psi, theta, 0.0]).as_matrix()
    assert np.allclose(rates[:3], R @ nu + np.array(wave), atol=1e-14)
    assert rates[3] == 0.02
    assert rates[4] == pytest.approx(0.04 / math.cos(theta))


def test_nominal_model_is_equation_18():
    v = Remus100()
    model = NominalModel.from_vehicle(v, u_rd=1.0)
    u, vv, w, q, r, th = 0.9, 0.05, -0.04, 0.03, -0.02, 0.1
    X, ds, dr = 4.0, 0.1, -0.15
    acc = model.accelerations(u, vv, w, q, r, th, X, ds, dr)
    mu = v.mass - v.X_udot
    Iy, Iz = v.I_yy - v.M_qdot, v.I_zz - v.N_rdot
    expected = (
        (v.X_uu * abs(u)) * u / mu + X / mu,
        (v.Y_uv * 1.0 + v.Y_vv * abs(vv)) * vv / (v.mass - v.Y_vdot),
        (v.Z_uw * 1.0 + v.Z_ww * abs(w)) * w / (v.mass - v.Z_wdot),
        ((v.M_uq + v.M_qq * abs(q)) * q - v.z_g * v.weight * math.sin(th)
         + v.M_uuds * u * u * ds) / Iy,
        ((v.N_ur + v.N_rr * abs(r)) * r + v.N_uudr * u * u * dr) / Iz,
    )
    assert np.allclose(acc, expected, rtol=1e-13)


def test_coupled_plant_mass_matrix_is_symmetric_positive_definite():
    M = CoupledPlant(Remus100()).mass_matrix
    assert np.allclose(M, M.T)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_coupled_plant_accelerations_solve_the_mass_matrix_system():
    plant = CoupledPlant(Remus100(), PlantSettings(hydro_scale=1.3))
    for _ in range(20):
        state = RNG.normal(0, [0.3, 0.1, 0.1, 0.1, 0.1, 0.3]) + [1.0, 0, 0, 0, 0, 0]
        X, ds, dr = RNG.uniform(0, 10), RNG.uniform(-0.3, 0.3), RNG.uniform(-0.3, 0.3)
        f = np.array(plant.forces(*state, X, ds, dr))
        acc = np.array(plant.accelerations(*state, X, ds, dr))
        assert np.allclose(acc, np.linalg.solve(plant.mass_matrix, f), rtol=1e-10, atol=1e-12)


def test_straight_level_motion_stays_in_the_vertical_symmetry_plane():
    # at theta = 0 with centred fins and no sway/heave/rates, nothing excites sway or yaw;
    # only the surge deceleration couples into pitch through m z_g (CG below the CB)
    v = Remus100()
    plant = CoupledPlant(v)
    acc = plant.accelerations(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert acc[0] < 0  # unpowered: drag decelerates
    assert acc[1] == 0.0 and acc[4] == 0.0
    assert acc[3] > 0  # decelerating, the low CG swings forward: nose up
    # at the trim thrust (drag balanced) the vehicle flies straight and level
    trim = plant.accelerations(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -v.X_uu, 0.0, 0.0)
    assert trim == pytest.approx((0.0,) * 5, abs=1e-15)


@pytest.mark.parametrize("model", ["coupled", "nominal"])
def test_fin_moment_signs_agree_between_plant_and_controller_model(model):
    """The laws divide by k_delta: a plant whose fin moment has the other sign diverges."""
    v = Remus100()
    plant = make_plant(v, PlantSettings(model=model), 1.0)
    nominal = NominalModel.from_vehicle(v, 1.0)
    base = plant.accelerations(1.0, 0, 0, 0, 0, 0.0, 2.0, 0.0, 0.0)
    pitch = plant.accelerations(1.0, 0, 0, 0, 0, 0.0, 2.0, 0.1, 0.0)
    yaw = plant.accelerations(1.0, 0, 0, 0, 0, 0.0, 2.0, 0.0, 0.1)
    assert np.sign(pitch[3] - base[3]) == np.sign(nominal.F_M * nominal.fin_gain_pitch(1.0))
    assert np.sign(yaw[4] - base[4]) == np.sign(nominal.F_N * nominal.fin_gain_yaw(1.0))
    assert nominal.fin_gain_pitch(1.0) < 0 and nominal.fin_gain_yaw(1.0) < 0


def test_hydro_scale_scales_nominal_plant_damping():
    v = Remus100()
    a1 = make_plant(v, PlantSettings(model="nominal", hydro_scale=1.0), 1.0)
    a2 = make_plant(v, PlantSettings(model="nominal", hydro_scale=2.0), 1.0)
    assert a2.accelerations(1.0, 0, 0, 0, 0, 0, 0, 0, 0)[0] == pytest.approx(
        2.0 * a1.accelerations(1.0, 0, 0, 0, 0, 0, 0, 0, 0)[0])


def test_propeller_speed_inverts_the_thrust_law_47():
    v = Remus100()
    assert propeller_speed(v.max_thrust, v) == pytest.approx(v.max_rpm)
    n = 600.0 / 60.0
    X = v.thrust_coefficient * v.water_density * v.prop_diameter**4 * n * n
    assert propeller_speed(X, v) == pytest.approx(600.0)
    assert propeller_speed(-1.0, v) == 0.0


def test_coupled_plant_forces_at_one_state_by_hand():
    """Prestero's 5-DOF right-hand side written out term by term for one state."""
    v = Remus100()
    plant = CoupledPlant(v)
    u, vv, w, q, r, th, X, ds, dr = 1.2, 0.1, -0.05, 0.04, -0.03, 0.2, 5.0, 0.1, -0.2
    m, zg, W, B = v.mass, v.z_g, v.weight, v.buoyancy
    Xh = (v.X_uu * u * abs(u) + v.X_wq * w * q + v.X_qq * q * q + v.X_vr * vv * r
          + v.X_rr * r * r - (W - B) * math.sin(th) + X + m * (vv * r - w * q))
    Yh = (v.Y_vv * vv * abs(vv) + v.Y_rr * r * abs(r) + v.Y_uv * u * vv + v.Y_ur * u * r
          + v.Y_uudr * u * u * dr - m * (u * r + zg * q * r))
    Zh = (v.Z_ww * w * abs(w) + v.Z_qq * q * abs(q) + v.Z_uw * u * w + v.Z_uq * u * q
          + v.Z_uuds * u * u * ds + (W - B) * math.cos(th) + m * (u * q + zg * q * q))
    Mh = (v.M_ww * w * abs(w) + v.M_qq * q * abs(q) + v.M_uw * u * w + v.M_uq * u * q
          + v.M_uuds * u * u * ds - zg * W * math.sin(th) + m * zg * (vv * r - w * q))
    Nh = (v.N_vv * vv * abs(vv) + v.N_rr * r * abs(r) + v.N_uv * u * vv + v.N_ur * u * r
          + v.N_uudr * u * u * dr)
    assert plant.forces(u, vv, w, q, r, th, X, ds, dr) == pytest.approx(
        (Xh, Yh, Zh, Mh, Nh), rel=1e-13)
    # the numbers themselves, for the record: surge drag and thrust nearly balance here
    assert Xh == pytest.approx(-1.62 * 1.44 - 35.5 * -0.002 - 1.93 * 0.0016 + 35.5 * -0.003
                               - 1.93 * 0.0009 + 5.0 + 30.48 * (-0.003 + 0.002), rel=1e-12)
