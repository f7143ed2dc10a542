"""The hardware layer (vhip_wbc.sim.hardware) and push profiles: validation, exact oracles
of each part, and "no hardware: section, no change" (bit-identical results)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from vhip_wbc.cli import main
from vhip_wbc.constants import GRAVITY_MPS2
from vhip_wbc.exceptions import ScenarioError
from vhip_wbc.paths import SCENARIOS_DIR
from vhip_wbc.robot.model import load_robot
from vhip_wbc.scenario import load_scenario, parse_scenario
from vhip_wbc.sim.hardware import Actuator, Sensor, build_hardware, controller_robot, draw_parameters, streams
from vhip_wbc.sim.perturbations import ConstantForcePush, profile_scales
from vhip_wbc.spec import ActuationSpec, HardwareSpec, LinkErrorSpec, ModelErrorSpec, SensingSpec

SCENARIO = str(SCENARIOS_DIR / "valkyrie_rear_default.yaml")
BASE = {"robot": "valkyrie_scale", "controller": {"type": "default"}, "duration_s": 2.0,
        "push": {"direction_deg": 0, "normalized_impulse": 0.1, "duration_s": 0.15, "start_s": 0.5}}


def scenario(**extra):
    m = {**BASE, **extra}
    return parse_scenario(m, source="t.yaml")


# ------------------------------------------------------------------ validation


@pytest.mark.parametrize(("override", "field"), [
    ("hardware.sensing.joint_velocity_noise_radps=-0.1", "hardware.sensing.joint_velocity_noise_radps"),
    ("hardware.sensing.latency_ticks=1.5", "hardware.sensing.latency_ticks"),
    ("hardware.preset=atlas_hydro", "hardware.preset"),
    ("hardware.actuation.bandwidth_hz=0", "hardware.actuation.bandwidth_hz"),
    ("hardware.actuation.colomb_nm=1", "hardware.actuation.colomb_nm"),
    ("hardware.seed=-1", "hardware.seed"),
    ("hardware.model.links.nolink.mass_offset_kg=1", "hardware.model.links.nolink"),
    ("push.profile=square", "push.profile"),
    ("push.profile=samples", "push.profile"),
    ("push.profile_samples=[[0,1],[0.1,-2]]", "push.profile_samples"),
])
def test_bad_hardware_and_profile_input_is_one_line_exit_2(tmp_path, capsys, override, field):
    args = ["trial", SCENARIO, "--out", str(tmp_path / "runs"), "--set", override]
    if override.startswith("push.profile_samples"):
        args += ["--set", "push.profile=samples", "--set", "push.duration_s=null"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert f"{field}" in err, err
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("samples", [
    [[0.0, 0.0], [0.1, 0.0]],          # zero impulse
    [[0.0, -100.0], [0.1, -50.0]],     # negative impulse
    [[0.0, 10.0], [0.0, 20.0]],        # times not increasing
    [[-0.1, 10.0], [0.1, 20.0]],       # before the push
    [[0.0, 10.0]],                     # one sample
])
def test_profile_samples_must_integrate_to_a_positive_impulse(samples):
    push = {**BASE["push"], "profile": "samples", "profile_samples": samples}
    push.pop("duration_s")
    with pytest.raises(ScenarioError) as e:
        scenario(push=push)
    assert "push.profile_samples" in str(e.value)


def test_profile_csv(tmp_path):
    p = tmp_path / "f.csv"
    p.write_text("# a comment\nt_s,force_n\n0,0\n0.05,300\n0.1,100\n0.12,0\n")
    push = {k: v for k, v in BASE["push"].items() if k != "duration_s"}
    sc = scenario(push={**push, "profile": "samples", "profile_csv": str(p)})
    assert sc.push.duration_s == pytest.approx(0.12)
    assert sc.push.profile_samples[1] == (0.05, 300.0)
    with pytest.raises(ScenarioError, match="push.profile_csv"):
        scenario(push={**push, "profile": "samples", "profile_csv": str(tmp_path / "no.csv")})
    p.write_text("t_s,force_n\n0,0\n0.05,x\n")
    with pytest.raises(ScenarioError, match="push.profile_csv.*line 3"):
        scenario(push={**push, "profile": "samples", "profile_csv": str(p)})


def test_preset_values_and_own_keys_override():
    sc = scenario(hardware={"preset": "atlas_hydraulic", "actuation": {"stiction_nm": 12.0}})
    hw = sc.hardware
    assert hw.preset == "atlas_hydraulic" and hw.actuation.stiction_nm == 12.0
    assert hw.actuation.coulomb_nm == 2.0 and hw.sensing.latency_ticks == 3
    assert scenario(hardware={}).hardware == HardwareSpec()
    assert not HardwareSpec().enabled


# ------------------------------------------------------------------ push profiles


@pytest.mark.parametrize("profile", ["constant", "half_sine", "triangle", "samples"])
def test_profiles_apply_the_same_impulse(profile):
    robot = load_robot("valkyrie_scale")
    push = dict(BASE["push"])
    if profile == "samples":  # a Fig. 5-5-like rise and long tail
        push.pop("duration_s")
        push.update(profile_samples=[[0, 0], [0.04, 1.0], [0.08, 0.8], [0.2, 0.1], [0.25, 0]])
    push["profile"] = profile
    sc = scenario(push=push)
    p = ConstantForcePush(robot, sc.push)
    m = robot.mj_model
    dt = float(m.opt.timestep)
    p.extend_model(m, None)
    t = np.arange(0, 2.0, dt)
    forces = np.array([p.force_world_n(x) for x in t])
    impulse = forces.sum(axis=0) * dt
    expected = 0.1 * robot.total_mass_kg
    assert impulse[0] == pytest.approx(expected, rel=1e-9) and abs(impulse[1]) < 1e-9
    assert p.summary()["impulse_ns"] == pytest.approx(expected, rel=1e-9)
    peak = np.abs(forces[:, 0]).max() / (expected / sc.push.duration_s)
    want = {"constant": 1.0, "half_sine": math.pi / 2, "triangle": 2.0}.get(profile)
    if want is not None:
        assert peak == pytest.approx(want, rel=1e-2)  # step means of the shape


def test_profile_scales_mean_one():
    sc = scenario(push={**BASE["push"], "profile": "half_sine"})
    s = profile_scales(sc.push, 150, 0.001)
    assert s.mean() == pytest.approx(1.0, abs=1e-12) and s[0] < 0.02 and s[75] > 1.5


# ------------------------------------------------------------------ parts, exact oracles


class _Data:
    def __init__(self, nu, nv):
        self.ctrl = np.zeros(nu)
        self.qvel = np.zeros(nv)


def test_actuator_delay_and_first_order_lag():
    robot = load_robot("valkyrie_scale")
    nj = robot.n_joints
    spec = ActuationSpec(delay_ticks=2, bandwidth_hz=10.0)
    act = Actuator(spec, robot, 2, 0.001, streams(0)[2], np.ones(nj, bool))
    data = _Data(robot.mj_model.nu, robot.mj_model.nv)
    idx = np.asarray(robot.ctrl_index)
    zero, one = np.zeros(nj), np.ones(nj)
    applied = []
    for tick in range(40):
        cmd = zero if tick < 5 else one
        for _ in range(2):
            act.apply(None, data, cmd, idx)
            applied.append(data.ctrl[idx[0]])
    applied = np.array(applied)
    start = 2 * (5 + 2)  # the step reaches the lag 2 ticks late
    assert np.all(applied[:start] == 0.0)
    a = 1 - math.exp(-2 * math.pi * 10.0 * 0.001)
    n = np.arange(1, len(applied) - start + 1)
    np.testing.assert_allclose(applied[start:], 1 - (1 - a) ** n, rtol=1e-12)


def test_actuator_stiction_band_and_limits():
    robot = load_robot("valkyrie_scale")
    nj = robot.n_joints
    spec = ActuationSpec(coulomb_nm=1.0, stiction_nm=4.0, torque_limit_scale=0.5)
    act = Actuator(spec, robot, 1, 0.001, streams(0)[2], np.ones(nj, bool))
    data = _Data(robot.mj_model.nu, robot.mj_model.nv)
    idx = np.asarray(robot.ctrl_index)
    cmd = np.full(nj, 2.0)
    cmd[0] = 1e4
    act.apply(None, data, cmd, idx)
    out = data.ctrl[idx]
    assert out[1] == 0.0  # at rest, 2 N m < the 3 N m band above Coulomb: lost
    assert out[0] == pytest.approx(0.5 * robot.torque_limit_nm[0] - 3.0)
    data.qvel[robot.mj_dof_index] = 1.0  # moving: no band
    act.apply(None, data, cmd, idx)
    assert data.ctrl[idx[1]] == 2.0


def test_sensor_latency_exact_without_noise():
    sensor = Sensor(SensingSpec(latency_ticks=3), 8, 7, streams(0)[1])
    q_out, v_out = np.empty(8), np.empty(7)
    for k in range(10):
        q = np.zeros(8)
        q[6] = 1.0
        q[7] = k
        sensor.measure(0.0, q, np.full(7, float(k)), q_out, v_out)
        assert q_out[7] == max(0, k - 3) and v_out[0] == max(0, k - 3)


def test_sensor_noise_statistics_and_seed():
    spec = SensingSpec(joint_velocity_noise_radps=0.1)
    a, b = (Sensor(spec, 8, 7, streams(s)[1]) for s in (1, 1))
    errs = []
    for _ in range(4000):
        q = np.zeros(8)
        q[6] = 1.0
        qa, va, qb, vb = np.empty(8), np.empty(7), np.empty(8), np.empty(7)
        a.measure(0, q, np.zeros(7), qa, va)
        b.measure(0, q, np.zeros(7), qb, vb)
        assert np.array_equal(va, vb) and np.array_equal(qa, q)
        errs.append(va[6])
    assert np.std(errs) == pytest.approx(0.1, rel=0.05)


def test_base_velocity_noise_moves_the_measured_icp_by_sigma_over_omega():
    """The ICP the height law tests (experiments/model_gap 2b): base linear velocity noise
    σ (Pinocchio's local frame) reaches the CoM velocity as R σ-noise exactly (joints and
    base at rest: ċ = R v_base), so the ICP offset ċ/ω has σ/ω per world axis (Eq. 2-9)."""
    robot = load_robot("valkyrie_scale")
    qpos, _ = robot.standing_state()
    q = robot.q_pin(qpos)
    v = np.zeros(robot.nv)
    sigma = 0.03
    sensor = Sensor(SensingSpec(base_velocity_noise_mps=sigma), robot.nq, robot.nv, streams(0)[1])
    model = robot.pin_model
    data = model.createData()
    q_out, v_out = np.empty(robot.nq), np.empty(robot.nv)
    offsets = []
    for _ in range(2000):
        sensor.measure(0.0, q, v, q_out, v_out)
        assert np.array_equal(q_out, q) and not v_out[3:].any()
        pin.centerOfMass(model, data, q_out, v_out, False)
        rot = pin.Quaternion(q_out[6], *q_out[3:6]).toRotationMatrix()
        np.testing.assert_allclose(data.vcom[0], rot @ v_out[:3], atol=1e-12)
        omega = math.sqrt(GRAVITY_MPS2 / data.com[0][2])
        offsets.append(data.vcom[0][:2] / omega)
    std = np.std(np.array(offsets), axis=0)
    omega = math.sqrt(GRAVITY_MPS2 / data.com[0][2])
    np.testing.assert_allclose(std, sigma / omega, rtol=0.06)  # 2000 draws: SE of a std 1.6 %


def test_model_error_com_bias_and_masses_exact():
    robot = load_robot("valkyrie_scale")
    q0 = robot.q_pin(robot.standing_state()[0])
    spec = HardwareSpec(sensing=SensingSpec(com_bias_m=(0.02, -0.01)),
                        model=ModelErrorSpec(mass_scale=1.1, links=(LinkErrorSpec("torso", 3.0, (0.0, 0.0, 0.0)),)))
    draw = draw_parameters(spec, streams(0)[0])
    assert draw.mass_scale == 1.1 and draw.com_bias_m == (0.02, -0.01)
    ctrl = controller_robot(robot, spec, draw)
    assert ctrl.total_mass_kg == pytest.approx(1.1 * robot.total_mass_kg + 3.0, rel=1e-12)
    assert robot.total_mass_kg == pytest.approx(float(pin.computeTotalMass(robot.pin_model)))  # untouched
    # the CoM bias alone: the whole-body CoM moves by exactly b (any posture)
    only_bias = HardwareSpec(sensing=SensingSpec(com_bias_m=(0.02, -0.01)))
    biased = controller_robot(robot, only_bias, draw_parameters(only_bias, streams(0)[0]))
    for q in (q0, pin.randomConfiguration(robot.pin_model, -0.3 * np.ones(robot.nq), 0.3 * np.ones(robot.nq))):
        q = q.copy()
        q[3:7] = (0, 0, 0, 1)
        c_true = pin.centerOfMass(robot.pin_model, robot.pin_model.createData(), q)
        c_ctrl = pin.centerOfMass(biased.pin_model, biased.pin_model.createData(), q)
        np.testing.assert_allclose(c_ctrl - c_true, [0.02, -0.01, 0.0], atol=1e-12)
    # a link's CoM offset moves the whole-body CoM by m_link δ / M
    body = mujoco.mj_name2id(robot.mj_model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    m_link = float(robot.mj_model.body_mass[body])
    off = HardwareSpec(model=ModelErrorSpec(links=(LinkErrorSpec("torso", 0.0, (0.05, 0.0, 0.0)),)))
    moved = controller_robot(robot, off, draw_parameters(off, streams(0)[0]))
    q = q0.copy()
    q[3:7] = (0, 0, 0, 1)
    d = (pin.centerOfMass(moved.pin_model, moved.pin_model.createData(), q)
         - pin.centerOfMass(robot.pin_model, robot.pin_model.createData(), q))
    assert d[0] == pytest.approx(m_link * 0.05 / robot.total_mass_kg, rel=1e-6)


def test_ground_friction_on_a_copy_only():
    robot = load_robot("valkyrie_scale")
    before = robot.mj_model.geom_friction.copy()
    sc = scenario(hardware={"ground": {"friction": 0.3}, "actuation": {"coulomb_nm": 1.5}})
    from vhip_wbc.trial import assemble

    trial = assemble(sc)
    m = trial.sim.model
    assert m is not robot.mj_model
    ground = np.asarray(robot.mj_ground_geom_ids)
    assert np.all(m.geom_friction[ground, 0] == 0.3)
    assert np.all(m.geom_friction[np.concatenate(robot.mj_foot_geom_ids), 0] == 0.3)
    assert np.all(m.dof_frictionloss[robot.mj_dof_index] == 1.5)
    np.testing.assert_array_equal(robot.mj_model.geom_friction, before)
    assert build_hardware(None, robot, 0.002, 0.001) is None


# ------------------------------------------------------------------ trials


def _result(sc):
    from vhip_wbc.trial import run_trial

    d = run_trial(sc).to_dict()
    d.pop("wall_s")
    return d


@pytest.mark.slow
def test_no_or_empty_hardware_section_is_bit_identical():
    plain = _result(scenario())
    assert _result(scenario(hardware={})) == plain
    assert _result(scenario(hardware={"seed": 7})) == plain


@pytest.mark.slow
def test_hardware_is_deterministic_per_seed_and_logged():
    from vhip_wbc.trial import assemble, simulate

    sc = scenario(hardware={"preset": "valkyrie_sea", "seed": 3})
    a, b = simulate(assemble(sc)), simulate(assemble(sc))
    ra, rb = dict(a.result), dict(b.result)
    ra.pop("wall_s"), rb.pop("wall_s")
    assert ra == rb
    assert np.array_equal(a.recorder.trimmed("qpos"), b.recorder.trimmed("qpos"))
    applied = a.recorder.signal("hardware/tau_applied_nm")
    cmd = a.recorder.trimmed("tau_applied")
    assert applied.shape == cmd.shape and np.isfinite(applied[1:]).all()
    assert not np.allclose(applied[1:], cmd[1:])  # lag, delay and noise: not the command
    assert ra["controller_summary"]["hardware"]["preset"] == "valkyrie_sea"
    other = simulate(assemble(scenario(hardware={"preset": "valkyrie_sea", "seed": 4})))
    assert not np.array_equal(other.recorder.trimmed("qpos"), a.recorder.trimmed("qpos"))


def test_load_scenario_with_preset_cli_override():
    sc = load_scenario(SCENARIO, ["hardware.preset=valkyrie_sea"])
    assert sc.hardware.enabled and sc.hardware.sensing.latency_ticks == 2
