"""The run summary's figures from chunks, driver and policy diagnostics and TCR scores."""

from __future__ import annotations

import pytest

from audio_vla_core.run_summary import DRIVER_STATUS, RunSummary


def test_executed_rate_is_the_growth_of_the_drivers_chunk_counter() -> None:
    s = RunSummary()
    for t in range(4):  # holding while the policy warms up
        s.add_status(DRIVER_STATUS, 100.0 + t, "ok", {"sent_chunk": "0", "sent_hold": str(25 * t)})
    for t in range(4, 15):  # then 1 Hz reports while 25 chunk actions a second go out
        s.add_status(DRIVER_STATUS, 100.0 + t, "ok", {"sent_chunk": str(10 + 25 * (t - 4)),
                                                      "sent_hold": str(75 + (t == 14) * 3)})
    d = s.as_dict()
    assert d["executed_action_rate_hz"] == pytest.approx(25.0)
    assert d["executed_actions"] == 260
    assert d["hold_ticks"] == 3  # while executing; the warm-up's holds are not a stall


def test_a_restarted_driver_starts_its_counter_over() -> None:
    s = RunSummary()
    s.add_status(DRIVER_STATUS, 0.0, "ok", {"sent_chunk": "500"})
    s.add_status(DRIVER_STATUS, 1.0, "ok", {"sent_chunk": "3"})  # counters reset
    s.add_status(DRIVER_STATUS, 2.0, "ok", {"sent_chunk": "28"})
    s.add_status(DRIVER_STATUS, 4.0, "ok", {"sent_chunk": "78"})
    assert s.as_dict()["executed_action_rate_hz"] == pytest.approx(25.0)


def test_a_second_driver_on_the_domain_does_not_mix_into_the_rate() -> None:
    s = RunSummary()
    for t in range(10):  # this run's arm executes 25 a second; a stray one reports a constant
        s.add_status(DRIVER_STATUS, float(t), "ok", {"sent_chunk": str(25 * t)}, "slcan:/run/piper")
        s.add_status(DRIVER_STATUS, t + 0.5, "ok", {"sent_chunk": "7"}, "can:can0")
    d = s.as_dict()
    assert d["executed_action_rate_hz"] == pytest.approx(25.0)
    assert d["executed_actions"] == 225 and d["arms_reporting"] == 2


def test_the_simulators_slowest_moment_is_reported() -> None:
    s = RunSummary()
    for rtf, lag in (("1.000", "0.002"), ("0.610", "0.180"), ("0.950", "0.150")):
        s.add_status("workcell: workcell", 1.0, "running",
                     {"real_time_factor": rtf, "lag_s": lag})
    d = s.as_dict()
    assert d["sim_real_time_factor_min"] == 0.61 and d["sim_lag_max_s"] == 0.18
    assert "simulator                real-time factor min 0.61, lag max 0.180 s" in s.lines()


def test_chunk_delays_policy_figures_and_tcr() -> None:
    s = RunSummary()
    for k in range(26):
        s.add_chunk(10.0 + k * 0.2, 10.0 + k * 0.2 - (0.010 if k % 2 else 0.020))
    s.add_status("policy: policy", 1.0, "running",
                 {"latency_p50_ms": "14.0", "latency_p99_ms": "19.5",
                  "observation_age_max_ms": "33.1", "refusals": "2", "waiting_ticks": "4"})
    s.add_status("camera: something else", 1.0, "ok", {"latency_p50_ms": "99"})
    s.add_tcr("EAWM", 0.5, 5.0, 10.0, final=False)
    d = s.as_dict()
    assert d["chunks"] == 26 and d["chunk_rate_hz"] == pytest.approx(5.0)
    assert d["observation_to_chunk_p50_ms"] == pytest.approx(15.0)
    assert d["inference_p50_ms"] == 14.0 and d["inference_p99_ms"] == 19.5
    assert d["observation_age_max_ms"] == 33.1 and d["refusals"] == 2
    assert d["waiting_ticks"] == 4 and d["sim_real_time_factor_min"] is None
    lines = "\n".join(s.lines())
    assert "refused observations     2 (policy: running)" in lines
    assert "simulator" not in lines
    assert "chunks produced          26 (5.00 Hz)" in lines
    assert "TCR                      0.50 (EAWM: 5 of 10, live)" in lines


def test_an_empty_run_says_what_is_missing() -> None:
    lines = "\n".join(RunSummary().lines())
    assert "chunks produced          0 (n/a)" in lines
    assert "executed action rate     n/a (0 chunk actions, 0 hold ticks since)" in lines
    assert "TCR                      no scorer in this run" in lines


def test_the_shutdown_after_the_last_chunk_ran_out_does_not_count() -> None:
    s = RunSummary()
    for k in range(50):  # 10 s of chunks, five a second, each running 1 s
        s.add_chunk(100.05 + 0.2 * k, 100.0 + 0.2 * k, horizon_s=0.96)
    sent = [0, 25, 50, 60, 85, 110, 135, 160, 185, 210, 235, 260, 260, 260]
    for t, n in enumerate(sent):  # a 0.6 s stall at 102-103 s; the policy stopped at 109.8 s
        s.add_status(DRIVER_STATUS, 100.0 + t, "ok",
                     {"sent_chunk": str(n), "sent_hold": str(15 * (t >= 3) + 25 * max(t - 11, 0))})
    d = s.as_dict()
    assert d["executed_action_rate_hz"] == pytest.approx((235 - 25) / 9)  # the stall counts
    assert d["executed_actions"] == 260
    assert d["hold_ticks"] == 15  # the holds while the driver outlived the policy do not


def test_a_driver_stopped_before_the_last_chunk_ran_out_does_not_dilute_the_rate() -> None:
    s = RunSummary()
    s.add_chunk(110.05, 110.0, horizon_s=0.96)  # the last chunk runs until 110.96 s
    for t in range(11):  # the driver stopped at 110.0 s and reported once more at 110.9 s
        s.add_status(DRIVER_STATUS, 100.0 + t, "ok", {"sent_chunk": str(25 * t)})
    s.add_status(DRIVER_STATUS, 110.9, "ok", {"sent_chunk": "250"})
    assert s.as_dict()["executed_action_rate_hz"] == pytest.approx(25.0)
