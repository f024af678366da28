"""The vendor's own SDK (piper_sdk 0.6.2, unmodified) as an independent client of piper-sim.

It opens the SLCAN pty with python-can's ``slcan`` interface (``CreateCanBus(bustype="slcan")``),
decodes our feedback with its own parser and drives the simulated arm with its own encoder.
"""
from __future__ import annotations

import time

import pytest
from piper_sdk import C_PiperInterface_V2

from support.processes import wait_for


# The SDK itself still passes python-can's deprecated ``bustype`` argument.
@pytest.mark.filterwarnings("ignore:The 'bustype' argument is deprecated:DeprecationWarning")
def test_vendor_sdk_reads_feedback_and_drives_the_simulated_arm(piper_sim) -> None:
    sim = piper_sim("--driver-info-hz", "0")  # 1,660 frames/s: the SDK keeps up on a busy machine
    piper = C_PiperInterface_V2(str(sim.path), judge_flag=False, can_auto_init=False)
    piper.CreateCanBus(str(sim.path), bustype="slcan", expected_bitrate=1_000_000,
                       judge_flag=False)  # python-can waits 2 s after opening a serial port
    piper.ConnectPort()
    try:
        wait_for(lambda: piper.GetArmJointMsgs().Hz > 100, 10.0, "SDK sees joint feedback")
        status = piper.GetArmStatus().arm_status
        assert (status.ctrl_mode, status.arm_status, status.mode_feed) == (0x00, 0x00, 0x01)
        pose = piper.GetArmEndPoseMsgs().end_pose  # zero pose, vendor units 0.001 mm / deg
        assert (pose.X_axis, pose.Y_axis, pose.Z_axis) == (56128, 0, 213266)
        assert (pose.RX_axis, pose.RY_axis, pose.RZ_axis) == (0, 85000, 0)
        assert piper.GetArmEnableStatus() == [False] * 6

        piper.EnableArm(7)
        wait_for(lambda: piper.GetArmEnableStatus() == [True] * 6, 5.0, "motors enabled")
        target = (30000, 45000, -20000, 10000, 5000, -15000)  # 0.001 deg
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline:
            piper.MotionCtrl_2(0x01, 0x01, 100, 0x00)
            piper.JointCtrl(*target)
            piper.GripperCtrl(40000, 1000, 0x01, 0)
            joints = piper.GetArmJointMsgs().joint_state
            if (joints.joint_1, joints.joint_2, joints.joint_3, joints.joint_4, joints.joint_5,
                    joints.joint_6) == target:
                break
            time.sleep(0.02)
        joints = piper.GetArmJointMsgs().joint_state
        assert (joints.joint_1, joints.joint_2, joints.joint_3, joints.joint_4, joints.joint_5,
                joints.joint_6) == target
        wait_for(lambda: piper.GetArmGripperMsgs().gripper_state.grippers_angle == 40000, 3.0,
                 "gripper at 40 mm")
        assert piper.GetArmStatus().arm_status.ctrl_mode == 0x01
    finally:
        piper.DisconnectPort()
    frames = {(s.can_id, s.data.hex().upper()) for s in sim.sent()}
    assert (0x471, "0702000000000000") in frames
    assert (0x151, "0101640000000000") in frames
    assert (0x155, "000075300000AFC8") in frames  # 30000, 45000 big-endian
    assert (0x159, "00009C4003E80100") in frames  # 40000 um, 1000 mN*m, enable
