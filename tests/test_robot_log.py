"""RobotLog: the one shape every log reader returns; bad logs are one clear UserError."""

import numpy as np
import pytest

from syntrack.errors import UserError
from syntrack.robot_log import RobotLog


def _signals(n=100):
    t = np.arange(n) * 0.005
    return dict(t_s=t, tau_right_Nm=np.sin(t), tau_left_Nm=np.cos(t), v_m_s=0.1 * t,
                omega_rad_s=np.zeros(n))


def test_a_complete_log_is_kept_read_only_and_reports_its_wheel_signals():
    log = RobotLog("test", **_signals(), phi_right_rad=np.zeros(100), phi_left_rad=np.ones(100))
    assert log.n_samples == 100 and log.has_wheel_speeds
    assert not log.t_s.flags.writeable
    assert not RobotLog("test", **_signals()).has_wheel_speeds


@pytest.mark.parametrize(("change", "message"), [
    ({"tau_left_Nm": None}, "the log has no tau_left_Nm"),
    ({"v_m_s": np.zeros(99)}, "v_m_s has 99 samples"),
    ({"omega_rad_s": np.full(100, np.nan)}, "omega_rad_s holds a value that is not finite"),
    ({"t_s": np.zeros(100)}, "t_s is not strictly increasing"),
    ({"tau_right_Nm": np.zeros((100, 2))}, "must be one column"),
])
def test_a_bad_log_is_one_user_error_naming_the_signal(change, message):
    with pytest.raises(UserError, match=message):
        RobotLog("bad.csv", **{**_signals(), **change})


def test_a_log_too_short_to_identify_from_is_refused():
    with pytest.raises(UserError, match="identification needs at least"):
        RobotLog("short", **_signals(5))
